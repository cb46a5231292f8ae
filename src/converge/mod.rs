//! Speed against error: each algorithm renders for the same wall-time budget while its error
//! against a reference is recorded at log-spaced times (`bidir converge`).
//!
//! Timing: the clock runs only while the GPU renders (each `Renderer::render` call, which
//! returns when its submission has finished). Reading the image back and computing the
//! metrics at a checkpoint happen with the clock stopped, so checkpoints do not distort the
//! curves; the time they took is reported separately.

pub mod plot;
pub mod report;

use crate::gpu::GpuContext;
use crate::image::ImageRgb;
use crate::image::metrics::compare;
use crate::render::{Algorithm, RenderSettings, Renderer, Sampler};
use crate::scene::Scene;
use crate::scene::features::KernelFeatures;
use anyhow::Result;
use std::sync::atomic::{AtomicBool, Ordering};
use web_time::Instant;

/// The error at one moment of one algorithm's run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Checkpoint {
    /// Render time so far, readbacks excluded.
    pub seconds: f64,
    pub spp: u32,
    pub rmse: f64,
    pub rel_mse: f64,
    pub mean_ratio: [f64; 3],
}

/// One algorithm's run to the budget.
pub struct AlgorithmRun {
    pub algorithm: Algorithm,
    pub sampler: Sampler,
    pub kernels: KernelFeatures,
    pub checkpoints: Vec<Checkpoint>,
    /// The image at the budget.
    pub image: ImageRgb,
    pub render_seconds: f64,
    /// Time spent reading images back and computing metrics (not on the clock).
    pub readback_seconds: f64,
    pub rays: u64,
    /// GPU milliseconds per iteration of each pass (empty without timestamp queries).
    pub pass_ms: Vec<(&'static str, f64)>,
    pub shader_compile_seconds: f64,
    pub pixels: u64,
}

impl AlgorithmRun {
    /// The algorithm's name, with "-sobol" for sobol samples (the default sampler is
    /// independent) and "-full" for the unspecialised kernels.
    pub fn label(&self) -> String {
        let mut label = self.algorithm.name().to_string();
        if self.sampler != Sampler::default() {
            label = format!("{label}-{}", self.sampler.name());
        }
        if self.kernels == KernelFeatures::Full {
            label.push_str("-full");
        }
        label
    }

    pub fn spp(&self) -> u32 {
        self.checkpoints.last().map_or(0, |c| c.spp)
    }

    pub fn samples_per_second(&self) -> f64 {
        self.spp() as f64 * self.pixels as f64 / self.render_seconds.max(1e-9)
    }

    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.render_seconds.max(1e-9)
    }

    /// The final checkpoint: the error at the budget.
    pub fn at_budget(&self) -> Option<&Checkpoint> {
        self.checkpoints.last()
    }

    /// Efficiency = 1 / (MSE · time) at the budget, with MSE = RMSE².
    pub fn efficiency(&self) -> f64 {
        self.at_budget()
            .map_or(0.0, |c| 1.0 / (c.rmse * c.rmse * c.seconds).max(1e-300))
    }

    /// Least-squares slope of log RMSE against log time over the checkpoints after the first
    /// second (or all but the first when the run is shorter): −½ for an unbiased estimator.
    pub fn rmse_slope(&self) -> Option<f64> {
        let late: Vec<&Checkpoint> = self
            .checkpoints
            .iter()
            .filter(|c| c.seconds >= 1.0)
            .collect();
        let points: Vec<&Checkpoint> = if late.len() >= 3 {
            late
        } else {
            self.checkpoints.iter().skip(1).collect()
        };
        log_log_slope(points.iter().map(|c| (c.seconds, c.rmse)))
    }

    /// Least-squares slope of log relMSE against log spp over the checkpoints from 4 spp on
    /// (the earliest ones are a handful of samples): −1 for independent samples of a
    /// finite-variance estimator; a stratified sampler is steeper where the image's noise
    /// lies in the dimensions it stratifies well.
    pub fn rel_mse_spp_slope(&self) -> Option<f64> {
        log_log_slope(
            self.checkpoints
                .iter()
                .filter(|c| c.spp >= 4)
                .map(|c| (c.spp as f64, c.rel_mse)),
        )
    }
}

/// Least-squares slope of log y against log x; None with fewer than 2 usable points.
pub fn log_log_slope(points: impl Iterator<Item = (f64, f64)>) -> Option<f64> {
    let p: Vec<(f64, f64)> = points
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Checkpoint times: every half stop (×√2) from `first` up to the budget, then the budget.
pub fn checkpoint_times(budget: f64) -> Vec<f64> {
    let first = (budget / 64.0).clamp(0.05, 0.25);
    let mut times = Vec::new();
    let mut t = first;
    while t < budget * 0.999 {
        times.push(t);
        t *= std::f64::consts::SQRT_2;
    }
    times.push(budget);
    times
}

/// What the error is measured against: the reference image, over the pixels where `mask`
/// holds (all when None).
#[derive(Clone, Copy)]
pub struct Reference<'a> {
    pub image: &'a ImageRgb,
    pub mask: Option<&'a [bool]>,
}

/// Renders `scene` with `settings` (its algorithm replaced by `algorithm`; the sampler is
/// `settings.sampler`) for `budget` seconds of render time, recording the error against `reference` at every checkpoint.
/// `stop` ends the run early, keeping what was measured.
pub fn run_algorithm(
    ctx: &GpuContext,
    scene: &Scene,
    reference: Reference<'_>,
    settings: &RenderSettings,
    algorithm: Algorithm,
    budget: f64,
    stop: &AtomicBool,
) -> Result<AlgorithmRun> {
    let mut renderer = Renderer::new(
        ctx,
        scene,
        RenderSettings {
            algorithm,
            ..settings.clone()
        },
    )?;
    let (w, h) = (settings.width, settings.height);
    let times = checkpoint_times(budget);
    let mut next = 0;
    let mut clock = 0.0f64;
    let mut readback = 0.0f64;
    let mut seconds_per_iteration = 0.0f64;
    let mut checkpoints = Vec::new();
    let mut image = ImageRgb::new(w as usize, h as usize);
    while next < times.len() && !stop.load(Ordering::SeqCst) {
        let left = times[next] - clock;
        let batch = if seconds_per_iteration > 0.0 {
            ((left / seconds_per_iteration).ceil() as u32)
                .clamp(1, renderer.max_iterations_per_submit())
        } else {
            1
        };
        let t0 = Instant::now();
        renderer.render(batch)?;
        let dt = t0.elapsed().as_secs_f64();
        clock += dt;
        seconds_per_iteration = dt / batch as f64;
        if clock < times[next] {
            continue;
        }
        let t1 = Instant::now();
        image = ImageRgb::from_rgba(w, h, &renderer.read_image()?);
        let m = compare(&image, reference.image, reference.mask)?;
        checkpoints.push(Checkpoint {
            seconds: clock,
            spp: renderer.samples(),
            rmse: m.rmse,
            rel_mse: m.rel_mse,
            mean_ratio: m.mean_ratio,
        });
        readback += t1.elapsed().as_secs_f64();
        while next < times.len() && times[next] <= clock {
            next += 1;
        }
        log::info!(
            "{}: {:.2} s, {} spp, relMSE {:.5}",
            algorithm.name(),
            clock,
            renderer.samples(),
            m.rel_mse
        );
    }
    let counters = renderer.counters();
    if counters.non_finite > 0 {
        log::warn!(
            "{}: {} non-finite samples were discarded",
            algorithm.name(),
            counters.non_finite
        );
    }
    Ok(AlgorithmRun {
        algorithm,
        sampler: settings.sampler,
        kernels: settings.kernels,
        checkpoints,
        image,
        render_seconds: clock,
        readback_seconds: readback,
        rays: counters.rays,
        pass_ms: renderer.pass_times_ms(),
        shader_compile_seconds: renderer.setup.shader_compile_seconds,
        pixels: w as u64 * h as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_log_spaced_and_end_at_the_budget() {
        let t = checkpoint_times(60.0);
        assert_eq!(*t.last().unwrap(), 60.0);
        assert!((t[0] - 0.25).abs() < 1e-12);
        for w in t.windows(2).take(t.len() - 2) {
            assert!((w[1] / w[0] - std::f64::consts::SQRT_2).abs() < 1e-9);
        }
        let short = checkpoint_times(2.0);
        assert!(short.len() >= 6 && short[0] >= 0.05);
    }

    #[test]
    fn slope_of_a_power_law() {
        let pts = (1..10).map(|i| (i as f64, 3.0 * (i as f64).powf(-0.5)));
        assert!((log_log_slope(pts).unwrap() + 0.5).abs() < 1e-12);
        assert!(log_log_slope([(1.0, 1.0)].into_iter()).is_none());
    }
}
