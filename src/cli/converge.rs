//! `bidir converge`: equal-time convergence of several algorithms against a reference, with
//! the CSV, the log-log plot (SVG and PNG), the crop strip and a markdown report in one folder.

use super::common::{SceneArgs, TransportArgs};
use crate::converge::report::{Crop, checkpoints_csv, crop_strip, markdown_table};
use crate::converge::{AlgorithmRun, Reference, plot, run_algorithm};
use crate::gpu::GpuContext;
use crate::image::{ImageRgb, RenderMetadata, read_exr, write_exr, write_png};
use crate::render::{Algorithm, RenderSettings, Renderer, Sampler};
use crate::scene::Scene;
use crate::scene::features::KernelFeatures;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::fmt::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Args, Debug, Clone)]
pub struct ConvergeArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The reference EXR. Without one, a long BPT render (--reference-time) is made first.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Seconds of BPT for the reference when --reference is not given.
    #[arg(long, default_value_t = 600.0)]
    pub reference_time: f64,
    /// Restrict the metrics to the pixels that are white in this PNG.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    #[arg(long, requires = "mask")]
    pub invert_mask: bool,
    /// Algorithms to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pt,lt,bpt")]
    pub algos: Vec<Algorithm>,
    /// Samplers to compare, comma-separated: each algorithm runs once with each, side by side
    /// (the runs with sobol samples are labelled ALGO-sobol). When omitted, the
    /// one --sampler names.
    #[arg(long, value_delimiter = ',')]
    pub samplers: Vec<Sampler>,
    /// Render time per algorithm, in seconds.
    #[arg(long, default_value_t = 60.0)]
    pub time: f64,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    #[arg(long, default_value_t = 256)]
    pub height: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    #[command(flatten)]
    pub transport: TransportArgs,
    /// A square crop X,Y,SIZE for the crop strip (repeatable); three defaults otherwise.
    #[arg(long = "crop", value_parser = Crop::parse)]
    pub crops: Vec<Crop>,
    /// Exposure in stops of the PNGs.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Run each algorithm twice, with kernels specialised to the scene and with the full
    /// ones, side by side (labelled ALGO and ALGO-full).
    #[arg(long)]
    pub compare_full_kernels: bool,
    /// Which kernels to build when not comparing both.
    #[arg(long, value_enum, default_value_t = KernelFeatures::Scene)]
    pub features: KernelFeatures,
}

pub fn run(args: ConvergeArgs) -> Result<()> {
    if !(args.time > 0.0 && args.time.is_finite()) {
        bail!("--time must be a positive number of seconds");
    }
    if args.algos.is_empty() {
        bail!("--algos needs at least one algorithm");
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let scene = args.scene.load()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let ctx = GpuContext::new(args.transport.adapter.as_deref())?;
    let settings = RenderSettings {
        width: args.width,
        height: args.height,
        max_depth: args.transport.max_depth,
        seed: args.seed,
        mis: args.transport.mis,
        sampler: args.transport.sampler,
        light_paths: args.transport.light_paths,
        connections: args.transport.connections,
        rr_depth: args.transport.rr_depth,
        ..Default::default()
    };
    let (reference, reference_note) = match &args.reference {
        Some(path) => {
            let r = read_exr(path)?;
            if (r.width, r.height) != (args.width as usize, args.height as usize) {
                bail!(
                    "{} is {}×{}, but the renders are {}×{}; pass --width and --height to match",
                    path.display(),
                    r.width,
                    r.height,
                    args.width,
                    args.height
                );
            }
            (r, format!("`{}`", path.display()))
        }
        None => make_reference(&ctx, &scene, &settings, &args, &stop)?,
    };
    let mask = args
        .mask
        .as_deref()
        .map(|m| super::read_mask(m, args.invert_mask))
        .transpose()?;

    let kernels: Vec<KernelFeatures> = if args.compare_full_kernels {
        vec![KernelFeatures::Scene, KernelFeatures::Full]
    } else {
        vec![args.features]
    };
    let samplers = if args.samplers.is_empty() {
        vec![args.transport.sampler]
    } else {
        args.samplers.clone()
    };
    let mut runs: Vec<AlgorithmRun> = Vec::new();
    let mut jobs = Vec::new();
    for &algorithm in &args.algos {
        for &sampler in &samplers {
            for &k in &kernels {
                jobs.push((algorithm, sampler, k));
            }
        }
    }
    for (algorithm, sampler, kernels) in jobs {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let settings = RenderSettings {
            kernels,
            sampler,
            ..settings.clone()
        };
        log::info!(
            "{}: rendering for {} s ({kernels:?} kernels, {} sampler)",
            algorithm.name(),
            args.time,
            sampler.name()
        );
        let target = Reference {
            image: &reference,
            mask: mask.as_deref(),
        };
        let run = run_algorithm(&ctx, &scene, target, &settings, algorithm, args.time, &stop)?;
        let meta = RenderMetadata {
            spp: run.spp(),
            seed: args.seed,
            algorithm: algorithm.name().into(),
            scene: scene.name.clone(),
            max_depth: args.transport.max_depth,
            ..Default::default()
        };
        if meta.spp > 0 {
            write_exr(
                &args.out.join(format!("{}.exr", run.label())),
                &run.image,
                &meta,
            )?;
        }
        runs.push(run);
    }
    write_outputs(&args, &ctx, &scene, &reference, &reference_note, &runs)?;
    println!("wrote {}", args.out.join("report.md").display());
    Ok(())
}

/// A BPT reference in two independent halves; their difference estimates its own noise.
fn make_reference(
    ctx: &GpuContext,
    scene: &Scene,
    settings: &RenderSettings,
    args: &ConvergeArgs,
    stop: &AtomicBool,
) -> Result<(ImageRgb, String)> {
    if !(args.reference_time > 0.0 && args.reference_time.is_finite()) {
        bail!("--reference-time must be a positive number of seconds");
    }
    let mut halves = Vec::new();
    let mut spp = 0;
    for (i, seed) in [0x5eed_0001u32, 0x5eed_0002].into_iter().enumerate() {
        log::info!(
            "reference half {}: {} s of BPT",
            i + 1,
            args.reference_time / 2.0
        );
        let mut r = Renderer::new(
            ctx,
            scene,
            RenderSettings {
                seed: settings.seed ^ seed,
                algorithm: Algorithm::Bpt,
                ..settings.clone()
            },
        )?;
        let start = std::time::Instant::now();
        while start.elapsed().as_secs_f64() < args.reference_time / 2.0
            && !stop.load(Ordering::SeqCst)
        {
            r.render(r.max_iterations_per_submit().min(4))?;
        }
        if r.samples() == 0 {
            bail!("interrupted before the reference had any samples");
        }
        spp += r.samples();
        halves.push(ImageRgb::from_rgba(
            settings.width,
            settings.height,
            &r.read_image()?,
        ));
    }
    let (a, b) = (&halves[0], &halves[1]);
    let mut merged = a.clone();
    let mut noise = 0.0f64;
    for ((m, pa), pb) in merged.pixels.iter_mut().zip(&a.pixels).zip(&b.pixels) {
        for c in 0..3 {
            m[c] = 0.5 * (pa[c] + pb[c]);
            let d = (pa[c] - pb[c]) as f64;
            // E[(a − b)²] = 2σ² per half, and the mean of the halves has σ²/2.
            noise += d * d / 4.0 / ((m[c] as f64).powi(2) + 1e-2);
        }
    }
    noise /= (merged.pixels.len() * 3) as f64;
    let meta = RenderMetadata {
        spp,
        seed: settings.seed,
        algorithm: "bpt".into(),
        scene: scene.name.clone(),
        max_depth: settings.max_depth,
        ..Default::default()
    };
    write_exr(&args.out.join("reference.exr"), &merged, &meta)?;
    log::info!("reference: {spp} spp, its own relMSE is about {noise:.2e}");
    Ok((
        merged,
        format!(
            "a BPT render of {} s ({spp} spp, `reference.exr`). Its own noise, estimated from two independent halves, is relMSE ≈ {noise:.2e}: errors near that level measure the reference, not the algorithm",
            args.reference_time
        ),
    ))
}

fn write_outputs(
    args: &ConvergeArgs,
    ctx: &GpuContext,
    scene: &Scene,
    reference: &ImageRgb,
    reference_note: &str,
    runs: &[AlgorithmRun],
) -> Result<()> {
    let out = &args.out;
    let write = |name: &str, data: &str| -> Result<()> {
        let p = out.join(name);
        std::fs::write(&p, data).with_context(|| format!("writing {}", p.display()))
    };
    write("convergence.csv", &checkpoints_csv(runs))?;
    if runs.iter().any(|r| !r.checkpoints.is_empty()) {
        let svg = plot::error_plot_svg(runs, &format!("{}: RMSE against render time", scene.name))?;
        write("error.svg", &svg)?;
        plot::svg_to_png(&svg, &out.join("error.png"))?;
    }
    let crops = if args.crops.is_empty() {
        Crop::defaults(reference.width, reference.height)
    } else {
        args.crops.clone()
    };
    for c in &crops {
        if c.x + c.size > reference.width || c.y + c.size > reference.height {
            bail!(
                "--crop {},{},{} leaves the {}×{} image",
                c.x,
                c.y,
                c.size,
                reference.width,
                reference.height
            );
        }
    }
    let mut images: Vec<&ImageRgb> = runs.iter().map(|r| &r.image).collect();
    images.push(reference);
    let zoom = (192 / crops.iter().map(|c| c.size).max().unwrap_or(64)).clamp(1, 8);
    write_png(
        &out.join("crops.png"),
        &crop_strip(&images, &crops, zoom, 4),
        args.exposure,
    )?;

    let mut md = String::new();
    let _ = writeln!(md, "# Convergence: {}\n", scene.name);
    let cmd: Vec<String> = std::env::args().collect();
    let _ = writeln!(md, "Made by `{}`.\n", cmd.join(" "));
    let _ = writeln!(
        md,
        "- Adapter: {} ({}).\n- Image {}×{}, max depth {}, {} s of render time per algorithm, MIS {}.\n- Reference: {reference_note}.",
        ctx.adapter_label(),
        ctx.driver_label(),
        args.width,
        args.height,
        args.transport.max_depth,
        args.time,
        args.transport.mis.name()
    );
    if let Some(m) = &args.mask {
        let _ = writeln!(
            md,
            "- Metrics over the pixels {} `{}`.",
            if args.invert_mask {
                "black in"
            } else {
                "white in"
            },
            m.display()
        );
    }
    let _ = writeln!(
        md,
        "- Time is render time only: each checkpoint's readback and metrics ran with the clock stopped ({}).\n",
        runs.iter()
            .map(|r| format!("{} {:.2} s", r.label(), r.readback_seconds))
            .collect::<Vec<_>>()
            .join(", ")
    );
    md.push_str(&markdown_table(runs));
    let _ = writeln!(
        md,
        "\nsamples/s counts pixel samples (one eye and one light subpath make one BPT sample); rays/s counts every ray the passes traced, on the GPU. The RMSE slope is the least-squares slope of log RMSE against log time after the first second: −0.5 for an unbiased estimator, flatter for bias or an accumulation floor. The relMSE slope is that of log relMSE against log spp from 4 spp on: −1 for independent samples, steeper where a stratified sampler (sobol) stratifies the dimensions that carry the noise.\n"
    );
    let _ = writeln!(md, "![error against time](error.png)\n");
    let _ = writeln!(
        md,
        "Crops at equal time (`crops.png`), columns: {}, reference; rows: the crops {}.\n",
        runs.iter()
            .map(|r| r.label().to_uppercase())
            .collect::<Vec<_>>()
            .join(", "),
        crops
            .iter()
            .map(|c| format!("({}, {}, {})", c.x, c.y, c.size))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(md, "![crops](crops.png)");
    write("report.md", &md)
}
