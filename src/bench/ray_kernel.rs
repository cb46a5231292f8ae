//! The GPU side of `bidir bench-rays`: a kernel that makes one closest-hit or any-hit query
//! per ray (`shaders/bench_rays.wgsl`) against the renderer's scene bindings, and the wall
//! clock around each dispatch.
//!
//! The kernel links the scene modules (`shaders::scene_modules`) and binds the renderer's
//! groups 0 and 1 ([`Renderer::scene_bindings`]), so it runs the renderer's own
//! `trace_closest` / `trace_occluded`, whatever the BVH behind them. Group 2 holds the rays
//! and the answers. Alpha coverage is off (`HAS_ALPHA` = false): every triangle is opaque,
//! as in the CPU reference, so the queries are pure traversal.

use super::ray_sets::Ray;
use crate::gpu::GpuContext;
use crate::gpu::binding_parts::BindingParts;
use crate::gpu::pipelines::{buffer_entry, dispatch_size, storage_entry};
use crate::gpu::readback::read_buffer;
use crate::gpu::shaders::scene_modules;
use crate::render::Renderer;
use crate::render::renderer::SceneBindings;
use anyhow::{Context, Result, bail};
use web_time::Instant;
use wgpu::util::DeviceExt;

pub const BENCH_RAYS_WGSL: &str = include_str!("../../shaders/bench_rays.wgsl");

/// The full WGSL source of the kernel, for a scene cut into `parts` with a traversal stack of
/// `traversal_stack` entries.
pub fn kernel_source(parts: &BindingParts, traversal_stack: u32) -> String {
    format!(
        "{}\n{BENCH_RAYS_WGSL}",
        scene_modules(parts, traversal_stack)
    )
}

/// Which query the kernel makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    Closest,
    AnyHit,
}

impl Query {
    pub const ALL: [Query; 2] = [Query::Closest, Query::AnyHit];

    fn entry_point(self) -> &'static str {
        match self {
            Query::Closest => "bench_closest_hit",
            Query::AnyHit => "bench_any_hit",
        }
    }
}

/// A closest-hit answer read back: `tri` is the GPU's triangle index (its own packing
/// order), `None` on a miss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpuHit {
    pub t: f32,
    pub tri: Option<u32>,
}

/// The two pipelines over the renderer's scene.
pub struct RayKernel<'a> {
    ctx: &'a GpuContext,
    /// Fetched once: fetching them queues a write of the renderer's parameters.
    bindings: SceneBindings<'a>,
    io_layout: wgpu::BindGroupLayout,
    pipelines: [(Query, wgpu::ComputePipeline); 2],
}

/// One ray set on the GPU with room for both answers.
pub struct GpuRaySet {
    count: u32,
    closest: wgpu::Buffer,
    occluded: wgpu::Buffer,
    group: wgpu::BindGroup,
}

impl<'a> RayKernel<'a> {
    pub fn new(ctx: &'a GpuContext, renderer: &'a Renderer) -> Result<RayKernel<'a>> {
        let device = &ctx.device;
        let b = renderer.scene_bindings()?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("bench_rays"),
            source: wgpu::ShaderSource::Wgsl(kernel_source(&b.parts, b.traversal_stack).into()),
        });
        let io_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bench rays io"),
            entries: &[
                storage_entry(0, true),
                storage_entry(1, false),
                storage_entry(2, false),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("bench rays"),
            bind_group_layouts: &[Some(b.scene_layout), Some(b.state_layout), Some(&io_layout)],
            immediate_size: 0,
        });
        let constants = [("HAS_ALPHA", 0.0)];
        let pipelines = Query::ALL.map(|q| {
            let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(q.entry_point()),
                layout: Some(&layout),
                module: &module,
                entry_point: Some(q.entry_point()),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: true,
                },
                cache: None,
            });
            (q, p)
        });
        Ok(RayKernel {
            ctx,
            bindings: b,
            io_layout,
            pipelines,
        })
    }

    /// Uploads `rays` (at least one) and makes room for the answers.
    pub fn upload(&self, rays: &[Ray]) -> Result<GpuRaySet> {
        let device = &self.ctx.device;
        if rays.is_empty() {
            bail!("an empty ray set cannot be uploaded");
        }
        let limit = device
            .limits()
            .max_storage_buffer_binding_size
            .min(device.limits().max_buffer_size);
        let bytes = std::mem::size_of_val(rays) as u64;
        if bytes > limit {
            bail!(
                "{} rays need {} MiB, over this adapter's storage buffer limit of {} MiB; ask for fewer rays",
                rays.len(),
                bytes >> 20,
                limit >> 20
            );
        }
        let count = u32::try_from(rays.len()).context("over 2³² rays")?;
        let ray_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bench rays"),
            contents: bytemuck::cast_slice(rays),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let answers = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let closest = answers("bench closest", 8 * u64::from(count));
        let occluded = answers("bench occluded", 4 * u64::from(count));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bench rays io"),
            layout: &self.io_layout,
            entries: &[
                buffer_entry(0, &ray_buffer),
                buffer_entry(1, &closest),
                buffer_entry(2, &occluded),
            ],
        });
        Ok(GpuRaySet {
            count,
            closest,
            occluded,
            group,
        })
    }

    /// One dispatch of `query` over `set`: the seconds from submit to the GPU being done.
    pub fn dispatch(&self, set: &GpuRaySet, query: Query) -> Result<f64> {
        let device = &self.ctx.device;
        let pipeline = &self
            .pipelines
            .iter()
            .find(|(q, _)| *q == query)
            .expect("a pipeline per query")
            .1;
        let b = &self.bindings;
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, b.scene_group, &[0]);
            pass.set_bind_group(1, b.state_group, &[]);
            pass.set_bind_group(2, &set.group, &[]);
            let (x, y) = dispatch_size(
                set.count,
                device.limits().max_compute_workgroups_per_dimension,
            );
            pass.dispatch_workgroups(x, y, 1);
        }
        let commands = encoder.finish();
        let start = Instant::now();
        self.ctx.queue.submit([commands]);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the ray queries")?;
        Ok(start.elapsed().as_secs_f64())
    }

    /// The closest-hit answers of the last closest-hit dispatch over `set`.
    pub fn read_closest(&self, set: &GpuRaySet) -> Result<Vec<GpuHit>> {
        let bytes = read_buffer(
            &self.ctx.device,
            &self.ctx.queue,
            &set.closest,
            8 * u64::from(set.count),
        )?;
        let words: &[[u32; 2]] = bytemuck::cast_slice(&bytes);
        Ok(words
            .iter()
            .map(|&[t, tri]| GpuHit {
                t: f32::from_bits(t),
                tri: (tri != u32::MAX).then_some(tri),
            })
            .collect())
    }

    /// The any-hit answers of the last any-hit dispatch over `set`.
    pub fn read_occluded(&self, set: &GpuRaySet) -> Result<Vec<bool>> {
        let bytes = read_buffer(
            &self.ctx.device,
            &self.ctx.queue,
            &set.occluded,
            4 * u64::from(set.count),
        )?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        Ok(words.iter().map(|&w| w != 0).collect())
    }
}

/// The timed runs of one query over one set.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct QueryTiming {
    /// Rays per second of the fastest run.
    pub rays_per_second: f64,
    pub best_seconds: f64,
    /// Every timed run, in order (after one untimed warm-up dispatch).
    pub run_seconds: Vec<f64>,
}

/// One untimed warm-up dispatch, then `runs` timed ones; the best counts.
pub fn time_query(
    kernel: &RayKernel,
    set: &GpuRaySet,
    query: Query,
    runs: u32,
) -> Result<QueryTiming> {
    kernel.dispatch(set, query)?;
    let run_seconds = (0..runs.max(1))
        .map(|_| kernel.dispatch(set, query))
        .collect::<Result<Vec<_>>>()?;
    let best_seconds = run_seconds.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(QueryTiming {
        rays_per_second: f64::from(set.count) / best_seconds.max(1e-12),
        best_seconds,
        run_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_validates_with_naga() {
        let src = kernel_source(
            &BindingParts::default(),
            crate::scene::bvh_wide::TRAVERSAL_STACK,
        );
        let module = crate::gpu::shaders::validated_module(&src, Default::default());
        for q in Query::ALL {
            assert!(
                module
                    .entry_points
                    .iter()
                    .any(|e| e.name == q.entry_point())
            );
        }
    }
}
