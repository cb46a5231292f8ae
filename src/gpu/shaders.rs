//! Shader assembly: each pass is one entry-point file plus the pure modules it needs,
//! concatenated in dependency order. The pure modules (common, rng, sampling, intersect,
//! bsdf) have no bindings, so the shader unit tests link them on their own.

/// The WGSL modules, embedded at compile time.
pub mod modules {
    pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
    pub const RNG: &str = include_str!("../../shaders/rng.wgsl");
    pub const SAMPLING: &str = include_str!("../../shaders/sampling.wgsl");
    pub const INTERSECT: &str = include_str!("../../shaders/intersect.wgsl");
    pub const BSDF: &str = include_str!("../../shaders/bsdf.wgsl");
    pub const BINDINGS: &str = include_str!("../../shaders/bindings.wgsl");
    pub const SCENE: &str = include_str!("../../shaders/scene.wgsl");
    pub const LIGHTS: &str = include_str!("../../shaders/lights.wgsl");
    pub const PASS_TRACE_EYE_SUBPATHS: &str =
        include_str!("../../shaders/pass_trace_eye_subpaths.wgsl");
    pub const PASS_CONNECT_EYE_VERTICES: &str =
        include_str!("../../shaders/pass_connect_eye_vertices.wgsl");
    pub const PASS_ACCUMULATE_ITERATION: &str =
        include_str!("../../shaders/pass_accumulate_iteration.wgsl");
}

use modules::*;

/// The compute passes of one iteration, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pass {
    TraceEyeSubpaths,
    ConnectEyeVertices,
    AccumulateIteration,
}

impl Pass {
    pub const ALL: [Pass; 3] = [
        Pass::TraceEyeSubpaths,
        Pass::ConnectEyeVertices,
        Pass::AccumulateIteration,
    ];

    /// The entry point, which is also the pass's name in logs and stats.
    pub fn entry_point(self) -> &'static str {
        match self {
            Pass::TraceEyeSubpaths => "trace_eye_subpaths",
            Pass::ConnectEyeVertices => "connect_eye_vertices",
            Pass::AccumulateIteration => "accumulate_iteration",
        }
    }

    fn modules(self) -> &'static [&'static str] {
        match self {
            Pass::TraceEyeSubpaths => &[
                COMMON,
                RNG,
                SAMPLING,
                INTERSECT,
                BSDF,
                BINDINGS,
                SCENE,
                PASS_TRACE_EYE_SUBPATHS,
            ],
            Pass::ConnectEyeVertices => &[
                COMMON,
                RNG,
                SAMPLING,
                INTERSECT,
                BSDF,
                BINDINGS,
                SCENE,
                LIGHTS,
                PASS_CONNECT_EYE_VERTICES,
            ],
            Pass::AccumulateIteration => &[COMMON, BINDINGS, PASS_ACCUMULATE_ITERATION],
        }
    }
}

/// The full WGSL source of a pass.
pub fn pass_source(pass: Pass) -> String {
    pass.modules().join("\n")
}

/// The pure modules (no bindings), for shader unit tests.
pub fn pure_modules() -> String {
    [COMMON, RNG, SAMPLING, INTERSECT, BSDF].join("\n")
}

/// The pure modules plus the scene bindings and queries (BVH traversal, lights), for tests
/// that trace rays against an uploaded scene.
pub fn scene_modules() -> String {
    [
        COMMON, RNG, SAMPLING, INTERSECT, BSDF, BINDINGS, SCENE, LIGHTS,
    ]
    .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pass_validates_with_naga() {
        for pass in Pass::ALL {
            let src = pass_source(pass);
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{}: {}", pass.entry_point(), e.emit_to_string(&src)));
            let mut validator = naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::default(),
            );
            validator
                .validate(&module)
                .unwrap_or_else(|e| panic!("{}: {}", pass.entry_point(), e.emit_to_string(&src)));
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
