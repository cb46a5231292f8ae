//! Properties of the progressive renderer: determinism per seed, independence across seeds,
//! and the default scene rendering to a finite, lit image.

use crate::harness::ctx;
use bidir::gpu::shaders::SplatMode;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::LoadOptions;
use bidir::scene::builtin::default_scene;

fn render(seed: u32, spp: u32, algorithm: Algorithm, splat: SplatMode) -> Vec<[f32; 4]> {
    let scene = default_scene(&LoadOptions::default()).unwrap();
    let mut r = Renderer::new(
        ctx(),
        &scene,
        RenderSettings {
            width: 16,
            height: 16,
            max_depth: 5,
            seed,
            algorithm,
            splat: Some(splat),
            ..Default::default()
        },
    )
    .unwrap();
    r.render(spp).unwrap();
    assert_eq!(r.counters().non_finite, 0);
    r.read_image().unwrap()
}

/// Bit for bit wherever the arithmetic is order-independent: PT (no splats) and BPT with the
/// fixed-point splat buffer (integer adds commute). Float atomics add splats in whatever order
/// the threads arrive, so BPT with float splats repeats only to rounding.
#[test]
fn same_seed_same_image_other_seed_other_image() {
    for algo in [Algorithm::Pt, Algorithm::Bpt] {
        let a = render(1, 2, algo, SplatMode::Fixed);
        let b = render(1, 2, algo, SplatMode::Fixed);
        assert_eq!(
            a, b,
            "{algo:?}: the same seed must give the same image bit for bit"
        );
    }
    let a = render(1, 2, Algorithm::Bpt, SplatMode::Float);
    let b = render(1, 2, Algorithm::Bpt, SplatMode::Float);
    for (x, y) in a.iter().zip(&b) {
        for c in 0..3 {
            assert!(
                (x[c] - y[c]).abs() <= 1e-5 * x[c].abs().max(1e-3),
                "{x:?} vs {y:?}"
            );
        }
    }
    let c = render(2, 2, Algorithm::Bpt, SplatMode::Float);
    assert_ne!(a, c, "different seeds must give different images");
    assert!(a.iter().all(|p| p.iter().all(|v| v.is_finite())));
    let mean: f32 = a.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>() / a.len() as f32;
    assert!(mean > 0.05, "the default scene rendered black: {mean}");
}

/// The viewer renders iterations in chunks of pixels (`Renderer::step`). With one light
/// subpath per pixel each pixel meets the same light subpath either way, so chunked and whole
/// iterations agree bit for bit (fixed-point splats); with fewer light subpaths than pixels
/// every chunk still gets its share, and the image stays finite and lit.
#[test]
fn chunked_iterations_equal_whole_iterations() {
    let scene = default_scene(&LoadOptions::default()).unwrap();
    for algorithm in [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt] {
        let settings = RenderSettings {
            width: 24,
            height: 20,
            max_depth: 5,
            seed: 3,
            algorithm,
            light_paths: Some(480),
            splat: Some(SplatMode::Fixed),
            ..Default::default()
        };
        let mut whole = Renderer::new(ctx(), &scene, settings.clone()).unwrap();
        whole.render(3).unwrap();
        let mut chunked = Renderer::new(ctx(), &scene, settings.clone()).unwrap();
        let mut steps = 0;
        while chunked.samples() < 3 {
            let before = chunked.samples();
            let out = chunked.step(160).unwrap();
            assert_eq!(out.iteration_done, chunked.samples() == before + 1);
            steps += 1;
        }
        // 480 pixels in chunks of 160 rounded down to whole 64s: 128, 128, 128, 96.
        assert_eq!(steps, 12, "{algorithm:?}");
        assert_eq!(
            whole.read_image().unwrap(),
            chunked.read_image().unwrap(),
            "{algorithm:?}: chunked iterations differ from whole ones"
        );

        // A restart in the middle of an iteration drops its partial splats.
        chunked.step(160).unwrap();
        chunked.restart(3);
        chunked.render(3).unwrap();
        assert_eq!(whole.read_image().unwrap(), chunked.read_image().unwrap());
    }

    let mut few_lights = Renderer::new(
        ctx(),
        &scene,
        RenderSettings {
            width: 24,
            height: 20,
            max_depth: 5,
            light_paths: Some(7),
            ..Default::default()
        },
    )
    .unwrap();
    while few_lights.samples() < 2 {
        few_lights.step(64).unwrap();
    }
    let img = few_lights.read_image().unwrap();
    assert!(img.iter().all(|p| p.iter().all(|v| v.is_finite())));
    assert!(img.iter().map(|p| p[0]).sum::<f32>() > 0.0);
}

/// The readback the web page uses (it may not wait) hands over the same bytes as the blocking
/// one, once the device has made progress, and nothing before the mapping completes.
#[test]
fn the_readback_without_waiting_returns_what_the_blocking_one_does() {
    use bidir::gpu::readback::PendingReadback;
    let scene = default_scene(&LoadOptions::default()).unwrap();
    let mut r = Renderer::new(
        ctx(),
        &scene,
        RenderSettings {
            width: 16,
            height: 16,
            max_depth: 3,
            algorithm: Algorithm::Pt,
            ..Default::default()
        },
    )
    .unwrap();
    r.render(2).unwrap();
    let blocking = r.read_image().unwrap();
    let c = ctx();
    let pending = PendingReadback::start(&c.device, &c.queue, r.accumulation_buffer(), 0, 16 * 256);
    // Bounded by time, not by polls: a busy machine can take longer than many quick polls.
    let start = std::time::Instant::now();
    let bytes = loop {
        if let Some(b) = pending.take() {
            break b.unwrap();
        }
        assert!(
            start.elapsed().as_secs() < 30,
            "the mapping never completed"
        );
        c.device.poll(wgpu::PollType::Poll).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    let read: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
    assert_eq!(read, &blocking[..]);
}
