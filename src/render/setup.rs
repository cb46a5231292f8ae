//! The steps of [`Renderer::new`](super::renderer::Renderer::new), in the order it takes them:
//! check the settings and the adapter, pick the splat mode, build the BVH and the lights, plan
//! the path-state memory (waves), create the buffers, the pipelines and the bind groups, fill
//! the constant frame parameters, and warm the pipelines up.

use std::mem::size_of;
use web_time::Instant;

use anyhow::{Result, bail};

use super::camera::set_camera;
use super::counters::COUNTER_SLOTS;
use super::renderer::RenderSettings;
use super::strategies::StrategyImages;
use super::waves::{Wave, plan_waves};
use crate::gpu::GpuContext;
use crate::gpu::binding_parts::{BindingParts, SplitArray};
use crate::gpu::layout::{FrameParams, PathVertex};
use crate::gpu::pipeline_cache::DiskPipelineCache;
use crate::gpu::pipelines::{KernelConfig, PassPipelines, buffer_entry};
use crate::gpu::scene_buffers::SceneBuffers;
use crate::gpu::shaders::{Pass, SplatMode};
use crate::scene::Scene;
use crate::scene::bvh::Bvh;
use crate::scene::bvh_wide::WideBvh;
use crate::scene::features::FeatureSet;
use crate::scene::lights::LightSet;

/// The deepest path a subpath's length can describe (common.wgsl PATH_LENGTH_SHIFT: 16 bits).
pub const MAX_DEPTH: u32 = u16::MAX as u32;

pub(super) fn check_settings(settings: &RenderSettings) -> Result<()> {
    if settings.width == 0 || settings.height == 0 {
        bail!("the image size must be at least 1×1");
    }
    if settings.max_depth == 0 {
        bail!("--max-depth must be at least 1");
    }
    // A subpath's length shares slot 0's flags word (common.wgsl PATH_LENGTH_SHIFT).
    if settings.max_depth > MAX_DEPTH {
        bail!(
            "--max-depth {} is over the most the path state can hold, {MAX_DEPTH}",
            settings.max_depth
        );
    }
    if settings.light_paths == Some(0) && settings.algorithm.traces_light_subpaths() {
        bail!(
            "--light-paths must be at least 1 for --algo {}",
            settings.algorithm.name()
        );
    }
    Ok(())
}

/// Float splats where the adapter has float atomics, fixed point elsewhere, or the request.
pub(super) fn splat_mode(device: &wgpu::Device, requested: Option<SplatMode>) -> Result<SplatMode> {
    let has_float_atomics = device
        .features()
        .contains(wgpu::Features::SHADER_FLOAT32_ATOMIC);
    Ok(match requested {
        None if has_float_atomics => SplatMode::Float,
        None => SplatMode::Fixed,
        Some(SplatMode::Float) if !has_float_atomics => bail!(
            "this adapter has no SHADER_FLOAT32_ATOMIC, so float splats are not available; use fixed-point splats"
        ),
        Some(mode) => mode,
    })
}

/// The binary BVH over the scene's triangles (its triangle order is the upload order).
pub(super) fn build_bvh(scene: &Scene) -> Bvh {
    Bvh::build(&scene.triangle_list())
}

/// The wide BVH the GPU traverses, collapsed from `bvh` (whose triangles it reorders so that
/// each wide node's leaves are adjacent).
pub(super) fn wide_bvh(scene: &Scene, bvh: &mut Bvh) -> Result<WideBvh> {
    log::info!(
        "BVH: {} triangles, {} nodes, depth {}, SAH cost {:.2}, built in {:.1} ms",
        bvh.triangle_order.len(),
        bvh.nodes.len(),
        bvh.depth,
        bvh.sah_cost,
        bvh.build_seconds * 1e3
    );
    if bvh.triangle_order.len() != scene.triangles.len() {
        bail!(
            "{}: the BVH holds {} triangles, the scene {}",
            scene.name,
            bvh.triangle_order.len(),
            scene.triangles.len()
        );
    }
    let wide = WideBvh::from_binary(bvh)
        .map_err(|e| anyhow::anyhow!("{}: the BVH cannot be uploaded: {e}", scene.name))?;
    log::info!(
        "wide BVH: {} nodes, {:.2} children per node, at most {} stack entries (the kernels get {})",
        wide.nodes.len(),
        wide.mean_children,
        wide.max_stack,
        wide.traversal_stack()
    );
    Ok(wide)
}

pub(super) fn build_lights(scene: &Scene) -> LightSet {
    let light_set = LightSet::build(scene);
    if light_set.lights.is_empty() {
        log::warn!(
            "{}: the scene has no light with positive power; the image will be black",
            scene.name
        );
    }
    light_set
}

/// BPT's light subpaths per iteration when the settings leave them open: a quarter of the
/// pixels, unless a delta light (point, spot or directional) can make caustics (the scene has
/// a delta vertex too), then one per pixel. Fewer light subpaths make a BPT sample cheaper
/// (the light and splat passes scale with them) and give the t = 1 techniques fewer samples.
/// That pays where eye subpaths can sample the paths too: at equal time (60 s, 256²)
/// cornell_spheres (area light, mirror and glass) had relMSE 0.00503/0.00497 with one per
/// pixel and 0.00451/0.00388 with a quarter, and cornell_point_glass with its mirror and glass
/// made diffuse (a point light, nothing specular) 0.00549/0.00544 against 0.00484/0.00474
/// (two seeds compared after 30 s each, two rounds). No eye subpath hits a delta light, so
/// light tracing is the only technique for the caustics it makes through a delta vertex:
/// cornell_point_glass itself had 0.00194/0.00187 against 0.00215/0.00226 (40 s).
pub(super) fn default_light_paths(
    mut settings: RenderSettings,
    features: &FeatureSet,
    scene: &str,
) -> RenderSettings {
    if settings.algorithm == super::Algorithm::Bpt && settings.light_paths.is_none() {
        let pixels = settings.width as u64 * settings.height as u64;
        let caustics = features.has_delta_light_caustics();
        let n = if caustics {
            pixels
        } else {
            pixels.div_ceil(BPT_PIXELS_PER_LIGHT_PATH)
        };
        // An image too large for u32 pixels fails in plan_memory, which names it.
        let n = n.min(u32::MAX as u64) as u32;
        log::info!(
            "{scene}: {n} light subpaths per iteration{}",
            if caustics {
                " (one per pixel: a delta light shines through a delta vertex, whose caustics only light tracing samples)"
            } else {
                ""
            }
        );
        settings.light_paths = Some(n);
    }
    settings
}

/// Pixels per light subpath of BPT by default, where eye subpaths can sample every path.
pub const BPT_PIXELS_PER_LIGHT_PATH: u64 = 4;

/// A scene where nothing scatters needs no path beyond the first segment.
pub(super) fn trim_depth(
    mut settings: RenderSettings,
    features: &FeatureSet,
    scene: &str,
) -> RenderSettings {
    let needed = features.max_depth_needed(settings.max_depth);
    if needed < settings.max_depth {
        log::info!("{scene}: nothing scatters light, so paths stop at depth {needed}");
        settings.max_depth = needed;
    }
    settings
}

/// What the image and the algorithm need of the path-state memory, in waves that each fit
/// one storage binding.
#[derive(Debug)]
pub(super) struct MemoryPlan {
    pub pixels: u64,
    pub light_paths: u64,
    pub waves: Vec<Wave>,
    pub vertex_bytes: u64,
    pub accumulation_bytes: u64,
    pub wave_pixels: u64,
    pub wave_lights: u64,
    /// The splat bindings 6 and 10 (splat_fixed.wgsl splits its pairs over both).
    pub splat_bytes: [u64; 2],
    pub strategy_bytes: u64,
}

pub(super) fn plan_memory(
    settings: &RenderSettings,
    splat_mode: SplatMode,
    limits: &wgpu::Limits,
    param_slots: u32,
) -> Result<MemoryPlan> {
    let pixels = settings.width as u64 * settings.height as u64;
    let binding_limit = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    // The per-pixel bindings hold at most one RGBA f32 per pixel (the compensated mean's
    // blocks are split in two for that, bindings.wgsl).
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
    let light_paths = if settings.algorithm.traces_light_subpaths() {
        settings.light_paths.map_or(pixels, u64::from)
    } else {
        0
    };
    let vertex_bytes = settings.max_depth as u64 * size_of::<PathVertex>() as u64;
    let stores_eye_vertices = settings.algorithm.connects_subpaths();
    let Some(waves) = plan_waves(
        pixels,
        light_paths,
        vertex_bytes,
        binding_limit,
        stores_eye_vertices,
    ) else {
        bail!(
            "--max-depth {} does not fit one subpath in a storage binding",
            settings.max_depth
        );
    };
    if waves.len() as u32 >= param_slots {
        bail!(
            "the image needs {} waves; at most {} are supported",
            waves.len(),
            param_slots - 1
        );
    }
    let wave_pixels = waves.iter().map(|w| w.pixels as u64).max().unwrap_or(0);
    let wave_lights = waves.iter().map(|w| w.lights as u64).max().unwrap_or(0);
    let splat_regions = 1 + 2 * settings.strategies.techniques().len() as u64;
    let splat_bytes = splat_mode
        .binding_entry_bytes()
        .map(|b| splat_regions * pixels * b);
    let strategy_bytes = (splat_regions - 1) * pixels * 16;
    if splat_bytes[0].max(strategy_bytes) > binding_limit {
        // The largest image of the same aspect ratio whose splat buffer fits.
        let per_pixel =
            (splat_regions * splat_mode.binding_entry_bytes()[0]).max((splat_regions - 1) * 16);
        let fit = (binding_limit / per_pixel) as f64;
        let aspect = settings.width as f64 / settings.height as f64;
        let h = (fit / aspect).sqrt().floor();
        let w = (h * aspect).floor();
        let what = if settings.strategies.techniques().is_empty() {
            "the image".to_string()
        } else {
            "--strategies".to_string()
        };
        bail!(
            "{what} at {}×{} needs {} MiB of splat buffer, over this adapter's storage binding limit of {} MiB; at this aspect ratio {w}×{h} fits",
            settings.width,
            settings.height,
            splat_bytes[0].max(strategy_bytes) >> 20,
            binding_limit >> 20
        );
    }
    Ok(MemoryPlan {
        pixels,
        light_paths,
        waves,
        vertex_bytes,
        accumulation_bytes,
        wave_pixels,
        wave_lights,
        splat_bytes,
        strategy_bytes,
    })
}

/// The path-state buffers (bind group 1), in binding order, and the counters' staging copy.
pub(super) struct StateBuffers {
    pub accumulation: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    pub splats: wgpu::Buffer,
    /// Binding 12: fixed-point splats' B pairs (a dummy with float splats).
    pub splats_blue: wgpu::Buffer,
    pub strategy_means: wgpu::Buffer,
    pub counters_staging: wgpu::Buffer,
    /// Bindings 0, 1, 2, 5, 6, 7, 10: used by the passes only.
    pub rest: Vec<wgpu::Buffer>,
}

impl StateBuffers {
    pub fn new(
        device: &wgpu::Device,
        settings: &RenderSettings,
        plan: &MemoryPlan,
    ) -> StateBuffers {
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
        // Buffers only for the subpaths the algorithm stores: BPT's eye subpaths (PT evaluates
        // its own as it traces them, LT has none) and the light subpaths of LT and BPT.
        let eye_pixels = if settings.algorithm.connects_subpaths() {
            plan.wave_pixels
        } else {
            0
        };
        let pixels = plan.pixels;
        StateBuffers {
            accumulation: storage("accumulation", pixels * 16),
            counters: storage("counters", COUNTER_SLOTS * 4),
            splats: storage("splats", plan.splat_bytes[0]),
            splats_blue: storage("splats_blue", plan.splat_bytes[1]),
            strategy_means: storage("strategy_means", plan.strategy_bytes),
            counters_staging: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("counters staging"),
                size: COUNTER_SLOTS * 4,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            rest: vec![
                storage("eye_vertices", eye_pixels * plan.vertex_bytes),
                storage("contributions", eye_pixels * depth * 16),
                storage("light_vertices", plan.wave_lights * plan.vertex_bytes),
                storage("eye_image", pixels * 16),
                storage("accumulation_blocks", plan.accumulation_bytes),
                storage("accumulation_residuals", pixels * 8),
            ],
        }
    }
}

/// The frame-parameter buffer (read-only storage, bindings.wgsl says why): one slot per wave
/// (dynamic offsets).
pub(super) struct ParamsBuffer {
    pub buffer: wgpu::Buffer,
    pub size: u64,
    pub stride: u64,
}

impl ParamsBuffer {
    pub fn new(device: &wgpu::Device, limits: &wgpu::Limits, slots: u32) -> ParamsBuffer {
        let size = size_of::<FrameParams>() as u64;
        let stride = size.next_multiple_of(limits.min_storage_buffer_offset_alignment as u64);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame params"),
            size: stride * slots as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ParamsBuffer {
            buffer,
            size,
            stride,
        }
    }
}

/// The passes' pipelines for the scene's features, through the on-disk pipeline cache.
pub(super) fn build_pipelines(
    ctx: &GpuContext,
    splat: SplatMode,
    features: FeatureSet,
    settings: &RenderSettings,
    params: &ParamsBuffer,
    parts: BindingParts,
    traversal_stack: u32,
) -> Result<PassPipelines> {
    let disk_cache = DiskPipelineCache::open(ctx);
    let config = KernelConfig {
        splat,
        features,
        strategies: settings.strategies != StrategyImages::Off,
        parts,
        traversal_stack,
    };
    let pipelines = PassPipelines::new(
        &ctx.device,
        params.size,
        &config,
        disk_cache.as_ref().map(|c| &c.cache),
    )?;
    if let Some(c) = &disk_cache {
        c.save();
    }
    log::info!("kernels for {}", features.label());
    Ok(pipelines)
}

/// The bind groups of groups 0 and 1 for each pass (in `Pass::ALL` order, over its own
/// layout), and over all bindings where the full layouts exist (`PassPipelines::full`).
pub(super) fn bind_groups(
    device: &wgpu::Device,
    pipelines: &PassPipelines,
    params: &ParamsBuffer,
    scene: &SceneBuffers,
    state: &StateBuffers,
) -> (Vec<[wgpu::BindGroup; 2]>, Option<[wgpu::BindGroup; 2]>) {
    let scene_entries = scene_entries(params, scene);
    let state_entries = state_entries(state);
    let group = |label: &str,
                 layout: &wgpu::BindGroupLayout,
                 entries: &[wgpu::BindGroupEntry],
                 used: Option<&[u32]>| {
        let entries: Vec<wgpu::BindGroupEntry> = entries
            .iter()
            .filter(|e| used.is_none_or(|u| u.contains(&e.binding)))
            .cloned()
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &entries,
        })
    };
    let passes = Pass::ALL
        .map(|pass| {
            let p = pipelines.pass(pass);
            [
                group(
                    "scene",
                    &p.scene_layout,
                    &scene_entries,
                    Some(&p.bindings.scene),
                ),
                group(
                    "path state",
                    &p.state_layout,
                    &state_entries,
                    Some(&p.bindings.state),
                ),
            ]
        })
        .into_iter()
        .collect();
    let full = pipelines.full.as_ref().map(|[scene_layout, state_layout]| {
        [
            group("scene", scene_layout, &scene_entries, None),
            group("path state", state_layout, &state_entries, None),
        ]
    });
    (passes, full)
}

fn scene_entries<'a>(
    params: &'a ParamsBuffer,
    scene: &'a SceneBuffers,
) -> Vec<wgpu::BindGroupEntry<'a>> {
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &params.buffer,
                offset: 0,
                size: wgpu::BufferSize::new(params.size),
            }),
        },
        buffer_entry(4, &scene.tables),
    ];
    for (array, buffers) in SplitArray::ALL.into_iter().zip(&scene.split) {
        for (part, buffer) in buffers.iter().enumerate() {
            entries.push(buffer_entry(
                scene.parts.binding(array, part as u32),
                buffer,
            ));
        }
    }
    entries
}

fn state_entries(s: &StateBuffers) -> Vec<wgpu::BindGroupEntry<'_>> {
    let [
        eye_vertices,
        contributions,
        light_vertices,
        eye_image,
        blocks,
        residuals,
    ] = [0, 1, 2, 3, 4, 5].map(|i| &s.rest[i]);
    vec![
        buffer_entry(0, eye_vertices),
        buffer_entry(1, contributions),
        buffer_entry(2, &s.accumulation),
        buffer_entry(3, &s.counters),
        buffer_entry(4, light_vertices),
        buffer_entry(5, eye_image),
        buffer_entry(6, &s.splats),
        buffer_entry(7, &s.strategy_means),
        buffer_entry(8, blocks),
        buffer_entry(9, residuals),
        buffer_entry(10, &s.splats_blue),
    ]
}

/// The frame parameters every wave shares: camera, image, depth, lights, algorithm.
pub(super) fn base_params(
    settings: &RenderSettings,
    scene: &Scene,
    buffers: &SceneBuffers,
    light_paths: u64,
) -> FrameParams {
    let mut p: FrameParams = bytemuck::Zeroable::zeroed();
    set_camera(&mut p, &scene.camera, settings.width, settings.height);
    p.width = settings.width;
    p.height = settings.height;
    p.seed = settings.seed;
    p.max_depth = settings.max_depth;
    p.light_count = buffers.light_count;
    p.lights_base = buffers.lights_base;
    p.alias_base = buffers.alias_base;
    p.environment_base = buffers.environment_base;
    p.attributes_base = buffers.attributes_base;
    p.background_light = buffers.background_light.unwrap_or(u32::MAX);
    p.rr_depth = settings.rr_depth;
    p.light_paths = light_paths as u32;
    p.connections = settings.connections;
    p.algorithm = settings.algorithm.gpu_code();
    p.mis_heuristic = settings.mis.gpu_code();
    p.sampler = settings.sampler.gpu_code();
    let recorded = settings.strategies.techniques();
    p.strategies = recorded.len() as u32;
    p.strategy_first = recorded.first().map_or(0, |t| t.index());
    p
}

/// Drivers such as lavapipe compile a pipeline at its first dispatch, not at its creation:
/// one empty dispatch of every pass moves that cost here, into the compile time, and out of
/// the first iteration's. Returns the seconds it took.
pub(super) fn warm_up(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipelines: &PassPipelines,
    params: &ParamsBuffer,
    base: FrameParams,
    groups: &[[wgpu::BindGroup; 2]],
) -> Result<f64> {
    let started = Instant::now();
    let mut p = base;
    (p.width, p.height, p.max_depth) = (0, 0, 1);
    (p.pixel_count, p.light_path_count) = (0, 0);
    queue.write_buffer(&params.buffer, 0, bytemuck::bytes_of(&p));
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut cpass = encoder.begin_compute_pass(&Default::default());
        for (pass, [scene, state]) in Pass::ALL.into_iter().zip(groups) {
            cpass.set_pipeline(pipelines.get(pass));
            cpass.set_bind_group(0, scene, &[0]);
            cpass.set_bind_group(1, state, &[]);
            cpass.dispatch_workgroups(1, 1, 1);
        }
    }
    queue.submit([encoder.finish()]);
    device.poll(wgpu::PollType::wait_indefinitely())?;
    Ok(started.elapsed().as_secs_f64())
}

#[cfg(test)]
#[path = "setup_tests.rs"]
mod tests;
