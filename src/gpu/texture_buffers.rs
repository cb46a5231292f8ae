//! Packs a scene's textures and per-triangle vertex attributes into the one storage buffer,
//! `surface_data` (binding 5 of group 0, an array of vec4 words), that `shaders/textures.wgsl`
//! reads: the texture words first, padded to whole vec4s, then from vec4 `attributes_base`
//! (a frame parameter) the attributes. One binding and not two, because a browser's WebGPU
//! allows 8 to 10 storage buffers per shader stage.
//!
//! Why storage buffers and not wgpu textures: WebGPU has no bindless texture arrays, and one
//! texture binding per image would run into the per-stage binding limits at a handful of
//! images. One `array<u32>` of RGBA8 texels with a header per texture holds any number of
//! images of any size in one binding, and the filtering (wrap modes, nearest or bilinear,
//! sRGB decoded per texel before filtering) is a few lines of WGSL that the tests check
//! against `scene::textures` in Rust.
//!
//! `texture_data`, one u32 per word:
//! - words 0..4: [first texture header word, flags (bit 0: tri_attributes is real), 0, 0];
//! - from word 4, per material, 56 words: 7 slots (base colour, metallic-roughness, normal,
//!   emissive, specular, specular colour, transmission) of 8 words: [texture index or
//!   u32::MAX, texture coordinate set, the 2×3 KHR_texture_transform matrix row by row as
//!   f32 bits]. The specular colour texture multiplies F0 = min(F0(ior) · specularColor, 1) ·
//!   specularFactor and is clamped to F90 again: the same as glTF's min(F0(ior) · colour ·
//!   texture, 1) · factor wherever F0(ior) · colour ≤ 1, that is for any colour factor below
//!   about 25;
//! - per texture, 4 words: [first texel word, width, height, flags (bits 0–1 wrap S, 2–3
//!   wrap T, bit 4 bilinear)];
//! - the texels, RGBA8 (R in the low byte), row 0 at the top.
//!
//! `tri_attributes`, 5 × `vec4<u32>` per triangle in BVH order: uv0 of corners 0, 1, 2 and uv1
//! of corners 0, 1, 2 (f32 bits, 12 words); the three corners' colours (unorm8 RGBA) and a
//! word of tangent flags (bit k: corner k has a tangent, bit 3: its bitangent sign is −1);
//! the three corners' tangents (octahedral) and a zero.

use crate::scene::Scene;
use crate::scene::limits::SizeNeed;
use crate::scene::textures::TextureRef;

/// Words before the material slots (textures.wgsl MATERIAL_TABLES).
pub const HEADER_WORDS: usize = 4;
pub const MATERIAL_TEXTURE_WORDS: usize = 56;
pub const TEXTURE_HEADER_WORDS: usize = 4;
pub const ATTRIBUTE_VEC4S: usize = 5;

/// Whether the scene needs `tri_attributes` at all (textures or vertex colours).
pub fn has_attributes(scene: &Scene) -> bool {
    !scene.attributes.is_empty()
}

/// The size [`surface_data`] will have, for the limit checks.
pub fn needs<'a>(scene: &Scene) -> SizeNeed<'a> {
    let texels: u64 = scene.textures.iter().map(|t| t.texels.len() as u64).sum();
    let words = HEADER_WORDS as u64
        + (MATERIAL_TEXTURE_WORDS * scene.materials.len()) as u64
        + (TEXTURE_HEADER_WORDS * scene.textures.len()) as u64
        + texels;
    let tris = if has_attributes(scene) {
        scene.triangles.len() as u64
    } else {
        1
    };
    SizeNeed::new(
        "surface_data",
        words.div_ceil(4) + tris * ATTRIBUTE_VEC4S as u64,
        16,
    )
}

/// `surface_data`: [`texture_data`] padded to whole vec4s, then [`triangle_attributes`] in
/// `order`; and the vec4 where the attributes start.
pub fn surface_data(scene: &Scene, order: &[u32]) -> (Vec<[u32; 4]>, u32) {
    let words = texture_data(scene);
    let attributes = triangle_attributes(scene, order);
    let mut out = Vec::with_capacity(words.len().div_ceil(4) + attributes.len());
    out.extend(words.chunks(4).map(|c| {
        let mut v = [0; 4];
        v[..c.len()].copy_from_slice(c);
        v
    }));
    let base = out.len() as u32;
    out.extend(attributes);
    (out, base)
}

fn slot_words(r: Option<&TextureRef>) -> [u32; 8] {
    match r {
        None => [u32::MAX, 0, 0, 0, 0, 0, 0, 0],
        Some(r) => {
            let t = r.transform.map(f32::to_bits);
            [r.texture, r.texcoord, t[0], t[1], t[2], t[3], t[4], t[5]]
        }
    }
}

/// The `texture_data` words of `scene` (layout in the module comment).
pub fn texture_data(scene: &Scene) -> Vec<u32> {
    let headers = HEADER_WORDS + MATERIAL_TEXTURE_WORDS * scene.materials.len();
    let texels_start = headers + TEXTURE_HEADER_WORDS * scene.textures.len();
    let texels: usize = scene.textures.iter().map(|t| t.texels.len()).sum();
    let mut out = Vec::with_capacity(texels_start + texels);
    out.extend([headers as u32, has_attributes(scene) as u32, 0, 0]);
    for m in &scene.materials {
        let t = &m.textures;
        out.extend(slot_words(t.base_color.as_ref()));
        out.extend(slot_words(t.metallic_roughness.as_ref()));
        out.extend(slot_words(t.normal.as_ref().map(|(r, _)| r)));
        out.extend(slot_words(t.emissive.as_ref()));
        out.extend(slot_words(t.specular.as_ref()));
        out.extend(slot_words(t.specular_color.as_ref()));
        out.extend(slot_words(t.transmission.as_ref()));
    }
    let mut offset = texels_start;
    for t in &scene.textures {
        let flags = t.wrap[0].code() | (t.wrap[1].code() << 2) | ((t.linear as u32) << 4);
        out.extend([offset as u32, t.width, t.height, flags]);
        offset += t.texels.len();
    }
    for t in &scene.textures {
        out.extend(t.texels.iter().map(|&c| u32::from_le_bytes(c)));
    }
    out
}

/// The `tri_attributes` of `scene`, triangles in `order` (the BVH's), or one zero entry when
/// the scene has no vertex attributes.
pub fn triangle_attributes(scene: &Scene, order: &[u32]) -> Vec<[u32; 4]> {
    if !has_attributes(scene) {
        return vec![[0; 4]; ATTRIBUTE_VEC4S];
    }
    let unorm8 = |c: glam::Vec4| {
        let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u32;
        q(c.x) | (q(c.y) << 8) | (q(c.z) << 16) | (q(c.w) << 24)
    };
    let mut out = Vec::with_capacity(order.len() * ATTRIBUTE_VEC4S);
    for &orig in order {
        let t = &scene.triangles[orig as usize];
        let a = t.indices.map(|i| scene.attributes[i as usize]);
        let uv = |set: usize, k: usize| a[k].uv[set].to_array().map(f32::to_bits);
        let (u00, u01, u02) = (uv(0, 0), uv(0, 1), uv(0, 2));
        let (u10, u11, u12) = (uv(1, 0), uv(1, 1), uv(1, 2));
        out.push([u00[0], u00[1], u01[0], u01[1]]);
        out.push([u02[0], u02[1], u10[0], u10[1]]);
        out.push([u11[0], u11[1], u12[0], u12[1]]);
        let tangents = scene.tangents.get(orig as usize);
        let mut flags = 0u32;
        let mut oct = [0u32; 3];
        if let Some(tg) = tangents {
            for (k, t) in tg.iter().enumerate() {
                if t.truncate().length_squared() > 0.0 {
                    flags |= 1 << k;
                    oct[k] = super::scene_buffers::oct_encode(t.truncate().normalize());
                }
            }
            if tg[0].w < 0.0 {
                flags |= 8;
            }
        }
        out.push([
            unorm8(a[0].color),
            unorm8(a[1].color),
            unorm8(a[2].color),
            flags,
        ]);
        out.push([oct[0], oct[1], oct[2], 0]);
    }
    out
}
