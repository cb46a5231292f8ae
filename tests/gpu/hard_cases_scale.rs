//! Scale invariance where it shows (issue 15): a box 2·10⁻³ and 2·10⁻⁴ wide, with a glass
//! sphere resting on the floor, renders like the box at scale 1, pixel by pixel, at 128², a
//! resolution where the sphere's caustic and its contact line on the floor are resolved.
//!
//! Ray origins are moved off surfaces by an amount that must follow the scale of the geometry
//! (src/scene/ray_offset.rs). With the absolute offset of 2⁻¹⁶ near the origin that the renderer
//! had before, the small boxes moved the caustic and darkened the contact lines; a 24² image
//! (hard_cases.rs) did not show it.

use crate::convergence::{Chunked, assert_same_image, render_chunks};
use crate::hard_cases::{area_lit_box, transformed};
use crate::harness::{TestRng, run_pure};
use crate::scenes;
use bidir::render::Algorithm;
use bidir::scene::ray_offset::{offset_ray_origin, offset_scale_bits, offset_scale_decode};
use bidir::scene::{BsdfKind, Scene};
use glam::Vec3;

/// The WGSL offset (intersect.wgsl) against its Rust twin, bit for bit, on points of random
/// triangles from 10⁻⁶ to 10⁴ units, some of them straddling the origin or flat in one
/// coordinate.
#[test]
fn the_shader_offset_matches_the_cpu_twin_bit_for_bit() {
    let mut rng = TestRng(15);
    let mut inputs = Vec::new();
    let mut expected = Vec::new();
    for i in 0..4096 {
        let size = 10f32.powf(-6.0 + 10.0 * rng.unit());
        let centre = Vec3::from_array(std::array::from_fn(|_| rng.unit() - 0.5))
            * size
            * if i % 3 == 0 { 0.0 } else { 4.0 };
        let mut tri: [Vec3; 3] = std::array::from_fn(|_| {
            centre + Vec3::from_array(std::array::from_fn(|_| rng.unit() - 0.5)) * size
        });
        if i % 5 == 0 {
            for v in &mut tri {
                v.y = 0.0;
            }
        }
        let b = (rng.unit(), rng.unit());
        let (b1, b2) = if b.0 + b.1 > 1.0 {
            (1.0 - b.0, 1.0 - b.1)
        } else {
            b
        };
        let p = (1.0 - b1 - b2) * tri[0] + b1 * tri[1] + b2 * tri[2];
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize_or_zero();
        let n = if n == Vec3::ZERO { Vec3::Y } else { n };
        let bits = offset_scale_bits(tri);
        inputs.push(p.extend(f32::from_bits(bits)).to_array());
        inputs.push(n.extend(0.0).to_array());
        expected.push(offset_ray_origin(p, n, offset_scale_decode(bits)));
        expected.push(offset_scale_decode(bits));
    }
    let kernel = r#"
fn test_kernel(i: u32, x: vec4<f32>) {
    if i % 2u == 1u { return; }
    let n = t_in[i + 1u].xyz;
    let s = offset_scale_decode(bitcast<u32>(x.w));
    t_write(i, 0u, vec4<f32>(offset_ray_origin(x.xyz, n, s), 0.0));
    t_write(i + 1u, 0u, vec4<f32>(s, 0.0));
}
"#;
    let out = run_pure(kernel, &inputs, 1);
    for (k, (got, want)) in out.iter().zip(&expected).enumerate() {
        let got = Vec3::from_slice(&got[..3]);
        assert!(
            got.to_array().map(f32::to_bits) == want.to_array().map(f32::to_bits),
            "input {k}: GPU {got:?}, CPU {want:?}"
        );
    }
}

/// The area-lit box with a glass sphere standing on its floor (y = −1), under the light.
fn box_with_a_glass_sphere() -> Scene {
    let mut scene = area_lit_box();
    let glass = scene.materials.len() as u32;
    scene.materials.push(scenes::material(
        BsdfKind::SmoothDielectric,
        Vec3::ONE,
        Vec3::ZERO,
    ));
    let sphere = scenes::icosphere(Vec3::new(-0.35, -0.7, 0.2), 0.3, 3, false);
    scenes::add_triangles(&mut scene, sphere, glass);
    scene
}

fn render(scene: &Scene) -> Chunked {
    render_chunks(scene, Algorithm::Bpt, 128, 6, 6, 8)
}

#[test]
fn a_box_a_thousandth_and_a_ten_thousandth_of_the_size_renders_the_same_caustic() {
    let base = box_with_a_glass_sphere();
    let reference = render(&base);
    for scale in [1e-3, 1e-4] {
        let img = render(&transformed(&base, scale, Vec3::ZERO));
        assert_same_image(
            &format!("BPT at 128², scale {scale:e}"),
            &img,
            &reference,
            &|_| true,
        );
    }
}
