//! `bidir view`: the interactive progressive viewer, an eframe window on the renderer's own
//! wgpu device (egui-wgpu takes the existing instance, adapter, device and queue).
//!
//! - `app`: the frame loop; `panels` and `image_view`: the UI; `files`: open, drop, save.
//! - `session`: the scene, renderer builds on a worker thread, and the accumulation;
//!   `render_thread`: renders it chunk by chunk beside the UI.
//! - `budget`: how many pixels one submission may take so a frame stays in budget.
//! - `display`: the tonemap pass into the texture egui draws; `orbit`: the camera controller.
//! - `stats`: frame times.

pub mod app;
pub mod budget;
pub mod display;
pub mod files;
pub mod image_view;
pub mod orbit;
pub mod panels;
pub mod render_thread;
pub mod session;
pub mod stats;

pub use app::{ViewerApp, ViewerOptions};

use crate::gpu::GpuContext;
use crate::render::RenderSettings;
use crate::scene::Scene;
use anyhow::{Result, anyhow};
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

/// Opens the window and runs until it is closed.
pub fn run(
    ctx: GpuContext,
    scene: Scene,
    scene_path: Option<PathBuf>,
    settings: RenderSettings,
    options: ViewerOptions,
) -> Result<()> {
    let title = format!("bidir — {}", scene.name);
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(title)
            .with_inner_size([1000.0, 680.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: wgpu_setup(&ctx),
            ..Default::default()
        },
        ..Default::default()
    };
    let ctx = Arc::new(ctx);
    let failure = options.failure.clone();
    eframe::run_native(
        "bidir",
        native,
        Box::new(move |cc| {
            let render_state = cc
                .wgpu_render_state
                .clone()
                .ok_or("eframe started without its wgpu renderer")?;
            Ok(Box::new(ViewerApp::new(
                ctx,
                render_state,
                scene,
                scene_path,
                settings,
                options,
            )))
        }),
    )
    .map_err(|e| anyhow!("the viewer window failed: {e}"))?;
    match failure.lock().take() {
        Some(e) => Err(anyhow!("{e}")),
        None => Ok(()),
    }
}
