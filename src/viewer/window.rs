//! The native viewer's window: eframe on the renderer's device, and a new window on a new
//! device when the device is lost.

use super::app::{ViewerApp, ViewerOptions};
use super::device_loss;
use crate::gpu::GpuContext;
use crate::render::RenderSettings;
use crate::scene::Scene;
use anyhow::{Result, anyhow, bail};
use parking_lot::Mutex;
use std::path::PathBuf;
use std::sync::Arc;

/// The egui-wgpu setup that reuses `ctx`'s instance, adapter, device and queue.
pub fn wgpu_setup(ctx: &GpuContext) -> egui_wgpu::WgpuSetup {
    egui_wgpu::WgpuSetup::Existing(egui_wgpu::WgpuSetupExisting {
        instance: ctx.instance.clone(),
        adapter: ctx.adapter.clone(),
        device: ctx.device.clone(),
        queue: ctx.queue.clone(),
    })
}

/// What a window starts from: a scene, or what a window whose device was lost handed over.
enum Start {
    Scene(Box<Scene>, Option<PathBuf>, RenderSettings),
    Resume(device_loss::Resume),
}

/// Opens the window and runs until it is closed. When the device is lost, the window closes
/// and another opens on a new device from `adapter` (the `--adapter` choice), with the scene,
/// settings and camera of the lost one.
pub fn run(
    ctx: GpuContext,
    adapter: Option<&str>,
    scene: Scene,
    scene_path: Option<PathBuf>,
    settings: RenderSettings,
    mut options: ViewerOptions,
) -> Result<()> {
    let mut ctx = Arc::new(ctx);
    let mut start = Start::Scene(Box::new(scene), scene_path, settings);
    loop {
        let slot = Arc::new(Mutex::new(Some(start)));
        // A window unwound by egui's painter (device_loss::run_window) leaves its events
        // queued, and the next window's event loop can end on them before it opens: open it
        // again then, a few times at most.
        for _ in 0..4 {
            window(&ctx, &slot, options.clone())?;
            if slot.lock().is_none() {
                break;
            }
            log::warn!("the window closed before it opened; opening it again");
        }
        if slot.lock().is_some() {
            bail!("the viewer window did not open again after the device loss");
        }
        let Some(resume) = options.handover.lock().take() else {
            return Ok(());
        };
        ctx = Arc::new(GpuContext::new(adapter).map_err(|e| {
            anyhow!(
                "{}; no new device could be opened: {e:#}",
                resume.lost.problem
            )
        })?);
        log::warn!(
            "{}: a new window opens on a new device ({})",
            resume.lost.problem,
            ctx.adapter_label()
        );
        // Standing in for one driver reset, not for every device.
        options.lose_device_after_spp = None;
        options.lose_device_mid_frame = false;
        start = Start::Resume(resume);
    }
}

/// One eframe window on `ctx`; it takes what it starts from out of `start` once it opens.
fn window(
    ctx: &Arc<GpuContext>,
    start: &Arc<Mutex<Option<Start>>>,
    options: ViewerOptions,
) -> Result<()> {
    let name = match start.lock().as_ref() {
        Some(Start::Scene(scene, ..)) => scene.name.clone(),
        Some(Start::Resume(r)) => r.scene.name.clone(),
        None => bail!("the viewer window has nothing to show"),
    };
    let title = format!("bidir — {name}");
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(title)
            .with_inner_size([1000.0, 680.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: wgpu_setup(ctx),
            ..Default::default()
        },
        ..Default::default()
    };
    let failure = options.failure.clone();
    let (ctx, start) = (ctx.clone(), start.clone());
    let health = ctx.health.clone();
    device_loss::run_window(&health, move || {
        eframe::run_native(
            "bidir",
            native,
            Box::new(move |cc| {
                let render_state = cc
                    .wgpu_render_state
                    .clone()
                    .ok_or("eframe started without its wgpu renderer")?;
                let start = start.lock().take().ok_or("the window opened twice")?;
                Ok(Box::new(match start {
                    Start::Scene(scene, path, settings) => {
                        ViewerApp::new(ctx, render_state, *scene, path, settings, options)
                    }
                    Start::Resume(resume) => ViewerApp::resumed(ctx, render_state, resume, options),
                }))
            }),
        )
        .map_err(|e| anyhow!("the viewer window failed: {e}"))
    })?;
    match failure.lock().take() {
        Some(e) => Err(anyhow!("{e}")),
        None => Ok(()),
    }
}
