//! `bidir view [SCENE]`: the interactive viewer (src/viewer/).

use crate::gpu::GpuContext;
use crate::render::features::KernelFeatures;
use crate::render::strategies::StrategyImages;
use crate::render::{Algorithm, MisHeuristic, RenderSettings};
use crate::scene::LoadOptions;
use crate::viewer::ViewerOptions;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    /// A .gltf or .glb scene; the built-in Cornell box when omitted. Drop another file onto
    /// the window, or use File ▸ Open, to switch.
    pub scene: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = Algorithm::Bpt)]
    pub algo: Algorithm,
    #[arg(long, value_enum, default_value_t = MisHeuristic::Power)]
    pub mis: MisHeuristic,
    /// Light subpaths per iteration (LT and BPT); one per pixel when omitted.
    #[arg(long)]
    pub light_paths: Option<u32>,
    /// The render resolution (the window scales the image to fit).
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    #[arg(long, default_value_t = 512)]
    pub height: u32,
    #[arg(long, default_value_t = 8)]
    pub max_depth: u32,
    /// GPU time per frame spent on rendering, in milliseconds: each frame renders chunks
    /// of the current iteration sized to this from the measured speed.
    #[arg(long, default_value_t = 40)]
    pub frame_budget_ms: u64,
    #[arg(long)]
    pub adapter: Option<String>,
    #[arg(long)]
    pub camera: Option<String>,
    #[arg(long, value_parser = super::parse_rgb)]
    pub background: Option<glam::Vec3>,
    /// Let scenes (this one and any opened or dropped later) read buffers and images
    /// outside their own folder.
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// Automation: close after this many frames once the renderer is ready, printing the
    /// frame times and samples/s (the smoke test and the measurements use it).
    #[arg(long)]
    pub exit_after_frames: Option<u64>,
    /// Automation: close after this many seconds of rendering, leaving the UI idle (it
    /// refreshes a few times a second): the throughput measurement.
    #[arg(long, conflicts_with = "exit_after_frames")]
    pub exit_after_seconds: Option<f64>,
    /// Automation: save a screenshot of the window (PNG) before closing.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
}

pub fn run(args: ViewArgs) -> Result<()> {
    if !(1..=1000).contains(&args.frame_budget_ms) {
        bail!("--frame-budget-ms must be between 1 and 1000");
    }
    if args.screenshot.is_some()
        && args.exit_after_frames.is_none()
        && args.exit_after_seconds.is_none()
    {
        bail!("--screenshot needs --exit-after-frames or --exit-after-seconds");
    }
    if let Some(s) = args.exit_after_seconds
        && !(s > 0.0 && s.is_finite())
    {
        bail!("--exit-after-seconds must be a positive number");
    }
    let load = LoadOptions {
        camera: args.camera.clone(),
        background: args.background,
        allow_outside_paths: args.allow_outside_paths,
    };
    let scene = super::load_scene(args.scene.as_deref(), &load)?;
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let settings = RenderSettings {
        width: args.width,
        height: args.height,
        max_depth: args.max_depth,
        algorithm: args.algo,
        mis: args.mis,
        light_paths: args.light_paths,
        strategies: StrategyImages::Off,
        kernels: KernelFeatures::Scene,
        ..Default::default()
    };
    let options = ViewerOptions {
        load,
        frame_budget: Duration::from_millis(args.frame_budget_ms),
        exit_after_frames: args.exit_after_frames,
        exit_after_seconds: args.exit_after_seconds,
        screenshot: args.screenshot.clone(),
        failure: Default::default(),
    };
    crate::viewer::run(ctx, scene, args.scene.clone(), settings, options)
}
