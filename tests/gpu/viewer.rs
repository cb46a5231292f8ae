//! The viewer (`bidir view`) in egui_kittest with its wgpu renderer on the shared device: no
//! window, no X server. The harness runs `ViewerApp::frame`, the same code as the window.
//! Also the display pass against its f64 reference.

use crate::harness::ctx;
use bidir::gpu::shaders::SplatMode;
use bidir::render::{Algorithm, RenderSettings};
use bidir::scene::LoadOptions;
use bidir::scene::builtin::default_scene;
use bidir::viewer::display::{DisplayPass, DisplayTarget, Layout, Tonemapper, View, srgb_encode};
use bidir::viewer::{ViewerApp, ViewerOptions, wgpu_setup};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use std::sync::Arc;
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

const SIZE: u32 = 32;

fn render_state() -> egui_wgpu::RenderState {
    render_state_on(ctx())
}

fn render_state_on(gpu: &bidir::gpu::GpuContext) -> egui_wgpu::RenderState {
    let config = egui_wgpu::WgpuConfiguration {
        wgpu_setup: wgpu_setup(gpu),
        ..Default::default()
    };
    pollster::block_on(egui_wgpu::RenderState::create(
        &config,
        &gpu.instance,
        None,
        egui_wgpu::RendererOptions::PREDICTABLE,
    ))
    .expect("an egui-wgpu renderer on the test device")
}

fn harness_on(app: ViewerApp, render_state: egui_wgpu::RenderState) -> Harness<'static, ViewerApp> {
    Harness::builder()
        .with_size(egui::vec2(720.0, 560.0))
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(
            render_state,
        ))
        .build_ui_state(|ui, app: &mut ViewerApp| app.frame(ui), app)
}

/// A device loss (`Device::destroy` on a device of its own): the window hands its scene,
/// settings, camera and spp over; the window on a new device shows the loss and builds
/// nothing until "Start again" is clicked, then renders with the camera it was handed.
#[test]
fn a_lost_device_is_handed_over_and_the_new_window_offers_to_start_again() {
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        max_depth: 3,
        algorithm: Algorithm::Pt,
        ..Default::default()
    };
    let options = ViewerOptions {
        frame_budget: Duration::from_millis(20),
        ..Default::default()
    };
    let lost_gpu = Arc::new(ctx().with_limits(ctx().adapter.limits()).unwrap());
    let state = render_state_on(&lost_gpu);
    let app = ViewerApp::new(
        lost_gpu.clone(),
        state.clone(),
        default_scene(&LoadOptions::default()).unwrap(),
        None,
        settings.clone(),
        options.clone(),
    );
    let mut h = harness_on(app, state);
    wait_until(&mut h, "1 spp", |a| a.session().spp() >= 1);
    let camera = h.state().session().camera().clone();
    assert!(options.handover.lock().is_none());
    lost_gpu.device.destroy();
    let _ = lost_gpu.device.poll(wgpu::PollType::Poll);
    // wgpu reports the loss once the device's work in flight has been maintained: a few
    // frames when the render thread had a chunk queued.
    let (handover, gpu) = (options.handover.clone(), lost_gpu.clone());
    wait_until(&mut h, "the window hands its session over", move |_| {
        let _ = gpu.device.poll(wgpu::PollType::Poll);
        handover.lock().is_some()
    });
    let resume = options
        .handover
        .lock()
        .take()
        .expect("the window handed its session over");
    assert!(
        resume.lost.problem.contains("lost"),
        "{}",
        resume.lost.problem
    );
    assert!(resume.lost.spp >= 1);
    assert_eq!(resume.camera, camera);
    assert_eq!(resume.settings, settings);
    drop(h);

    let gpu = Arc::new(ctx().with_limits(ctx().adapter.limits()).unwrap());
    let state = render_state_on(&gpu);
    let app = ViewerApp::resumed(gpu, state.clone(), resume, options);
    let mut h = harness_on(app, state);
    h.run_steps(3);
    h.get_by_label_contains("The image had");
    assert!(h.state().session().renderer().is_none());
    assert!(
        h.state().session().building().is_none(),
        "built before the user chose"
    );
    h.get_by_label("Start again on the new device").click();
    wait_until(&mut h, "1 spp on the new device", |a| {
        a.session().spp() >= 1
    });
    assert_eq!(h.state().session().camera(), &camera);
    assert!(h.query_by_label("Start again on the new device").is_none());
}

fn harness(algorithm: Algorithm) -> Harness<'static, ViewerApp> {
    let render_state = render_state();
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        max_depth: 5,
        algorithm,
        splat: Some(SplatMode::Fixed),
        ..Default::default()
    };
    let app = ViewerApp::new(
        Arc::new(ctx().clone()),
        render_state.clone(),
        default_scene(&LoadOptions::default()).unwrap(),
        None,
        settings,
        ViewerOptions {
            frame_budget: Duration::from_millis(20),
            ..Default::default()
        },
    );
    let mut h = Harness::builder()
        .with_size(egui::vec2(720.0, 560.0))
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(
            render_state,
        ))
        .build_ui_state(|ui, app: &mut ViewerApp| app.frame(ui), app);
    wait_until(&mut h, "the first renderer is built", |a| a.is_ready());
    h
}

/// Steps frames until `done`, failing after a minute.
fn wait_until(h: &mut Harness<'_, ViewerApp>, what: &str, done: impl Fn(&ViewerApp) -> bool) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "timed out waiting until {what}; error: {:?}",
            h.state().session().error
        );
        h.step();
        std::thread::sleep(Duration::from_millis(2));
    }
    h.step();
}

#[test]
fn pause_stops_the_spp_counter_and_resume_restarts_it() {
    let mut h = harness(Algorithm::Pt);
    wait_until(&mut h, "1 spp", |a| a.session().spp() >= 1);
    h.get_by_label("Pause").click();
    h.run_steps(2);
    assert!(h.state().session().paused());
    let spp = h.state().session().spp();
    h.run_steps(15);
    assert_eq!(h.state().session().spp(), spp, "spp moved while paused");
    h.get_by_label("Resume").click();
    wait_until(&mut h, "spp grows after resume", |a| {
        a.session().spp() > spp
    });
}

#[test]
fn switching_the_algorithm_or_heuristic_restarts_accumulation() {
    let mut h = harness(Algorithm::Pt);
    wait_until(&mut h, "8 spp", |a| a.session().spp() >= 8);
    let pt_spp = h.state().session().spp();
    h.get_by_label("BPT").click();
    h.step();
    assert!(
        h.state().session().building().is_some(),
        "BPT needs new buffers and kernels: a build must start"
    );
    wait_until(&mut h, "the BPT renderer is built", |a| a.is_ready());
    {
        let s = h.state().session();
        let r = s.renderer().unwrap();
        assert_eq!(r.settings().algorithm, Algorithm::Bpt);
        // The new renderer may already have run an iteration or two (the frame loop does not
        // wait for the test), but it did not carry PT's samples over.
        assert!(
            r.samples() < pt_spp,
            "accumulation did not restart: {} samples after {pt_spp} of PT",
            r.samples()
        );
    }

    // The heuristic is a kernel parameter: it restarts in place, without a build. Paused, so
    // that the frame after the click renders nothing: a frame's budget may hold several
    // iterations of this small image, which made "at most 1 spp" depend on the machine.
    wait_until(&mut h, "2 spp of BPT", |a| a.session().spp() >= 2);
    h.get_by_label("Pause").click();
    h.run_steps(2);
    assert!(h.state().session().spp() >= 2);
    h.get_by_label("balance").click();
    h.step();
    assert!(h.state().session().building().is_none());
    assert_eq!(
        h.state().session().spp(),
        0,
        "the heuristic's switch must restart"
    );
    assert_eq!(
        h.state().session().renderer().unwrap().settings().mis,
        bidir::render::MisHeuristic::Balance
    );

    // So is the sampler.
    h.get_by_label("Resume").click();
    wait_until(&mut h, "1 spp with balance", |a| a.session().spp() >= 1);
    h.get_by_label("Pause").click();
    h.run_steps(2);
    h.get_by_label("sobol").click();
    h.step();
    assert!(h.state().session().building().is_none());
    assert_eq!(
        h.state().session().spp(),
        0,
        "the sampler's switch must restart"
    );
    assert_eq!(
        h.state().session().renderer().unwrap().settings().sampler,
        bidir::render::Sampler::Sobol
    );
}

/// The mean of the image area of a harness screenshot.
fn image_area_mean(h: &mut Harness<'_, ViewerApp>) -> f64 {
    let shot = h.render().expect("render the UI");
    let rect = h.get_by_label("viewer image").rect();
    let (mut sum, mut n) = (0.0, 0u64);
    for y in rect.min.y as u32..rect.max.y as u32 {
        for x in rect.min.x as u32..rect.max.x as u32 {
            let p = shot.get_pixel(x, y);
            sum += p[0] as f64 + p[1] as f64 + p[2] as f64;
            n += 1;
        }
    }
    sum / n.max(1) as f64
}

#[test]
fn the_strategy_selector_changes_the_image() {
    let mut h = harness(Algorithm::Bpt);
    wait_until(&mut h, "2 spp", |a| a.session().spp() >= 2);
    let full = image_area_mean(&mut h);

    h.get_by_label("path length k").click();
    h.step();
    assert!(
        h.state().session().building().is_some(),
        "strategy images need a build"
    );
    wait_until(&mut h, "the strategy renderer has 2 spp", |a| {
        a.is_ready() && a.session().spp() >= 2
    });
    let layout = h.state().layout().expect("a layout once shown");
    assert_eq!(layout.tiles, 4, "k = 3 has four techniques");
    assert_eq!(layout.size().0, 4 * SIZE + 3 * layout.gap);
    assert_eq!(
        h.state().view(),
        View::PathLength {
            k: 3,
            unweighted: false
        }
    );

    // One technique of the same length: no build, another image.
    h.get_by_label("one (s,t)").click();
    h.run_steps(3);
    assert!(h.state().session().building().is_none());
    assert!(matches!(h.state().view(), View::Technique { .. }));
    let one = image_area_mean(&mut h);
    assert!(
        (one - full).abs() > 0.02 * full.max(1.0),
        "one technique should look unlike the full image: {one} vs {full}"
    );
}

/// A scene that fails to load leaves the previous one rendering, with the error in the
/// status bar; a good one replaces it and resets the camera to its own.
#[test]
fn a_bad_scene_shows_its_error_and_keeps_the_previous_one() {
    let mut h = harness(Algorithm::Pt);
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.gltf");
    std::fs::write(
        &bad,
        "{ \"asset\": { \"version\": \"2.0\" }, \"buffers\": [ 7 ] }",
    )
    .unwrap();
    {
        let app = h.state();
        let mut s = app.session();
        bidir::viewer::files::load(app, &mut s, bad);
    }
    wait_until(&mut h, "the load finished", |a| {
        a.session().building().is_none()
    });
    {
        let s = h.state().session();
        let err = s.error.clone().expect("the load error is kept for the UI");
        assert!(err.contains("broken.gltf"), "{err}");
        assert_eq!(s.scene().name, "cornell_spheres");
        assert!(s.renderer().is_some());
    }
    h.get_by_label_contains("broken.gltf");
    let spp = h.state().session().spp();
    wait_until(&mut h, "the old scene renders on", |a| {
        a.session().spp() > spp
    });

    let good = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/cornell_point_glass/scene.gltf");
    {
        let app = h.state();
        let mut s = app.session();
        bidir::viewer::files::load(app, &mut s, good);
    }
    wait_until(&mut h, "the new scene is ready", |a| {
        a.is_ready() && a.session().scene().name == "cornell_point_glass"
    });
    assert!(h.state().session().error.is_none());
}

#[test]
fn ui_snapshot_after_four_samples() {
    let mut h = harness(Algorithm::Pt);
    h.get_by_label("Pause").click();
    h.step();
    // The readouts (frame times, samples/s) vary from run to run: fold them away, then
    // render exactly four samples, so the image is the same on every run.
    h.get_by_label("Progress").click();
    h.step();
    {
        let mut session = h.state().session();
        session.restart();
        session.renderer_mut().unwrap().render(4).unwrap();
    }
    h.run_steps(3);
    assert_eq!(h.state().session().spp(), 4);
    h.snapshot("viewer_pt_4spp");
}

/// Reads an Rgba8 texture back (rows padded to 256 bytes).
fn read_texture(target: &DisplayTarget) -> Vec<[u8; 4]> {
    let (w, h) = target.size;
    let row = (w * 4).next_multiple_of(256);
    let device = &ctx().device;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        target.texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    ctx().queue.submit([enc.finish()]);
    let bytes =
        bidir::gpu::readback::read_buffer(device, &ctx().queue, &buffer, (row * h) as u64).unwrap();
    (0..h)
        .flat_map(|y| {
            let bytes = &bytes;
            (0..w).map(move |x| {
                let i = (y * row + x * 4) as usize;
                [bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]
            })
        })
        .collect()
}

fn storage(data: &[[f32; 4]]) -> wgpu::Buffer {
    ctx()
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(data),
            usage: wgpu::BufferUsages::STORAGE,
        })
}

#[test]
fn the_display_pass_matches_its_f64_reference() {
    let (w, h) = (7u32, 3u32);
    let values: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            let x = i as f32;
            [x * 0.05, (x * 0.37).sin().abs() * 3.0, 1e-3 * x * x, 1.0]
        })
        .chain([[f32::NAN, -1.0, f32::INFINITY, 1.0]])
        .collect();
    let image = storage(&values);
    // Strategy regions: region r holds the constant 0.1 r.
    let regions: Vec<[f32; 4]> = (0..6)
        .flat_map(|r| (0..w * h).map(move |_| [0.1 * r as f32, 0.05, 0.0, 1.0]))
        .collect();
    let strategies = storage(&regions);
    let device = &ctx().device;
    let mut pass = DisplayPass::new(device);
    let to_byte = |v: f64| (srgb_encode(v) * 255.0) as f32;
    // Runs the pass over `layout` into a fresh target and reads the texture back.
    let mut display = |layout: &Layout, tonemapper: Tonemapper, ev: f32| {
        let target = DisplayTarget::new(device, layout.size());
        pass.run(
            device,
            &ctx().queue,
            &image,
            &strategies,
            layout,
            tonemapper,
            ev,
            &target,
        );
        read_texture(&target)
    };
    for tonemapper in Tonemapper::ALL {
        for ev in [-2.0f32, 0.0, 1.5] {
            let layout = Layout {
                width: w,
                height: h,
                tiles: 1,
                gap: 0,
                regions: None,
            };
            let got = display(&layout, tonemapper, ev);
            for (i, p) in got.iter().enumerate() {
                let c = values[i].map(|v| v as f64 * 2f64.powf(ev as f64));
                let want = tonemapper.apply([c[0], c[1], c[2]]);
                for ch in 0..3 {
                    let expected = to_byte(want[ch]);
                    assert!(
                        (p[ch] as f32 - expected).abs() <= 1.0,
                        "{tonemapper:?} at {ev} EV, pixel {i} channel {ch}: {} vs {expected} (input {})",
                        p[ch],
                        values[i][ch]
                    );
                }
                assert_eq!(p[3], 255);
            }
        }
    }
    // A bad pixel (NaN, negative, +inf) shows black, black and white, never garbage.
    let bad = {
        let layout = Layout {
            width: w * h + 1,
            height: 1,
            tiles: 1,
            gap: 0,
            regions: None,
        };
        display(&layout, Tonemapper::Clamp, 0.0)[(w * h) as usize]
    };
    assert_eq!(bad, [0, 0, 255, 255]);

    // Three tiles from regions 1, 3, 5 with black gaps between them.
    let layout = Layout {
        width: w,
        height: h,
        tiles: 3,
        gap: 2,
        regions: Some((1, 2)),
    };
    let got = display(&layout, Tonemapper::Clamp, 0.0);
    let width = layout.size().0;
    for y in 0..h {
        for x in 0..width {
            let p = got[(y * width + x) as usize];
            match layout.pixel_at(x, y) {
                None => assert_eq!(&p[..3], &[0, 0, 0], "gap at ({x}, {y})"),
                Some((tile, _, _)) => {
                    let expected = to_byte(0.1 * (1 + 2 * tile) as f64);
                    assert!((p[0] as f32 - expected).abs() <= 1.0, "tile {tile}: {p:?}");
                }
            }
        }
    }
}

/// What reaches the screen is what the PNG writer writes for the same accumulation: the
/// mean of the presented image area (egui's own rendering, screenshotted) against the mean of
/// the 8-bit sRGB values `write_png` makes of the renderer's image, within 2/255 per channel.
/// The display once handed egui an sRGB-decoding view, so the screen showed linear values as
/// if they were display values (the back wall's centre at 99 instead of 168).
#[test]
fn the_presented_image_matches_the_png_writer() {
    let mut h = harness(Algorithm::Pt);
    wait_until(&mut h, "4 spp", |a| a.session().spp() >= 4);
    h.get_by_label("Pause").click();
    h.run_steps(3);
    let image = h
        .state()
        .session()
        .renderer()
        .unwrap()
        .read_image()
        .unwrap();
    let png_mean = image
        .iter()
        .map(|p| {
            (0..3)
                .map(|c| {
                    let v = if p[c].is_finite() {
                        p[c].clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    ((srgb_encode(v as f64) * 255.0 + 0.5) as u8) as f64
                })
                .sum::<f64>()
        })
        .sum::<f64>()
        / image.len() as f64;
    let shown = image_area_mean(&mut h);
    eprintln!("image area mean {shown:.2}, PNG writer {png_mean:.2} (sum of R, G and B)");
    assert!(
        (shown - png_mean).abs() <= 3.0 * 2.0,
        "the screen shows {shown:.2} where the PNG has {png_mean:.2} (sum of R, G, B over 0..255)"
    );
}
