//! The web page's eframe app: the native renderer on the browser's device, driven from the
//! frame callback. Each frame submits at most one chunk of an iteration (render/stepping.rs),
//! sized by how long the last one took to come back (`chunk_pacing.rs`, with
//! `Queue::on_submitted_work_done`), and never waits: the image shown is refreshed by the
//! display pass on the GPU, and reading it back (for automation, PNG or EXR) completes
//! between frames (gpu/readback.rs `PendingReadback`).

use super::browser::{self, Inbox};
use super::chunk_pacing::ChunkPacing;
use super::page_options::PageOptions;
use crate::gpu::GpuContext;
use crate::gpu::readback::PendingReadback;
use crate::image::io::{ImageRgb, RenderMetadata, exr_bytes, png_bytes};
use crate::render::{RenderSettings, Renderer};
use crate::scene::environment::EnvironmentMap;
use crate::scene::{
    LoadOptions, Scene, builtin::default_scene, gltf_import::load_gltf_from_memory,
};
use crate::viewer::display::{DisplayPass, DisplayTarget, Layout, Tonemapper, View};
use crate::viewer::orbit::OrbitCamera;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use web_time::Instant;

/// The first chunk of a renderer, before anything is measured.
const FIRST_CHUNK: u32 = 4096;
/// How long a chunk may hold the GPU: the page's frame rate while it renders on a slow GPU.
const CHUNK_TARGET: std::time::Duration = std::time::Duration::from_millis(200);

/// A chunk submitted and not yet back.
struct ChunkInFlight {
    submitted: Instant,
    done: Arc<AtomicBool>,
}

/// What a readback of the image is for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Purpose {
    /// `window.bidirImage`, once the address's spp are done.
    Publish,
    SavePng,
    SaveExr,
}

pub struct WebApp {
    gpu: GpuContext,
    render_state: egui_wgpu::RenderState,
    options: PageOptions,
    scene: Scene,
    orbit: OrbitCamera,
    settings: RenderSettings,
    renderer: Option<Renderer>,
    error: Option<String>,
    display: DisplayPass,
    target: Option<DisplayTarget>,
    texture: Option<egui::TextureId>,
    /// (renderer generation, spp, tonemapper, exposure) of the image on screen.
    shown: Option<(u64, u32, Tonemapper, f32)>,
    generation: u64,
    tonemapper: Tonemapper,
    exposure: f32,
    pacing: ChunkPacing,
    chunk: Option<ChunkInFlight>,
    /// Whether the next chunk back is a new renderer's first (its time is compilation).
    first_chunk: bool,
    /// Wall time rendering since the last restart (for samples/s), and when it started.
    rendering_since: Option<Instant>,
    rendered_seconds: f64,
    /// Samples per pixel to stop at; None renders on.
    stop_at: Option<u32>,
    paused: bool,
    published: bool,
    readback: Option<(Purpose, PendingReadback)>,
    inbox: Inbox,
    notice: Option<String>,
    /// Frames drawn, for the page's statistics.
    frames: u32,
    /// Where the image is on the canvas, in device pixels: x, y, width, height.
    image_rect: [f32; 4],
}

impl WebApp {
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        options: PageOptions,
    ) -> Result<WebApp, Box<dyn std::error::Error + Send + Sync>> {
        let rs = cc
            .wgpu_render_state
            .clone()
            .ok_or("eframe started without its wgpu renderer")?;
        let gpu = GpuContext::from_existing(
            rs.instance.clone(),
            rs.adapter.clone(),
            rs.device.clone(),
            rs.queue.clone(),
        );
        log::info!(
            "adapter: {}; {} storage buffers per stage, {} MiB per binding",
            gpu.adapter_label(),
            gpu.limits().max_storage_buffers_per_shader_stage,
            gpu.limits().max_storage_buffer_binding_size >> 20
        );
        let scene = default_scene(&LoadOptions::default()).map_err(|e| format!("{e:#}"))?;
        let settings = RenderSettings {
            width: options.width,
            height: options.height,
            max_depth: options.max_depth,
            seed: options.seed,
            algorithm: options.algorithm,
            sampler: options.sampler,
            ..Default::default()
        };
        let mut app = WebApp {
            display: DisplayPass::new(&gpu.device),
            orbit: OrbitCamera::from_camera(&scene.camera, &scene.bounds),
            gpu,
            render_state: rs,
            stop_at: options.spp,
            options,
            scene,
            settings,
            renderer: None,
            error: None,
            target: None,
            texture: None,
            shown: None,
            generation: 0,
            tonemapper: Tonemapper::Clamp,
            exposure: 0.0,
            pacing: ChunkPacing::new(CHUNK_TARGET, FIRST_CHUNK, FIRST_CHUNK),
            chunk: None,
            first_chunk: true,
            rendering_since: None,
            rendered_seconds: 0.0,
            paused: false,
            published: false,
            readback: None,
            inbox: Inbox::default(),
            notice: None,
            frames: 0,
            image_rect: [0.0; 4],
        };
        app.rebuild();
        Ok(app)
    }

    /// A new renderer for the scene and settings (after a load or a settings change).
    fn rebuild(&mut self) {
        self.renderer = None;
        self.chunk = None;
        self.generation += 1;
        self.published = false;
        let started = Instant::now();
        match Renderer::new(&self.gpu, &self.scene, self.settings.clone()) {
            Ok(r) => {
                self.pacing = ChunkPacing::new(CHUNK_TARGET, FIRST_CHUNK, r.iteration_pixels());
                self.first_chunk = true;
                log::info!(
                    "{}: renderer ready in {:.2} s",
                    self.scene.name,
                    started.elapsed().as_secs_f64()
                );
                self.renderer = Some(r);
                self.error = None;
                self.restart_clock();
            }
            Err(e) => self.fail(format!("{}: {e:#}", self.scene.name)),
        }
    }

    fn restart_clock(&mut self) {
        self.rendering_since = None;
        self.rendered_seconds = 0.0;
    }

    fn fail(&mut self, e: String) {
        log::error!("{e}");
        browser::set_title("bidir: failed");
        self.error = Some(e);
    }

    /// Loads the files of the inbox: one .glb, or one .gltf with the files it refers to.
    fn take_files(&mut self) {
        let files: Vec<_> = self.inbox.borrow_mut().drain(..).collect();
        if files.is_empty() {
            return;
        }
        let mut read = Vec::new();
        for f in files {
            match f {
                Ok(f) => read.push(f),
                Err(e) => return self.fail(e),
            }
        }
        let lower = |n: &str| n.to_ascii_lowercase();
        let is_scene = |n: &str| lower(n).ends_with(".glb") || lower(n).ends_with(".gltf");
        let is_environment = |n: &str| lower(n).ends_with(".exr") || lower(n).ends_with(".hdr");
        let scene_file = read.iter().find(|(n, _)| is_scene(n));
        let environment_file = read.iter().find(|(n, _)| is_environment(n));
        if scene_file.is_none() && environment_file.is_none() {
            let names: Vec<&str> = read.iter().map(|(n, _)| n.as_str()).collect();
            return self.fail(format!(
                "{}: none of these is a .glb or .gltf scene or an .exr or .hdr environment map",
                names.join(", ")
            ));
        }
        let mut loaded = Vec::new();
        if let Some((name, bytes)) = scene_file {
            // A .gltf's buffers and images are the other files, by name (the browser hands
            // over names without folders).
            let resolve = |uri: &str| {
                let uri = uri.rsplit('/').next().unwrap_or(uri);
                read.iter()
                    .find(|(n, _)| n == uri || crate::scene::percent_decode(uri) == *n)
                    .map(|(_, b)| b.clone())
            };
            match load_gltf_from_memory(name, bytes, &resolve, &LoadOptions::default()) {
                Ok(mut scene) => {
                    log::info!("{name}: {} triangles", scene.triangles.len());
                    // Named as the CLI names a file's scene: by its stem.
                    scene.name = name
                        .rsplit_once('.')
                        .map_or(name.as_str(), |(s, _)| s)
                        .to_string();
                    self.orbit = OrbitCamera::from_camera(&scene.camera, &scene.bounds);
                    self.scene = scene;
                    loaded.push(name.clone());
                }
                Err(e) => return self.fail(format!("{e:#}")),
            }
        }
        if let Some((name, bytes)) = environment_file {
            let extension = name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase());
            match EnvironmentMap::from_bytes(name.clone(), bytes, extension.as_deref(), 1.0, 0.0) {
                Ok(map) => {
                    log::info!("{name}: {}×{} environment map", map.width, map.height);
                    self.scene.environment = Some(Arc::new(map));
                    loaded.push(name.clone());
                }
                Err(e) => return self.fail(format!("{e:#}")),
            }
        }
        self.stop_at = self.options.spp;
        self.rebuild();
        let names = loaded.join(" and ");
        browser::set_title(&format!("bidir: loaded {names}"));
        self.notice = Some(format!("loaded {names}"));
    }

    fn done(&self) -> bool {
        let spp = self.renderer.as_ref().map_or(0, Renderer::samples);
        self.stop_at.is_some_and(|n| spp >= n)
    }

    /// The render loop's share of a frame: collects the chunk that came back, submits the
    /// next one, and starts the automation readback when the address's spp are done. The
    /// chunk's completion asks `ctx` for the next frame.
    fn render(&mut self, ctx: &egui::Context) {
        if let Some(c) = &self.chunk {
            if !c.done.load(Ordering::Acquire) {
                return;
            }
            if self.first_chunk {
                // Mostly the driver compiling the pipelines at their first use.
                log::info!(
                    "the first chunk came back after {:.2} s",
                    c.submitted.elapsed().as_secs_f64()
                );
                self.first_chunk = false;
            } else {
                self.pacing.record(c.submitted.elapsed());
            }
            self.chunk = None;
            // The tab's title follows the progress (and tells automation where it is).
            let spp = self.renderer.as_ref().map_or(0, Renderer::samples);
            if !self.done() {
                browser::set_title(&format!("bidir: {spp} spp"));
            }
        }
        if self.done() && !self.published && self.readback.is_none() {
            self.start_readback(Purpose::Publish);
        }
        if self.renderer.is_none() {
            return;
        }
        if self.paused || self.done() || self.error.is_some() {
            if let Some(t) = self.rendering_since.take() {
                self.rendered_seconds += t.elapsed().as_secs_f64();
            }
            return;
        }
        let Some(renderer) = self.renderer.as_mut() else {
            return;
        };
        self.rendering_since.get_or_insert_with(Instant::now);
        let pixels = self.pacing.next();
        let submitted = Instant::now();
        match renderer.step(pixels) {
            Ok(_) => {
                let done = Arc::new(AtomicBool::new(false));
                let flag = done.clone();
                let ctx = ctx.clone();
                self.gpu.queue.on_submitted_work_done(move || {
                    flag.store(true, Ordering::Release);
                    ctx.request_repaint();
                });
                self.chunk = Some(ChunkInFlight { submitted, done });
            }
            Err(e) => self.fail(format!("rendering failed: {e:#}")),
        }
    }

    fn start_readback(&mut self, purpose: Purpose) {
        let Some(r) = &self.renderer else {
            return;
        };
        let bytes = self.settings.width as u64 * self.settings.height as u64 * 16;
        let pending = PendingReadback::start(
            &self.gpu.device,
            &self.gpu.queue,
            r.accumulation_buffer(),
            0,
            bytes,
        );
        self.readback = Some((purpose, pending));
    }

    fn seconds(&self) -> f64 {
        self.rendered_seconds
            + self
                .rendering_since
                .map_or(0.0, |t| t.elapsed().as_secs_f64())
    }

    fn samples_per_second(&self) -> f64 {
        let spp = self.renderer.as_ref().map_or(0, Renderer::samples) as f64;
        let pixels = self.settings.width as f64 * self.settings.height as f64;
        spp * pixels / self.seconds().max(1e-9)
    }

    /// Hands a completed readback to its purpose.
    fn finish_readback(&mut self) {
        let Some((purpose, pending)) = &self.readback else {
            return;
        };
        let Some(bytes) = pending.take() else {
            return;
        };
        let purpose = *purpose;
        self.readback = None;
        let bytes = match bytes {
            Ok(b) => b,
            Err(e) => return self.fail(format!("reading the image back failed: {e:#}")),
        };
        // A Vec<u8> need not be aligned for f32s: copy, not cast.
        let rgba: &[[f32; 4]] = &bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&bytes);
        let (w, h) = (self.settings.width, self.settings.height);
        let spp = self.renderer.as_ref().map_or(0, Renderer::samples);
        match purpose {
            Purpose::Publish => {
                let rgb: Vec<f32> = rgba.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
                let stats = [
                    ("spp", spp.into()),
                    ("width", w.into()),
                    ("height", h.into()),
                    ("seconds", self.seconds().into()),
                    ("samples_per_second", self.samples_per_second().into()),
                    ("adapter", self.gpu.adapter_label().into()),
                    ("frames", self.frames.into()),
                    ("chunk_pixels", self.pacing.next().into()),
                    (
                        "image_rect",
                        js_sys::Array::of4(
                            &self.image_rect[0].into(),
                            &self.image_rect[1].into(),
                            &self.image_rect[2].into(),
                            &self.image_rect[3].into(),
                        )
                        .into(),
                    ),
                    ("scene", self.scene.name.clone().into()),
                ];
                browser::publish_image(&rgb, &stats);
                browser::set_title(&format!("bidir: done {spp} spp"));
                self.published = true;
                log::info!(
                    "{spp} spp in {:.2} s: {:.3} M samples/s",
                    self.seconds(),
                    self.samples_per_second() * 1e-6
                );
            }
            Purpose::SavePng | Purpose::SaveExr => {
                let image = ImageRgb::from_rgba(w, h, rgba);
                let stem = format!(
                    "{}_{}_{spp}spp",
                    self.scene.name,
                    self.settings.algorithm.name()
                );
                let saved = if purpose == Purpose::SavePng {
                    png_bytes(&image, self.exposure)
                        .map(|b| (format!("{stem}.png"), "image/png", b))
                } else {
                    let meta = RenderMetadata {
                        spp,
                        seed: self.settings.seed,
                        max_depth: self.settings.max_depth,
                        algorithm: self.settings.algorithm.name().to_string(),
                        scene: self.scene.name.clone(),
                        merged_seeds: Vec::new(),
                    };
                    exr_bytes(&image, &meta).map(|b| (format!("{stem}.exr"), "image/x-exr", b))
                };
                match saved
                    .map_err(|e| format!("{e:#}"))
                    .and_then(|(name, mime, b)| browser::download(&name, mime, &b).map(|()| name))
                {
                    Ok(name) => self.notice = Some(format!("saved {name}")),
                    Err(e) => self.fail(format!("saving failed: {e}")),
                }
            }
        }
    }

    /// Runs the display pass when the image or the display settings changed.
    fn refresh_display(&mut self) {
        let Some(renderer) = &self.renderer else {
            return;
        };
        let shown = (
            self.generation,
            renderer.samples(),
            self.tonemapper,
            self.exposure,
        );
        if self.shown == Some(shown) {
            return;
        }
        let Ok(layout) = Layout::of(View::Image, renderer) else {
            return;
        };
        let target = DisplayTarget::ensure(
            &mut self.target,
            &self.render_state,
            layout.size(),
            &mut self.texture,
        );
        self.display.show(
            &self.render_state,
            renderer,
            &layout,
            self.tonemapper,
            self.exposure,
            target,
        );
        self.shown = Some(shown);
    }

    fn image(&mut self, ui: &mut egui::Ui) {
        let Some(id) = self.texture else {
            ui.label("Preparing the renderer…");
            return;
        };
        let (w, h) = (self.settings.width as f32, self.settings.height as f32);
        let avail = ui.available_size();
        let ppp = ui.ctx().pixels_per_point();
        // Automated (the address gives spp): one image pixel per screen pixel, so that a
        // screenshot shows what the PNG writer writes.
        let scale = if self.options.spp.is_some() {
            1.0 / ppp
        } else {
            (avail.x / w).min(avail.y / h).clamp(0.1, 4.0)
        };
        let response = ui.add(
            egui::Image::new((id, egui::vec2(w, h) * scale)).sense(egui::Sense::click_and_drag()),
        );
        let r = response.rect;
        self.image_rect = [
            r.min.x * ppp,
            r.min.y * ppp,
            r.width() * ppp,
            r.height() * ppp,
        ];
        let drag = response.drag_delta();
        let scroll = if response.hovered() {
            ui.input(|i| i.smooth_scroll_delta.y)
        } else {
            0.0
        };
        if drag != egui::Vec2::ZERO || scroll != 0.0 {
            if drag != egui::Vec2::ZERO {
                self.orbit.orbit(-drag.x * 0.01, -drag.y * 0.01);
            }
            if scroll != 0.0 {
                self.orbit.dolly(scroll / 50.0);
            }
            if let Some(r) = &mut self.renderer {
                r.set_camera(&self.orbit.camera());
                self.chunk = None;
                self.published = false;
                self.restart_clock();
            }
        }
    }
}

impl eframe::App for WebApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frames += 1;
        let dropped: Vec<egui::DroppedFileHandle> = ui.input(|i| i.raw.dropped_files.clone());
        if !dropped.is_empty() {
            browser::read_dropped(dropped, &self.inbox, ui.ctx());
        }
        self.take_files();
        self.render(ui.ctx());
        self.finish_readback();
        self.refresh_display();
        egui::Panel::right("controls")
            .resizable(false)
            .default_size(250.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::CentralPanel::default().show(ui, |ui| self.image(ui));
        // No frame is drawn while a chunk is on the GPU: its completion asks for the next
        // one (see `render`). Drawing frames meanwhile queues presents behind the chunk, and
        // headless Chromium, which does not wait for a frame to be shown before the next,
        // then spends its time on them: a 32² image took 68 s there instead of 7 s. The
        // timed repaint is a fallback should a completion's request be missed.
        if self.chunk.is_some() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(1000));
        } else if self.readback.is_some() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(20));
        } else if !self.paused && !self.done() {
            ui.ctx().request_repaint();
        }
    }
}

#[path = "app_controls.rs"]
mod controls;
