//! `bidir render`: progressive rendering to a sample count or a time budget, with a progress
//! bar, Ctrl-C that keeps what was accumulated, image outputs and a stats file.

use super::common::{SceneArgs, TransportArgs};
use crate::gpu::GpuContext;
use crate::gpu::shaders::SplatMode;
use crate::image::{ImageRgb, RenderMetadata, write_image};
use crate::render::strategies::StrategyImages;
use crate::render::{Algorithm, RenderSettings, Renderer};
use crate::render::{MisHeuristic, Sampler};
use crate::scene::features::KernelFeatures;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Light-transport algorithm.
    #[arg(long, value_enum, default_value_t = Algorithm::Bpt)]
    pub algo: Algorithm,
    #[command(flatten)]
    pub transport: TransportArgs,
    /// Splat arithmetic: float atomics where the adapter has them, else 64-bit fixed point.
    #[arg(long, value_enum, default_value_t = SplatChoice::Auto)]
    pub splats: SplatChoice,
    /// Also write each (s,t) technique of path lengths 2..5 into this folder: one EXR of its
    /// MIS-weighted and one of its unweighted contribution, and pyramid PNGs of both.
    #[arg(long, value_name = "DIR")]
    pub strategies: Option<PathBuf>,
    /// Samples per pixel (the default when neither --spp nor --time is given: 64).
    #[arg(long, conflicts_with = "time")]
    pub spp: Option<u32>,
    /// Render for this many seconds instead of a fixed sample count.
    #[arg(long)]
    pub time: Option<f64>,
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    #[arg(long, default_value_t = 512)]
    pub height: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Output image(s): .png (tonemapped sRGB) or .exr (linear float). Repeatable.
    #[arg(short = 'o', long = "output", default_value = "render.png")]
    pub outputs: Vec<PathBuf>,
    /// Exposure in stops for PNG output.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Write render statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Kernels specialised to the scene's BSDF and light kinds, or the full ones.
    #[arg(long, value_enum, default_value_t = KernelFeatures::Scene)]
    pub features: KernelFeatures,
    /// Copy the image back from the GPU this often (seconds), so that if the GPU device is
    /// lost (a driver reset) the last copy is written; 0: after every submission.
    #[arg(long, default_value_t = 10.0)]
    pub checkpoint_seconds: f64,
    /// For tests: destroy the GPU device once this many spp are done, as a driver reset would.
    #[arg(long, hide = true)]
    pub lose_device_after_spp: Option<u32>,
}

/// The image as last copied back from the GPU.
struct Checkpoint {
    image: Vec<[f32; 4]>,
    spp: u32,
    taken: Instant,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SplatChoice {
    Auto,
    Float,
    Fixed,
}

#[derive(serde::Serialize)]
struct Stats<'a> {
    scene: &'a str,
    algo: Algorithm,
    mis: MisHeuristic,
    sampler: Sampler,
    spp: u32,
    seconds: f64,
    samples_per_second: f64,
    rays: u64,
    rays_per_second: f64,
    rays_by_pass: std::collections::BTreeMap<&'static str, u64>,
    non_finite_samples: u64,
    splat_overflows: u64,
    width: u32,
    height: u32,
    max_depth: u32,
    seed: u32,
    adapter: String,
    driver: String,
    interrupted: bool,
    pass_ms_per_iteration: std::collections::BTreeMap<&'static str, f64>,
    setup: &'a crate::render::renderer::SetupReport,
}

pub fn run(args: RenderArgs) -> Result<()> {
    for out in &args.outputs {
        match crate::image::io::extension(out).as_deref() {
            Some("png") | Some("exr") => {}
            _ => bail!("{}: unknown output format; use .png or .exr", out.display()),
        }
    }
    if let Some(t) = args.time
        && !(t > 0.0 && t.is_finite())
    {
        bail!("--time must be a positive number of seconds");
    }
    if args.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    if args.checkpoint_seconds.is_nan() || args.checkpoint_seconds < 0.0 {
        bail!("--checkpoint-seconds must be 0 or more");
    }
    // Installed first, so Ctrl-C during setup also stops cleanly.
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler cannot be installed in the same process (tests call run twice);
        // then Ctrl-C keeps its default behaviour.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let setup = super::setup_progress::SetupProgress::start("loading the scene", args.quiet);
    let scene = args.scene.load()?;
    setup.step(&format!(
        "{} triangles: building the BVH, uploading, compiling the kernels",
        scene.triangles.len()
    ));
    let ctx = GpuContext::new(args.transport.adapter.as_deref())?;
    let settings = RenderSettings {
        width: args.width,
        height: args.height,
        max_depth: args.transport.max_depth,
        seed: args.seed,
        algorithm: args.algo,
        rr_depth: args.transport.rr_depth,
        mis: args.transport.mis,
        sampler: args.transport.sampler,
        light_paths: args.transport.light_paths,
        connections: args.transport.connections,
        splat: match args.splats {
            SplatChoice::Auto => None,
            SplatChoice::Float => Some(SplatMode::Float),
            SplatChoice::Fixed => Some(SplatMode::Fixed),
        },
        strategies: if args.strategies.is_some() {
            StrategyImages::All
        } else {
            StrategyImages::Off
        },
        kernels: args.features,
    };
    let mut renderer = Renderer::new(&ctx, &scene, settings)?;
    drop(setup);

    let target_spp = args
        .spp
        .unwrap_or(if args.time.is_some() { u32::MAX } else { 64 });
    let budget = args.time.map(Duration::from_secs_f64);
    let bar = progress_bar(&args, target_spp, budget);
    let pixels = args.width as f64 * args.height as f64;
    let start = Instant::now();
    let mut batch = 1u32;
    let mut seconds_per_iteration = 0.0f64;
    let checkpoint_every = Duration::from_secs_f64(args.checkpoint_seconds);
    let mut checkpoint: Option<Checkpoint> = None;
    let mut failure: Option<anyhow::Error> = None;
    while renderer.samples() < target_spp && !stop.load(Ordering::SeqCst) {
        let elapsed = start.elapsed();
        if let Some(b) = budget {
            if elapsed >= b {
                break;
            }
            if seconds_per_iteration > 0.0 {
                let left = (b - elapsed).as_secs_f64() / seconds_per_iteration;
                batch = batch.min(left.ceil().max(1.0) as u32);
            }
        }
        batch = batch.min(target_spp - renderer.samples());
        let t0 = Instant::now();
        if let Err(e) = renderer.render(batch) {
            failure = Some(e);
            break;
        }
        seconds_per_iteration = t0.elapsed().as_secs_f64() / batch as f64;
        if checkpoint
            .as_ref()
            .is_none_or(|c| c.taken.elapsed() >= checkpoint_every)
        {
            match renderer.read_image() {
                Ok(image) => {
                    checkpoint = Some(Checkpoint {
                        image,
                        spp: renderer.samples(),
                        taken: Instant::now(),
                    })
                }
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        if args
            .lose_device_after_spp
            .is_some_and(|n| renderer.samples() >= n)
        {
            log::warn!("--lose-device-after-spp: destroying the GPU device");
            ctx.device.destroy();
        }
        // Aim at about a quarter second per submission: responsive Ctrl-C and progress.
        batch =
            ((0.25 / seconds_per_iteration) as u32).clamp(1, renderer.max_iterations_per_submit());
        let done = renderer.samples();
        let rate = done as f64 * pixels / start.elapsed().as_secs_f64();
        match budget {
            Some(_) => bar.set_position(start.elapsed().as_millis() as u64),
            None => bar.set_position(done as u64),
        }
        bar.set_message(format!("{done} spp, {:.2} M samples/s", rate * 1e-6));
    }
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let interrupted = stop.load(Ordering::SeqCst);
    if interrupted {
        log::warn!(
            "interrupted: writing the {} spp accumulated so far",
            renderer.samples()
        );
    }

    let final_image = match failure {
        None => renderer.read_image(),
        Some(e) => Err(e),
    };
    let (spp, image) = match final_image {
        Ok(image) => (renderer.samples(), image),
        Err(e) => return write_checkpoint(&args, &scene.name, checkpoint, e),
    };
    if spp == 0 {
        bail!("interrupted before the first sample was rendered; nothing was written");
    }
    let image = ImageRgb::from_rgba(args.width, args.height, &image);
    let counters = renderer.counters();
    if counters.non_finite > 0 {
        log::warn!("{} non-finite samples were discarded", counters.non_finite);
    }
    if counters.splat_overflow > 0 {
        log::warn!(
            "{} splats exceeded the fixed-point range and were discarded",
            counters.splat_overflow
        );
    }
    let meta = metadata(&args, &scene.name, spp);
    for out in &args.outputs {
        write_image(out, &image, &meta, args.exposure)?;
        log::info!("wrote {}", out.display());
    }
    if let Some(dir) = &args.strategies {
        super::strategies::write_strategy_images(dir, &renderer, &meta, args.exposure)?;
        log::info!("wrote the strategy images to {}", dir.display());
    }
    let samples_per_second = spp as f64 * pixels / seconds.max(1e-9);
    log::info!(
        "{spp} spp in {seconds:.2} s: {:.3} M samples/s, {:.1} M rays/s",
        samples_per_second * 1e-6,
        counters.rays as f64 / seconds.max(1e-9) * 1e-6
    );
    let pass_ms: std::collections::BTreeMap<_, _> = renderer.pass_times_ms().into_iter().collect();
    for (pass, ms) in &pass_ms {
        log::info!("  {pass}: {ms:.2} ms per iteration (GPU)");
    }
    if let Some(path) = &args.stats {
        let stats = Stats {
            scene: &scene.name,
            algo: args.algo,
            mis: args.transport.mis,
            sampler: args.transport.sampler,
            spp,
            seconds,
            samples_per_second,
            rays: counters.rays,
            rays_per_second: counters.rays as f64 / seconds.max(1e-9),
            rays_by_pass: counters
                .rays_by_pass
                .iter()
                .map(|(pass, rays)| (pass.entry_point(), *rays))
                .collect(),
            non_finite_samples: counters.non_finite,
            splat_overflows: counters.splat_overflow,
            width: args.width,
            height: args.height,
            max_depth: args.transport.max_depth,
            seed: args.seed,
            adapter: ctx.adapter_label(),
            driver: ctx.driver_label(),
            interrupted,
            pass_ms_per_iteration: pass_ms,
            setup: &renderer.setup,
        };
        let json = serde_json::to_string_pretty(&stats)?;
        std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// What the written images record of the render (the EXR header).
fn metadata(args: &RenderArgs, scene: &str, spp: u32) -> RenderMetadata {
    RenderMetadata {
        spp,
        seed: args.seed,
        algorithm: args.algo.name().to_string(),
        scene: scene.to_string(),
        max_depth: args.transport.max_depth,
        ..Default::default()
    }
}

/// After a failure mid-render (the device lost, a GPU error): writes the last checkpoint to
/// the outputs, if there is one, and returns the failure, so that the exit code is non-zero.
fn write_checkpoint(
    args: &RenderArgs,
    scene: &str,
    checkpoint: Option<Checkpoint>,
    failure: anyhow::Error,
) -> Result<()> {
    let Some(c) = checkpoint else {
        return Err(failure.context(
            "rendering failed before the first image was copied back; nothing was written",
        ));
    };
    let image = ImageRgb::from_rgba(args.width, args.height, &c.image);
    let meta = metadata(args, scene, c.spp);
    for out in &args.outputs {
        write_image(out, &image, &meta, args.exposure)?;
    }
    let names: Vec<String> = args
        .outputs
        .iter()
        .map(|o| o.display().to_string())
        .collect();
    Err(failure.context(format!(
        "rendering stopped; wrote the last image copied back from the GPU ({} spp, {:.1} s before the failure) to {}",
        c.spp,
        c.taken.elapsed().as_secs_f64(),
        names.join(", ")
    )))
}

fn progress_bar(
    args: &RenderArgs,
    target_spp: u32,
    budget: Option<Duration>,
) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    let bar = match budget {
        Some(b) => ProgressBar::new(b.as_millis() as u64),
        None => ProgressBar::new(target_spp as u64),
    };
    if args.quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    } else {
        bar.set_draw_target(ProgressDrawTarget::stderr());
    }
    let template = "{bar:40} {percent:>3}% {msg} [{elapsed_precise}, ETA {eta}]";
    bar.set_style(ProgressStyle::with_template(template).expect("valid template"));
    bar
}
