//! The progressive renderer: owns the scene on the GPU, the path-state buffers and the
//! pipelines, and records one iteration as a list of passes:
//!
//! 1. `trace_light_subpaths`  — light subpaths → light-vertex buffer            (LT, BPT)
//! 2. `trace_eye_subpaths`    — eye subpaths → eye-vertex buffer                (PT, BPT)
//! 3. `connect_eye_vertices`  — every (s,t) with t ≥ 2 at each eye vertex, MIS  (PT, BPT)
//! 4. `splat_light_vertices`  — t = 1: light vertices → camera → atomic splats  (LT, BPT)
//! 5. `sum_eye_contributions` — per-vertex contributions → this iteration's eye image
//! 6. `resolve_iteration`     — eye image + splats → running mean (once, whole image)
//!
//! When the vertex buffers for the whole image would exceed the adapter's storage binding
//! limit, passes 1–5 run in waves of pixels (and of light subpaths, in proportion).
//! Recording whole iterations is `iterations.rs`; chunks of one, `stepping.rs`.

use super::camera::set_camera;
use super::counters::COUNTER_SLOTS;
pub use super::counters::Counters;
use super::stepping::IterationProgress;
use super::strategies::StrategyImages;
use super::timing::PassTimer;
use super::waves::{Wave, plan_waves};
use super::{Algorithm, MisHeuristic};
use crate::gpu::GpuContext;
use crate::gpu::layout::{FrameParams, PathVertex};
use crate::gpu::pipeline_cache::DiskPipelineCache;
use crate::gpu::pipelines::{KernelConfig, PassPipelines, SCENE_BINDINGS, STATE_BINDINGS};
use crate::gpu::scene_buffers::SceneBuffers;
use crate::gpu::shaders::{Pass, SplatMode};
use crate::scene::Scene;
use crate::scene::bvh::Bvh;
use crate::scene::bvh_wide::WideBvh;
use crate::scene::features::{FeatureSet, KernelFeatures};
use crate::scene::lights::LightSet;
use anyhow::{Result, bail};
use std::mem::size_of;
use std::time::Instant;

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
    /// Light subpaths per iteration; None = one per pixel.
    pub light_paths: Option<u32>,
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
            light_paths: None,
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
}

pub struct Renderer {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) settings: RenderSettings,
    pub(super) pipelines: PassPipelines,
    pub(super) params_buffer: wgpu::Buffer,
    pub(super) params_stride: u64,
    pub(super) param_slots: u32,
    pub(super) scene_group: wgpu::BindGroup,
    pub(super) state_group: wgpu::BindGroup,
    pub(super) accumulation: wgpu::Buffer,
    splats: wgpu::Buffer,
    pub(super) strategy_means: wgpu::Buffer,
    pub(super) counters: wgpu::Buffer,
    pub(super) counters_staging: wgpu::Buffer,
    /// GPU counters summed over batches in 64 bits (the GPU's are 32-bit, cleared per batch).
    pub(super) counter_totals: Counters,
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
    _scene: SceneBuffers,
}

const PARAM_SLOTS: u32 = 64;

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

impl Renderer {
    pub fn new(ctx: &GpuContext, scene: &Scene, settings: RenderSettings) -> Result<Renderer> {
        if settings.width == 0 || settings.height == 0 {
            bail!("the image size must be at least 1×1");
        }
        if settings.max_depth == 0 {
            bail!("--max-depth must be at least 1");
        }
        if settings.light_paths == Some(0) && settings.algorithm.traces_light_subpaths() {
            bail!(
                "--light-paths must be at least 1 for --algo {}",
                settings.algorithm.name()
            );
        }
        let device = ctx.device.clone();
        let queue = ctx.queue.clone();
        let limits = device.limits();
        let needed = SCENE_BINDINGS + STATE_BINDINGS;
        if limits.max_storage_buffers_per_shader_stage < needed {
            bail!(
                "this adapter allows {} storage buffers per shader stage; the passes need {needed}",
                limits.max_storage_buffers_per_shader_stage
            );
        }
        let has_float_atomics = device
            .features()
            .contains(wgpu::Features::SHADER_FLOAT32_ATOMIC);
        let splat_mode = match settings.splat {
            None if has_float_atomics => SplatMode::Float,
            None => SplatMode::Fixed,
            Some(SplatMode::Float) if !has_float_atomics => bail!(
                "this adapter has no SHADER_FLOAT32_ATOMIC, so float splats are not available; use fixed-point splats"
            ),
            Some(mode) => mode,
        };

        let triangles: Vec<[glam::Vec3; 3]> = (0..scene.triangles.len())
            .map(|i| scene.triangle_positions(i))
            .collect();
        let bvh = Bvh::build(&triangles);
        log::info!(
            "BVH: {} triangles, {} nodes, depth {}, SAH cost {:.2}, built in {:.1} ms",
            triangles.len(),
            bvh.nodes.len(),
            bvh.depth,
            bvh.sah_cost,
            bvh.build_seconds * 1e3
        );
        let wide = WideBvh::from_binary(&bvh)
            .map_err(|e| anyhow::anyhow!("{}: the BVH cannot be uploaded: {e}", scene.name))?;
        log::info!(
            "wide BVH: {} nodes, {:.2} children per node, at most {} stack entries",
            wide.nodes.len(),
            wide.mean_children,
            wide.max_stack
        );
        let light_set = LightSet::build(scene);
        if light_set.lights.is_empty() {
            log::warn!(
                "{}: the scene has no light with positive power; the image will be black",
                scene.name
            );
        }
        let scene_buffers = SceneBuffers::upload(&device, scene, &bvh, &wide, &light_set)?;
        // Model only what the scene needs: its BSDF and light kinds pick the kernels, and a
        // scene where nothing scatters needs no path beyond the first segment.
        let features = FeatureSet::for_kernels(settings.kernels, scene, &light_set);
        let mut settings = settings;
        let needed = features.max_depth_needed(settings.max_depth);
        if needed < settings.max_depth {
            log::info!(
                "{}: nothing scatters light, so paths stop at depth {needed}",
                scene.name
            );
            settings.max_depth = needed;
        }
        let run_splats = settings.algorithm.traces_light_subpaths() && features.splats_possible();

        let pixels = settings.width as u64 * settings.height as u64;
        let binding_limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        // The compensated mean's blocks (two RGBA f32 per pixel) are the largest binding.
        let accumulation_bytes = pixels * 32;
        if accumulation_bytes > binding_limit || pixels > u32::MAX as u64 {
            bail!(
                "a {}×{} image needs {} MiB of accumulation, over this adapter's storage binding limit of {} MiB",
                settings.width,
                settings.height,
                accumulation_bytes >> 20,
                binding_limit >> 20
            );
        }
        let light_paths = if settings.algorithm.traces_light_subpaths() {
            settings.light_paths.map_or(pixels, u64::from)
        } else {
            0
        };
        let vertex_bytes = settings.max_depth as u64 * size_of::<PathVertex>() as u64;
        let Some(waves) = plan_waves(pixels, light_paths, vertex_bytes, binding_limit) else {
            bail!(
                "--max-depth {} does not fit one subpath in a storage binding",
                settings.max_depth
            );
        };
        if waves.len() as u32 >= PARAM_SLOTS {
            bail!(
                "the image needs {} waves; at most {} are supported",
                waves.len(),
                PARAM_SLOTS - 1
            );
        }
        let wave_pixels = waves.iter().map(|w| w.pixels as u64).max().unwrap_or(0);
        let wave_lights = waves.iter().map(|w| w.lights as u64).max().unwrap_or(0);
        let splat_regions = 1 + 2 * settings.strategies.techniques().len() as u64;
        let splat_bytes = splat_regions * pixels * splat_mode.entry_bytes();
        let strategy_bytes = (splat_regions - 1) * pixels * 16;
        if splat_bytes.max(strategy_bytes) > binding_limit {
            bail!(
                "--strategies at {}×{} needs {} MiB of splat buffer, over this adapter's storage binding limit of {} MiB; render the strategy images smaller",
                settings.width,
                settings.height,
                splat_bytes >> 20,
                binding_limit >> 20
            );
        }

        let storage = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                // At least one PathVertex: bindings are checked against the struct size.
                size: size.max(size_of::<PathVertex>() as u64),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let depth = settings.max_depth as u64;
        // Buffers only for the subpaths the algorithm traces (LT has no eye subpaths).
        let eye_pixels = if settings.algorithm.traces_eye_subpaths() {
            wave_pixels
        } else {
            0
        };
        let eye_vertices = storage("eye_vertices", eye_pixels * vertex_bytes);
        let eye_path_lengths = storage("eye_path_lengths", eye_pixels * 4);
        let contributions = storage("contributions", eye_pixels * depth * 16);
        let accumulation = storage("accumulation", pixels * 16);
        let accumulation_blocks = storage("accumulation_blocks", accumulation_bytes);
        let counters = storage("counters", COUNTER_SLOTS * 4);
        let light_vertices = storage("light_vertices", wave_lights * vertex_bytes);
        let light_path_lengths = storage("light_path_lengths", wave_lights * 4);
        let eye_image = storage("eye_image", pixels * 16);
        let splats = storage("splats", splat_bytes);
        let strategy_means = storage("strategy_means", strategy_bytes);
        let counters_staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counters staging"),
            size: COUNTER_SLOTS * 4,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let params_size = size_of::<FrameParams>() as u64;
        let params_stride =
            params_size.next_multiple_of(limits.min_uniform_buffer_offset_alignment as u64);
        let params_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame params"),
            size: params_stride * PARAM_SLOTS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let disk_cache = DiskPipelineCache::open(ctx);
        let config = KernelConfig {
            splat: splat_mode,
            features,
            strategies: settings.strategies != StrategyImages::Off,
        };
        let pipelines = PassPipelines::new(
            &device,
            params_size,
            &config,
            disk_cache.as_ref().map(|c| &c.cache),
        );
        if let Some(c) = &disk_cache {
            c.save();
        }
        log::info!("kernels for {}", features.label());
        let scene_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &pipelines.scene_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &params_buffer,
                        offset: 0,
                        size: wgpu::BufferSize::new(params_size),
                    }),
                },
                entry(1, &scene_buffers.bvh_nodes),
                entry(2, &scene_buffers.tri_geometry),
                entry(3, &scene_buffers.tri_normals),
                entry(4, &scene_buffers.materials),
                entry(5, &scene_buffers.lights),
                entry(6, &scene_buffers.light_cdf),
                entry(7, &scene_buffers.texture_data),
                entry(8, &scene_buffers.tri_attributes),
                entry(9, &scene_buffers.environment),
            ],
        });
        let state_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("path state"),
            layout: &pipelines.state_layout,
            entries: &[
                entry(0, &eye_vertices),
                entry(1, &eye_path_lengths),
                entry(2, &contributions),
                entry(3, &accumulation),
                entry(4, &counters),
                entry(5, &light_vertices),
                entry(6, &light_path_lengths),
                entry(7, &eye_image),
                entry(8, &splats),
                entry(9, &strategy_means),
                entry(10, &accumulation_blocks),
            ],
        });

        let mut base_params: FrameParams = bytemuck::Zeroable::zeroed();
        set_camera(
            &mut base_params,
            &scene.camera,
            settings.width,
            settings.height,
        );
        base_params.width = settings.width;
        base_params.height = settings.height;
        base_params.seed = settings.seed;
        base_params.max_depth = settings.max_depth;
        base_params.light_count = scene_buffers.light_count;
        base_params.background_light = scene_buffers.background_light.unwrap_or(u32::MAX);
        base_params.rr_depth = settings.rr_depth;
        base_params.light_paths = light_paths as u32;
        base_params.algorithm = settings.algorithm.gpu_code();
        base_params.mis_heuristic = settings.mis.gpu_code();
        let recorded = settings.strategies.techniques();
        base_params.strategies = recorded.len() as u32;
        base_params.strategy_first = recorded.first().map_or(0, |t| t.index());

        // Drivers such as lavapipe compile a pipeline at its first dispatch, not at its
        // creation: one empty dispatch of every pass moves that cost here, into the compile
        // time, and out of the first iteration's.
        let warm_up = Instant::now();
        {
            let mut p = base_params;
            (p.width, p.height, p.max_depth) = (0, 0, 1);
            (p.pixel_count, p.light_path_count) = (0, 0);
            queue.write_buffer(&params_buffer, 0, bytemuck::bytes_of(&p));
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut cpass = encoder.begin_compute_pass(&Default::default());
                for pass in Pass::ALL {
                    cpass.set_pipeline(pipelines.get(pass));
                    cpass.set_bind_group(0, &scene_group, &[0]);
                    cpass.set_bind_group(1, &state_group, &[]);
                    cpass.dispatch_workgroups(1, 1, 1);
                }
            }
            queue.submit([encoder.finish()]);
            device.poll(wgpu::PollType::wait_indefinitely())?;
        }
        let compile_seconds = pipelines.compile_seconds + warm_up.elapsed().as_secs_f64();
        log::info!("shader compile and first dispatch: {compile_seconds:.2} s");

        let timer = ctx
            .has_timestamps
            .then(|| PassTimer::new(&device, &queue, PARAM_SLOTS * Pass::ALL.len() as u32));
        let setup = SetupReport {
            triangles: triangles.len(),
            lights: light_set.lights.len(),
            bvh_nodes: wide.nodes.len(),
            bvh_depth: bvh.depth,
            bvh_build_seconds: bvh.build_seconds,
            bvh_sah_cost: bvh.sah_cost,
            shader_compile_seconds: compile_seconds,
            scene_bytes: scene_buffers.bytes,
            waves: waves.len(),
            light_paths: light_paths as u32,
            splat_mode: settings
                .algorithm
                .traces_light_subpaths()
                .then_some(splat_mode),
            features: features.label(),
        };
        Ok(Renderer {
            device,
            queue,
            max_dispatch: limits.max_compute_workgroups_per_dimension,
            run_splats,
            settings,
            pipelines,
            params_buffer,
            params_stride,
            param_slots: PARAM_SLOTS,
            scene_group,
            state_group,
            accumulation,
            splats,
            strategy_means,
            counters,
            counters_staging,
            counter_totals: Counters::default(),
            waves,
            progress: None,
            base_params,
            samples: 0,
            timer,
            setup,
            _scene: scene_buffers,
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
    pub fn scene_bindings(&self) -> SceneBindings<'_> {
        let p = self.wave_params(Some(self.waves[0]), self.samples + 1);
        self.queue
            .write_buffer(&self.params_buffer, 0, bytemuck::bytes_of(&p));
        SceneBindings {
            scene_layout: &self.pipelines.scene_layout,
            state_layout: &self.pipelines.state_layout,
            scene_group: &self.scene_group,
            state_group: &self.state_group,
        }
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

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Samples per pixel accumulated so far.
    pub fn samples(&self) -> u32 {
        self.samples
    }
}
