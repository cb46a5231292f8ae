//! The atomic splat buffer: float atomics and 64-bit fixed point give the same image for the
//! same seed (up to the rounding of each, since float adds arrive in any order), neither
//! drifts over thousands of iterations, the fixed-point overflow guard drops and counts what
//! it cannot hold instead of wrapping, and a 1e5 light and a 1e-3 glow fit in one image.

use crate::harness::ctx;
use crate::scenes;
use bidir::gpu::shaders::SplatMode;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::{BsdfKind, Scene};
use glam::Vec3;

/// Inside a closed emissive sphere (radiance `le`, black) every pixel sees exactly `le` at
/// depth 1; light tracing estimates it by splatting emitter points (s = 1, t = 1) only.
fn glowing_sphere(le: f32) -> Scene {
    let m = scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::splat(le));
    scenes::build(
        vec![(scenes::icosphere(Vec3::ZERO, 1.0, 2, true), m)],
        vec![],
        scenes::camera(Vec3::new(0.1, 0.05, 0.0), Vec3::new(0.0, 0.0, -1.0), 1.2),
        None,
    )
}

fn light_trace(
    scene: &Scene,
    splat: SplatMode,
    size: u32,
    depth: u32,
    spp: u32,
    light_paths: Option<u32>,
) -> Renderer {
    let mut r = Renderer::new(
        ctx(),
        scene,
        RenderSettings {
            width: size,
            height: size,
            max_depth: depth,
            seed: 3,
            algorithm: Algorithm::Lt,
            splat: Some(splat),
            light_paths,
            ..Default::default()
        },
    )
    .unwrap();
    r.render_samples(spp).unwrap();
    r
}

fn supports_float_splats() -> bool {
    ctx()
        .device
        .features()
        .contains(wgpu::Features::SHADER_FLOAT32_ATOMIC)
}

/// Fixed point rounds each splat to 2^-20; float atomics round each add to 24 bits.
#[test]
fn float_and_fixed_splats_agree_for_the_same_seed() {
    assert!(
        supports_float_splats(),
        "lavapipe has SHADER_FLOAT32_ATOMIC; without it only the fixed path can be tested"
    );
    let scene = glowing_sphere(1.0);
    let a = light_trace(&scene, SplatMode::Float, 16, 3, 16, None);
    let b = light_trace(&scene, SplatMode::Fixed, 16, 3, 16, None);
    let (ia, ib) = (a.read_image().unwrap(), b.read_image().unwrap());
    let mut worst = 0.0f32;
    for (x, y) in ia.iter().zip(&ib) {
        for c in 0..3 {
            let d = (x[c] - y[c]).abs();
            worst = worst.max(d / x[c].max(1e-3));
            assert!(d <= 1e-4 + 1e-5 * x[c], "float {x:?} against fixed {y:?}");
        }
    }
    eprintln!("float against fixed splats: worst relative difference {worst:.2e}");
    let mean: f32 = ia.iter().map(|p| p[0]).sum::<f32>() / ia.len() as f32;
    assert!(mean > 0.5, "the splat image is nearly black: {mean}");
    assert_eq!(a.counters().non_finite + b.counters().non_finite, 0);
    assert_eq!(b.counters().splat_overflow, 0);
}

/// 1024 iterations of the depth-1 glowing sphere with 16 light subpaths per pixel: both splat
/// paths stay on the exact answer (1 in every pixel) within 4 standard errors of the image
/// mean, and on each other.
#[test]
fn splat_accumulation_does_not_drift_over_a_thousand_iterations() {
    let scene = glowing_sphere(1.0);
    let spp = 1024;
    let mut images = Vec::new();
    for mode in [SplatMode::Float, SplatMode::Fixed] {
        let r = light_trace(&scene, mode, 8, 1, spp, Some(16 * 64));
        assert_eq!(r.samples(), spp);
        assert_eq!(r.counters().non_finite, 0);
        let img = r.read_image().unwrap();
        let v: Vec<f64> = img.iter().map(|p| p[1] as f64).collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        eprintln!("{mode:?}: image mean {mean:.6} ± {se:.6} after {spp} iterations");
        assert!(
            (mean - 1.0).abs() <= 4.0 * se + 1e-4,
            "{mode:?}: {mean} ± {se}, expected 1"
        );
        images.push(img);
    }
    for (x, y) in images[0].iter().zip(&images[1]) {
        assert!(
            (x[1] - y[1]).abs() <= 1e-4 * x[1].abs().max(1.0),
            "{x:?} against {y:?}"
        );
    }
}

/// An emitter so bright that a single splat exceeds 2^63 / 2^20: the fixed-point buffer
/// drops and counts those splats; nothing wraps into garbage and nothing is non-finite.
#[test]
fn fixed_point_overflow_is_counted_not_wrapped() {
    let scene = glowing_sphere(1e20);
    let r = light_trace(&scene, SplatMode::Fixed, 8, 1, 2, None);
    assert!(r.counters().splat_overflow > 0, "no overflow was counted");
    assert_eq!(r.counters().non_finite, 0);
    let img = r.read_image().unwrap();
    assert!(
        img.iter()
            .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0))
    );
}

/// Extreme dynamic range (issue 6, case 8): a spot light of intensity 1e5 on one floor and
/// a glowing panel of radiance 1e-3 over another, direct light only. The fixed-point splats
/// neither overflow on the bright floor nor round away the dim one: they match the float
/// splats for the same seed in both, and nothing is non-finite.
#[test]
fn fixed_point_splats_keep_a_1e5_spot_and_a_1e_3_glow_in_one_image() {
    use bidir::scene::PunctualLight;
    let grey = scenes::material(BsdfKind::Lambert, Vec3::splat(0.5), Vec3::ZERO);
    let glow = scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::splat(1e-3));
    let left = scenes::quad(
        Vec3::new(-2.0, 0.0, 1.0),
        Vec3::new(1.8, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -2.0),
    );
    let right = scenes::quad(
        Vec3::new(0.2, 0.0, 1.0),
        Vec3::new(1.8, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -2.0),
    );
    // The panel faces down onto the right floor, out of the camera's view.
    let panel = scenes::quad(
        Vec3::new(0.3, 1.0, -1.0),
        Vec3::new(1.6, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 2.0),
    );
    let spot = PunctualLight::Spot {
        position: Vec3::new(-1.1, 1.5, 0.0),
        direction: Vec3::new(0.0, -1.0, 0.0),
        intensity: Vec3::splat(1e5),
        cos_inner: 20f32.to_radians().cos(),
        cos_outer: 25f32.to_radians().cos(),
    };
    let scene = scenes::build(
        vec![(left, grey.clone()), (right, grey), (panel, glow)],
        vec![spot],
        scenes::camera(Vec3::new(0.0, 0.6, 3.0), Vec3::new(0.0, 0.0, 0.0), 1.0),
        None,
    );
    let float = light_trace(&scene, SplatMode::Float, 24, 2, 16, None);
    let fixed = light_trace(&scene, SplatMode::Fixed, 24, 2, 16, None);
    for r in [&float, &fixed] {
        assert_eq!(r.counters().non_finite, 0);
        assert_eq!(r.counters().splat_overflow, 0);
    }
    let (a, b) = (float.read_image().unwrap(), fixed.read_image().unwrap());
    let (mut bright, mut dim) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(&b) {
        let (x, y) = (x[0] as f64, y[0] as f64);
        // Fixed point rounds each splat to 2^-20 ≈ 1e-6; float adds to 24 bits.
        assert!(
            (x - y).abs() <= 1e-5 * x + 2e-6,
            "float {x} against fixed {y}"
        );
        if x > 1.0 {
            bright = bright.max(x);
        } else if x > 0.0 {
            dim = dim.max(x);
        }
    }
    eprintln!("brightest pixel {bright:.3e}, dimmest lit region up to {dim:.3e}");
    assert!(
        bright > 1e3,
        "the spot should light its floor brightly: {bright}"
    );
    assert!(
        dim > 1e-5 && dim < 1e-2,
        "the glow should light its floor dimly: {dim}"
    );
}
