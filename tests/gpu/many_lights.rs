//! Many lights (issue 15): a ceiling of 2048 small emissive triangles whose powers differ by
//! two orders of magnitude. The GPU's O(1) light picking (the alias table of
//! src/scene/light_alias.rs) picks each light with its pick probability (chi-square), and PT,
//! LT and BPT agree on the image.

use crate::chi2::chi2_p_value;
use crate::convergence::assert_pt_lt_and_bpt_agree;
use crate::hard_cases::area_lit_box;
use crate::harness::{TestRng, run_with_scene, scene_renderer};
use crate::scenes;
use bidir::scene::lights::LightSet;
use bidir::scene::{BsdfKind, Scene};
use glam::Vec3;

/// The area-lit box with its one light replaced by a `grid` × `grid` array of small emissive
/// quads of random sizes in eight emission levels from 0.5 to 40.
fn box_lit_by_many_small_lights(grid: u32) -> Scene {
    let mut scene = area_lit_box();
    let light = scene.materials.len() as u32 - 1;
    scene.triangles.retain(|t| t.material != light);
    let first = scene.materials.len() as u32;
    for k in 0..8 {
        let e = 0.5 * 1.87f32.powi(k);
        scene.materials.push(scenes::material(
            BsdfKind::Lambert,
            Vec3::ZERO,
            Vec3::new(e, 0.9 * e, 0.8 * e),
        ));
    }
    let mut rng = TestRng(2048);
    let cell = 1.2 / grid as f32;
    for i in 0..grid * grid {
        let size = cell * (0.2 + 0.7 * rng.unit());
        let corner = Vec3::new(
            -0.6 + cell * (i % grid) as f32,
            0.99,
            -0.6 + cell * (i / grid) as f32,
        );
        let quad = scenes::quad(corner, Vec3::new(size, 0.0, 0.0), Vec3::new(0.0, 0.0, size));
        scenes::add_triangles(&mut scene, quad, first + i * 5 % 8);
    }
    scene
}

#[test]
fn the_gpu_picks_each_of_2048_lights_with_its_probability() {
    let scene = box_lit_by_many_small_lights(32);
    let set = LightSet::build(&scene);
    assert_eq!(set.lights.len(), 2048);
    let renderer = scene_renderer(&scene);
    let mut rng = TestRng(15);
    let inputs: Vec<[f32; 4]> = (0..1 << 18).map(|_| rng.unit4()).collect();
    let kernel = r#"
fn test_kernel(i: u32, x: vec4<f32>) {
    t_write(i, 0u, vec4<f32>(f32(pick_light(x.x)), f32(pick_light(x.y)), f32(pick_light(x.z)), f32(pick_light(x.w))));
}
"#;
    let out = run_with_scene(&renderer, kernel, &inputs, 1);
    let mut observed = vec![0.0f64; set.lights.len()];
    for picks in &out {
        for &p in picks {
            observed[p as usize] += 1.0;
        }
    }
    let n = 4.0 * inputs.len() as f64;
    let expected: Vec<f64> = set
        .lights
        .iter()
        .map(|l| f64::from(l.pick_probability) * n)
        .collect();
    let (low, high) = expected
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
    assert!(high > 50.0 * low, "the lights' powers should differ widely");
    let p = chi2_p_value("alias-table light picks", &observed, &expected);
    assert!(
        p > 1e-3,
        "the GPU's light picks do not follow the pick probabilities (p = {p:.2e})"
    );
}

#[test]
fn pt_lt_and_bpt_agree_under_2048_lights() {
    assert_pt_lt_and_bpt_agree(&box_lit_by_many_small_lights(32), 24, 4);
}

/// The issue's size, 100 352 emissive triangles: a benchmark-sized case, run by hand with
/// `cargo test --release --test gpu many_lights -- --ignored --nocapture`.
#[test]
#[ignore = "benchmark-sized (100 352 lights, about a minute): run with --ignored"]
fn pt_lt_and_bpt_agree_under_100_000_lights() {
    let scene = box_lit_by_many_small_lights(224);
    let start = std::time::Instant::now();
    let set = LightSet::build(&scene);
    let table = set.alias_table();
    eprintln!(
        "{} lights: power distribution and alias table built in {:.1} ms",
        table.entries.len(),
        start.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(set.lights.len(), 2 * 224 * 224);
    assert_pt_lt_and_bpt_agree(&scene, 24, 4);
}
