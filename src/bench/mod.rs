//! `bidir bench-rays`: the throughput of the renderer's ray queries alone.
//!
//! Three ray sets are made once on the CPU from a seed (`ray_sets`: primary camera rays,
//! diffuse bounces from their hits, shadow rays from those hits to the lights) and can be
//! saved for other tracers (`ray_file`, whose doc comment has the file layout). Each set is
//! uploaded and timed with a kernel that makes nothing but closest-hit or any-hit queries
//! (`ray_kernel`); a sample of the answers is checked against the CPU BVH (`check`); the
//! outcome is a table and JSON (`report`). `lane_model` models, on the CPU, how SIMD batches
//! spend the traversal of the same rays (`--lane-model N`).

pub mod check;
pub mod lane_model;
pub mod ray_file;
pub mod ray_kernel;
pub mod ray_order;
pub mod ray_sets;
pub mod report;

use crate::gpu::GpuContext;
use crate::render::{RenderSettings, Renderer};
use crate::scene::Scene;
use crate::scene::bvh::Bvh;
use anyhow::Result;
use glam::Vec3;
use ray_kernel::{Query, RayKernel, time_query};
use ray_sets::{RaySetOptions, RaySets, SetKind};
use report::{BenchReport, SetReport};

/// The ray sets of a scene with the CPU BVH they were traced with.
pub struct Prepared {
    pub triangles: Vec<[Vec3; 3]>,
    pub bvh: Bvh,
    pub options: RaySetOptions,
    pub sets: RaySets,
}

/// Builds the CPU BVH of `scene` and makes the ray sets.
pub fn prepare(scene: &Scene, options: RaySetOptions) -> Result<Prepared> {
    if scene.triangles.is_empty() {
        anyhow::bail!("{}: the scene has no triangles to trace", scene.name);
    }
    let triangles = scene.triangle_list();
    let bvh = Bvh::build(&triangles);
    log::info!(
        "CPU BVH over {} triangles in {:.2} s",
        triangles.len(),
        bvh.build_seconds
    );
    let start = web_time::Instant::now();
    let sets = ray_sets::generate(scene, &triangles, &bvh, &options);
    log::info!(
        "made {} primary, {} diffuse and {} shadow rays in {:.2} s",
        sets.primary.len(),
        sets.diffuse.len(),
        sets.shadow.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(Prepared {
        triangles,
        bvh,
        options,
        sets,
    })
}

/// Times both queries over each set on `ctx` (`runs` timed dispatches each) and checks up
/// to `check_sample` answers per set and query against the CPU BVH. The GPU traverses the
/// wide collapse of `gpu_bvh` (the prepared one, or another builder's tree).
pub fn run(
    ctx: &GpuContext,
    scene: &Scene,
    prepared: &Prepared,
    gpu_bvh: Bvh,
    runs: u32,
    check_sample: usize,
) -> Result<BenchReport> {
    // The renderer owns the scene buffers and bindings; its own image is never rendered.
    let settings = RenderSettings {
        width: 8,
        height: 8,
        ..Default::default()
    };
    let renderer = Renderer::with_bvh(ctx, scene, settings, gpu_bvh)?;
    let kernel = RayKernel::new(ctx, &renderer)?;
    let reference = check::Reference {
        triangles: &prepared.triangles,
        bvh: &prepared.bvh,
        scene_diagonal: f64::from(scene.bounds.extent().length()),
    };
    let mut sets = Vec::new();
    for kind in SetKind::ALL {
        let rays = prepared.sets.get(kind);
        let mut report = SetReport {
            name: kind,
            rays: rays.len(),
            closest: None,
            any_hit: None,
            closest_hits: 0,
            occluded: 0,
            check: Default::default(),
        };
        if !rays.is_empty() {
            let gpu = kernel.upload(rays)?;
            let closest = time_query(&kernel, &gpu, Query::Closest, runs)?;
            let any_hit = time_query(&kernel, &gpu, Query::AnyHit, runs)?;
            log::info!(
                "{}: {} rays, closest {:.3} M/s, any hit {:.3} M/s",
                kind.name(),
                rays.len(),
                closest.rays_per_second * 1e-6,
                any_hit.rays_per_second * 1e-6
            );
            let answers = check::Answers {
                closest: &kernel.read_closest(&gpu)?,
                occluded: &kernel.read_occluded(&gpu)?,
            };
            let sample = check::sample_indices(rays.len(), check_sample);
            report.check = check::check_set(kind, &reference, rays, &answers, &sample);
            report.closest_hits = answers.closest.iter().filter(|h| h.tri.is_some()).count();
            report.occluded = answers.occluded.iter().filter(|&&o| o).count();
            report.closest = Some(closest);
            report.any_hit = Some(any_hit);
        }
        sets.push(report);
    }
    Ok(BenchReport {
        scene: scene.name.clone(),
        triangles: scene.triangles.len(),
        adapter: ctx.adapter_label(),
        driver: ctx.driver_label(),
        width: prepared.options.width,
        height: prepared.options.height,
        seed: prepared.options.seed,
        order: prepared.options.order,
        runs,
        timing: report::TIMING,
        check_sample,
        check_passed: sets.iter().all(|s| s.check.passed()),
        sets,
    })
}
