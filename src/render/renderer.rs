//! The progressive renderer: owns the scene on the GPU, the path-state buffers and the
//! pipelines, and records one iteration as a list of passes:
//!
//! 1. `trace_eye_subpaths`   — eye subpaths → eye-vertex buffer
//! 2. `connect_eye_vertices` — every strategy ending at each eye vertex, MIS-weighted
//! 3. `accumulate_iteration` — this iteration's samples → running mean
//!
//! When the eye-vertex buffer for the whole image would exceed the adapter's storage binding
//! limit, the image is processed in waves of pixels, each running all three passes.

use super::Algorithm;
use super::camera::set_camera;
use super::timing::PassTimer;
use crate::gpu::GpuContext;
use crate::gpu::layout::{EyeVertex, FrameParams};
use crate::gpu::pipelines::{PassPipelines, dispatch_size};
use crate::gpu::readback::read_buffer;
use crate::gpu::scene_buffers::SceneBuffers;
use crate::gpu::shaders::Pass;
use crate::scene::Scene;
use crate::scene::bvh::Bvh;
use crate::scene::lights::LightSet;
use anyhow::{Result, bail};
use std::mem::size_of;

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
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            max_depth: 8,
            seed: 0,
            rr_depth: 5,
            algorithm: Algorithm::Pt,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Samples that came out NaN or infinite and were discarded.
    pub non_finite: u64,
    /// Rays traced (closest-hit and shadow).
    pub rays: u64,
}

/// Facts about the setup, for logs and stats.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SetupReport {
    pub triangles: usize,
    pub lights: usize,
    pub bvh_nodes: usize,
    pub bvh_depth: u32,
    pub bvh_build_seconds: f64,
    pub bvh_sah_cost: f64,
    pub shader_compile_seconds: f64,
    pub scene_bytes: u64,
    pub waves: usize,
}

/// See [`Renderer::scene_bindings`]. Group 0 takes dynamic offset 0.
pub struct SceneBindings<'a> {
    pub scene_layout: &'a wgpu::BindGroupLayout,
    pub state_layout: &'a wgpu::BindGroupLayout,
    pub scene_group: &'a wgpu::BindGroup,
    pub state_group: &'a wgpu::BindGroup,
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    settings: RenderSettings,
    pipelines: PassPipelines,
    params_buffer: wgpu::Buffer,
    params_stride: u64,
    param_slots: u32,
    scene_group: wgpu::BindGroup,
    state_group: wgpu::BindGroup,
    accumulation: wgpu::Buffer,
    counters: wgpu::Buffer,
    counters_staging: wgpu::Buffer,
    /// GPU counters summed over batches in 64 bits (the GPU's are 32-bit, cleared per batch).
    counter_totals: Counters,
    /// (first pixel, pixel count) of each wave.
    waves: Vec<(u32, u32)>,
    base_params: FrameParams,
    samples: u32,
    timer: Option<PassTimer>,
    max_dispatch: u32,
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
        let device = ctx.device.clone();
        let queue = ctx.queue.clone();
        let limits = device.limits();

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
        let light_set = LightSet::build(scene);
        if light_set.lights.is_empty() {
            log::warn!(
                "{}: the scene has no light with positive power; the image will be black",
                scene.name
            );
        }
        let scene_buffers = SceneBuffers::upload(&device, scene, &bvh, &light_set)?;

        let pixels = settings.width as u64 * settings.height as u64;
        let binding_limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let accumulation_bytes = pixels * 16;
        if accumulation_bytes > binding_limit || pixels > u32::MAX as u64 {
            bail!(
                "a {}×{} image needs {} MiB of accumulation, over this adapter's storage binding limit of {} MiB",
                settings.width,
                settings.height,
                accumulation_bytes >> 20,
                binding_limit >> 20
            );
        }
        let vertex_bytes = settings.max_depth as u64 * size_of::<EyeVertex>() as u64;
        let wave_pixels = ((binding_limit / vertex_bytes) / 64 * 64).min(pixels);
        if wave_pixels == 0 {
            bail!(
                "--max-depth {} does not fit one eye path in a storage binding",
                settings.max_depth
            );
        }
        let waves: Vec<(u32, u32)> = (0..pixels)
            .step_by(wave_pixels as usize)
            .map(|start| (start as u32, (pixels - start).min(wave_pixels) as u32))
            .collect();
        if waves.len() as u32 > PARAM_SLOTS {
            bail!(
                "the image needs {} waves; at most {PARAM_SLOTS} are supported",
                waves.len()
            );
        }

        let storage = |label: &str, size: u64, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE | extra,
                mapped_at_creation: false,
            })
        };
        let copy = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let eye_vertices = storage(
            "eye_vertices",
            wave_pixels * vertex_bytes,
            wgpu::BufferUsages::COPY_SRC,
        );
        let eye_path_lengths = storage(
            "eye_path_lengths",
            wave_pixels * 4,
            wgpu::BufferUsages::COPY_SRC,
        );
        let contributions = storage(
            "contributions",
            wave_pixels * settings.max_depth as u64 * 16,
            wgpu::BufferUsages::COPY_SRC,
        );
        let accumulation = storage("accumulation", accumulation_bytes, copy);
        let counters = storage("counters", 16, copy);
        let counters_staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counters staging"),
            size: 16,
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

        let pipelines = PassPipelines::new(&device, params_size);
        log::info!("shader compile: {:.2} s", pipelines.compile_seconds);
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

        let timer = ctx
            .has_timestamps
            .then(|| PassTimer::new(&device, &queue, PARAM_SLOTS * Pass::ALL.len() as u32));
        let setup = SetupReport {
            triangles: triangles.len(),
            lights: light_set.lights.len(),
            bvh_nodes: bvh.nodes.len(),
            bvh_depth: bvh.depth,
            bvh_build_seconds: bvh.build_seconds,
            bvh_sah_cost: bvh.sah_cost,
            shader_compile_seconds: pipelines.compile_seconds,
            scene_bytes: scene_buffers.bytes,
            waves: waves.len(),
        };
        Ok(Renderer {
            device,
            queue,
            max_dispatch: limits.max_compute_workgroups_per_dimension,
            settings,
            pipelines,
            params_buffer,
            params_stride,
            param_slots: PARAM_SLOTS,
            scene_group,
            state_group,
            accumulation,
            counters,
            counters_staging,
            counter_totals: Counters::default(),
            waves,
            base_params,
            samples: 0,
            timer,
            setup,
            _scene: scene_buffers,
        })
    }

    /// The bind groups of the passes with the parameters of the first wave of the next
    /// iteration written to dynamic offset 0, so a test kernel can query the scene (trace
    /// rays, sample lights) with the renderer's own buffers.
    pub fn scene_bindings(&self) -> SceneBindings<'_> {
        let mut p = self.base_params;
        p.iteration = self.samples;
        p.sample_index = self.samples + 1;
        p.pixel_offset = self.waves[0].0;
        p.pixel_count = self.waves[0].1;
        self.queue
            .write_buffer(&self.params_buffer, 0, bytemuck::bytes_of(&p));
        SceneBindings {
            scene_layout: &self.pipelines.scene_layout,
            state_layout: &self.pipelines.state_layout,
            scene_group: &self.scene_group,
            state_group: &self.state_group,
        }
    }

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Samples per pixel accumulated so far.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The most iterations one `render` call can record in one submission.
    pub fn max_iterations_per_submit(&self) -> u32 {
        (self.param_slots / self.waves.len() as u32).max(1)
    }

    /// Records and runs `iterations` progressive iterations in one submission, and waits for
    /// them to finish.
    pub fn render(&mut self, iterations: u32) -> Result<()> {
        let iterations = iterations.clamp(1, self.max_iterations_per_submit());
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("iterations"),
            });
        let mut slot = 0u32;
        for _ in 0..iterations {
            self.samples += 1;
            for wave in 0..self.waves.len() {
                let (offset, count) = self.waves[wave];
                let mut p = self.base_params;
                p.iteration = self.samples - 1;
                p.sample_index = self.samples;
                p.pixel_offset = offset;
                p.pixel_count = count;
                let dynamic_offset = slot as u64 * self.params_stride;
                self.queue.write_buffer(
                    &self.params_buffer,
                    dynamic_offset,
                    bytemuck::bytes_of(&p),
                );
                self.encode_wave(&mut encoder, dynamic_offset as u32, count);
                slot += 1;
            }
        }
        if let Some(timer) = &self.timer {
            timer.resolve(&mut encoder);
        }
        encoder.copy_buffer_to_buffer(&self.counters, 0, &self.counters_staging, 0, 16);
        encoder.clear_buffer(&self.counters, 0, None);
        self.queue.submit([encoder.finish()]);
        self.device.poll(wgpu::PollType::wait_indefinitely())?;
        if let Some(timer) = &mut self.timer {
            timer.collect(&self.device)?;
        }
        let slice = self.counters_staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        self.device.poll(wgpu::PollType::wait_indefinitely())?;
        {
            let data = slice.get_mapped_range()?;
            let c: &[u32] = bytemuck::cast_slice(&data);
            self.counter_totals.non_finite += c[0] as u64;
            self.counter_totals.rays += c[1] as u64;
        }
        self.counters_staging.unmap();
        Ok(())
    }

    /// The three passes of one wave.
    fn encode_wave(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        dynamic_offset: u32,
        pixels: u32,
    ) {
        let depth = self.settings.max_depth;
        for pass in Pass::ALL {
            let threads = match pass {
                Pass::ConnectEyeVertices => pixels * depth,
                _ => pixels,
            };
            let (x, y) = dispatch_size(threads, self.max_dispatch);
            let timestamp_writes = self.timer.as_mut().and_then(|t| t.writes(pass));
            let mut cpass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(pass.entry_point()),
                timestamp_writes,
            });
            cpass.set_pipeline(self.pipelines.get(pass));
            cpass.set_bind_group(0, &self.scene_group, &[dynamic_offset]);
            cpass.set_bind_group(1, &self.state_group, &[]);
            cpass.dispatch_workgroups(x, y, 1);
        }
    }

    /// The running mean, RGBA per pixel (A = 1), top row first.
    pub fn read_image(&self) -> Result<Vec<[f32; 4]>> {
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        let bytes = read_buffer(&self.device, &self.queue, &self.accumulation, pixels * 16)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// Counters summed over everything rendered so far.
    pub fn counters(&self) -> Counters {
        self.counter_totals
    }

    /// Mean GPU milliseconds per iteration of each pass (summed over waves), when the adapter
    /// has timestamp queries.
    pub fn pass_times_ms(&self) -> Vec<(&'static str, f64)> {
        let Some(timer) = &self.timer else {
            return Vec::new();
        };
        let iterations = self.samples.max(1) as f64;
        timer
            .totals_ns
            .iter()
            .map(|&(pass, ns, _)| (pass.entry_point(), ns * 1e-6 / iterations))
            .collect()
    }
}
