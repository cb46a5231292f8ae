//! Shader assembly: each pass is one entry-point file plus the modules it needs, concatenated
//! in dependency order, with the splat module chosen at pipeline creation. The pure modules
//! (common, rng, sampling, intersect, bsdf, bsdf_transmission, mis, scatter) have no bindings, so the shader unit tests
//! link them on their own.

/// The WGSL modules, embedded at compile time.
pub mod modules {
    pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
    pub const RNG: &str = include_str!("../../shaders/rng.wgsl");
    pub const SAMPLING: &str = include_str!("../../shaders/sampling.wgsl");
    pub const INTERSECT: &str = include_str!("../../shaders/intersect.wgsl");
    pub const BSDF: &str = include_str!("../../shaders/bsdf.wgsl");
    pub const BSDF_TRANSMISSION: &str = include_str!("../../shaders/bsdf_transmission.wgsl");
    pub const MIS: &str = include_str!("../../shaders/mis.wgsl");
    pub const SCATTER: &str = include_str!("../../shaders/scatter.wgsl");
    pub const BINDINGS: &str = include_str!("../../shaders/bindings.wgsl");
    pub const SCENE: &str = include_str!("../../shaders/scene.wgsl");
    pub const TEXTURES: &str = include_str!("../../shaders/textures.wgsl");
    pub const ENVIRONMENT: &str = include_str!("../../shaders/environment.wgsl");
    pub const LIGHTS: &str = include_str!("../../shaders/lights.wgsl");
    pub const CAMERA: &str = include_str!("../../shaders/camera.wgsl");
    pub const PATH_VERTEX: &str = include_str!("../../shaders/path_vertex.wgsl");
    pub const DIRECT_TECHNIQUES: &str = include_str!("../../shaders/direct_techniques.wgsl");
    pub const SPLAT_FLOAT: &str = include_str!("../../shaders/splat_float.wgsl");
    pub const SPLAT_FIXED: &str = include_str!("../../shaders/splat_fixed.wgsl");
    pub const SHADOW_RAY_QUEUE: &str = include_str!("../../shaders/shadow_ray_queue.wgsl");
    pub const STRATEGIES: &str = include_str!("../../shaders/strategies.wgsl");
    pub const STRATEGIES_OFF: &str = include_str!("../../shaders/strategies_off.wgsl");
    pub const PASS_TRACE_LIGHT_SUBPATHS: &str =
        include_str!("../../shaders/pass_trace_light_subpaths.wgsl");
    pub const PASS_TRACE_EYE_SUBPATHS: &str =
        include_str!("../../shaders/pass_trace_eye_subpaths.wgsl");
    pub const PASS_CONNECT_EYE_VERTICES: &str =
        include_str!("../../shaders/pass_connect_eye_vertices.wgsl");
    pub const PASS_SPLAT_LIGHT_VERTICES: &str =
        include_str!("../../shaders/pass_splat_light_vertices.wgsl");
    pub const PASS_SUM_EYE_CONTRIBUTIONS: &str =
        include_str!("../../shaders/pass_sum_eye_contributions.wgsl");
    pub const PASS_RESOLVE_ITERATION: &str =
        include_str!("../../shaders/pass_resolve_iteration.wgsl");
}

use super::binding_parts::BindingParts;
use modules::*;

/// How the atomic splat buffer adds: `atomic<f32>` where the adapter has
/// SHADER_FLOAT32_ATOMIC, 64-bit fixed point in u32 pairs everywhere else.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SplatMode {
    Float,
    Fixed,
}

impl SplatMode {
    fn module(self) -> &'static str {
        match self {
            SplatMode::Float => SPLAT_FLOAT,
            SplatMode::Fixed => SPLAT_FIXED,
        }
    }

    /// Bytes per splat entry (three channels).
    pub fn entry_bytes(self) -> u64 {
        let [main, blue] = self.binding_entry_bytes();
        main + blue
    }

    /// Bytes per entry in each of the two splat bindings (8 and 12): fixed point keeps B's
    /// pair apart so that neither binding needs more than 16 bytes an entry.
    pub fn binding_entry_bytes(self) -> [u64; 2] {
        match self {
            SplatMode::Float => [12, 0],
            SplatMode::Fixed => [16, 8],
        }
    }
}

/// The compute passes of one iteration, in order. The first five run per wave of pixels; the
/// resolve pass runs once over the whole image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pass {
    TraceLightSubpaths,
    TraceEyeSubpaths,
    ConnectEyeVertices,
    SplatLightVertices,
    SumEyeContributions,
    ResolveIteration,
}

/// Where a pass's module list takes the splat module and the strategy-image module, both
/// chosen at pipeline creation.
const SPLAT_SLOT: &str = "// <splat module>";
const STRATEGIES_SLOT: &str = "// <strategies module>";

impl Pass {
    pub const ALL: [Pass; 6] = [
        Pass::TraceLightSubpaths,
        Pass::TraceEyeSubpaths,
        Pass::ConnectEyeVertices,
        Pass::SplatLightVertices,
        Pass::SumEyeContributions,
        Pass::ResolveIteration,
    ];

    /// The entry point, which is also the pass's name in logs and stats.
    pub fn entry_point(self) -> &'static str {
        match self {
            Pass::TraceLightSubpaths => "trace_light_subpaths",
            Pass::TraceEyeSubpaths => "trace_eye_subpaths",
            Pass::ConnectEyeVertices => "connect_eye_vertices",
            Pass::SplatLightVertices => "splat_light_vertices",
            Pass::SumEyeContributions => "sum_eye_contributions",
            Pass::ResolveIteration => "resolve_iteration",
        }
    }

    /// The modules in dependency order, with the slots for the chosen modules.
    fn modules(self) -> &'static [&'static str] {
        match self {
            Pass::TraceLightSubpaths => &[
                COMMON,
                RNG,
                SAMPLING,
                INTERSECT,
                BSDF,
                BSDF_TRANSMISSION,
                MIS,
                SCATTER,
                BINDINGS,
                SCENE,
                TEXTURES,
                ENVIRONMENT,
                LIGHTS,
                PASS_TRACE_LIGHT_SUBPATHS,
            ],
            Pass::TraceEyeSubpaths => &[
                COMMON,
                RNG,
                SAMPLING,
                INTERSECT,
                BSDF,
                BSDF_TRANSMISSION,
                MIS,
                SCATTER,
                BINDINGS,
                SCENE,
                TEXTURES,
                ENVIRONMENT,
                LIGHTS,
                CAMERA,
                PATH_VERTEX,
                SPLAT_SLOT,
                STRATEGIES_SLOT,
                DIRECT_TECHNIQUES,
                PASS_TRACE_EYE_SUBPATHS,
            ],
            Pass::ConnectEyeVertices => &[
                COMMON,
                RNG,
                SAMPLING,
                INTERSECT,
                BSDF,
                BSDF_TRANSMISSION,
                MIS,
                BINDINGS,
                SCENE,
                TEXTURES,
                ENVIRONMENT,
                LIGHTS,
                PATH_VERTEX,
                SPLAT_SLOT,
                STRATEGIES_SLOT,
                DIRECT_TECHNIQUES,
                SHADOW_RAY_QUEUE,
                PASS_CONNECT_EYE_VERTICES,
            ],
            Pass::SplatLightVertices => &[
                COMMON,
                RNG,
                SAMPLING,
                INTERSECT,
                BSDF,
                BSDF_TRANSMISSION,
                MIS,
                BINDINGS,
                SCENE,
                TEXTURES,
                CAMERA,
                PATH_VERTEX,
                SPLAT_SLOT,
                STRATEGIES_SLOT,
                SHADOW_RAY_QUEUE,
                PASS_SPLAT_LIGHT_VERTICES,
            ],
            Pass::SumEyeContributions => &[COMMON, BINDINGS, PASS_SUM_EYE_CONTRIBUTIONS],
            Pass::ResolveIteration => &[
                COMMON,
                BINDINGS,
                SPLAT_SLOT,
                STRATEGIES_SLOT,
                PASS_RESOLVE_ITERATION,
            ],
        }
    }
}

/// The full WGSL source of a pass, with the given splat module, and with the strategy-image
/// bookkeeping only when `strategies` is on.
/// The scene arrays' accessors follow bindings.wgsl, for the way `parts` cuts the arrays.
pub fn pass_source(
    pass: Pass,
    splat: SplatMode,
    strategies: bool,
    parts: &BindingParts,
    traversal_stack: u32,
) -> String {
    let accessors = parts.wgsl();
    pass.modules()
        .iter()
        .map(|&m| match m {
            SPLAT_SLOT => splat.module().to_string(),
            STRATEGIES_SLOT if strategies => STRATEGIES.to_string(),
            STRATEGIES_SLOT => STRATEGIES_OFF.to_string(),
            BINDINGS => format!("{BINDINGS}\n{accessors}"),
            SCENE => scene_module(traversal_stack),
            _ => m.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The pure modules (no bindings), for shader unit tests.
pub fn pure_modules() -> String {
    [
        COMMON,
        RNG,
        SAMPLING,
        INTERSECT,
        BSDF,
        BSDF_TRANSMISSION,
        MIS,
        SCATTER,
    ]
    .join("\n")
}

/// scene.wgsl with its traversal stack of `entries` (a scene's `WideBvh::traversal_stack`).
fn scene_module(entries: u32) -> String {
    format!("const TRAVERSAL_STACK: u32 = {entries}u;\n{SCENE}")
}

/// The pure modules plus the scene bindings and queries (BVH traversal, lights), for kernels
/// that trace rays against an uploaded scene cut into `parts`, with a traversal stack of
/// `traversal_stack` entries.
pub fn scene_modules(parts: &BindingParts, traversal_stack: u32) -> String {
    [
        COMMON,
        RNG,
        SAMPLING,
        INTERSECT,
        BSDF,
        BSDF_TRANSMISSION,
        MIS,
        BINDINGS,
        &parts.wgsl(),
        &scene_module(traversal_stack),
        TEXTURES,
        ENVIRONMENT,
        LIGHTS,
    ]
    .join("\n")
}

/// Parses and validates WGSL with naga, panicking with its report (for unit tests).
#[cfg(test)]
pub fn validated_module(src: &str, capabilities: naga::valid::Capabilities) -> naga::Module {
    let module =
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities)
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    module
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::bvh_wide::TRAVERSAL_STACK;

    #[test]
    fn every_pass_validates_with_naga() {
        // Whole arrays, and every split array in several parts.
        let split = BindingParts::plan([36, 65, 65, 65], 1000, "limit", 20).unwrap();
        assert_eq!(split.extra_bindings(), 8);
        for (pass, splat, strategies, parts) in Pass::ALL.into_iter().flat_map(|p| {
            [SplatMode::Float, SplatMode::Fixed]
                .into_iter()
                .flat_map(move |m| [(p, m, false), (p, m, true)])
                .flat_map(move |(p, m, st)| {
                    [(p, m, st, BindingParts::default()), (p, m, st, split)]
                })
        }) {
            let src = pass_source(pass, splat, strategies, &parts, TRAVERSAL_STACK);
            let module = validated_module(
                &src,
                naga::valid::Capabilities::default()
                    | naga::valid::Capabilities::SHADER_FLOAT32_ATOMIC,
            );
            assert!(
                module
                    .entry_points
                    .iter()
                    .any(|e| e.name == pass.entry_point()),
                "{} has no entry point of its name",
                pass.entry_point()
            );
        }
    }
}
