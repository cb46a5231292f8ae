// common.wgsl: constants, the structs shared with the CPU (their layouts are checked against
// the Rust structs by a test), and small helpers. Pure: no bindings.

const PI: f32 = 3.14159265358979;
const INV_PI: f32 = 0.318309886183791;
const INV_4PI: f32 = 0.0795774715459477;
const F32_MAX: f32 = 3.40282e38;
const INVALID: u32 = 0xffffffffu;

// BSDF kinds (src/gpu/layout.rs GpuMaterial::kind).
const BSDF_LAMBERT: u32 = 0u;
const BSDF_SMOOTH_CONDUCTOR: u32 = 1u;
const BSDF_ROUGH_CONDUCTOR: u32 = 2u;
const BSDF_SMOOTH_DIELECTRIC: u32 = 3u;
const BSDF_THIN_DIELECTRIC: u32 = 4u;
const BSDF_PLASTIC: u32 = 5u;
const BSDF_METALLIC_ROUGHNESS: u32 = 6u;
const BSDF_ROUGH_DIELECTRIC: u32 = 7u;

// The scene's features (src/render/features.rs): pipeline-overridable, so a kernel built
// for a scene without, say, glass keeps no glass code once the driver folds the constants.
// Every case of a BSDF or light switch is guarded by its constant. The defaults (all true)
// are the unspecialised kernels, and what the shader unit tests link.
override HAS_LAMBERT: bool = true;
override HAS_SMOOTH_CONDUCTOR: bool = true;
override HAS_ROUGH_CONDUCTOR: bool = true;
override HAS_SMOOTH_DIELECTRIC: bool = true;
override HAS_THIN_DIELECTRIC: bool = true;
override HAS_PLASTIC: bool = true;
override HAS_METALLIC_ROUGHNESS: bool = true;
// Rough transmission (Walter et al. 2007): the rough-dielectric kind, and the transmitting
// share of metallic-roughness materials.
override HAS_ROUGH_DIELECTRIC: bool = true;
// Texture lookups (any material texture or vertex colour) and normal maps (textures.wgsl).
override HAS_TEXTURES: bool = true;
override HAS_NORMAL_MAPS: bool = true;
// KHR_materials_specular's textures (textures.wgsl). On lavapipe a texture lookup that no
// lane takes still costs much of its price, so each optional slot is compiled in only for
// scenes that use it; the transmission texture goes with HAS_ROUGH_DIELECTRIC.
override HAS_SPECULAR_TEXTURES: bool = true;
// Alpha coverage tests in traversal (some material is alphaMode MASK or BLEND).
override HAS_ALPHA: bool = true;
override HAS_AREA_LIGHTS: bool = true;
override HAS_POINT_LIGHTS: bool = true;
override HAS_SPOT_LIGHTS: bool = true;
override HAS_DIRECTIONAL_LIGHTS: bool = true;
override HAS_BACKGROUND: bool = true;
// The background is an environment map (environment.wgsl), not a constant colour.
override HAS_ENVIRONMENT_MAP: bool = true;

// Light kinds (src/gpu/layout.rs GpuLight::kind).
const LIGHT_AREA: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;
const LIGHT_DIRECTIONAL: u32 = 3u;
const LIGHT_BACKGROUND: u32 = 4u;

// Transport direction, for the adjoint BSDF (refraction scales radiance by 1/η² only).
const MODE_RADIANCE: u32 = 0u;
const MODE_IMPORTANCE: u32 = 1u;

// A material as the BSDFs read it, unpacked from its 64-byte storage form
// (`PackedMaterial`, `load_material`).
struct Material {
    base_color: vec4<f32>,   // rgb; a = coverage (alpha factor × texture × vertex colour)
    emission: vec4<f32>,     // rgb radiance; a = normal map scale
    // Plastic, metallic-roughness: the dielectric coat's Schlick Fresnel, F0 in rgb (from the
    // IOR and KHR_materials_specular's colour and factor) and F90 in a (the specular factor).
    coat: vec4<f32>,
    alpha: f32,              // GGX alpha = roughness²
    ior: f32,
    metallic: f32,           // metallic-roughness: the metal's share
    transmission: f32,       // metallic-roughness: the dielectric's transmitting share
    kind: u32,
    double_sided: u32,
    thin_walled: u32,        // transmission without KHR_materials_volume: no bending
    alpha_mode: u32,         // ALPHA_* (coverage test in traversal)
    alpha_cutoff: f32,
}

// The storage form of a Material (src/gpu/layout.rs GpuMaterial), 64 bytes: the coat as four
// 16-bit unorms (its values lie in [0, 1]; half floats would need a shader capability that not
// every device has) and the small enums in one word. A wider struct (80 bytes) measured 5–10% slower in
// BPT on the Cornell box, which reads materials at every connection.
struct PackedMaterial {
    base_color: vec4<f32>,
    emission: vec4<f32>,
    alpha: f32,
    ior: f32,
    coat: vec2<u32>,         // pack2x16unorm (F0.r, F0.g), (F0.b, F90)
    flags: u32,              // bits 0–7 kind, 8 double-sided, 9–10 alpha mode, 11 thin-walled
    metallic: f32,
    transmission: f32,
    alpha_cutoff: f32,
}

fn unpack_material(p: PackedMaterial) -> Material {
    let c = vec4<f32>(unpack2x16unorm(p.coat.x), unpack2x16unorm(p.coat.y));
    return Material(p.base_color, p.emission, c, p.alpha, p.ior, p.metallic, p.transmission,
        p.flags & 0xffu, (p.flags >> 8u) & 1u, (p.flags >> 11u) & 1u, (p.flags >> 9u) & 3u, p.alpha_cutoff);
}

const ALPHA_OPAQUE: u32 = 0u;
const ALPHA_MASK: u32 = 1u;
const ALPHA_BLEND: u32 = 2u;

struct Light {
    kind: u32,
    triangle: u32,           // area lights: triangle index (BVH order)
    double_sided: u32,
    pad0: u32,
    position: vec4<f32>,     // point/spot: xyz; area: w = area
    direction: vec4<f32>,    // spot: xyz axis, w = cos_outer; directional: travel direction
    radiance: vec4<f32>,     // rgb radiance / intensity / irradiance; w = pick probability
    params: vec4<f32>,       // spot: x = cos_inner; directional: xyz scene centre, w = scene radius
}

struct FrameParams {
    cam_origin: vec4<f32>,
    cam_right: vec4<f32>,    // scaled by tan(yfov/2)·aspect
    cam_up: vec4<f32>,       // scaled by tan(yfov/2)
    cam_forward: vec4<f32>,
    width: u32,
    height: u32,
    iteration: u32,
    seed: u32,
    max_depth: u32,
    pixel_offset: u32,       // first pixel of this wave
    pixel_count: u32,        // pixels in this wave
    light_count: u32,
    background_light: u32,   // index of the background in the light list, or INVALID
    rr_depth: u32,           // Russian roulette starts at this vertex depth
    sample_index: u32,       // 1-based count of samples in the running mean after this one
    light_path_offset: u32,  // first light subpath of this wave
    light_path_count: u32,   // light subpaths traced in this wave
    light_paths: u32,        // light subpaths per iteration, all waves (the t = 1 sample count)
    algorithm: u32,          // ALGORITHM_*
    mis_heuristic: u32,      // MIS_BALANCE or MIS_POWER
    image_plane_dist: f32,   // pinhole to image plane, in pixels: height / (2 tan(yfov/2))
    strategies: u32,         // techniques accumulated separately (0: none), from strategy_first
    strategy_first: u32,     // first technique index with a strategy image (strategies.wgsl)
    lights_base: u32,        // scene_tables: first vec4 of the lights (bindings.wgsl)
    alias_base: u32,         // scene_tables: first vec4 of the lights' alias table
    environment_base: u32,   // scene_tables: first vec4 of the environment map
    attributes_base: u32,    // surface_data: first vec4 of the triangles' attributes
    connections: u32,        // BPT: light vertices each eye vertex connects to (0: all)
    sampler: u32,            // SAMPLER_* (rng.wgsl)
    pad0: u32,               // to the struct's 16-byte alignment (176 bytes)
    pad1: u32,
    pad2: u32,
}

// Algorithms (src/render/mod.rs Algorithm): which passes run and which techniques compete.
const ALGORITHM_PT: u32 = 0u;   // eye subpaths, s = 0 and s = 1
const ALGORITHM_LT: u32 = 1u;   // light subpaths, t = 1 only (every technique has weight 1)
const ALGORITHM_BPT: u32 = 2u;  // every (s,t), MIS-weighted

// Path vertex flags.
const VERTEX_CONNECTABLE: u32 = 1u;   // the BSDF has a non-delta part: connections may end here
const VERTEX_EMITTER: u32 = 2u;       // light subpath slot 0: a point on an area light
// Slot 0's flags word also holds the subpath's length, from this bit up (bindings.wgsl).
const PATH_LENGTH_SHIFT: u32 = 16u;

// One stored subpath vertex, eye or light. Slot k of a subpath holds its vertex at depth k
// (light: slot 0 = the emitter point; eye: slot k = depth k+1, the camera is not stored).
struct PathVertex {
    position: vec4<f32>,     // xyz; w = bitcast triangle index, or INVALID for an escaped eye ray (xyz = direction)
    throughput: vec4<f32>,   // rgb subpath throughput up to (excluding) this vertex's BSDF; w = MIS dvcm
    wo: vec4<f32>,           // xyz unit direction towards the previous vertex; w = MIS dvc
    normals: vec4<u32>,      // x = oct(shading normal), y = oct(geometric normal), z = material, w = VERTEX_* flags
}

// bitcast<f32> of a word known only at run time. A NaN pattern such as INVALID must go
// through this, not into bitcast<f32> directly: a browser's WGSL compiler (Tint) evaluates
// the constant expression bitcast<f32>(INVALID) at shader creation and rejects the NaN.
fn f32_from_bits(bits: u32) -> f32 {
    return bitcast<f32>(bits);
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

fn is_finite3(v: vec3<f32>) -> bool {
    // NaN fails every comparison; the bound rejects ±Inf.
    return all(abs(v) <= vec3<f32>(F32_MAX));
}

fn sqr(x: f32) -> f32 {
    return x * x;
}

// Orthonormal basis around a unit normal (Duff et al., JCGT 2017).
struct Frame {
    t: vec3<f32>,
    b: vec3<f32>,
    n: vec3<f32>,
}

fn frame_from_normal(n: vec3<f32>) -> Frame {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    return Frame(
        vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        vec3<f32>(b, s + n.y * n.y * a, -n.y),
        n,
    );
}

fn to_local(f: Frame, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(v, f.t), dot(v, f.b), dot(v, f.n));
}

fn to_world(f: Frame, v: vec3<f32>) -> vec3<f32> {
    return v.x * f.t + v.y * f.b + v.z * f.n;
}

// Octahedral unit-vector encoding into 2×16 bits (Cigolle et al., JCGT 2014).
fn oct_encode(n: vec3<f32>) -> u32 {
    var p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if n.z < 0.0 {
        p = (1.0 - abs(p.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), p >= vec2<f32>(0.0));
    }
    return pack2x16snorm(p);
}

fn oct_decode(e: u32) -> vec3<f32> {
    let p = unpack2x16snorm(e);
    var n = vec3<f32>(p, 1.0 - abs(p.x) - abs(p.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}
