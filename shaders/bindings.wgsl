// bindings.wgsl: every buffer the passes share. Group 0 is the scene (read-only, uploaded
// once) and the per-wave parameters; group 1 is the per-iteration path state. The Rust side
// that creates them is src/gpu/pipelines.rs.

// A node of the 4-wide BVH in 48 bytes, three loads (src/scene/bvh_quantized.rs): the grid its
// children's boxes are stored on (origin in grid.xyz as f32 bits, the steps' f32 exponents in
// bytes 0–2 of grid.w), the boxes' bounds as bytes, child i in byte i (minima x, y, z in
// q_lo.xyz, maxima in q_lo.w, q_hi_base.xy), and the children: the first interior child's node
// index in q_hi_base.z and the first leaf triangle in q_hi_base.w (28 bits each), each child's
// kind (0 empty, 1–8 a leaf of that many triangles, 15 interior) in the nibbles of grid.w's
// byte 3 (children 0, 1) and the top 4 bits of q_hi_base.zw (children 2, 3).
struct QuantizedNode {
    grid: vec4<u32>,
    q_lo: vec4<u32>,
    q_hi_base: vec4<u32>,
}

// The per-wave parameters are a read-only storage buffer, not a uniform one. Mesa's lavapipe
// (22.3) specialises a shader whose if or loop conditions read uniforms: on every bind it clones
// the shader's NIR, substitutes the uniforms' values and, when that removes half the code,
// compiles the copy, keeping each copy until the pipeline is destroyed. A pass then grew the
// process by up to 1.2 MB per iteration (tests/gpu/memory.rs). Storage loads are never
// substituted, and the parameters are read the same way (src/gpu/pipelines.rs).
@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read> bvh_nodes: array<QuantizedNode>;
// Three vec4 per triangle in BVH order: v0 (w = bitcast material), v1 (w = bitcast light
// index or INVALID), v2 (w = the ray-offset scales, offset_scale_decode in intersect.wgsl).
@group(0) @binding(2) var<storage, read> tri_geometry: array<vec4<f32>>;
// Per triangle: the octahedral-encoded vertex normals n0, n1, n2 (w unused).
@group(0) @binding(3) var<storage, read> tri_normals: array<vec4<u32>>;
// The scene's small tables in one array (src/gpu/scene_tables.rs packs it), so that a pass
// needs one storage binding for all of them, not four (a browser's WebGPU allows 8 to 10 per
// stage): from vec4 0 the materials (MATERIAL_VEC4S each), from params.lights_base the lights
// (LIGHT_VEC4S each), from params.alias_base the lights' alias table (two entries per vec4:
// column i is light i with probability bitcast<f32>(x) and light y otherwise), and from
// params.environment_base the environment map and its CDFs (four f32 words per vec4; the
// layout is in environment.wgsl, a single 0 when there is no map). Read through
// packed_material(i), load_light(i), light_alias_at(i) and env_f32(i) below.
@group(0) @binding(4) var<storage, read> scene_tables: array<vec4<u32>>;
// Textures and vertex attributes in one array of vec4 words (src/gpu/texture_buffers.rs has
// the layout): material texture slots, texture headers and RGBA8 texels, read one u32 word
// at a time through texture_word(i); and from vec4 params.attributes_base, per triangle in
// BVH order, the interpolated vertex attributes (texture coordinates, colours, tangents),
// read through tri_attribute(i). A small dummy in scenes without textures.
@group(0) @binding(5) var<storage, read> surface_data: array<vec4<u32>>;
// bvh_nodes, tri_geometry, tri_normals and surface_data are read only through their
// accessors (bvh_node(i), tri_geometry_at(i), tri_normals_at(i), surface_data_at(i)), generated
// after this module by src/gpu/binding_parts.rs: an array too big for one binding continues
// in bindings 6 and up.

const MATERIAL_VEC4S: u32 = 4u;
const LIGHT_VEC4S: u32 = 5u;

fn packed_material(i: u32) -> PackedMaterial {
    let b = MATERIAL_VEC4S * i;
    let c = scene_tables[b + 2u];
    let d = scene_tables[b + 3u];
    return PackedMaterial(bitcast<vec4<f32>>(scene_tables[b]), bitcast<vec4<f32>>(scene_tables[b + 1u]),
        bitcast<f32>(c.x), bitcast<f32>(c.y), c.zw, d.x, bitcast<f32>(d.y), bitcast<f32>(d.z), bitcast<f32>(d.w));
}

fn load_light(i: u32) -> Light {
    let b = params.lights_base + LIGHT_VEC4S * i;
    let h = scene_tables[b];
    return Light(h.x, h.y, h.z, h.w, bitcast<vec4<f32>>(scene_tables[b + 1u]), bitcast<vec4<f32>>(scene_tables[b + 2u]),
        bitcast<vec4<f32>>(scene_tables[b + 3u]), bitcast<vec4<f32>>(scene_tables[b + 4u]));
}

fn light_alias_at(i: u32) -> vec2<u32> {
    let w = scene_tables[params.alias_base + (i >> 1u)];
    return select(w.xy, w.zw, (i & 1u) != 0u);
}

fn env_f32(i: u32) -> f32 {
    return bitcast<f32>(scene_tables[params.environment_base + (i >> 2u)][i & 3u]);
}

// The lengths of eye and light subpath `local` of the wave (slot 0's flags word).
fn eye_path_length(local: u32) -> u32 {
    return eye_vertices[local * params.max_depth].normals.w >> PATH_LENGTH_SHIFT;
}

fn light_path_length(local: u32) -> u32 {
    return light_vertices[local * params.max_depth].normals.w >> PATH_LENGTH_SHIFT;
}

fn texture_word(i: u32) -> u32 {
    return surface_data_at(i >> 2u)[i & 3u];
}

fn tri_attribute(i: u32) -> vec4<u32> {
    return surface_data_at(params.attributes_base + i);
}

// Eye subpaths: max_depth slots per pixel of the wave. Slot 0's normals.w holds, above the
// VERTEX_* flags, the subpath's length (PATH_LENGTH_SHIFT; path_vertex.wgsl reads it), so no
// binding of its own is spent on the lengths.
@group(1) @binding(0) var<storage, read_write> eye_vertices: array<PathVertex>;
// The MIS-weighted contribution of each (pixel, eye vertex) to the pixel.
@group(1) @binding(1) var<storage, read_write> contributions: array<vec4<f32>>;
// The running mean over iterations, one per image pixel.
@group(1) @binding(2) var<storage, read_write> accumulation: array<vec4<f32>>;
// Counters, indexed by the COUNTER_* constants below.
@group(1) @binding(3) var<storage, read_write> counters: array<atomic<u32>>;
// Light subpaths: max_depth slots per light subpath of the wave, the length in slot 0 as for
// the eye subpaths.
@group(1) @binding(4) var<storage, read_write> light_vertices: array<PathVertex>;
// This iteration's eye estimate of each image pixel (all strategies with t ≥ 2).
@group(1) @binding(5) var<storage, read_write> eye_image: array<vec4<f32>>;
// Binding 6, the atomic splat buffer, is declared by splat_float.wgsl or splat_fixed.wgsl, and
// so is binding 10, the second half of the fixed-point splats (unused with float splats).
// Binding 7: the per-technique running means of the strategy images (see strategies.wgsl).
@group(1) @binding(7) var<storage, read_write> strategy_means: array<vec4<f32>>;
// Bindings 8 and 9: per pixel, the compensated mean's block base B and residual sum R
// (pass_resolve_iteration.wgsl): (B.rgb, R.r) and (R.g, R.b), split so that no binding needs
// more than 16 bytes per pixel (a 3840×2160 image then fits lavapipe's 128 MiB bindings).
@group(1) @binding(8) var<storage, read_write> accumulation_blocks: array<vec4<f32>>;
@group(1) @binding(9) var<storage, read_write> accumulation_residuals: array<vec2<f32>>;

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
    return unpack_material(packed_material(i));
}

fn material_flags(i: u32) -> u32 {
    return scene_tables[MATERIAL_VEC4S * i + 3u].x;
}

fn material_double_sided(i: u32) -> bool {
    return (material_flags(i) & 0x100u) != 0u;
}

fn material_alpha_mode(i: u32) -> u32 {
    return (material_flags(i) >> 9u) & 3u;
}

// A flat invocation index over a 2-D dispatch of 64-wide workgroups.
fn flat_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * 64u;
}
