//! bidir's BVH builder against the `obvhs` crate's PLOC builder (issue 14: evaluate it for
//! build time, SAH cost and traversal speed, and use it or say why not).
//!
//!     cargo run --release -p bvh_builders -- [SCENE.gltf] [--runs K] [--size N]
//!
//! For each builder: the build time, the tree's SAH cost by bidir's measure
//! (`Bvh::sah_cost`: traversal and intersection cost 1 each, over the root's area), its
//! depth and leaves; then bench-rays' three ray sets (N × N rays each, default 1024) traced on
//! the GPU over the tree's 4-wide collapse, the best of K runs per query, with a sample of
//! the answers checked against the CPU BVH. The trees go to the GPU the same way: obvhs's
//! `Bvh2` has bidir's layout (root at 0, siblings adjacent, leaves indexing a primitive
//! order), so it converts node for node (`Bvh::from_nodes` checks it). Spatial pre-splits
//! are off: they reference a triangle from several leaves, which the upload does not do.
//! The builders run one after another in this process, so the ratios are side by side.

use anyhow::{Context, Result, bail};
use bidir::bench::{self, ray_order::RayOrder, ray_sets::RaySetOptions, ray_sets::SetKind};
use bidir::gpu::GpuContext;
use bidir::scene::bvh::{Bvh, BvhNode};
use bidir::scene::{LoadOptions, builtin::default_scene, load_gltf};
use glam::Vec3;
use obvhs::BvhBuildParams;
use std::time::{Duration, Instant};

/// obvhs's glam is another major version than bidir's: vectors cross as arrays.
fn obvhs_vec(v: Vec3) -> obvhs_glam::Vec3A {
    obvhs_glam::Vec3A::from_array(v.to_array())
}

fn build_obvhs(triangles: &[[Vec3; 3]], params: BvhBuildParams) -> Result<Bvh> {
    let tris: Vec<obvhs::triangle::Triangle> = triangles
        .iter()
        .map(|[a, b, c]| obvhs::triangle::Triangle {
            v0: obvhs_vec(*a),
            v1: obvhs_vec(*b),
            v2: obvhs_vec(*c),
        })
        .collect();
    let start = Instant::now();
    let mut core = Duration::ZERO;
    let built = obvhs::bvh2::builder::build_bvh2_from_tris(&tris, params, &mut core);
    let seconds = start.elapsed().as_secs_f64();
    let nodes = built
        .nodes
        .iter()
        .map(|n| BvhNode {
            min: n.aabb.min.to_array(),
            left_or_first: n.first_index,
            max: n.aabb.max.to_array(),
            count: n.prim_count,
        })
        .collect();
    Bvh::from_nodes(nodes, built.primitive_indices, triangles.len(), seconds)
        .map_err(|e| anyhow::anyhow!("the obvhs tree does not convert: {e}"))
}

fn main() -> Result<()> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format_timestamp(None)
        .init();
    let mut args = std::env::args().skip(1);
    let (mut scene_path, mut runs, mut size) = (None, 5u32, 1024u32);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => runs = args.next().context("--runs K")?.parse()?,
            "--size" => size = args.next().context("--size N")?.parse()?,
            _ if a.starts_with("--") => bail!("unknown option {a}"),
            _ => scene_path = Some(a),
        }
    }
    let scene = match &scene_path {
        Some(p) => load_gltf(std::path::Path::new(p), &LoadOptions::default())?,
        None => default_scene(&LoadOptions::default())?,
    };
    let ctx = GpuContext::new(None)?;
    let options = RaySetOptions {
        width: size,
        height: size,
        count: size * size,
        seed: 0,
        order: RayOrder::Pixel,
    };
    let prepared = bench::prepare(&scene, options)?;
    let slow_no_splits = BvhBuildParams {
        pre_split: false,
        ..BvhBuildParams::slow_build()
    };
    let builders: [(&str, Option<BvhBuildParams>); 4] = [
        ("bidir binned SAH", None),
        ("obvhs PLOC fast_build", Some(BvhBuildParams::fast_build())),
        (
            "obvhs PLOC medium_build",
            Some(BvhBuildParams::medium_build()),
        ),
        ("obvhs PLOC slow_build, no pre-splits", Some(slow_no_splits)),
    ];
    println!(
        "{}: {} triangles, {size}² rays per set, best of {runs}, on {}\n",
        scene.name,
        scene.triangles.len(),
        ctx.adapter_label()
    );
    let sets = SetKind::ALL.map(|k| k.name());
    println!(
        "| builder | build | SAH cost | depth | leaves | {} |",
        sets.map(|s| format!("{s} closest / any hit (M rays/s)"))
            .join(" | ")
    );
    println!("|---|---|---|---|---|{}", "---|".repeat(sets.len()));
    for (name, params) in builders {
        let bvh = match params {
            None => Bvh::build(&prepared.triangles),
            Some(p) => build_obvhs(&prepared.triangles, p)?,
        };
        let row = format!(
            "| {name} | {:.0} ms | {:.2} | {} | {} |",
            bvh.build_seconds * 1e3,
            bvh.sah_cost,
            bvh.depth,
            bvh.leaf_count
        );
        let report = bench::run(&ctx, &scene, &prepared, bvh, runs, 2000)?;
        if !report.check_passed {
            bail!("{name}: {}", report.check_failures().join("\n"));
        }
        let cells: Vec<String> = report
            .sets
            .iter()
            .map(|s| {
                let m = |q: &Option<bidir::bench::ray_kernel::QueryTiming>| {
                    q.as_ref()
                        .map_or("–".into(), |t| format!("{:.2}", t.rays_per_second * 1e-6))
                };
                format!("{} / {}", m(&s.closest), m(&s.any_hit))
            })
            .collect();
        println!("{row} {} |", cells.join(" | "));
    }
    Ok(())
}
