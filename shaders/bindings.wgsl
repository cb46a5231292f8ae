// bindings.wgsl: every buffer the passes share. Group 0 is the scene (read-only, uploaded
// once) and the per-wave parameters; group 1 is the per-iteration path state. The Rust side
// that creates them is src/gpu/pipelines.rs.

// A node of the 4-wide BVH (src/scene/bvh_wide.rs): its children's boxes per axis, and per
// child an interior node index (count 0), a leaf's first triangle (count ≥ 1 triangles), or
// nothing (count WIDE_EMPTY).
struct WideNode {
    lo_x: vec4<f32>,
    lo_y: vec4<f32>,
    lo_z: vec4<f32>,
    hi_x: vec4<f32>,
    hi_y: vec4<f32>,
    hi_z: vec4<f32>,
    child: vec4<u32>,
    count: vec4<u32>,
}

@group(0) @binding(0) var<uniform> params: FrameParams;
@group(0) @binding(1) var<storage, read> bvh_nodes: array<WideNode>;
// Three vec4 per triangle in BVH order: v0 (w = bitcast material), v1 (w = bitcast light
// index or INVALID), v2 (w = the ray-offset scales, offset_scale_decode in intersect.wgsl).
@group(0) @binding(2) var<storage, read> tri_geometry: array<vec4<f32>>;
// Per triangle: the octahedral-encoded vertex normals n0, n1, n2 (w unused).
@group(0) @binding(3) var<storage, read> tri_normals: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> materials: array<PackedMaterial>;
@group(0) @binding(5) var<storage, read> lights: array<Light>;
// The lights' alias table (src/scene/light_alias.rs): column i is light i with probability
// bitcast<f32>(x) and light y otherwise.
@group(0) @binding(6) var<storage, read> light_alias: array<vec2<u32>>;
// Textures (src/gpu/texture_buffers.rs has the layout): material texture slots, texture
// headers and RGBA8 texels, one u32 each; and per triangle in BVH order the interpolated
// vertex attributes (texture coordinates, colours, tangents). One-word dummies in scenes
// without textures.
@group(0) @binding(7) var<storage, read> texture_data: array<u32>;
@group(0) @binding(8) var<storage, read> tri_attributes: array<vec4<u32>>;
// The environment map, its marginal and conditional CDFs, packed in one array; the layout is
// in environment.wgsl (and src/gpu/environment_buffer.rs). One 0 when there is no map.
@group(0) @binding(9) var<storage, read> environment: array<f32>;
// bvh_nodes, tri_geometry, tri_normals, texture_data and tri_attributes are read only through
// their accessors (bvh_node(i), tri_geometry_at(i), tri_normals_at(i), texture_word(i),
// tri_attribute(i)), generated after this module by src/gpu/binding_parts.rs: an array too big
// for one binding continues in bindings 10 and up.

// Eye subpaths: max_depth slots per pixel of the wave.
@group(1) @binding(0) var<storage, read_write> eye_vertices: array<PathVertex>;
@group(1) @binding(1) var<storage, read_write> eye_path_lengths: array<u32>;
// The MIS-weighted contribution of each (pixel, eye vertex) to the pixel.
@group(1) @binding(2) var<storage, read_write> contributions: array<vec4<f32>>;
// The running mean over iterations, one per image pixel.
@group(1) @binding(3) var<storage, read_write> accumulation: array<vec4<f32>>;
// Counters, indexed by the COUNTER_* constants below.
@group(1) @binding(4) var<storage, read_write> counters: array<atomic<u32>>;
// Light subpaths: max_depth slots per light subpath of the wave.
@group(1) @binding(5) var<storage, read_write> light_vertices: array<PathVertex>;
@group(1) @binding(6) var<storage, read_write> light_path_lengths: array<u32>;
// This iteration's eye estimate of each image pixel (all strategies with t ≥ 2).
@group(1) @binding(7) var<storage, read_write> eye_image: array<vec4<f32>>;
// Binding 8, the atomic splat buffer, is declared by splat_float.wgsl or splat_fixed.wgsl, and
// so is binding 12, the second half of the fixed-point splats (unused with float splats).
// Binding 9: the per-technique running means of the strategy images (see strategies.wgsl).
@group(1) @binding(9) var<storage, read_write> strategy_means: array<vec4<f32>>;
// Bindings 10 and 11: per pixel, the compensated mean's block base B and residual sum R
// (pass_resolve_iteration.wgsl): (B.rgb, R.r) and (R.g, R.b), split so that no binding needs
// more than 16 bytes per pixel (a 3840×2160 image then fits lavapipe's 128 MiB bindings).
@group(1) @binding(10) var<storage, read_write> accumulation_blocks: array<vec4<f32>>;
@group(1) @binding(11) var<storage, read_write> accumulation_residuals: array<vec2<f32>>;

// The counters (src/render/renderer.rs Counters reads them in this order).
const COUNTER_NON_FINITE_SAMPLES: u32 = 0u;   // eye samples discarded as NaN or ∞
const COUNTER_NON_FINITE_SPLATS: u32 = 1u;    // splats discarded as NaN or ∞
const COUNTER_SPLAT_OVERFLOWS: u32 = 2u;      // splats beyond the fixed-point range
const COUNTER_RAYS_LIGHT: u32 = 4u;           // rays traced by trace_light_subpaths
const COUNTER_RAYS_EYE: u32 = 5u;             // rays traced by trace_eye_subpaths
const COUNTER_RAYS_CONNECT: u32 = 6u;         // shadow rays of connect_eye_vertices
const COUNTER_RAYS_SPLAT: u32 = 7u;           // shadow rays of splat_light_vertices
const COUNTERS: u32 = 8u;

// Material `i` unpacked for its BSDF (common.wgsl). Its kind, sidedness and alpha mode alone are
// cheaper read from the packed flags.
fn load_material(i: u32) -> Material {
    return unpack_material(materials[i]);
}

fn material_double_sided(i: u32) -> bool {
    return (materials[i].flags & 0x100u) != 0u;
}

fn material_alpha_mode(i: u32) -> u32 {
    return (materials[i].flags >> 9u) & 3u;
}

// A flat invocation index over a 2-D dispatch of 64-wide workgroups.
fn flat_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * 64u;
}
