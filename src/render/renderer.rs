//! The progressive renderer: owns the scene on the GPU, the path-state buffers and the
//! pipelines, and records one iteration as a list of passes:
//!
//! 1. `trace_light_subpaths`  — light subpaths → light-vertex buffer            (LT, BPT)
//! 2. `trace_eye_subpaths`    — eye subpaths, s = 0 and s = 1 at each vertex: PT's
//!    whole sample, or BPT's eye-vertex buffer                                   (PT, BPT)
//! 3. `connect_eye_vertices`  — every (s,t) with s ≥ 2, t ≥ 2 at each eye vertex (BPT)
//! 4. `splat_light_vertices`  — t = 1: light vertices → camera → atomic splats  (LT, BPT)
//! 5. `sum_eye_contributions` — per-vertex contributions → this iteration's eye image (BPT)
//! 6. `resolve_iteration`     — eye image + splats → running mean (once, whole image)
//!
//! When the vertex buffers for the whole image would exceed the adapter's storage binding
//! limit, passes 1–5 run in waves of pixels (and of light subpaths, in proportion).
//! Recording whole iterations is `iterations.rs`; chunks of one, `stepping.rs`.

use super::camera::set_camera;
pub use super::counters::Counters;
use super::setup;
use super::stepping::IterationProgress;
use super::strategies::StrategyImages;
use super::timing::PassTimer;
use super::waves::Wave;
use super::{Algorithm, MisHeuristic, Sampler};
use crate::gpu::GpuContext;
use crate::gpu::binding_parts::BindingParts;
use crate::gpu::layout::FrameParams;
use crate::gpu::pipelines::PassPipelines;
use crate::gpu::scene_buffers::SceneBuffers;
use crate::gpu::shaders::{Pass, SplatMode};
use crate::scene::Scene;
use crate::scene::bvh::Bvh;
use crate::scene::features::{FeatureSet, KernelFeatures};
use anyhow::Result;

#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Path segments, as Mitsuba's max_depth: 1 = emitters seen directly.
    pub max_depth: u32,
    pub seed: u32,
    /// Russian roulette starts after this many vertices.
    pub rr_depth: u32,
    pub algorithm: Algorithm,
    pub mis: MisHeuristic,
    /// The random numbers: Owen-scrambled Sobol or independent (rng.wgsl).
    pub sampler: Sampler,
    /// Light subpaths per iteration; None = one per pixel, except for BPT in a scene where no
    /// delta light shines through a delta vertex: a quarter of the pixels
    /// (setup::default_light_paths).
    pub light_paths: Option<u32>,
    /// BPT's connections per eye vertex, to light vertices of its light subpath drawn
    /// stratified and weighted by their number; 0 = to every one (the default: fewer won at
    /// equal time on one scene of five, README "--connections").
    pub connections: u32,
    /// The splat buffer's arithmetic; None = float atomics where the adapter has them.
    pub splat: Option<SplatMode>,
    /// Which (s,t) techniques are also accumulated on their own (strategy images).
    pub strategies: StrategyImages,
    /// Kernels specialised to the scene's BSDF and light kinds, or the full ones.
    pub kernels: KernelFeatures,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            max_depth: 8,
            seed: 0,
            rr_depth: 5,
            algorithm: Algorithm::Bpt,
            mis: MisHeuristic::Power,
            sampler: Sampler::default(),
            light_paths: None,
            connections: 0,
            splat: None,
            strategies: StrategyImages::Off,
            kernels: KernelFeatures::Scene,
        }
    }
}

/// Facts about the setup, for logs and stats.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SetupReport {
    pub triangles: usize,
    pub lights: usize,
    /// Nodes of the wide BVH the GPU traverses.
    pub bvh_nodes: usize,
    pub bvh_depth: u32,
    pub bvh_build_seconds: f64,
    pub bvh_sah_cost: f64,
    pub shader_compile_seconds: f64,
    pub scene_bytes: u64,
    pub waves: usize,
    pub light_paths: u32,
    /// BPT's connections per eye vertex (0: every light vertex).
    pub connections: u32,
    pub splat_mode: Option<SplatMode>,
    /// The BSDF and light kinds the kernels were compiled for.
    pub features: String,
}

/// See [`Renderer::scene_bindings`]. Group 0 takes dynamic offset 0.
pub struct SceneBindings<'a> {
    pub scene_layout: &'a wgpu::BindGroupLayout,
    pub state_layout: &'a wgpu::BindGroupLayout,
    pub scene_group: &'a wgpu::BindGroup,
    pub state_group: &'a wgpu::BindGroup,
    /// How the scene's big arrays are cut and the traversal stack's entries: kernels on these
    /// groups link `shaders::scene_modules(parts, traversal_stack)`.
    pub parts: BindingParts,
    pub traversal_stack: u32,
}

pub struct Renderer {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    /// The device's loss and errors, checked after each submission and readback.
    pub(super) health: crate::gpu::context::DeviceHealth,
    pub(super) settings: RenderSettings,
    pub(super) pipelines: PassPipelines,
    pub(super) params_buffer: wgpu::Buffer,
    pub(super) params_stride: u64,
    pub(super) param_slots: u32,
    /// Groups 0 and 1 of each pass, in `Pass::ALL` order.
    pub(super) pass_groups: Vec<[wgpu::BindGroup; 2]>,
    /// Groups 0 and 1 over all bindings, for kernels outside the passes.
    full_groups: Option<[wgpu::BindGroup; 2]>,
    pub(super) accumulation: wgpu::Buffer,
    splats: wgpu::Buffer,
    splats_blue: wgpu::Buffer,
    pub(super) strategy_means: wgpu::Buffer,
    pub(super) counters: wgpu::Buffer,
    pub(super) counters_staging: wgpu::Buffer,
    /// GPU counters summed over batches in 64 bits (the GPU's are 32-bit, cleared per batch).
    pub(super) counter_totals: Counters,
    /// In a browser: the state of the counters' mapping in flight (render/counters.rs).
    #[cfg(target_arch = "wasm32")]
    pub(super) counters_mapping: Option<crate::gpu::readback::MapRequest>,
    /// Each wave's pixels and light subpaths.
    pub(super) waves: Vec<Wave>,
    /// How far the iteration being rendered in chunks has got (`step`), if one is.
    pub(super) progress: Option<IterationProgress>,
    base_params: FrameParams,
    pub(super) samples: u32,
    pub(super) timer: Option<PassTimer>,
    pub(super) max_dispatch: u32,
    /// Whether the splat pass can produce anything (FeatureSet::splats_possible).
    pub(super) run_splats: bool,
    pub setup: SetupReport,
    scene_buffers: SceneBuffers,
    /// The path-state buffers only the bind group refers to.
    _state: Vec<wgpu::Buffer>,
}

const PARAM_SLOTS: u32 = 64;

impl Renderer {
    /// Sets the renderer up for `scene` as a list of named steps (render/setup.rs).
    pub fn new(ctx: &GpuContext, scene: &Scene, settings: RenderSettings) -> Result<Renderer> {
        setup::check_settings(&settings)?;
        Self::with_bvh(ctx, scene, settings, setup::build_bvh(scene))
    }

    /// As [`Renderer::new`], over a BVH of the scene's triangles built elsewhere (to compare
    /// builders: `benches/bvh_builders.rs`).
    pub fn with_bvh(
        ctx: &GpuContext,
        scene: &Scene,
        settings: RenderSettings,
        mut bvh: Bvh,
    ) -> Result<Renderer> {
        let device = ctx.device.clone();
        let queue = ctx.queue.clone();
        let limits = device.limits();
        setup::check_settings(&settings)?;
        let splat_mode = setup::splat_mode(&device, settings.splat)?;
        let wide = setup::wide_bvh(scene, &mut bvh)?;
        let light_set = setup::build_lights(scene);
        let scene_buffers = SceneBuffers::upload(&device, scene, &bvh, &wide, &light_set)?;
        // Model only what the scene needs: its BSDF and light kinds pick the kernels, and a
        // scene where nothing scatters needs no path beyond the first segment.
        let scene_features = FeatureSet::of(scene, &light_set);
        let features = scene_features.for_kernels(settings.kernels);
        let settings = setup::trim_depth(settings, &features, &scene.name);
        let settings = setup::default_light_paths(settings, &scene_features, &scene.name);
        let run_splats = settings.algorithm.traces_light_subpaths() && features.splats_possible();
        let plan = setup::plan_memory(&settings, splat_mode, &limits, PARAM_SLOTS)?;
        let state = setup::StateBuffers::new(&device, &settings, &plan);
        let params = setup::ParamsBuffer::new(&device, &limits, PARAM_SLOTS);
        let pipelines = setup::build_pipelines(
            ctx,
            splat_mode,
            features,
            &settings,
            &params,
            scene_buffers.parts,
            scene_buffers.traversal_stack,
        )?;
        let (pass_groups, full_groups) =
            setup::bind_groups(&device, &pipelines, &params, &scene_buffers, &state);
        let base_params = setup::base_params(&settings, scene, &scene_buffers, plan.light_paths);
        let compile_seconds = pipelines.compile_seconds
            + setup::warm_up(
                &device,
                &queue,
                &pipelines,
                &params,
                base_params,
                &pass_groups,
            )?;
        ctx.health.check()?;
        log::info!("shader compile and first dispatch: {compile_seconds:.2} s");
        let timer = ctx
            .has_timestamps
            .then(|| PassTimer::new(&device, &queue, PARAM_SLOTS * Pass::ALL.len() as u32));
        let setup = SetupReport {
            triangles: scene.triangles.len(),
            lights: light_set.lights.len(),
            bvh_nodes: wide.nodes.len(),
            bvh_depth: bvh.depth,
            bvh_build_seconds: bvh.build_seconds,
            bvh_sah_cost: bvh.sah_cost,
            shader_compile_seconds: compile_seconds,
            scene_bytes: scene_buffers.bytes,
            waves: plan.waves.len(),
            light_paths: plan.light_paths as u32,
            connections: base_params.connections,
            splat_mode: settings
                .algorithm
                .traces_light_subpaths()
                .then_some(splat_mode),
            features: features.label(),
        };
        Ok(Renderer {
            device,
            queue,
            health: ctx.health.clone(),
            max_dispatch: limits.max_compute_workgroups_per_dimension,
            run_splats,
            settings,
            pipelines,
            params_buffer: params.buffer,
            params_stride: params.stride,
            param_slots: PARAM_SLOTS,
            pass_groups,
            full_groups,
            accumulation: state.accumulation,
            splats: state.splats,
            splats_blue: state.splats_blue,
            strategy_means: state.strategy_means,
            counters: state.counters,
            counters_staging: state.counters_staging,
            counter_totals: Counters::default(),
            #[cfg(target_arch = "wasm32")]
            counters_mapping: None,
            waves: plan.waves,
            progress: None,
            base_params,
            samples: 0,
            timer,
            setup,
            scene_buffers,
            _state: state.rest,
        })
    }

    /// The parameters of `wave` (None: the whole image, for the resolve pass) of the
    /// iteration that brings the sample count to `sample_index`.
    pub(super) fn wave_params(&self, wave: Option<Wave>, sample_index: u32) -> FrameParams {
        let mut p = self.base_params;
        p.iteration = sample_index - 1;
        p.sample_index = sample_index;
        let w = wave.unwrap_or(Wave {
            pixel_offset: 0,
            pixels: self.settings.width * self.settings.height,
            light_offset: 0,
            lights: 0,
        });
        p.pixel_offset = w.pixel_offset;
        p.pixel_count = w.pixels;
        p.light_path_offset = w.light_offset;
        p.light_path_count = w.lights;
        p
    }

    /// The bind groups of the passes with the parameters of the first wave of the next
    /// iteration written to dynamic offset 0, so a test kernel can query the scene (trace
    /// rays, sample lights) with the renderer's own buffers.
    /// How the scene's big arrays are cut over bindings (binding_parts.rs).
    pub fn binding_parts(&self) -> BindingParts {
        self.scene_buffers.parts
    }

    pub fn scene_bindings(&self) -> Result<SceneBindings<'_>> {
        let (Some([scene_layout, state_layout]), Some([scene_group, state_group])) =
            (&self.pipelines.full, &self.full_groups)
        else {
            anyhow::bail!(
                "this adapter's max_storage_buffers_per_shader_stage cannot hold all the bindings that kernels outside the passes use"
            );
        };
        let p = self.wave_params(Some(self.waves[0]), self.samples + 1);
        self.queue
            .write_buffer(&self.params_buffer, 0, bytemuck::bytes_of(&p));
        Ok(SceneBindings {
            scene_layout,
            state_layout,
            scene_group,
            state_group,
            parts: self.scene_buffers.parts,
            traversal_stack: self.scene_buffers.traversal_stack,
        })
    }

    /// Starts the accumulation over with another seed: the next iteration is sample 1 of an
    /// image independent of everything rendered before.
    pub fn restart(&mut self, seed: u32) {
        self.samples = 0;
        self.settings.seed = seed;
        self.base_params.seed = seed;
        // A chunked iteration in progress is dropped, with the splats it has made so far.
        self.progress = None;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&self.accumulation, 0, None);
        encoder.clear_buffer(&self.splats, 0, None);
        encoder.clear_buffer(&self.splats_blue, 0, None);
        encoder.clear_buffer(&self.strategy_means, 0, None);
        self.queue.submit([encoder.finish()]);
    }

    /// Moves the camera (same image size) and restarts the accumulation with the same seed.
    pub fn set_camera(&mut self, camera: &crate::scene::Camera) {
        set_camera(
            &mut self.base_params,
            camera,
            self.settings.width,
            self.settings.height,
        );
        self.restart(self.settings.seed);
    }

    /// Switches the MIS heuristic (a parameter of the kernels, not a compile-time choice)
    /// and restarts the accumulation.
    pub fn set_mis(&mut self, mis: MisHeuristic) {
        self.settings.mis = mis;
        self.base_params.mis_heuristic = mis.gpu_code();
        self.restart(self.settings.seed);
    }

    /// Switches the sampler (a parameter of the kernels) and restarts the accumulation.
    pub fn set_sampler(&mut self, sampler: Sampler) {
        self.settings.sampler = sampler;
        self.base_params.sampler = sampler.gpu_code();
        self.restart(self.settings.seed);
    }

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Samples per pixel accumulated so far.
    pub fn samples(&self) -> u32 {
        self.samples
    }
}
