//! Recording whole progressive iterations: each is every wave's passes (in the order of
//! `renderer.rs`'s list) and then the resolve pass, several iterations to a submission, each
//! with its own slot of the dynamic-offset parameter buffer.

use super::renderer::Renderer;
use super::waves::Wave;
use crate::gpu::pipelines::dispatch_size;
use crate::gpu::shaders::Pass;
use anyhow::Result;

/// Eye subpaths each invocation of the eye pass traces, one after another (lane i takes the
/// wave's pixels i, i + n, i + 2n, … for n invocations): a lane whose path ends starts its
/// next one instead of idling until the longest path of its SIMD batch ends. 2 to 32 measured
/// alike on lavapipe (PT +11% over one path per lane); 4 keeps a 256² wave at 16 k
/// invocations, enough to fill a GPU.
const EYE_PATHS_PER_LANE: u32 = 4;
/// Light subpaths each invocation of the light pass traces, one after another (lane i of n
/// takes the wave's subpaths i, i + n, …): a lane whose subpath ends starts its next one
/// instead of idling, masked, until the longest subpath of its SIMD batch ends (path
/// regeneration). 4 keeps a 256² wave at 16 k invocations, enough to fill a GPU.
const LIGHT_PATHS_PER_LANE: u32 = 4;

impl Renderer {
    /// The most iterations one `render` call can record in one submission.
    pub fn max_iterations_per_submit(&self) -> u32 {
        (self.param_slots / (self.waves.len() as u32 + 1)).max(1)
    }

    /// Renders `iterations` more iterations, in as many submissions as that takes.
    pub fn render_samples(&mut self, iterations: u32) -> Result<()> {
        let mut left = iterations;
        while left > 0 {
            let n = left.min(self.max_iterations_per_submit());
            self.render(n)?;
            left -= n;
        }
        Ok(())
    }

    /// Records and runs `iterations` progressive iterations in one submission, and waits for
    /// them to finish.
    pub fn render(&mut self, iterations: u32) -> Result<()> {
        // An iteration begun in chunks (`step`) is finished first.
        while self.progress.is_some() {
            self.step(u32::MAX)?;
        }
        let iterations = iterations.clamp(1, self.max_iterations_per_submit());
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("iterations"),
            });
        let mut slot = 0u32;
        for _ in 0..iterations {
            self.samples += 1;
            for wave in 0..=self.waves.len() {
                let w = self.waves.get(wave).copied();
                let p = self.wave_params(w, self.samples);
                let dynamic_offset = slot as u64 * self.params_stride;
                self.queue.write_buffer(
                    &self.params_buffer,
                    dynamic_offset,
                    bytemuck::bytes_of(&p),
                );
                match w {
                    Some(w) => self.encode_wave(&mut encoder, dynamic_offset as u32, w),
                    None => self.encode_pass(
                        &mut encoder,
                        dynamic_offset as u32,
                        Pass::ResolveIteration,
                        p.pixel_count,
                    ),
                }
                slot += 1;
            }
        }
        self.finish_submission(encoder)
    }

    /// The per-wave passes the algorithm needs.
    pub(super) fn encode_wave(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        dynamic_offset: u32,
        w: Wave,
    ) {
        let depth = self.settings.max_depth;
        let algorithm = self.settings.algorithm;
        let passes = [
            (
                Pass::TraceLightSubpaths,
                algorithm.traces_light_subpaths(),
                w.lights.div_ceil(LIGHT_PATHS_PER_LANE),
            ),
            (
                Pass::TraceEyeSubpaths,
                algorithm.traces_eye_subpaths(),
                w.pixels.div_ceil(EYE_PATHS_PER_LANE),
            ),
            (
                Pass::ConnectEyeVertices,
                algorithm.connects_subpaths(),
                w.pixels * depth,
            ),
            (Pass::SplatLightVertices, self.run_splats, w.lights * depth),
            (
                Pass::SumEyeContributions,
                algorithm.connects_subpaths(),
                w.pixels,
            ),
        ];
        for (pass, runs, threads) in passes {
            if runs && threads > 0 {
                self.encode_pass(encoder, dynamic_offset, pass, threads);
            }
        }
    }

    pub(super) fn encode_pass(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        dynamic_offset: u32,
        pass: Pass,
        threads: u32,
    ) {
        let (x, y) = dispatch_size(threads, self.max_dispatch);
        let timestamp_writes = self.timer.as_mut().and_then(|t| t.writes(pass));
        let mut cpass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(pass.entry_point()),
            timestamp_writes,
        });
        let [scene, state] = &self.pass_groups[Pass::ALL
            .iter()
            .position(|&p| p == pass)
            .expect("every pass has groups")];
        cpass.set_pipeline(self.pipelines.get(pass));
        cpass.set_bind_group(0, scene, &[dynamic_offset]);
        cpass.set_bind_group(1, state, &[]);
        cpass.dispatch_workgroups(x, y, 1);
    }
}
