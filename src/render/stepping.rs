//! Rendering one iteration in chunks of pixels, for a front end that must keep every GPU
//! submission within a frame budget (the viewer): a BPT iteration at 512² takes seconds on
//! a software rasteriser, and a click must not wait for it.
//!
//! A chunk is a slice of a wave (see `waves.rs`) with the light subpaths in proportion, so it
//! runs the same per-wave passes; the resolve pass runs once, after the last chunk. With one
//! light subpath per pixel, each pixel connects to the same light subpath as in a whole-wave
//! iteration, so chunked and whole iterations give the same image (bit for bit with
//! fixed-point splats).

use super::renderer::Renderer;
use super::waves::{Wave, chunk_of_wave, min_chunk_pixels};
use crate::gpu::shaders::Pass;
use anyhow::Result;

/// Where the iteration being rendered in chunks stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IterationProgress {
    /// The wave the next chunk comes from.
    pub wave: usize,
    /// Pixels of that wave already rendered.
    pub pixels_done: u32,
}

/// What one [`Renderer::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepOutcome {
    /// Pixels traced in this chunk.
    pub pixels: u32,
    /// Whether the chunk finished an iteration (the sample count went up by one).
    pub iteration_done: bool,
}

impl Renderer {
    /// Pixels traced per iteration.
    pub fn iteration_pixels(&self) -> u32 {
        self.waves.iter().map(|w| w.pixels).sum()
    }

    /// The share of the current iteration already rendered, in [0, 1).
    pub fn iteration_fraction(&self) -> f64 {
        let Some(p) = self.progress else {
            return 0.0;
        };
        let done: u32 = self.waves[..p.wave].iter().map(|w| w.pixels).sum::<u32>() + p.pixels_done;
        done as f64 / self.iteration_pixels().max(1) as f64
    }

    /// Renders the next chunk of at most `max_pixels` pixels (more when a chunk must hold
    /// more to trace a light subpath of its own), in one submission, and waits for it.
    pub fn step(&mut self, max_pixels: u32) -> Result<StepOutcome> {
        let mut progress = self.progress.unwrap_or_default();
        let sample_index = self.samples + 1;
        let wave: Wave = self.waves[progress.wave];
        let chunk = chunk_of_wave(
            wave,
            progress.pixels_done,
            max_pixels,
            min_chunk_pixels(wave),
        );
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("iteration chunk"),
            });
        let p = self.wave_params(Some(chunk), sample_index);
        self.queue
            .write_buffer(&self.params_buffer, 0, bytemuck::bytes_of(&p));
        self.encode_wave(&mut encoder, 0, chunk);

        progress.pixels_done += chunk.pixels;
        if progress.pixels_done == wave.pixels {
            progress = IterationProgress {
                wave: progress.wave + 1,
                pixels_done: 0,
            };
        }
        let iteration_done = progress.wave == self.waves.len();
        if iteration_done {
            let p = self.wave_params(None, sample_index);
            let offset = self.params_stride;
            self.queue
                .write_buffer(&self.params_buffer, offset, bytemuck::bytes_of(&p));
            self.encode_pass(
                &mut encoder,
                offset as u32,
                Pass::ResolveIteration,
                p.pixel_count,
            );
            self.samples = sample_index;
            self.progress = None;
        } else {
            self.progress = Some(progress);
        }
        self.finish_submission(encoder)?;
        Ok(StepOutcome {
            pixels: chunk.pixels,
            iteration_done,
        })
    }
}
