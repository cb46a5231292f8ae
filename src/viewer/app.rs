//! The viewer application: one egui frame = take a finished build, render chunks within the
//! frame budget, refresh the display texture when the image changed, then lay out the UI
//! (menu, controls, the image with camera and inspector, the status bar).
//!
//! [`ViewerApp::frame`] is the whole frame, so the eframe window and the kittest harness run
//! exactly the same code.

use super::device_loss::{Choice, Lost, Resume};
use super::display::{DisplayPass, DisplayTarget, Layout, Tonemapper, View};
use super::render_thread::RenderThread;
use super::session::Session;
use super::stats::FrameStats;
use crate::gpu::GpuContext;
use crate::render::RenderSettings;
use crate::scene::{LoadOptions, Scene};
use parking_lot::{Mutex, MutexGuard};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How the viewer was started.
#[derive(Clone, Debug, Default)]
pub struct ViewerOptions {
    pub load: LoadOptions,
    /// GPU time per frame for rendering.
    pub frame_budget: Duration,
    /// Automation (the smoke test): after this many frames with the image rendering, take a
    /// screenshot (when asked), print the frame statistics and close.
    pub exit_after_frames: Option<u64>,
    /// Automation: close after this much rendering time, with the UI left idle (it
    /// refreshes a few times a second), to measure throughput.
    pub exit_after_seconds: Option<f64>,
    pub screenshot: Option<PathBuf>,
    /// Automation: where the window leaves the error that made it close, so the process
    /// can exit non-zero.
    pub failure: Arc<Mutex<Option<String>>>,
    /// Automation: destroy the device once the image has this many spp, standing in for a
    /// driver reset (the first device only).
    pub lose_device_after_spp: Option<u32>,
    /// Automation: after the loss, go on drawing the UI until the window closes, so that
    /// egui paints on the lost device as it does when a driver reset comes between a frame's
    /// UI and its painting (device_loss::run_window catches what egui does then).
    pub lose_device_mid_frame: bool,
    /// Where a window whose device was lost leaves what the next window needs
    /// (device_loss.rs); `viewer::run` opens that one on a new device.
    pub handover: Arc<Mutex<Option<Resume>>>,
}

/// What the display texture last showed, to redraw it only when something changed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Shown {
    generation: u64,
    spp: u32,
    view: View,
    tonemapper: Tonemapper,
    exposure: f32,
}

pub struct ViewerApp {
    session: Arc<Mutex<Session>>,
    /// The egui context the render thread asks for repaints (set on the first frame).
    repaint: Arc<Mutex<Option<egui::Context>>>,
    render_state: egui_wgpu::RenderState,
    display: DisplayPass,
    target: Option<DisplayTarget>,
    pub(super) texture: Option<egui::TextureId>,
    pub(super) layout: Option<Layout>,
    shown: Option<Shown>,
    pub(super) view: View,
    pub(super) tonemapper: Tonemapper,
    pub(super) exposure: f32,
    pub(super) stats: FrameStats,
    pub(super) options: ViewerOptions,
    pub(super) dialog: Option<super::files::Dialog>,
    /// A message for the status bar (saved files, errors that are not build errors).
    pub(super) notice: Option<(String, Instant)>,
    pub(super) inspector: super::image_view::Inspector,
    /// Frames rendered since the renderer became ready (automation).
    ready_frames: u64,
    screenshot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    screenshot_requested: bool,
    pub(super) closing: bool,
    summary_printed: bool,
    /// Settings changed by a slider still being dragged: applied when it is let go.
    pub(super) pending_settings: Option<RenderSettings>,
    /// On a window opened after a device loss: what was lost, until the user chooses.
    pub(super) lost: Option<Lost>,
    /// Declared last: dropped (stopped and joined) after nothing else needs the session.
    _render_thread: RenderThread,
}

impl ViewerApp {
    pub fn new(
        ctx: Arc<GpuContext>,
        render_state: egui_wgpu::RenderState,
        scene: impl Into<Arc<Scene>>,
        scene_path: Option<PathBuf>,
        settings: RenderSettings,
        options: ViewerOptions,
    ) -> ViewerApp {
        let budget = frame_budget(&options);
        let session = Session::new(ctx, scene.into(), scene_path, settings, budget);
        Self::with_session(session, render_state, options, None)
    }

    /// The window after a device loss, on the new device: it shows what was lost and builds
    /// nothing until the user starts again.
    pub fn resumed(
        ctx: Arc<GpuContext>,
        render_state: egui_wgpu::RenderState,
        resume: Resume,
        options: ViewerOptions,
    ) -> ViewerApp {
        let lost = resume.lost.clone();
        let session = Session::resumed(ctx, resume, frame_budget(&options));
        Self::with_session(session, render_state, options, Some(lost))
    }

    fn with_session(
        session: Session,
        render_state: egui_wgpu::RenderState,
        options: ViewerOptions,
        lost: Option<Lost>,
    ) -> ViewerApp {
        let display = DisplayPass::new(&render_state.device);
        let session = Arc::new(Mutex::new(session));
        let repaint = Arc::new(Mutex::new(None));
        ViewerApp {
            _render_thread: RenderThread::spawn(session.clone(), repaint.clone()),
            session,
            repaint,
            render_state,
            display,
            target: None,
            texture: None,
            layout: None,
            shown: None,
            view: View::Image,
            tonemapper: Tonemapper::Clamp,
            exposure: 0.0,
            stats: FrameStats::default(),
            options,
            dialog: None,
            notice: None,
            inspector: Default::default(),
            ready_frames: 0,
            screenshot: Arc::new(Mutex::new(None)),
            screenshot_requested: false,
            closing: false,
            summary_printed: false,
            pending_settings: None,
            lost,
        }
    }

    /// The session, locked (the render thread waits meanwhile).
    pub fn session(&self) -> MutexGuard<'_, Session> {
        self.session.lock()
    }

    /// How the display texture is laid out, once something is shown.
    pub fn layout(&self) -> Option<Layout> {
        self.layout
    }

    pub fn view(&self) -> View {
        self.view
    }

    /// Whether a renderer is ready and no build is running.
    pub fn is_ready(&self) -> bool {
        let s = self.session.lock();
        s.renderer().is_some() && s.building().is_none()
    }

    /// Frame-time statistics since the start.
    pub fn frame_stats(&self) -> &FrameStats {
        &self.stats
    }

    /// Shows `view`; a view of other strategy images rebuilds the renderer to record them.
    pub fn set_view(&mut self, session: &mut Session, view: View) {
        use crate::render::strategies::StrategyImages;
        self.view = view;
        let wanted = match view.strategy_k() {
            None => StrategyImages::Off,
            Some(k) => StrategyImages::PathLength(k),
        };
        if session.settings().strategies != wanted {
            let settings = RenderSettings {
                strategies: wanted,
                ..session.settings().clone()
            };
            session.set_settings(settings);
        }
    }

    pub(super) fn notify(&mut self, text: impl Into<String>) {
        let text = text.into();
        log::info!("{text}");
        self.notice = Some((text, Instant::now()));
    }

    /// One whole frame: display refresh and UI. The render thread renders meanwhile.
    pub fn frame(&mut self, ui: &mut egui::Ui) {
        self.stats.frame_started();
        if self.repaint.lock().is_none() {
            *self.repaint.lock() = Some(ui.ctx().clone());
        }
        let shared = self.session.clone();
        let mut session = shared.lock();
        if self.device_lost(&session, ui) {
            // Nothing more is drawn on the lost device.
            if std::env::var_os("BIDIR_RACE").is_none() {
                return;
            }
        }
        self.refresh_display(&session);

        super::files::handle_dropped_files(self, &mut session, ui);
        super::panels::menu_bar(self, &mut session, ui);
        super::panels::status_bar(self, &mut session, ui);
        super::panels::controls(self, &mut session, ui);
        egui::CentralPanel::default()
            .show(ui, |ui| super::image_view::show(self, &mut session, ui));
        super::files::show_dialog(self, &mut session, ui);
        self.after_device_loss(&mut session, ui);
        self.automation(&session, ui);
        let building = session.building().is_some();
        if session.renderer().is_some() && !building && !session.paused() {
            self.stats.rendered();
        }
        drop(session);

        if self.options.exit_after_frames.is_some() {
            // Measuring: frames back to back, as while the user drags the camera.
            ui.ctx().request_repaint();
        } else if building || self.notice.is_some() {
            // Builds finish and notices expire without input.
            ui.ctx().request_repaint_after(Duration::from_millis(100));
        }
    }

    /// Runs the display pass when the image or the display settings changed.
    fn refresh_display(&mut self, session: &Session) {
        let Some(renderer) = session.renderer() else {
            return;
        };
        if session.building().is_some() {
            // Keep showing the last image until the new renderer is ready.
            return;
        }
        let shown = Shown {
            generation: session.generation,
            spp: renderer.samples(),
            view: self.view,
            tonemapper: self.tonemapper,
            exposure: self.exposure,
        };
        if self.shown == Some(shown) {
            return;
        }
        let layout = match Layout::of(self.view, renderer) {
            Ok(l) => l,
            Err(_) => {
                // The renderer for this view is still to be built; show the image meanwhile.
                self.view = View::Image;
                return;
            }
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
        self.layout = Some(layout);
        self.shown = Some(shown);
    }

    /// Whether the device is lost. The first frame that sees it hands the session over and
    /// closes the window (the next one opens on a new device). `--lose-device-after-spp`
    /// destroys the device here, on the UI thread, so that the frame that follows paints
    /// nothing on it.
    fn device_lost(&mut self, session: &Session, ui: &egui::Ui) -> bool {
        if let Some(spp) = self.options.lose_device_after_spp
            && session.spp() >= spp
        {
            log::warn!("--lose-device-after-spp: destroying the GPU device at {spp} spp");
            self.options.lose_device_after_spp = None;
            let device = &session.gpu().device;
            device.destroy();
            // The loss is reported from the device's maintenance: let it run now.
            let _ = device.poll(wgpu::PollType::Poll);
        }
        let Some(problem) = session.device_problem() else {
            return false;
        };
        if !self.closing {
            log::error!("{problem}: the viewer starts again on a new device");
            *self.options.handover.lock() = Some(session.hand_over(problem));
            self.closing = true;
            self.summary_printed = true;
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
        }
        true
    }

    /// In the window opened after a device loss: the dialog until the user chooses.
    fn after_device_loss(&mut self, session: &mut Session, ui: &egui::Ui) {
        if let Some(lost) = &self.lost {
            let automated = self.options.exit_after_frames.is_some()
                || self.options.exit_after_seconds.is_some();
            let adapter = session.gpu().adapter_label();
            let choice = match automated {
                true => Choice::StartAgain,
                false => super::device_loss::dialog(ui.ctx(), lost, &adapter),
            };
            match choice {
                Choice::Undecided => {}
                Choice::StartAgain => {
                    log::info!("starting again on {adapter} after the device loss");
                    self.lost = None;
                    session.start_again();
                }
                Choice::Quit => {
                    self.lost = None;
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
    }

    /// `--exit-after-frames` and `--screenshot`: for the smoke test and for measurements.
    fn automation(&mut self, session: &Session, ui: &egui::Ui) {
        let (frames, seconds) = (
            self.options.exit_after_frames,
            self.options.exit_after_seconds,
        );
        if frames.is_none() && seconds.is_none() {
            return;
        }
        if session.renderer().is_some() && session.building().is_none() {
            self.ready_frames += 1;
        }
        let due = frames.is_some_and(|f| self.ready_frames >= f)
            || seconds
                .is_some_and(|s| self.ready_frames > 0 && session.elapsed().as_secs_f64() >= s);
        if let (Some(e), None) = (&session.error, session.renderer()) {
            *self.options.failure.lock() = Some(e.clone());
            self.closing = true;
        }
        if due && !self.closing {
            match &self.options.screenshot {
                Some(path) if !self.screenshot_requested => {
                    let slot = self.screenshot.clone();
                    ui.ctx().request_screenshot(move |image| {
                        *slot.lock() = Some(image);
                    });
                    self.screenshot_requested = true;
                    log::info!("screenshot requested for {}", path.display());
                }
                Some(path) => {
                    let taken = self.screenshot.lock().take();
                    if let Some(image) = taken {
                        if let Err(e) = super::files::save_screenshot(path, &image) {
                            *self.options.failure.lock() = Some(format!("{e:#}"));
                        }
                        self.closing = true;
                    }
                }
                None => self.closing = true,
            }
        }
        if self.closing && !self.summary_printed {
            println!("{}", self.summary(session));
            self.summary_printed = true;
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    /// One line of what the session measured: frames, frame times, spp and samples/s.
    pub fn summary(&self, s: &Session) -> String {
        let (w, h) = s
            .renderer()
            .map(|r| (r.settings().width, r.settings().height))
            .unwrap_or_default();
        format!(
            "{} at {w}x{h}: {} spp in {:.1} s, {:.4} M samples/s; {}",
            s.settings().algorithm.name().to_uppercase(),
            s.spp(),
            s.elapsed().as_secs_f64(),
            s.samples_per_second() * 1e-6,
            self.stats.summary()
        )
    }
}

impl Drop for ViewerApp {
    /// A window unwound by egui's painter on a lost device (device_loss::run_window) still
    /// hands its session over.
    fn drop(&mut self) {
        if !std::thread::panicking() || self.options.handover.lock().is_some() {
            return;
        }
        let session = self.session.lock();
        if let Some(problem) = session.device_problem() {
            *self.options.handover.lock() = Some(session.hand_over(problem));
        }
    }
}

fn frame_budget(options: &ViewerOptions) -> Duration {
    if options.frame_budget.is_zero() {
        Duration::from_millis(40)
    } else {
        options.frame_budget
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame(ui);
    }

    fn on_exit(&mut self) {
        if self.options.exit_after_frames.is_none() && self.options.exit_after_seconds.is_none() {
            log::info!("{}", self.summary(&self.session.lock()));
        }
    }
}
