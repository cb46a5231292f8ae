//! `bidir view [SCENE]`: the interactive viewer (src/viewer/).

use super::common::{SceneArgs, TransportArgs};
use crate::gpu::GpuContext;
use crate::render::strategies::StrategyImages;
use crate::render::{Algorithm, RenderSettings};
use crate::scene::features::KernelFeatures;
use crate::viewer::ViewerOptions;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    // The outside-paths permission holds for the scenes opened later too.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Light-transport algorithm (switchable in the window).
    #[arg(long, value_enum, default_value_t = Algorithm::Bpt)]
    pub algo: Algorithm,
    #[command(flatten)]
    pub transport: TransportArgs,
    /// The render resolution (the window scales the image to fit).
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    #[arg(long, default_value_t = 512)]
    pub height: u32,
    /// GPU time per frame spent on rendering, in milliseconds: each frame renders chunks
    /// of the current iteration sized to this from the measured speed.
    #[arg(long, default_value_t = 40)]
    pub frame_budget_ms: u64,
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
    /// Testing: destroy the GPU device once the image has this many spp, as a driver reset
    /// would; the viewer then starts again on a new device.
    #[arg(long, hide = true)]
    pub lose_device_after_spp: Option<u32>,
    /// Testing: with --lose-device-after-spp, go on painting on the lost device until the
    /// window closes, as after a driver reset between a frame's UI and its painting.
    #[arg(long, hide = true, requires = "lose_device_after_spp")]
    pub lose_device_mid_frame: bool,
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
    let load = args.scene.load_options();
    let scene = args.scene.load()?;
    let ctx = GpuContext::new(args.transport.adapter.as_deref())?;
    let settings = RenderSettings {
        width: args.width,
        height: args.height,
        max_depth: args.transport.max_depth,
        algorithm: args.algo,
        mis: args.transport.mis,
        sampler: args.transport.sampler,
        light_paths: args.transport.light_paths,
        connections: args.transport.connections,
        rr_depth: args.transport.rr_depth,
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
        lose_device_after_spp: args.lose_device_after_spp,
        lose_device_mid_frame: args.lose_device_mid_frame,
        handover: Default::default(),
    };
    crate::viewer::run(
        ctx,
        args.transport.adapter.as_deref(),
        scene,
        args.scene.scene.clone(),
        settings,
        options,
    )
}
