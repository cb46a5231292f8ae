// textures.wgsl: what a material is at one point of a triangle. Texture coordinates, vertex
// colours and tangents interpolated from tri_attributes; texels fetched from texture_data
// with the sampler's wrap modes and nearest or bilinear filtering, sRGB colour textures
// decoded per texel before filtering; the shading material (base colour × factor × vertex
// colour, metallic-roughness, emission) and the normal-mapped shading normal.
// Needs bindings.wgsl. The CPU side is src/gpu/texture_buffers.rs, whose layout comment this
// file follows; src/scene/textures.rs does the same lookup in Rust.
//
// Every function is a no-op returning the untextured value when HAS_TEXTURES (or
// HAS_NORMAL_MAPS) is false, so scenes without textures compile none of this.

const MATERIAL_TABLES: u32 = 4u;           // first word of the per-material slots
const MATERIAL_TEXTURE_WORDS: u32 = 56u;   // 7 slots × 8 words, per material
const TEXTURE_WORDS: u32 = 4u;             // per texture header
const ATTRIBUTE_VEC4S: u32 = 5u;           // tri_attributes per triangle
const SLOT_BASE_COLOR: u32 = 0u;
const SLOT_METALLIC_ROUGHNESS: u32 = 1u;
const SLOT_NORMAL: u32 = 2u;
const SLOT_EMISSIVE: u32 = 3u;
const SLOT_SPECULAR: u32 = 4u;
const SLOT_SPECULAR_COLOR: u32 = 5u;
const SLOT_TRANSMISSION: u32 = 6u;
const WRAP_REPEAT: u32 = 0u;
const WRAP_CLAMP: u32 = 1u;
const WRAP_MIRRORED: u32 = 2u;

fn texture_data_f32(i: u32) -> f32 {
    return bitcast<f32>(texture_word(i));
}

// The first word of material `material`'s texture slot `slot` (its texture index).
fn slot_word(material: u32, slot: u32) -> u32 {
    return MATERIAL_TABLES + MATERIAL_TEXTURE_WORDS * material + 8u * slot;
}

fn has_texture(material: u32, slot: u32) -> bool {
    return texture_word(slot_word(material, slot)) != INVALID;
}

// Texture coordinate set `set` of triangle `tri` at barycentrics b = (b1, b2).
fn triangle_uv(tri: u32, uv_set: u32, b: vec2<f32>) -> vec2<f32> {
    let base = ATTRIBUTE_VEC4S * tri;
    let a0 = tri_attribute(base);
    let a1 = tri_attribute(base + 1u);
    let a2 = tri_attribute(base + 2u);
    var uv0: vec2<f32>;
    var uv1: vec2<f32>;
    var uv2: vec2<f32>;
    if uv_set == 0u {
        uv0 = bitcast<vec2<f32>>(a0.xy);
        uv1 = bitcast<vec2<f32>>(a0.zw);
        uv2 = bitcast<vec2<f32>>(a1.xy);
    } else {
        uv0 = bitcast<vec2<f32>>(a1.zw);
        uv1 = bitcast<vec2<f32>>(a2.xy);
        uv2 = bitcast<vec2<f32>>(a2.zw);
    }
    return (1.0 - b.x - b.y) * uv0 + b.x * uv1 + b.y * uv2;
}

// texture_word(1), bit 0: tri_attributes holds real data (else a dummy, and every vertex
// colour is white).
fn triangle_color(tri: u32, b: vec2<f32>) -> vec4<f32> {
    if (texture_word(1) & 1u) == 0u {
        return vec4<f32>(1.0);
    }
    let a3 = tri_attribute(ATTRIBUTE_VEC4S * tri + 3u);
    return (1.0 - b.x - b.y) * unpack4x8unorm(a3.x) + b.x * unpack4x8unorm(a3.y) + b.y * unpack4x8unorm(a3.z);
}

fn wrap_texel(i: i32, n: i32, mode: u32) -> i32 {
    switch mode {
        case WRAP_CLAMP: {
            return clamp(i, 0, n - 1);
        }
        case WRAP_MIRRORED: {
            let m = ((i % (2 * n)) + 2 * n) % (2 * n);
            return select(2 * n - 1 - m, m, m < n);
        }
        default: {
            return ((i % n) + n) % n;
        }
    }
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

fn texel_at(offset: u32, width: u32, x: i32, y: i32, srgb: bool) -> vec4<f32> {
    let t = unpack4x8unorm(texture_word(offset + u32(y) * width + u32(x)));
    return select(t, vec4<f32>(srgb_to_linear(t.rgb), t.a), srgb);
}

// Texture `texture` at texture coordinate uv (glTF: (0,0) is the top-left texel's corner).
fn texture_lookup(texture: u32, uv: vec2<f32>, srgb: bool) -> vec4<f32> {
    let h = texture_word(0) + TEXTURE_WORDS * texture;
    let offset = texture_word(h);
    let w = i32(texture_word(h + 1u));
    let hgt = i32(texture_word(h + 2u));
    let flags = texture_word(h + 3u);
    let wrap_s = flags & 3u;
    let wrap_t = (flags >> 2u) & 3u;
    // Far outside [0,1] a float loses the fraction; fold repeat early so i32 stays exact.
    let p = uv * vec2<f32>(f32(w), f32(hgt));
    if (flags & 16u) == 0u {
        let q = vec2<i32>(floor(clamp(p, vec2<f32>(-1e8), vec2<f32>(1e8))));
        return texel_at(offset, u32(w), wrap_texel(q.x, w, wrap_s), wrap_texel(q.y, hgt, wrap_t), srgb);
    }
    let q = clamp(p - 0.5, vec2<f32>(-1e8), vec2<f32>(1e8));
    let f0 = floor(q);
    let f = q - f0;
    let i0 = vec2<i32>(f0);
    let x0 = wrap_texel(i0.x, w, wrap_s);
    let x1 = wrap_texel(i0.x + 1, w, wrap_s);
    let y0 = wrap_texel(i0.y, hgt, wrap_t);
    let y1 = wrap_texel(i0.y + 1, hgt, wrap_t);
    let a = texel_at(offset, u32(w), x0, y0, srgb);
    let b = texel_at(offset, u32(w), x1, y0, srgb);
    let c = texel_at(offset, u32(w), x0, y1, srgb);
    let d = texel_at(offset, u32(w), x1, y1, srgb);
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

// The value of material `material`'s texture slot at barycentrics b of `tri`, or 1 when
// the slot is empty.
fn material_texture(material: u32, slot: u32, tri: u32, b: vec2<f32>, srgb: bool) -> vec4<f32> {
    let r = slot_word(material, slot);
    let texture = texture_word(r);
    if texture == INVALID {
        return vec4<f32>(1.0);
    }
    let uv = triangle_uv(tri, texture_word(r + 1u), b);
    let t = vec3<f32>(texture_data_f32(r + 2u), texture_data_f32(r + 3u), texture_data_f32(r + 4u));
    let s = vec3<f32>(texture_data_f32(r + 5u), texture_data_f32(r + 6u), texture_data_f32(r + 7u));
    let uv_t = vec2<f32>(dot(t, vec3<f32>(uv, 1.0)), dot(s, vec3<f32>(uv, 1.0)));
    return texture_lookup(texture, uv_t, srgb);
}

// GGX alpha from a (textured) perceptual roughness, with the floor each kind keeps.
fn material_alpha(kind: u32, roughness: f32) -> f32 {
    let a = roughness * roughness;
    return select(a, max(a, 1e-3), kind == BSDF_ROUGH_CONDUCTOR || kind == BSDF_METALLIC_ROUGHNESS
        || kind == BSDF_ROUGH_DIELECTRIC);
}

// Material `index` as it is at barycentrics b of triangle `tri`, for its BSDF. Emission is
// left at the factor: it is looked up where it is used (emission_at), not at every vertex.
fn shading_material(index: u32, tri: u32, b: vec2<f32>) -> Material {
    var m = load_material(index);
    if !HAS_TEXTURES {
        return m;
    }
    let base = material_texture(index, SLOT_BASE_COLOR, tri, b, true) * triangle_color(tri, b);
    m.base_color = m.base_color * base;
    if has_texture(index, SLOT_METALLIC_ROUGHNESS) {
        let mr = material_texture(index, SLOT_METALLIC_ROUGHNESS, tri, b, false);
        // The factor's roughness is sqrt(alpha); the texture's G scales it, B scales metallic.
        m.alpha = material_alpha(m.kind, sqrt(m.alpha) * mr.g);
        m.metallic *= mr.b;
    }
    if HAS_SPECULAR_TEXTURES && (has_texture(index, SLOT_SPECULAR) || has_texture(index, SLOT_SPECULAR_COLOR)) {
        // KHR_materials_specular: F0 = min(F0 · colour texture, F90) · A, F90 = factor · A
        // (the factor's min(·, 1) is taken before the colour texture, see texture_buffers.rs).
        let a = material_texture(index, SLOT_SPECULAR, tri, b, false).a;
        let colour = material_texture(index, SLOT_SPECULAR_COLOR, tri, b, true).rgb;
        m.coat = vec4<f32>(min(m.coat.rgb * colour, vec3<f32>(m.coat.a)) * a, m.coat.a * a);
    }
    if HAS_ROUGH_DIELECTRIC && has_texture(index, SLOT_TRANSMISSION) {
        // KHR_materials_transmission: R scales transmissionFactor.
        m.transmission *= material_texture(index, SLOT_TRANSMISSION, tri, b, false).r;
    }
    return m;
}

// The base colour's alpha (factor × texture × vertex colour) of material `index` at
// barycentrics b of triangle `tri`.
fn base_alpha(index: u32, tri: u32, b: vec2<f32>) -> f32 {
    var a = packed_material(index).base_color.a;
    if HAS_TEXTURES {
        a *= material_texture(index, SLOT_BASE_COLOR, tri, b, true).a * triangle_color(tri, b).a;
    }
    return a;
}

// The share of the surface that is there (glTF alphaMode): 1 when opaque, 0 or 1 for MASK
// (alpha ≥ alphaCutoff), alpha for BLEND.
fn coverage(index: u32, tri: u32, b: vec2<f32>) -> f32 {
    let mode = material_alpha_mode(index);
    if !HAS_ALPHA || mode == ALPHA_OPAQUE {
        return 1.0;
    }
    let a = base_alpha(index, tri, b);
    if mode == ALPHA_MASK {
        return select(0.0, 1.0, a >= packed_material(index).alpha_cutoff);
    }
    return clamp(a, 0.0, 1.0);
}

// Whether a ray from org along dir passes through triangle `tri` at barycentrics b: always
// where the surface is masked away, and with probability 1 − alpha where it blends
// (stochastic transparency), decided by a hash of the ray, the triangle and the iteration.
// Every ray query (closest hit, shadow rays, connections, light subpaths) asks this, so PT,
// LT and BPT see the same surfaces.
fn alpha_passes(tri: u32, b: vec2<f32>, org: vec3<f32>, dir: vec3<f32>) -> bool {
    let index = triangle_material(tri);
    let mode = material_alpha_mode(index);
    if mode == ALPHA_OPAQUE {
        return false;
    }
    let c = coverage(index, tri, b);
    if mode == ALPHA_MASK {
        return c == 0.0;
    }
    let o = bitcast<vec3<u32>>(org);
    let d = bitcast<vec3<u32>>(dir);
    let key = vec4<u32>(o.x ^ d.z, o.y ^ d.x, o.z ^ d.y, tri ^ (params.iteration * 0x9e3779b9u) ^ params.seed);
    let u = f32(pcg4d(key).x >> 8u) * (1.0 / 16777216.0);
    return u >= c;
}

// Emitted radiance of material `index` at barycentrics b of triangle `tri`, where a ray hit it.
fn emission_at(index: u32, tri: u32, b: vec2<f32>) -> vec3<f32> {
    let e = packed_material(index).emission.rgb;
    if !HAS_TEXTURES {
        return e;
    }
    return e * material_texture(index, SLOT_EMISSIVE, tri, b, true).rgb;
}

// Emitted radiance at a point sampled on the emitter (next-event estimation, light
// subpaths): times the coverage, since rays see a half-transparent emitter half the time
// and see its full radiance when they do.
fn emission_sampled_at(index: u32, tri: u32, b: vec2<f32>) -> vec3<f32> {
    let e = emission_at(index, tri, b);
    if !HAS_ALPHA {
        return e;
    }
    return e * coverage(index, tri, b);
}

// The shading normal n (unit, as authored) tilted by material `index`'s normal map.
fn normal_mapped(index: u32, tri: u32, b: vec2<f32>, n: vec3<f32>) -> vec3<f32> {
    if !HAS_NORMAL_MAPS || !has_texture(index, SLOT_NORMAL) {
        return n;
    }
    let base = ATTRIBUTE_VEC4S * tri;
    let a3 = tri_attribute(base + 3u);
    let a4 = tri_attribute(base + 4u);
    // a3.w: bit k set = corner k has a tangent; bit k + 3 set = its bitangent sign is −1.
    if (a3.w & 7u) != 7u {
        return n;
    }
    let b0 = 1.0 - b.x - b.y;
    let t_raw = b0 * oct_decode(a4.x) + b.x * oct_decode(a4.y) + b.y * oct_decode(a4.z);
    let t_len = length(t_raw - n * dot(n, t_raw));
    if !(t_len > 1e-6) {
        return n;
    }
    let t = (t_raw - n * dot(n, t_raw)) / t_len;
    let sign = select(1.0, -1.0, (a3.w & 8u) != 0u);
    let bt = cross(n, t) * sign;
    let scale = packed_material(index).emission.a;
    let c = material_texture(index, SLOT_NORMAL, tri, b, false).rgb * 2.0 - 1.0;
    let m = normalize(vec3<f32>(c.xy * scale, c.z));
    let mapped = m.x * t + m.y * bt + m.z * n;
    let len = length(mapped);
    return select(n, mapped / len, len > 1e-6);
}
