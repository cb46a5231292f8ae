//! Hard cases of issue 6 that assert a number against an analytic value:
//! - long accumulation (case 9): 1e5 iterations of a scene whose every pixel has the same
//!   known expectation and a skewed per-sample distribution end within 1e-5 of it;
//! - a grazing camera (case 10): a checker plane seen at 0.25°–1.75° below the horizon
//!   converges to the checker's mean albedo times the sky;
//! - the warning for zero-area emissive triangles names the scene and the count;
//! - shading normals 45° off the geometric normal, lit at grazing incidence and seen only
//!   through a light-subpath bounce: LT = PT = BPT pins Veach's adjoint correction in the
//!   light pass's scatter.

use crate::convergence::{Chunked, assert_same_image, render_chunks};
use crate::harness::ctx;
use crate::scenes;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::{BsdfKind, Scene};
use glam::Vec3;
use std::sync::{Mutex, Once};
use std::time::Instant;

/// A grating of vertical emissive stripes (radiance 1 + `contrast`) before a sky of radiance
/// 1, seen by a camera at the origin with tan(yfov/2) = 1, so the plane z = −1 spans the
/// image and one pixel is 1/8 wide. Each pixel holds one stripe over 1/8 of its width, so
/// every pixel's expectation is 1 + contrast/8, and each sample is 1 (probability 7/8) or
/// 1 + contrast (1/8): a skewed distribution, the kind that makes a running mean drift.
pub fn stripe_grating(contrast: f32) -> Scene {
    let glow = scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::splat(1.0 + contrast));
    let stripes = (0..16)
        .flat_map(|i| {
            let x = -1.0 + i as f32 / 8.0 + 3.0 / 64.0;
            scenes::quad(
                Vec3::new(x, -2.0, -1.0),
                Vec3::new(1.0 / 64.0, 0.0, 0.0),
                Vec3::new(0.0, 4.0, 0.0),
            )
        })
        .collect();
    scenes::build(
        vec![(stripes, glow)],
        vec![],
        scenes::camera(
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, -1.0),
            std::f32::consts::FRAC_PI_2,
        ),
        Some(Vec3::ONE),
    )
}

/// The running mean as the resolve pass computed it before compensation,
/// `mean + (sample − mean)/n` in f32, over `iterations` samples of the grating's
/// distribution per pixel: the relative error of the image mean against the exact mean of
/// the same samples.
fn plain_f32_running_mean_drift(pixels: u32, iterations: u32, contrast: f32) -> f64 {
    let mut rng = crate::harness::TestRng(99);
    let mut drift = 0.0;
    for _ in 0..pixels {
        let (mut mean, mut sum) = (0.0f32, 0.0f64);
        for n in 1..=iterations {
            let x = if rng.unit() < 0.125 {
                1.0 + contrast
            } else {
                1.0
            };
            sum += x as f64;
            mean += (x - mean) / n as f32;
        }
        let exact = sum / iterations as f64;
        drift += (mean as f64 - exact) / exact;
    }
    drift / pixels as f64
}

/// Mean and standard error of `values`, from their spread (each pixel an independent
/// estimate of the same value).
fn mean_and_error(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The 1e5 iterations at a contrast of 1e-2, where a plain f32 running mean drifts
/// by 1.6e-3 (CPU model, printed). About 80 s on lavapipe. It took 9 minutes and 60 GB before
/// the eye pass stopped triggering a lavapipe leak for rays that escape to the sky
/// (tests/gpu/memory.rs).
#[test]
fn a_hundred_thousand_iterations_end_within_1e_5_of_the_exact_value() {
    long_accumulation(100_000, 1e-2);
}

fn long_accumulation(iterations: u32, contrast: f32) {
    let size = 16u32;
    let scene = stripe_grating(contrast);
    let expected = 1.0 + contrast as f64 / 8.0;
    let mut r = Renderer::new(
        ctx(),
        &scene,
        RenderSettings {
            width: size,
            height: size,
            max_depth: 1,
            algorithm: Algorithm::Pt,
            seed: 5,
            ..Default::default()
        },
    )
    .unwrap();
    let start = Instant::now();
    r.render_samples(iterations).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    assert_eq!(r.samples(), iterations);
    assert_eq!(r.counters().non_finite, 0);
    let img = r.read_image().unwrap();
    let plain = plain_f32_running_mean_drift(size * size, iterations, contrast);
    eprintln!(
        "long accumulation: {iterations} iterations at {size}² in {seconds:.1} s; a plain f32 running mean of the same distribution (CPU model) drifts by {plain:+.2e}"
    );
    for c in 0..3 {
        let (mean, se) = mean_and_error(img.iter().map(|p| p[c] as f64));
        let error = (mean - expected) / expected;
        eprintln!(
            "long accumulation channel {c}: {mean:.8} ± {se:.1e}, expected {expected:.8}: relative error {error:+.2e}"
        );
        // Within the noise of the image mean (4 standard errors: 2.6e-6 at 1e5) plus the f32 placement of the stripes (under 1e-8 of the value),
        // and within the 1e-5.
        assert!(
            (mean - expected).abs() <= 4.0 * se + 1e-7 * expected,
            "channel {c}: {mean} ± {se} against {expected}"
        );
        assert!(
            error.abs() <= 1e-5,
            "channel {c}: relative error {error:e} after {iterations} iterations"
        );
    }
}

/// A 16 × 240 checker of unit cells, albedos `dark` and `light` as separate triangles, on
/// the plane y = 0 from z = −16 to z = −256, under a sky of radiance 1. The camera, 1 above
/// the plane at x = 0, is pitched 1° down with a 1.5° field of view: rows see the plane from
/// 0.25° (229 units away, a pixel spans some 60 cells in depth) to 1.75° below the horizon.
fn grazing_checker(dark: f32, light: f32) -> Scene {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in -8..8 {
        for j in 16..256 {
            let cell = scenes::quad(
                Vec3::new(i as f32, 0.0, -(j as f32)),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, -1.0),
            );
            if (i + j) % 2 == 0 { &mut a } else { &mut b }.extend(cell);
        }
    }
    let lambert = |rho: f32| scenes::material(BsdfKind::Lambert, Vec3::splat(rho), Vec3::ZERO);
    let pitch = 1f32.to_radians();
    scenes::build(
        vec![(a, lambert(dark)), (b, lambert(light))],
        vec![],
        scenes::camera(
            Vec3::Y,
            Vec3::new(0.0, 1.0 - pitch.tan(), -1.0),
            1.5f32.to_radians(),
        ),
        Some(Vec3::ONE),
    )
}

/// Mean and standard error of channel `c` over the pixels `keep`, from the chunks' per-pixel
/// variances.
fn region_mean(img: &Chunked, c: usize, keep: impl Fn(usize) -> bool) -> (f64, f64) {
    let (mut sum, mut var, mut n) = (0.0, 0.0, 0.0);
    for (i, (m, v)) in img
        .mean_image()
        .iter()
        .zip(img.var_of_mean_image())
        .enumerate()
    {
        if keep(i) {
            (sum, var, n) = (sum + m[c], var + v[c], n + 1.0);
        }
    }
    (sum / n, var.sqrt() / n)
}

/// A flat Lambertian plane under a constant sky reflects ρ·L wherever it is seen. Pixel
/// columns x and −x see mirror images of the checker, and the mirror of a cell is the
/// other albedo, so each row's mean is exactly (ρ_dark + ρ_light)/2 · L in expectation. The
/// far rows, where one pixel spans dozens of cells at 0.25°–0.6° incidence, must converge
/// to it within noise: no cracks between the cells' triangles (a crack shows the brighter
/// sky), no lost hits at grazing angles.
#[test]
fn a_grazing_view_of_a_checker_converges_to_its_mean_albedo() {
    let (dark, light) = (0.2f32, 0.8f32);
    let scene = grazing_checker(dark, light);
    let expected = 0.5 * (dark + light) as f64;
    let (size, chunks, spp) = (16u32, 8, 64);
    for algo in [Algorithm::Pt, Algorithm::Bpt] {
        let start = Instant::now();
        let img = render_chunks(&scene, algo, size, 2, chunks, spp);
        let seconds = start.elapsed().as_secs_f64();
        let far = |i: usize| i < 4 * size as usize;
        for c in 0..3 {
            for (name, (mean, se)) in [
                ("far rows", region_mean(&img, c, far)),
                ("whole image", region_mean(&img, c, |_| true)),
            ] {
                eprintln!(
                    "grazing checker {} channel {c}, {name}: {mean:.5} ± {se:.5}, expected {expected:.5} ({:+.1}σ; {seconds:.1} s)",
                    algo.name(),
                    (mean - expected) / se
                );
                assert!(
                    (mean - expected).abs() <= 4.0 * se,
                    "{} channel {c}, {name}: {mean} ± {se} against {expected}",
                    algo.name()
                );
            }
        }
    }
}

/// The warnings logged in this test binary (a logger installed on first use).
fn captured_warnings() -> &'static Mutex<Vec<String>> {
    struct Capture(Mutex<Vec<String>>);
    impl log::Log for Capture {
        fn enabled(&self, metadata: &log::Metadata) -> bool {
            metadata.level() <= log::Level::Warn
        }
        fn log(&self, record: &log::Record) {
            if self.enabled(record.metadata()) {
                self.0.lock().unwrap().push(record.args().to_string());
            }
        }
        fn flush(&self) {}
    }
    static CAPTURE: Capture = Capture(Mutex::new(Vec::new()));
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        log::set_logger(&CAPTURE).expect("no other logger in the GPU test binary");
        log::set_max_level(log::LevelFilter::Warn);
    });
    &CAPTURE.0
}

/// Zero-area emissive triangles are left out with a warning that names the scene and how
/// many were left out, both when the light set is built and when a renderer is.
#[test]
fn the_degenerate_emitter_warning_names_the_scene_and_the_count() {
    let warnings = captured_warnings();
    let mut scene = crate::delta_cases::box_with_degenerate_glows();
    scene.name = "three degenerate glows".into();
    let expected = "three degenerate glows: 3 emissive triangle(s) have zero area and are left out of the lights";
    let ours = || -> Vec<String> {
        let w = warnings.lock().unwrap();
        w.iter()
            .filter(|m| m.starts_with("three degenerate glows"))
            .cloned()
            .collect()
    };
    let set = bidir::scene::lights::LightSet::build(&scene);
    assert_eq!(set.skipped_degenerate, 3);
    assert_eq!(ours(), [expected]);
    let settings = RenderSettings {
        width: 8,
        height: 8,
        max_depth: 2,
        ..Default::default()
    };
    Renderer::new(ctx(), &scene, settings).unwrap();
    assert_eq!(ours(), [expected, expected]);
    eprintln!("captured warning: {expected}");
}

/// A floor whose shading normals lean 30° towards a low strip light, which reaches it at
/// 3°–25° above the geometric horizon (|wo·ns| / |wo·ng| up to 9.5). A black visor over the
/// strip hides it from the ceiling, so the camera, looking up at the ceiling, sees only light
/// that the floor scattered: emitter → floor → ceiling → eye. A light subpath scatters at
/// the floor, where Veach's adjoint correction carries its weight.
#[test]
fn a_light_subpath_bounce_off_leaning_shading_normals_agrees_with_pt() {
    let lambert = |rho: f32| scenes::material(BsdfKind::Lambert, Vec3::splat(rho), Vec3::ZERO);
    let quad = |p: [f32; 3], u: [f32; 3], v: [f32; 3]| {
        scenes::quad(Vec3::from(p), Vec3::from(u), Vec3::from(v))
    };
    let floor = quad([-3.0, 0.0, 2.0], [3.0, 0.0, 0.0], [0.0, 0.0, -4.0]);
    let ceiling = quad([-4.0, 1.0, -2.0], [4.5, 0.0, 0.0], [0.0, 0.0, 4.0]);
    let strip = quad([0.5, 0.2, -2.0], [0.0, 0.0, 4.0], [0.0, 0.2, 0.0]);
    let visor = quad([-0.6, 0.41, 2.0], [1.1, 0.0, 0.0], [0.0, 0.0, -4.0]);
    let mut scene = scenes::build(
        vec![
            (floor, lambert(0.8)),
            (ceiling, lambert(0.7)),
            (
                strip,
                scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::splat(10.0)),
            ),
            (visor, lambert(0.0)),
        ],
        vec![],
        scenes::camera(Vec3::new(-1.5, 0.5, 0.0), Vec3::new(-1.45, 1.0, -0.05), 1.6),
        None,
    );
    scene.materials[3].double_sided = true;
    let leaning = Vec3::new(30f32.to_radians().sin(), 30f32.to_radians().cos(), 0.0);
    for t in &scene.triangles {
        if t.material == 0 {
            for i in t.indices {
                scene.normals[i as usize] = leaning;
            }
        }
    }
    let (size, depth, chunks) = (16, 3, 8);
    let start = Instant::now();
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, chunks, 64);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, chunks, 256);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, chunks, 64);
    eprintln!(
        "leaning normals: rendered in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let (level, _) = region_mean(&pt, 0, |_| true);
    assert!(level > 0.01, "the ceiling should see the floor's light");
    assert_same_image("leaning normals: LT vs PT", &lt, &pt, &|_| true);
    assert_same_image("leaning normals: BPT vs PT", &bpt, &pt, &|_| true);
}
