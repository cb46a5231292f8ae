//! Kernels specialised to a scene's BSDF and light kinds compute exactly what the full
//! kernels compute: the override constants only remove cases the scene cannot reach, so the
//! arithmetic is the same and the images are equal bit for bit (PT, and BPT with the
//! fixed-point splats, whose sums do not depend on the order of the adds).

use crate::harness::ctx;
use bidir::gpu::shaders::SplatMode;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::builtin::default_scene;
use bidir::scene::features::KernelFeatures;
use bidir::scene::{LoadOptions, Scene};

fn render(scene: &Scene, algorithm: Algorithm, kernels: KernelFeatures) -> (Vec<[f32; 4]>, String) {
    let mut r = Renderer::new(
        ctx(),
        scene,
        RenderSettings {
            width: 16,
            height: 16,
            max_depth: 6,
            seed: 11,
            algorithm,
            splat: Some(SplatMode::Fixed),
            kernels,
            ..Default::default()
        },
    )
    .unwrap();
    r.render(4).unwrap();
    assert_eq!(r.counters().non_finite, 0);
    (r.read_image().unwrap(), r.setup.features.clone())
}

#[test]
fn specialised_and_full_kernels_render_the_same_image_bit_for_bit() {
    let scenes = [
        (
            "cornell_spheres",
            default_scene(&LoadOptions::default()).unwrap(),
        ),
        ("diffuse box", crate::convergence::diffuse_box()),
    ];
    for (name, scene) in &scenes {
        for algorithm in [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt] {
            let (special, features) = render(scene, algorithm, KernelFeatures::Scene);
            let (full, all) = render(scene, algorithm, KernelFeatures::Full);
            assert_ne!(
                features, all,
                "{name}: the scene should not need every feature"
            );
            assert!(
                special.iter().any(|p| p[0] > 0.0),
                "{name} {algorithm:?}: black image"
            );
            assert!(
                special == full,
                "{name} {algorithm:?}: specialised ({features}) and full kernels differ"
            );
        }
    }
}
