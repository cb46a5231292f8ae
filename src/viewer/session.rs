//! A viewer's rendering session: the scene, the renderer built for it, the camera, and the
//! progressive accumulation, advanced a frame budget at a time.
//!
//! Anything that changes the kernels or the buffers (a scene, the algorithm, the depth, the
//! light paths, the strategy images) builds a new renderer on a worker thread, so the UI keeps
//! answering while lavapipe compiles; the old renderer stays until the new one is ready, and
//! stays for good when the build fails (the error is shown, the previous scene kept).
//! Changes that are parameters only (camera, MIS heuristic) restart the accumulation in place.

use super::budget::ChunkBudget;
use super::device_loss::{Lost, Resume};
use super::orbit::OrbitCamera;
use crate::gpu::GpuContext;
use crate::render::stepping::StepOutcome;
use crate::render::{RenderSettings, Renderer};
use crate::scene::{LoadOptions, Scene, load_gltf};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant};

/// What a finished build hands back.
struct Built {
    scene: Arc<Scene>,
    path: Option<PathBuf>,
    renderer: Renderer,
}

struct PendingBuild {
    what: String,
    rx: Receiver<Result<Built, String>>,
    new_scene: bool,
}

pub struct Session {
    ctx: Arc<GpuContext>,
    scene: Arc<Scene>,
    scene_path: Option<PathBuf>,
    renderer: Option<Renderer>,
    pending: Option<PendingBuild>,
    /// The settings asked for (the renderer's may differ: it caps the depth a scene needs).
    settings: RenderSettings,
    camera: OrbitCamera,
    pub budget: ChunkBudget,
    paused: bool,
    /// Wall time spent accumulating since the last restart, pauses excluded.
    elapsed: Duration,
    last_frame: Option<Instant>,
    /// The last build or load error, for the UI.
    pub error: Option<String>,
    /// Counts renderer replacements, so display resources know when to rebind.
    pub generation: u64,
}

impl Session {
    /// Starts a session and the first build.
    pub fn new(
        ctx: Arc<GpuContext>,
        scene: Arc<Scene>,
        scene_path: Option<PathBuf>,
        settings: RenderSettings,
        frame_budget: Duration,
    ) -> Session {
        let mut s = Self::idle(ctx, scene, scene_path, settings, frame_budget);
        s.build(s.scene.clone(), s.scene_path.clone(), true);
        s
    }

    /// A session on a new device after the last one was lost: the scene, settings and camera
    /// of the lost one, and no renderer until [`Session::start_again`].
    pub fn resumed(ctx: Arc<GpuContext>, resume: Resume, frame_budget: Duration) -> Session {
        let mut s = Self::idle(
            ctx,
            resume.scene,
            resume.path,
            resume.settings,
            frame_budget,
        );
        s.camera = resume.camera;
        s
    }

    /// Builds a renderer for the session's scene, settings and camera (after a device loss).
    pub fn start_again(&mut self) {
        self.build(self.scene.clone(), self.scene_path.clone(), false);
    }

    /// What the next window needs to go on after this session's device was lost.
    pub fn hand_over(&self, problem: String) -> Resume {
        Resume {
            scene: self.scene.clone(),
            path: self.scene_path.clone(),
            settings: self.settings.clone(),
            camera: self.camera.clone(),
            lost: Lost {
                problem,
                spp: self.spp(),
            },
        }
    }

    /// The device's loss or first GPU error, once wgpu has reported one.
    pub fn device_problem(&self) -> Option<String> {
        self.ctx.health.problem()
    }

    fn idle(
        ctx: Arc<GpuContext>,
        scene: Arc<Scene>,
        scene_path: Option<PathBuf>,
        settings: RenderSettings,
        frame_budget: Duration,
    ) -> Session {
        let camera = OrbitCamera::from_camera(&scene.camera, &scene.bounds);
        Session {
            ctx,
            scene: scene.clone(),
            scene_path,
            renderer: None,
            pending: None,
            settings,
            camera,
            budget: ChunkBudget::new(frame_budget),
            paused: false,
            elapsed: Duration::ZERO,
            last_frame: None,
            error: None,
            generation: 0,
        }
    }

    /// Runs `job` (a renderer build) on a worker thread with the current settings; `poll`
    /// takes its result.
    fn spawn_build(
        &mut self,
        what: String,
        new_scene: bool,
        job: impl FnOnce(&GpuContext, RenderSettings) -> anyhow::Result<Built> + Send + 'static,
    ) {
        let (tx, rx) = channel();
        let ctx = self.ctx.clone();
        let settings = self.settings.clone();
        std::thread::spawn(move || {
            let _ = tx.send(job(&ctx, settings).map_err(|e| format!("{e:#}")));
        });
        self.pending = Some(PendingBuild {
            what,
            rx,
            new_scene,
        });
    }

    /// Builds a renderer for `scene` with the current settings; a new scene starts from its
    /// own camera, a rebuild keeps the viewer's.
    fn build(&mut self, scene: Arc<Scene>, path: Option<PathBuf>, new_scene: bool) {
        let what = format!(
            "{} ({})",
            scene.name,
            self.settings.algorithm.name().to_uppercase()
        );
        let camera = if new_scene {
            scene.camera.clone()
        } else {
            self.camera.camera()
        };
        self.spawn_build(what, new_scene, move |ctx, settings| {
            let mut renderer = Renderer::new(ctx, &scene, settings)?;
            renderer.set_camera(&camera);
            Ok(Built {
                scene,
                path,
                renderer,
            })
        });
    }

    /// Loads a scene file (None: the built-in Cornell box) on a worker thread; on success it
    /// replaces the current one.
    pub fn load(&mut self, path: Option<PathBuf>, opts: LoadOptions) {
        let what = path.as_ref().map_or("the built-in scene".to_string(), |p| {
            p.display().to_string()
        });
        self.spawn_build(what, true, move |ctx, settings| {
            let scene = Arc::new(match &path {
                Some(p) => load_gltf(p, &opts)?,
                None => crate::scene::builtin::default_scene(&opts)?,
            });
            let renderer = Renderer::new(ctx, &scene, settings)?;
            Ok(Built {
                scene,
                path,
                renderer,
            })
        });
    }

    /// Asks for new renderer settings: a parameter change restarts in place, anything else
    /// builds a new renderer.
    pub fn set_settings(&mut self, settings: RenderSettings) {
        if settings == self.settings {
            return;
        }
        // The MIS heuristic and the sampler are parameters of the kernels: changing only
        // them restarts the renderer in place.
        let only_parameters = RenderSettings {
            mis: self.settings.mis,
            sampler: self.settings.sampler,
            ..settings.clone()
        } == self.settings;
        self.settings = settings;
        match &mut self.renderer {
            Some(r) if only_parameters && self.pending.is_none() => {
                // Each setter restarts the accumulation: call only the one that changed.
                if r.settings().mis != self.settings.mis {
                    r.set_mis(self.settings.mis);
                }
                if r.settings().sampler != self.settings.sampler {
                    r.set_sampler(self.settings.sampler);
                }
                self.restarted();
            }
            _ => self.build(self.scene.clone(), self.scene_path.clone(), false),
        }
    }

    /// Takes a finished build, if there is one. Returns true when the renderer changed.
    pub fn poll(&mut self) -> bool {
        let Some(p) = &self.pending else {
            return false;
        };
        let result = match p.rx.try_recv() {
            Ok(r) => r,
            Err(TryRecvError::Empty) => return false,
            Err(TryRecvError::Disconnected) => Err("the build thread stopped".to_string()),
        };
        let p = self.pending.take().expect("checked above");
        match result {
            Ok(built) => {
                if p.new_scene {
                    self.camera =
                        OrbitCamera::from_camera(&built.scene.camera, &built.scene.bounds);
                }
                self.scene = built.scene;
                self.scene_path = built.path;
                self.renderer = Some(built.renderer);
                self.error = None;
                self.generation += 1;
                self.restarted();
                true
            }
            Err(e) => {
                log::error!("{}: {e}", p.what);
                self.error = Some(e);
                false
            }
        }
    }

    /// Renders one chunk of the current iteration, sized to the frame budget. None when
    /// there is nothing to render (paused, building, no renderer).
    pub fn render_chunk(&mut self) -> anyhow::Result<Option<StepOutcome>> {
        let now = Instant::now();
        let since_last = self.last_frame.map(|t| now - t);
        let Some(renderer) = self.renderer.as_mut() else {
            return Ok(None);
        };
        if self.paused || self.pending.is_some() {
            self.last_frame = None;
            return Ok(None);
        }
        self.last_frame = Some(now);
        // Wall time between chunks counts, capped so that a stall does not.
        if let Some(dt) = since_last {
            self.elapsed += dt.min(Duration::from_millis(250));
        }
        let n = self.budget.next_chunk(Duration::ZERO);
        let out = renderer.step(n)?;
        // Wall time, which is how long the session lock was held: it includes UI work
        // queued on the GPU ahead of the chunk, so chunks shrink while the UI paints
        // continuously (a drag) and grow back when it is idle. (Timestamp queries would
        // measure the passes alone, but lavapipe's come back far too small for this.)
        self.budget.record(out.pixels, now.elapsed());
        Ok(Some(out))
    }

    fn restarted(&mut self) {
        self.elapsed = Duration::ZERO;
        self.last_frame = None;
    }

    /// Starts the accumulation over.
    pub fn restart(&mut self) {
        if let Some(r) = &mut self.renderer {
            r.restart(r.settings().seed);
        }
        self.restarted();
    }

    pub fn camera(&self) -> &OrbitCamera {
        &self.camera
    }

    /// Moves the camera and restarts the accumulation.
    pub fn set_camera(&mut self, camera: OrbitCamera) {
        if camera == self.camera {
            return;
        }
        self.camera = camera;
        if let Some(r) = &mut self.renderer {
            r.set_camera(&self.camera.camera());
        }
        self.restarted();
    }

    /// Back to the scene's own (glTF) camera.
    pub fn reset_camera(&mut self) {
        let c = OrbitCamera::from_camera(&self.scene.camera, &self.scene.bounds);
        self.camera = c;
        if let Some(r) = &mut self.renderer {
            r.set_camera(&self.scene.camera);
        }
        self.restarted();
    }

    pub fn set_paused(&mut self, paused: bool) {
        self.paused = paused;
        self.last_frame = None;
    }

    pub fn paused(&self) -> bool {
        self.paused
    }

    pub fn renderer(&self) -> Option<&Renderer> {
        self.renderer.as_ref()
    }

    /// The renderer, for direct control (tests render exact sample counts through it).
    pub fn renderer_mut(&mut self) -> Option<&mut Renderer> {
        self.renderer.as_mut()
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn scene_path(&self) -> Option<&std::path::Path> {
        self.scene_path.as_deref()
    }

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// What is being built, while a build runs.
    pub fn building(&self) -> Option<&str> {
        self.pending.as_ref().map(|p| p.what.as_str())
    }

    /// Samples per pixel so far (0 without a renderer).
    pub fn spp(&self) -> u32 {
        self.renderer.as_ref().map_or(0, |r| r.samples())
    }

    /// Time spent accumulating since the last restart.
    pub fn elapsed(&self) -> Duration {
        self.elapsed
    }

    /// Pixel samples per second since the last restart.
    pub fn samples_per_second(&self) -> f64 {
        let Some(r) = &self.renderer else {
            return 0.0;
        };
        let samples = (r.samples() as f64 + r.iteration_fraction()) * r.iteration_pixels() as f64;
        samples / self.elapsed.as_secs_f64().max(1e-9)
    }

    pub fn gpu(&self) -> &Arc<GpuContext> {
        &self.ctx
    }
}
