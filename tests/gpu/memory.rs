//! The process does not grow while it renders. Each scenario renders a few iterations to
//! settle, then 200 more, and measures the resident set in between. A leak per iteration
//! (a buffer or bind group made per submission, or a driver leak a shader pattern triggers)
//! shows as megabytes; a flat renderer moves by well under one.
//!
//! RSS is a whole-process figure and the other tests of this binary run in parallel threads,
//! so the measurement runs alone: the test re-runs this binary with only `memory_probe`,
//! which prints one line per scenario. Linux only (it reads /proc/self/status).

use crate::harness::ctx;
use crate::scenes;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::{BsdfKind, LoadOptions, Scene};
use glam::Vec3;

const ITERATIONS: u32 = 200;
/// Over 200 iterations: the leak this guards against was 0.56 MB per iteration at 16².
const ALLOWED_GROWTH_MB: f64 = 4.0;

fn resident_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("a VmRSS line");
    kb / 1024.0
}

/// The long-accumulation case's emitting stripes before a sky (most camera rays escape),
/// with a grey floor below them, so that BPT has a surface to scatter from.
fn stripes_before_a_sky() -> Scene {
    let mut scene = crate::hard_cases_numeric::stripe_grating(0.5);
    scene.materials.push(scenes::material(
        BsdfKind::Lambert,
        Vec3::splat(0.5),
        Vec3::ZERO,
    ));
    let floor = scenes::quad(
        Vec3::new(-4.0, -1.0, 2.0),
        Vec3::new(8.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -8.0),
    );
    let grey = scene.materials.len() as u32 - 1;
    scenes::add_triangles(&mut scene, floor, grey);
    scene
}

/// Renders `ITERATIONS` iterations after a settling run and returns the growth in MB.
fn growth(scene: &Scene, algorithm: Algorithm, depth: u32, stepped: bool) -> f64 {
    let mut r = Renderer::new(
        ctx(),
        scene,
        RenderSettings {
            width: 16,
            height: 16,
            max_depth: depth,
            algorithm,
            ..Default::default()
        },
    )
    .unwrap();
    r.render_samples(8).unwrap();
    let before = resident_mb();
    if stepped {
        let target = r.samples() + ITERATIONS;
        while r.samples() < target {
            r.step(100).unwrap();
        }
    } else {
        r.render_samples(ITERATIONS).unwrap();
    }
    r.read_image().unwrap();
    resident_mb() - before
}

/// The measurement itself, run alone by `rendering_does_not_grow_the_process`.
#[test]
#[ignore = "run alone in its own process by rendering_does_not_grow_the_process"]
fn memory_probe() {
    let cornell = bidir::scene::builtin::default_scene(&LoadOptions::default()).unwrap();
    let sky = stripes_before_a_sky();
    // Warm the allocator and the driver up before the first measurement: the first sky PT
    // renderer's 200 iterations moved by 1 to 5 MB, a thousand by 3 (a one-time cost).
    growth(&cornell, Algorithm::Bpt, 4, false);
    growth(&sky, Algorithm::Pt, 1, false);
    // Every triangle emits and nothing scatters, as in tests/gpu/splats.rs.
    let glow = scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::ONE);
    let outside = scenes::build(
        vec![(scenes::icosphere(Vec3::ZERO, 1.0, 2, false), glow)],
        vec![],
        scenes::camera(Vec3::new(0.1, 0.05, 4.0), Vec3::new(0.0, 0.0, -1.0), 1.2),
        None,
    );
    let scenarios = [
        ("sky PT depth 1", &sky, Algorithm::Pt, 1, false),
        ("sky BPT depth 4", &sky, Algorithm::Bpt, 4, false),
        ("Cornell PT depth 8", &cornell, Algorithm::Pt, 8, false),
        ("Cornell LT depth 8", &cornell, Algorithm::Lt, 8, false),
        ("Cornell BPT depth 8", &cornell, Algorithm::Bpt, 8, false),
        (
            "Cornell BPT depth 8 in chunks",
            &cornell,
            Algorithm::Bpt,
            8,
            true,
        ),
        (
            "outside a glowing sphere, LT depth 1",
            &outside,
            Algorithm::Lt,
            1,
            false,
        ),
    ];
    for &(name, scene, algorithm, depth, stepped) in &scenarios {
        let mb = growth(scene, algorithm, depth, stepped);
        println!("memory probe: {name}: {mb:+.2} MB");
    }
}

/// Sky and Cornell box scenes, PT, LT and BPT, whole iterations and chunks, and light tracing
/// a scene whose every triangle emits. Each of them has grown on lavapipe (Mesa 22.3), by up to
/// 1.2 MB per iteration at 16²: lavapipe specialises a shader on the values of the uniforms its
/// branches read, anew on every bind, and keeps every copy (bindings.wgsl). The per-wave
/// parameters are a storage buffer for that reason; before, the sky scene grew until the eye
/// pass wrote the escaped ray's vertex after its loop, and the glowing sphere's splat pass grew
/// by 0.46 MB per iteration (issue 6, then a known failure).
#[test]
#[cfg(target_os = "linux")]
fn rendering_does_not_grow_the_process() {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "memory::memory_probe",
            "--exact",
            "--ignored",
            "--nocapture",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the probe failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("memory probe: "))
        .collect();
    assert_eq!(lines.len(), 7, "probe output: {stdout}");
    for line in lines {
        eprintln!("{line} over {ITERATIONS} iterations");
        let (name, mb) = line.rsplit_once(": ").unwrap();
        let mb: f64 = mb.trim_end_matches(" MB").parse().unwrap();
        assert!(
            mb < ALLOWED_GROWTH_MB,
            "{name}: the process grew by {mb:.2} MB over {ITERATIONS} iterations"
        );
    }
}
