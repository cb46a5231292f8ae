//! What a renderer hands back: the running mean and the strategy images (read back, or as
//! GPU buffers for display passes), the GPU counters and the per-pass times.

use super::renderer::{Counters, Renderer};
use super::strategies::Technique;
use crate::gpu::readback::{read_buffer, read_buffer_range};
use anyhow::{Result, bail};

impl Renderer {
    /// The running mean, RGBA per pixel (A = 1), top row first.
    pub fn read_image(&self) -> Result<Vec<[f32; 4]>> {
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        let bytes = read_buffer(&self.device, &self.queue, &self.accumulation, pixels * 16);
        self.health.check()?;
        let bytes = bytes?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// The running mean of one technique's weighted or unweighted contribution (rendered
    /// with `strategies` recording it), RGBA per pixel.
    pub fn read_strategy(&self, technique: Technique, unweighted: bool) -> Result<Vec<[f32; 4]>> {
        let Some(region) = self.strategy_region(technique, unweighted) else {
            bail!(
                "the renderer was created without a strategy image for {}",
                technique.stem()
            );
        };
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        let region = region as u64;
        let bytes = read_buffer_range(
            &self.device,
            &self.queue,
            &self.strategy_means,
            region * pixels * 16,
            pixels * 16,
        )?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// Where a technique's weighted or unweighted running mean lies in
    /// [`Renderer::strategy_means_buffer`], in whole-image regions; None when not recorded.
    pub fn strategy_region(&self, technique: Technique, unweighted: bool) -> Option<u32> {
        let recorded = self.settings.strategies.techniques();
        let i = recorded.iter().position(|&t| t == technique)? as u32;
        Some(2 * i + unweighted as u32)
    }

    /// The running mean, RGBA f32 per pixel, top row first: for display passes that read it
    /// on the GPU (the viewer's tonemap).
    pub fn accumulation_buffer(&self) -> &wgpu::Buffer {
        &self.accumulation
    }

    /// The strategy images' running means, one whole-image region of RGBA f32 per
    /// [`Renderer::strategy_region`].
    pub fn strategy_means_buffer(&self) -> &wgpu::Buffer {
        &self.strategy_means
    }

    /// Counters summed over everything rendered so far.
    pub fn counters(&self) -> Counters {
        self.counter_totals
    }

    /// Whether per-pass GPU times are measured (the adapter has timestamp queries).
    pub fn has_pass_timer(&self) -> bool {
        self.timer.is_some()
    }

    /// Mean GPU milliseconds per iteration of each pass that ran (summed over waves), when
    /// the adapter has timestamp queries.
    pub fn pass_times_ms(&self) -> Vec<(&'static str, f64)> {
        let Some(timer) = &self.timer else {
            return Vec::new();
        };
        let iterations = self.samples.max(1) as f64;
        timer
            .totals_ns
            .iter()
            .filter(|&&(_, _, count)| count > 0)
            .map(|&(pass, ns, _)| (pass.entry_point(), ns * 1e-6 / iterations))
            .collect()
    }
}
