//! Properties of the progressive renderer: determinism per seed, independence across seeds,
//! and the default scene rendering to a finite, lit image.

use crate::harness::ctx;
use bidir::render::{RenderSettings, Renderer};
use bidir::scene::LoadOptions;
use bidir::scene::builtin::default_scene;

fn render(seed: u32, spp: u32) -> Vec<[f32; 4]> {
    let scene = default_scene(&LoadOptions::default()).unwrap();
    let mut r = Renderer::new(
        ctx(),
        &scene,
        RenderSettings {
            width: 16,
            height: 16,
            max_depth: 5,
            seed,
            ..Default::default()
        },
    )
    .unwrap();
    r.render(spp).unwrap();
    assert_eq!(r.counters().non_finite, 0);
    r.read_image().unwrap()
}

#[test]
fn same_seed_same_image_other_seed_other_image() {
    let a = render(1, 2);
    let b = render(1, 2);
    let c = render(2, 2);
    assert_eq!(a, b, "the same seed must give the same image bit for bit");
    assert_ne!(a, c, "different seeds must give different images");
    assert!(a.iter().all(|p| p.iter().all(|v| v.is_finite())));
    let mean: f32 = a.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>() / a.len() as f32;
    assert!(mean > 0.05, "the default scene rendered black: {mean}");
}
