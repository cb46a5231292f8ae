//! Textures that light, cover and tint: PT = LT = BPT on a scene lit only by an emissive
//! texture (and the same light as separate untextured squares), alpha MASK and BLEND
//! coverage against an exact image in PT, LT and BPT, and KHR_materials_specular's and
//! KHR_materials_transmission's textures against the same values as factors.

use crate::convergence::{assert_same_image, render_chunks};
use crate::gltf_builder::{Gltf, Quad, camera_node, corner_uvs, quad};
use crate::textures::{SIZE, sky};
use bidir::render::Algorithm;
use bidir::scene::textures::srgb_to_linear;
use bidir::scene::{LoadOptions, Scene};
use glam::{Vec2, Vec3};
use serde_json::json;

/// A floor with a base-colour texture and a normal map, lit only by a panel above it: with
/// `textured`, one quad with an emissive checker texture of bright and black texels (nearest
/// filtering, so the texture decides where light leaves); without, the same light as eight
/// separate untextured emissive squares where the bright texels are.
fn emissive_texture_room(textured: bool) -> Scene {
    let mut g = Gltf::default();
    let floor_p = g.floats(&[
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ]);
    let floor_n = g.floats(&[[0.0, 1.0, 0.0]; 4]);
    let floor_uv = g.floats(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]);
    let floor_i = g.indices(&[0, 2, 1, 0, 3, 2]);
    // Texel (x, y) of the lamp covers x ∈ [−0.5 + x/4, −0.25 + x/4], z likewise with y.
    let cells: Vec<(u16, u16)> = if textured {
        vec![(0, 0)]
    } else {
        (0..16)
            .filter(|i| (i % 4 + i / 4) % 2 == 0)
            .map(|i| (i % 4, i / 4))
            .collect()
    };
    let (mut lamp_pos, mut lamp_idx) = (Vec::new(), Vec::new());
    for &(x, y) in &cells {
        let (x0, z0, w) = if textured {
            (-0.5, -0.5, 1.0)
        } else {
            (-0.5 + x as f32 / 4.0, -0.5 + y as f32 / 4.0, 0.25)
        };
        let b = lamp_pos.len() as u16;
        lamp_pos.extend([
            [x0, 1.0, z0],
            [x0 + w, 1.0, z0],
            [x0 + w, 1.0, z0 + w],
            [x0, 1.0, z0 + w],
        ]);
        lamp_idx.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    let lamp_p = g.floats(&lamp_pos);
    let lamp_n = g.floats(&vec![[0.0, -1.0, 0.0]; lamp_pos.len()]);
    let lamp_uv = if textured {
        g.floats(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    } else {
        g.floats(&vec![[0.0, 0.0]; lamp_pos.len()])
    };
    let lamp_i = g.indices(&lamp_idx);
    let bright = [255u8, 220, 160].map(|c| srgb_to_linear(c as f32 / 255.0) * 3.0);
    let mut lamp_material = json!({"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
        "emissiveFactor": [1.0, 1.0, 1.0], "emissiveTexture": {"index": 2},
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 3.0}}});
    if !textured {
        lamp_material = json!({"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
            "emissiveFactor": [bright[0] / 3.0, bright[1] / 3.0, bright[2] / 3.0],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 3.0}}});
    }
    g.png(
        "albedo.png",
        2,
        2,
        &[
            [230, 60, 40, 255],
            [40, 200, 90, 255],
            [50, 80, 220, 255],
            [200, 200, 200, 255],
        ],
    );
    g.png(
        "normal.png",
        2,
        1,
        &[[160, 128, 230, 255], [100, 150, 220, 255]],
    );
    g.png(
        "glow.png",
        4,
        4,
        &(0..16)
            .map(|i| {
                if (i % 4 + i / 4) % 2 == 0 {
                    [255, 220, 160, 255]
                } else {
                    [0, 0, 0, 255]
                }
            })
            .collect::<Vec<_>>(),
    );
    let camera = json!({"type": "perspective", "perspective": {"yfov": 1.0, "aspectRatio": 1.0, "znear": 0.01}});
    let rest = json!({
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": floor_p, "NORMAL": floor_n, "TEXCOORD_0": floor_uv}, "indices": floor_i, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": lamp_p, "NORMAL": lamp_n, "TEXCOORD_0": lamp_uv}, "indices": lamp_i, "material": 1}]},
        ],
        "materials": [
            {"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorTexture": {"index": 0}},
             "normalTexture": {"index": 1, "scale": 0.8},
             "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}},
            lamp_material,
        ],
        "images": [{"uri": "albedo.png"}, {"uri": "normal.png"}, {"uri": "glow.png"}],
        "samplers": [{"magFilter": 9728}],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1}, {"source": 2, "sampler": 0}],
        "cameras": [camera],
        "nodes": [{"mesh": 0}, {"mesh": 1}, {"camera": 0, "translation": [0.0, 1.6, 2.2], "rotation": [-0.2588190, 0.0, 0.0, 0.9659258]}],
        "extensionsUsed": ["KHR_materials_specular", "KHR_materials_emissive_strength"],
    });
    g.load("emissive_texture_room", rest, &LoadOptions::default())
        .unwrap()
}

#[test]
fn pt_lt_and_bpt_agree_under_an_emissive_texture_on_a_textured_normal_mapped_floor() {
    let scene = emissive_texture_room(true);
    let lights = bidir::scene::lights::LightSet::build(&scene);
    assert_eq!(lights.lights.len(), 2, "both lamp triangles carry light");
    let pt = render_chunks(&scene, Algorithm::Pt, SIZE, 4, 8, 32);
    let lt = render_chunks(&scene, Algorithm::Lt, SIZE, 4, 8, 32);
    let bpt = render_chunks(&scene, Algorithm::Bpt, SIZE, 4, 8, 16);
    let floor_lit = pt.mean_image().iter().filter(|p| p[0] > 1e-3).count();
    assert!(
        floor_lit > (SIZE * SIZE / 4) as usize,
        "the emissive texture lights the floor"
    );
    assert_same_image("PT vs BPT", &pt, &bpt, &|_| true);
    assert_same_image("LT vs BPT", &lt, &bpt, &|_| true);
    // The same light as eight untextured squares: an independent reference.
    let squares = render_chunks(
        &emissive_texture_room(false),
        Algorithm::Bpt,
        SIZE,
        4,
        8,
        16,
    );
    assert_same_image(
        "emissive texture vs emissive squares",
        &bpt,
        &squares,
        &|_| true,
    );
}

/// The accessors of a 6 × 6 backdrop at z = −1 facing +Z (positions, normals) and of the
/// unit window quad at z = 0 with corner UVs: both share the quad's indices.
fn backdrop_and_window(g: &mut Gltf) -> (usize, usize, Quad, usize) {
    let back_p = g.floats(&[
        [-3.0, 3.0, -1.0],
        [3.0, 3.0, -1.0],
        [3.0, -3.0, -1.0],
        [-3.0, -3.0, -1.0],
    ]);
    let back_n = g.floats(&[[0.0, 0.0, 1.0]; 4]);
    let q = quad(g, [0.0, 0.0, 1.0]);
    let uv = corner_uvs(g, 0.0, 0.0, 1.0, 1.0);
    (back_p, back_n, q, uv)
}

/// A white Lambert backdrop at z = −1 under a directional light shining down −Z (from behind
/// the camera), seen through a black quad at z = 0 that covers the middle of the frame: with
/// alphaMode MASK (a checker of opaque and clear texels, cutoff 0.5) or BLEND (alpha 0.5
/// everywhere). The quad blocks both the camera rays and the light where it is there.
fn masked_window(blend: bool) -> Scene {
    let mut g = Gltf::default();
    let (back_p, back_n, q, uv) = backdrop_and_window(&mut g);
    let i = q.indices;
    // 4 × 4 checker: texel (x, y) opaque where x + y is even.
    let texels: Vec<[u8; 4]> = (0..16)
        .map(|k| [0, 0, 0, if (k % 4 + k / 4) % 2 == 0 { 255 } else { 0 }])
        .collect();
    g.png("mask.png", 4, 4, &texels);
    let window = if blend {
        json!({"alphaMode": "BLEND", "pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorFactor": [0.0, 0.0, 0.0, 0.5]},
               "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}})
    } else {
        json!({"alphaMode": "MASK", "pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorTexture": {"index": 0}},
               "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}})
    };
    let rest = json!({
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": back_p, "NORMAL": back_n}, "indices": i, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": q.position, "NORMAL": q.normal, "TEXCOORD_0": uv}, "indices": i, "material": 1}]},
        ],
        "materials": [
            {"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorFactor": [0.8, 0.8, 0.8, 1.0]},
             "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}},
            window,
        ],
        "images": [{"uri": "mask.png"}],
        "samplers": [{"magFilter": 9728}],
        "textures": [{"source": 0, "sampler": 0}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 1.2, "aspectRatio": 1.0, "znear": 0.001}}],
        "nodes": [{"mesh": 0}, {"mesh": 1}, {"camera": 0, "translation": [0.0, 0.0, 1.5]},
                  {"extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 2.0}]}},
        "extensionsUsed": ["KHR_materials_specular", "KHR_lights_punctual"],
    });
    g.load("masked_window", rest, &LoadOptions::default())
        .unwrap()
}

/// The masked window's exact image: per pixel, over 8 × 8 sub-pixel camera rays, the
/// backdrop's radiance ρ/π·E where the camera ray passes the quad and the backdrop point's
/// ray to the light (+Z) passes it too, each pass weighted by its probability.
fn masked_window_reference(scene: &Scene, pass: &dyn Fn(Vec2) -> f32) -> Vec<f32> {
    let c = &scene.camera;
    let origin = c.camera_to_world.transform_point3(Vec3::ZERO);
    let tan = (c.yfov / 2.0).tan();
    let n = SIZE as usize;
    let radiance = 0.8 / std::f32::consts::PI * 2.0;
    (0..n * n)
        .map(|i| {
            let mut sum = 0.0;
            for k in 0..64 {
                let sx = ((i % n) as f32 + ((k % 8) as f32 + 0.5) / 8.0) / SIZE as f32;
                let sy = ((i / n) as f32 + ((k / 8) as f32 + 0.5) / 8.0) / SIZE as f32;
                let d = Vec3::new((2.0 * sx - 1.0) * tan, (1.0 - 2.0 * sy) * tan, -1.0);
                let at = |z: f32| origin + d * ((z - origin.z) / d.z);
                let (a, b) = (at(0.0), at(-1.0));
                // The quad [−1, 1]² at z = 0: UV (0,0) at its top-left corner.
                let through = |p: Vec3| {
                    if p.x.abs() < 1.0 && p.y.abs() < 1.0 {
                        pass(Vec2::new((p.x + 1.0) / 2.0, (1.0 - p.y) / 2.0))
                    } else {
                        1.0
                    }
                };
                sum += radiance * through(a) * through(Vec3::new(b.x, b.y, 0.0));
            }
            sum / 64.0
        })
        .collect()
}

#[test]
fn alpha_mask_and_blend_cover_what_the_texture_says_in_pt_lt_and_bpt() {
    for blend in [false, true] {
        let scene = masked_window(blend);
        let pass = |uv: Vec2| -> f32 {
            if blend {
                0.5
            } else {
                let (x, y) = ((uv.x * 4.0) as usize, (uv.y * 4.0) as usize);
                if (x.min(3) + y.min(3)) % 2 == 0 {
                    0.0
                } else {
                    1.0
                }
            }
        };
        let expected = masked_window_reference(&scene, &pass);
        let pt = render_chunks(&scene, Algorithm::Pt, SIZE, 2, 16, 16);
        let name = if blend { "BLEND" } else { "MASK" };
        let mut beyond = 0;
        for (i, e) in expected.iter().enumerate() {
            let d = pt.mean_image()[i][0] - *e as f64;
            let s = pt.var_of_mean_image()[i][0].sqrt();
            assert!(
                d.abs() <= 6.0 * s + 2e-3,
                "{name}: PT pixel {i} is {:.4}, expected {e:.4}",
                pt.mean_image()[i][0]
            );
            beyond += usize::from(d.abs() > 4.0 * s + 2e-3);
        }
        assert!(
            beyond * 100 < expected.len(),
            "{name}: {beyond} pixels beyond 4 standard errors"
        );
        let lt = render_chunks(&scene, Algorithm::Lt, SIZE, 2, 8, 16);
        let bpt = render_chunks(&scene, Algorithm::Bpt, SIZE, 2, 8, 16);
        assert_same_image(&format!("{name}: LT vs PT"), &lt, &pt, &|_| true);
        assert_same_image(&format!("{name}: BPT vs PT"), &bpt, &pt, &|_| true);
    }
}

/// A glossy plastic quad under a white sky whose coat is tinted either by
/// specularColorFactor or by a constant specularColorTexture of the same (linear) colour,
/// and weighted by a constant specularTexture alpha or the same specularFactor.
fn tinted_coat(textured: bool) -> Scene {
    let mut g = Gltf::default();
    let q = quad(&mut g, [0.0, 0.0, 1.0]);
    let uv = corner_uvs(&mut g, 0.0, 0.0, 1.0, 1.0);
    // sRGB 255/160/60 is linear (1, 0.3515, 0.0452); alpha 128 is 0.502.
    g.png("tint.png", 2, 2, &[[255, 160, 60, 128]; 4]);
    let colour = [
        1.0,
        srgb_to_linear(160.0 / 255.0),
        srgb_to_linear(60.0 / 255.0),
    ];
    let specular = if textured {
        json!({"specularFactor": 1.0, "specularColorFactor": [1.0, 1.0, 1.0],
               "specularTexture": {"index": 0}, "specularColorTexture": {"index": 0}})
    } else {
        json!({"specularFactor": 128.0 / 255.0, "specularColorFactor": colour})
    };
    let (camera, camera_node) = camera_node(1.0);
    let rest = json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": q.position, "NORMAL": q.normal, "TEXCOORD_0": uv},
            "indices": q.indices, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.3,
            "baseColorFactor": [0.2, 0.2, 0.2, 1.0]},
            "extensions": {"KHR_materials_specular": specular, "KHR_materials_ior": {"ior": 3.0}}}],
        "images": [{"uri": "tint.png"}],
        "textures": [{"source": 0}],
        "cameras": [camera],
        "nodes": [{"mesh": 0}, camera_node],
        "extensionsUsed": ["KHR_materials_specular", "KHR_materials_ior"],
    });
    g.load("tinted_coat", rest, &sky()).unwrap()
}

#[test]
fn specular_colour_and_weight_textures_tint_the_coat_like_their_factors() {
    let textured = render_chunks(&tinted_coat(true), Algorithm::Pt, SIZE, 2, 8, 16);
    let factors = render_chunks(&tinted_coat(false), Algorithm::Pt, SIZE, 2, 8, 16);
    assert_same_image("specular textures vs factors", &textured, &factors, &|_| {
        true
    });
    // The tint shows: red reflects more than blue.
    let m = factors.mean_image();
    let (r, b): (f64, f64) = m.iter().fold((0.0, 0.0), |(r, b), p| (r + p[0], b + p[2]));
    assert!(r > 1.1 * b, "red {r} vs blue {b}");
}

/// An emitting backdrop at z = −1 seen through a rough thin-walled window at z = 0 whose
/// dielectric transmits either by transmissionFactor or by a constant transmissionTexture
/// (R = 128, linear 0.502) of the same value. Nothing lights the window's front, so all
/// that reaches the camera came through it.
fn textured_window(textured: bool) -> Scene {
    let mut g = Gltf::default();
    let (back_p, back_n, q, uv) = backdrop_and_window(&mut g);
    let i = q.indices;
    g.png("transmission.png", 2, 2, &[[128, 0, 0, 255]; 4]);
    let transmission = if textured {
        json!({"transmissionFactor": 1.0, "transmissionTexture": {"index": 0}})
    } else {
        json!({"transmissionFactor": 128.0 / 255.0})
    };
    let (camera, camera_node) = camera_node(1.0);
    let rest = json!({
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": back_p, "NORMAL": back_n}, "indices": i, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": q.position, "NORMAL": q.normal, "TEXCOORD_0": uv}, "indices": i, "material": 1}]},
        ],
        "materials": [
            {"emissiveFactor": [1.0, 1.0, 1.0],
             "pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorFactor": [0.0, 0.0, 0.0, 1.0]}},
            {"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.3},
             "extensions": {"KHR_materials_transmission": transmission}},
        ],
        "images": [{"uri": "transmission.png"}],
        "textures": [{"source": 0}],
        "cameras": [camera],
        "nodes": [{"mesh": 0}, {"mesh": 1}, camera_node],
        "extensionsUsed": ["KHR_materials_transmission"],
    });
    g.load("textured_window", rest, &LoadOptions::default())
        .unwrap()
}

#[test]
fn transmission_texture_lets_light_through_like_its_factor() {
    let textured = textured_window(true);
    let m = &textured.materials[1];
    assert!(m.textures.transmission.is_some() && m.transmission == 1.0);
    let textured = render_chunks(&textured, Algorithm::Pt, SIZE, 3, 8, 16);
    let factor = render_chunks(&textured_window(false), Algorithm::Pt, SIZE, 3, 8, 16);
    assert_same_image(
        "transmission texture vs factor",
        &textured,
        &factor,
        &|_| true,
    );
    // Light comes through: about half of the backdrop's radiance 1, less the reflection.
    let mean = factor.mean_image().iter().map(|p| p[1]).sum::<f64>() / (SIZE * SIZE) as f64;
    assert!(
        mean > 0.3 && mean < 0.55,
        "mean radiance through the window {mean}"
    );
}
