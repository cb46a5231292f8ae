//! Textures on the GPU against the Rust lookup and against exact answers: a textured Lambert
//! quad filling the frame under a uniform sky of 1, at depth 2, is its albedo, so every pixel
//! must equal the box-filtered linear albedo of the texels under it (sRGB decoding, UV
//! orientation, wrap modes, filtering, KHR_texture_transform, TEXCOORD_1); and a constant
//! tilted normal map renders like tilted shading normals. Textures that light and cover
//! are in `texture_lighting.rs`.

use crate::convergence::{Chunked, assert_same_image, render_chunks};
use crate::gltf_builder::{Gltf, camera_node, corner_uvs, quad};
use bidir::render::Algorithm;
use bidir::scene::textures::srgb_to_linear;
use bidir::scene::{LoadOptions, Scene};
use glam::{Vec2, Vec3};
use serde_json::{Value, json};

pub const SIZE: u32 = 32;

pub fn sky() -> LoadOptions {
    LoadOptions {
        background: Some(Vec3::ONE),
        ..Default::default()
    }
}

/// A 4 × 4 texture of distinct colours: texel (x, y) = (60x + 20, 60y + 20, 200 − 40x).
fn distinct_texels() -> Vec<[u8; 4]> {
    (0..16)
        .map(|i| {
            let (x, y) = (i % 4, i / 4);
            [60 * x + 20, 60 * y + 20, 200 - 40 * x, 255]
        })
        .collect()
}

/// The textured quad scene: `uv0`/`uv1` are the corner UV rectangles of TEXCOORD_0/1, and
/// `texture_info` the material's baseColorTexture object (with texCoord and extensions).
fn textured_quad(sampler: Value, uv0: [f32; 4], uv1: [f32; 4], texture_info: Value) -> Scene {
    let mut g = Gltf::default();
    g.png("tex.png", 4, 4, &distinct_texels());
    let q = quad(&mut g, [0.0, 0.0, 1.0]);
    let t0 = corner_uvs(&mut g, uv0[0], uv0[1], uv0[2], uv0[3]);
    let t1 = corner_uvs(&mut g, uv1[0], uv1[1], uv1[2], uv1[3]);
    let (camera, camera_node) = camera_node(1.0);
    let rest = json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": q.position, "NORMAL": q.normal,
            "TEXCOORD_0": t0, "TEXCOORD_1": t1}, "indices": q.indices, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorTexture": texture_info},
            "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}],
        "images": [{"uri": "tex.png"}],
        "samplers": [sampler],
        "textures": [{"source": 0, "sampler": 0}],
        "cameras": [camera],
        "nodes": [{"mesh": 0}, camera_node],
        "extensionsUsed": ["KHR_materials_specular", "KHR_texture_transform"],
    });
    g.load("textured_quad", rest, &sky()).unwrap()
}

/// The expected image: per pixel the mean over 8 × 8 sub-pixel points of the Rust lookup of
/// the loaded texture, through the material's UV set and transform.
fn reference(scene: &Scene) -> Vec<Vec3> {
    let m = &scene.materials[0];
    let r = m.textures.base_color.unwrap();
    let tex = &scene.textures[r.texture as usize];
    // The corners' UVs of the quad (TL, TR, BR, BL in the builder's order).
    let uv = |s: Vec2| {
        let a = |k: usize| scene.attributes[k].uv[r.texcoord as usize];
        // Vertices keep the file's order: 0 TL, 1 TR, 2 BR, 3 BL.
        let top = a(0).lerp(a(1), s.x);
        let bottom = a(3).lerp(a(2), s.x);
        top.lerp(bottom, s.y)
    };
    let n = SIZE as usize;
    (0..n * n)
        .map(|i| {
            let (px, py) = ((i % n) as f32, (i / n) as f32);
            let mut sum = Vec3::ZERO;
            for k in 0..64 {
                let sub = Vec2::new((k % 8) as f32 + 0.5, (k / 8) as f32 + 0.5) / 8.0;
                let s = (Vec2::new(px, py) + sub) / SIZE as f32;
                sum += tex.sample(r.apply(uv(s)), true).truncate() * m.base_color;
            }
            sum / 64.0
        })
        .collect()
}

/// Renders with PT at depth 2 in 16 chunks and checks every pixel against `expected`: within
/// 6 standard errors (plus 1e-3 for 8-bit and f32 rounding) everywhere, fewer than 1% of
/// the values beyond 4, and the image mean within 4. (With 15 degrees of freedom in each
/// variance estimate, |t| > 6 has a chance of 3e-5 per value.)
fn assert_albedo(name: &str, scene: &Scene, expected: &[Vec3]) -> Chunked {
    let img = render_chunks(scene, Algorithm::Pt, SIZE, 2, 16, 16);
    let (mut d_sum, mut var_sum, mut worst) = (0.0f64, 0.0f64, (0.0f64, 0usize, 0usize));
    let mut beyond_4 = 0;
    for (i, e) in expected.iter().enumerate() {
        for c in 0..3 {
            let d = img.mean_image()[i][c] - e[c] as f64;
            let s = img.var_of_mean_image()[i][c].sqrt();
            d_sum += d;
            var_sum += s * s;
            let z = d.abs() / (6.0 * s + 1e-3);
            if z > worst.0 {
                worst = (z, i, c);
            }
            if d.abs() > 4.0 * s + 1e-3 {
                beyond_4 += 1;
            }
        }
    }
    assert!(
        beyond_4 * 100 < expected.len() * 3,
        "{name}: {beyond_4} values beyond 4 standard errors"
    );
    let (z, i, c) = worst;
    assert!(
        z <= 1.0,
        "{name}: pixel ({}, {}) channel {c} is {:.4}, expected {:.4} (± {:.4})",
        i % SIZE as usize,
        i / SIZE as usize,
        img.mean_image()[i][c],
        expected[i][c],
        img.var_of_mean_image()[i][c].sqrt()
    );
    let n = (expected.len() * 3) as f64;
    let (mean_d, mean_se) = (d_sum / n, var_sum.sqrt() / n);
    eprintln!("{name}: image mean off by {mean_d:.2e} ± {mean_se:.2e}");
    assert!(
        mean_d.abs() <= 4.0 * mean_se + 1e-4,
        "{name}: the image mean is off by {mean_d:.3e}"
    );
    img
}

#[test]
fn a_textured_quad_under_a_white_sky_is_its_srgb_decoded_texels_top_left_first() {
    let nearest = json!({"magFilter": 9728, "minFilter": 9728});
    let scene = textured_quad(nearest, [0.0, 0.0, 1.0, 1.0], [0.0; 4], json!({"index": 0}));
    let expected = reference(&scene);
    // Independently of the Rust lookup: 8 × 8 pixels per texel, texel (0, 0) at the top left.
    for (px, py) in [(2usize, 2usize), (29, 2), (2, 29), (13, 21)] {
        let t = distinct_texels()[py / 8 * 4 + px / 8];
        let want = Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32) / 255.0;
        let want = Vec3::new(
            srgb_to_linear(want.x),
            srgb_to_linear(want.y),
            srgb_to_linear(want.z),
        );
        let got = expected[py * SIZE as usize + px];
        assert!(
            (got - want).abs().max_element() < 1e-6,
            "({px}, {py}): {got} vs {want}"
        );
    }
    assert_albedo("nearest, [0,1]²", &scene, &expected);
}

#[test]
fn wrap_modes_and_bilinear_filtering_match_the_rust_lookup() {
    // UV from −1 to 2: three periods, each edge mode folds them differently.
    for (wrap_s, wrap_t) in [(10497, 33648), (33071, 10497), (33648, 33071)] {
        let sampler = json!({"magFilter": 9729, "wrapS": wrap_s, "wrapT": wrap_t});
        let scene = textured_quad(
            sampler,
            [-1.0, -1.0, 2.0, 2.0],
            [0.0; 4],
            json!({"index": 0}),
        );
        let expected = reference(&scene);
        assert_albedo(
            &format!("bilinear, wrap {wrap_s}/{wrap_t}"),
            &scene,
            &expected,
        );
    }
}

#[test]
fn texcoord_1_and_a_texture_transform_pick_the_texels_they_name() {
    let info = json!({"index": 0, "texCoord": 1, "extensions": {"KHR_texture_transform":
        {"offset": [0.25, -0.1], "rotation": 0.4, "scale": [1.5, 0.75]}}});
    let nearest = json!({"magFilter": 9728});
    let scene = textured_quad(nearest, [5.0, 5.0, 6.0, 6.0], [0.1, 0.2, 0.9, 0.7], info);
    let r = scene.materials[0].textures.base_color.unwrap();
    assert_eq!(r.texcoord, 1);
    let expected = reference(&scene);
    // Without the transform, or from TEXCOORD_0, the image would differ a lot.
    let img = assert_albedo("TEXCOORD_1 + transform", &scene, &expected);
    let mut plain = scene.clone();
    plain.materials[0]
        .textures
        .base_color
        .as_mut()
        .unwrap()
        .transform = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let off: f64 = reference(&plain)
        .iter()
        .zip(img.mean_image())
        .map(|(e, m)| (e.x as f64 - m[0]).abs())
        .sum::<f64>()
        / expected.len() as f64;
    assert!(
        off > 0.05,
        "the untransformed lookup is only {off} away: the test cannot tell"
    );
}

/// A Lambert floor under a point light off to its +X, −Y side, its shading normal tilted
/// either by a constant normal map or by its vertex normals (so both the tangent and the
/// bitangent direction show in the image).
fn lit_floor(normal_map: Option<[u8; 4]>, vertex_normal: [f32; 3], tangents: bool) -> Scene {
    let mut g = Gltf::default();
    let q = quad(&mut g, vertex_normal);
    let t0 = corner_uvs(&mut g, 0.0, 0.0, 1.0, 1.0);
    let mut attributes = json!({"POSITION": q.position, "NORMAL": q.normal, "TEXCOORD_0": t0});
    if tangents {
        attributes["TANGENT"] = json!(g.floats(&[[1.0, 0.0, 0.0, 1.0]; 4]));
    }
    let mut material = json!({"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorFactor": [0.8, 0.8, 0.8, 1.0]},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}});
    let mut rest = json!({});
    if let Some(texel) = normal_map {
        g.png("normal.png", 2, 2, &[texel; 4]);
        material["normalTexture"] = json!({"index": 0});
        rest["images"] = json!([{"uri": "normal.png"}]);
        rest["textures"] = json!([{"source": 0}]);
    }
    let (camera, camera_node) = camera_node(1.0);
    rest["meshes"] =
        json!([{"primitives": [{"attributes": attributes, "indices": q.indices, "material": 0}]}]);
    rest["materials"] = json!([material]);
    rest["cameras"] = json!([camera]);
    rest["extensionsUsed"] = json!(["KHR_materials_specular", "KHR_lights_punctual"]);
    rest["extensions"] =
        json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 2.0}]}});
    rest["nodes"] = json!([{"mesh": 0}, camera_node,
        {"translation": [0.9, -0.7, 0.6], "extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    g.load("lit_floor", rest, &LoadOptions::default()).unwrap()
}

#[test]
fn a_constant_tilted_normal_map_renders_like_tilted_shading_normals() {
    // Tangent space (0.45, −0.3, 0.84): tilted towards +X and −Y (the bitangent is +Y here).
    let texel = [185u8, 89, 235, 255];
    let m = Vec3::new(texel[0] as f32, texel[1] as f32, texel[2] as f32) / 255.0 * 2.0 - 1.0;
    let tilted = m.normalize().to_array();
    let reference = render_chunks(
        &lit_floor(None, tilted, false),
        Algorithm::Pt,
        SIZE,
        2,
        4,
        16,
    );
    for tangents in [true, false] {
        let mapped = render_chunks(
            &lit_floor(Some(texel), [0.0, 0.0, 1.0], tangents),
            Algorithm::Pt,
            SIZE,
            2,
            4,
            16,
        );
        let name = if tangents {
            "normal map, TANGENT"
        } else {
            "normal map, MikkTSpace"
        };
        assert_same_image(name, &mapped, &reference, &|_| true);
    }
    // And the tilt matters: the untilted floor is clearly different.
    let flat = render_chunks(
        &lit_floor(None, [0.0, 0.0, 1.0], false),
        Algorithm::Pt,
        SIZE,
        2,
        2,
        16,
    );
    let (a, b) = (flat.mean_image()[500][0], reference.mean_image()[500][0]);
    assert!(
        (a - b).abs() > 0.05,
        "flat {a} vs tilted {b}: the test cannot tell"
    );
}
