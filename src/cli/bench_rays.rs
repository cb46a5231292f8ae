//! `bidir bench-rays`: times the renderer's closest-hit and any-hit queries on primary,
//! diffuse and shadow ray sets, checks a sample against the CPU BVH, and optionally writes
//! the numbers as JSON and the rays as a file other tracers can replay (`crate::bench`).

use super::common::SceneArgs;
use crate::bench::ray_order::RayOrder;
use crate::bench::ray_sets::{Ray, RaySetOptions};
use crate::bench::{self, lane_model, ray_file};
use crate::gpu::GpuContext;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct BenchRaysArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Width of the image the primary rays sample (one ray per pixel).
    #[arg(long, default_value_t = 1024)]
    pub width: u32,
    /// Height of that image.
    #[arg(long, default_value_t = 1024)]
    pub height: u32,
    /// This many primary rays instead: the first N pixels of a near-square image.
    #[arg(long, value_name = "N", conflicts_with_all = ["width", "height"])]
    pub rays: Option<u32>,
    /// Timed runs per set and query (after one untimed warm-up); the best counts.
    #[arg(long, default_value_t = 5, value_name = "K")]
    pub runs: u32,
    /// Seed of the ray sets.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Rays per set whose GPU answers are checked against the CPU BVH.
    #[arg(long, default_value_t = 2000, value_name = "N")]
    pub check_rays: usize,
    /// The order of the diffuse and shadow rays: as made (pixel order), or sorted by origin
    /// and direction, which measures how much of their cost is SIMD divergence (the same rays).
    #[arg(long, value_enum, default_value_t = RayOrder::Pixel)]
    pub order: RayOrder,
    /// Also model, on the CPU, how SIMD batches of N lanes spend the traversal: each ray's node
    /// fetches, triangle tests and pops against what its batch runs in lockstep, and the lane
    /// efficiency (`src/bench/lane_model.rs`). lavapipe on AVX2 runs batches of 8.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=64))]
    pub lane_model: Option<u32>,
    /// Write the results as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write the three ray sets (layout in the README and `src/bench/ray_file.rs`).
    #[arg(long, value_name = "FILE")]
    pub save_rays: Option<PathBuf>,
    /// Pick the GPU adapter whose name contains this (case-insensitive).
    #[arg(long)]
    pub adapter: Option<String>,
}

impl BenchRaysArgs {
    fn ray_set_options(&self) -> Result<RaySetOptions> {
        let (width, height, count) = match self.rays {
            Some(0) => bail!("--rays must be at least 1"),
            Some(n) => {
                let width = (f64::from(n).sqrt().ceil() as u32).max(1);
                (width, n.div_ceil(width), n)
            }
            None => {
                if self.width == 0 || self.height == 0 {
                    bail!("--width and --height must be at least 1");
                }
                let count = u64::from(self.width) * u64::from(self.height);
                let count = u32::try_from(count).map_err(|_| {
                    anyhow::anyhow!("{}×{} is over 2³² rays", self.width, self.height)
                })?;
                (self.width, self.height, count)
            }
        };
        Ok(RaySetOptions {
            width,
            height,
            count,
            seed: self.seed,
            order: self.order,
        })
    }
}

pub fn run(args: BenchRaysArgs) -> Result<()> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let options = args.ray_set_options()?;
    let scene = args.scene.load()?;
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    // Refused before the rays are made: each set is one storage buffer.
    let limits = ctx.limits();
    let limit = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let bytes = u64::from(options.count) * std::mem::size_of::<Ray>() as u64;
    if bytes > limit {
        bail!(
            "{} rays need {} MiB, over this adapter's storage buffer limit of {} MiB; ask for fewer (--rays, --width, --height)",
            options.count,
            bytes >> 20,
            limit >> 20
        );
    }
    let prepared = bench::prepare(&scene, options)?;
    if let Some(path) = &args.save_rays {
        ray_file::write(path, &prepared.sets)?;
        log::info!("wrote the ray sets to {}", path.display());
    }
    let gpu_bvh = prepared.bvh.clone();
    let report = bench::run(&ctx, &scene, &prepared, gpu_bvh, args.runs, args.check_rays)?;
    print!("{}", report.table());
    let lane_model = match args.lane_model {
        Some(lanes) => {
            let model = lane_model::model(&prepared, lanes).map_err(anyhow::Error::msg)?;
            print!("{}", model.table());
            Some(model)
        }
        None => None,
    };
    if let Some(path) = &args.json {
        let mut json = serde_json::to_value(&report)?;
        if let Some(model) = &lane_model {
            json["lane_model"] = serde_json::to_value(model)?;
        }
        let json = serde_json::to_string_pretty(&json)?;
        std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?;
    }
    if !report.check_passed {
        bail!(
            "the GPU's ray queries disagree with the CPU BVH:\n{}",
            report.check_failures().join("\n")
        );
    }
    Ok(())
}
