//! The command line: `bidir render`, `compare`, `merge`, `converge`, `view` and `bench-rays`.

mod bench_rays;
mod common;
mod converge;
mod render;
mod setup_progress;
mod strategies;
mod view;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::ffi::OsString;

pub use render::RenderArgs;

#[derive(Parser, Debug)]
#[command(
    name = "bidir",
    version,
    about = "GPU light-transport renderer (PT, LT, BPT) on wgpu"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a glTF scene (or the built-in Cornell box) to PNG/EXR.
    Render(RenderArgs),
    /// Compare an EXR with a reference EXR: RMSE, relMSE, MAPE and per-channel means.
    Compare(CompareArgs),
    /// Average independent renders (different seeds), weighted by their spp.
    Merge(MergeArgs),
    /// Run algorithms for equal wall time and record their error against a reference.
    Converge(converge::ConvergeArgs),
    /// Open the interactive viewer: progressive rendering, camera, strategy view. Drop a
    /// scene onto the window, or use File ▸ Open, to switch.
    View(view::ViewArgs),
    /// Time the renderer's ray queries alone (closest and any hit) on primary, diffuse and
    /// shadow rays, checked against the CPU BVH.
    BenchRays(bench_rays::BenchRaysArgs),
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// EXRs written by `bidir render` (their headers hold the spp and seed).
    #[arg(required = true, num_args = 1..)]
    pub inputs: Vec<std::path::PathBuf>,
    /// The merged EXR.
    #[arg(short = 'o', long = "output")]
    pub output: std::path::PathBuf,
}

fn merge(args: MergeArgs) -> Result<()> {
    use crate::image::merge::{MergeInput, merge};
    if crate::image::io::extension(&args.output).as_deref() != Some("exr") {
        anyhow::bail!(
            "{}: the merged image must be an .exr",
            args.output.display()
        );
    }
    let inputs = args
        .inputs
        .iter()
        .map(|p| {
            let (image, meta) = crate::image::read_exr_with_metadata(p)?;
            Ok(MergeInput {
                name: p.display().to_string(),
                image,
                meta,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let (image, meta) = merge(&inputs)?;
    crate::image::write_exr(&args.output, &image, &meta)?;
    println!(
        "merged {} renders ({} spp, seeds {:?}) into {}",
        inputs.len(),
        meta.spp,
        meta.merged_seeds,
        args.output.display()
    );
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    pub test: std::path::PathBuf,
    pub reference: std::path::PathBuf,
    /// Restrict the metrics to the pixels that are white (> 127) in this PNG.
    #[arg(long)]
    pub mask: Option<std::path::PathBuf>,
    /// Invert the mask (compare where it is black).
    #[arg(long, requires = "mask")]
    pub invert_mask: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn read_mask(path: &std::path::Path, invert: bool) -> Result<Vec<bool>> {
    use anyhow::Context;
    let img = image::open(path)
        .with_context(|| format!("reading the mask {}", path.display()))?
        .to_luma8();
    Ok(img.pixels().map(|p| (p.0[0] > 127) != invert).collect())
}

fn compare(args: CompareArgs) -> Result<()> {
    let test = crate::image::read_exr(&args.test)?;
    let reference = crate::image::read_exr(&args.reference)?;
    let mask = args
        .mask
        .as_deref()
        .map(|m| read_mask(m, args.invert_mask))
        .transpose()?;
    let m = crate::image::metrics::compare(&test, &reference, mask.as_deref()).map_err(|e| {
        anyhow::anyhow!(
            "{} against {}: {e}",
            args.test.display(),
            args.reference.display()
        )
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&m)?);
    } else {
        println!("pixels  {}", m.pixels);
        println!("RMSE    {:.6}", m.rmse);
        println!("relMSE  {:.6}", m.rel_mse);
        println!("MAPE    {:.6}", m.mape);
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            println!(
                "mean {name}  {:.6} (reference {:.6}, ratio {:.4})",
                m.mean[c], m.reference_mean[c], m.mean_ratio[c]
            );
        }
    }
    Ok(())
}

/// Parses the command line and runs it.
pub fn run<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print and succeed; usage errors print and fail.
            let failed = e.use_stderr();
            e.print()?;
            if failed {
                std::process::exit(2);
            }
            return Ok(());
        }
    };
    match cli.command {
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare(args),
        Command::Merge(args) => merge(args),
        Command::Converge(args) => converge::run(args),
        Command::View(args) => view::run(args),
        Command::BenchRays(args) => bench_rays::run(args),
    }
}

/// The scene a command works on: the file given, or the built-in Cornell box.
pub(crate) fn load_scene(
    path: Option<&std::path::Path>,
    opts: &crate::scene::LoadOptions,
) -> Result<crate::scene::Scene> {
    match path {
        Some(path) => crate::scene::load_gltf(path, opts),
        None => crate::scene::builtin::default_scene(opts),
    }
}

/// Parses "R,G,B" into three finite, non-negative floats.
pub fn parse_rgb(s: &str) -> Result<glam::Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected R,G,B (three numbers), got '{s}'"));
    }
    let mut v = [0.0f32; 3];
    for (i, p) in parts.iter().enumerate() {
        let x: f32 = p.parse().map_err(|_| format!("'{p}' is not a number"))?;
        if !x.is_finite() || x < 0.0 {
            return Err(format!("'{p}' must be finite and non-negative"));
        }
        v[i] = x;
    }
    Ok(glam::Vec3::from_array(v))
}
