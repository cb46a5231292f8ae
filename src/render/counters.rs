//! The GPU counters (COUNTER_* in bindings.wgsl): non-finite samples, splat overflows and
//! rays per pass, cleared on the GPU after every submission and summed here in 64 bits; and
//! the end of every submission, which collects them with the pass times. In a browser, where
//! nothing may wait for the GPU, the counters are read back without waiting: copied out when
//! the staging buffer is free, added up once its mapping completes, a submission or more later,
//! and left counting on the GPU meanwhile.

use super::renderer::Renderer;
use crate::gpu::shaders::Pass;
use anyhow::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counters {
    /// Samples and splats that came out NaN or infinite and were discarded.
    pub non_finite: u64,
    /// Rays traced (closest-hit and shadow), all passes.
    pub rays: u64,
    /// Splats too large for the fixed-point splat buffer, discarded.
    pub splat_overflow: u64,
    /// Rays traced by each pass that traces any, counted on the GPU.
    pub rays_by_pass: [(Pass, u64); 4],
}

impl Default for Counters {
    fn default() -> Counters {
        Counters {
            non_finite: 0,
            rays: 0,
            splat_overflow: 0,
            rays_by_pass: RAY_COUNTERS.map(|(pass, _)| (pass, 0)),
        }
    }
}

/// The GPU counter slots (COUNTER_* in bindings.wgsl).
pub(super) const COUNTER_SLOTS: u64 = 8;
const RAY_COUNTERS: [(Pass, usize); 4] = [
    (Pass::TraceLightSubpaths, 4),
    (Pass::TraceEyeSubpaths, 5),
    (Pass::ConnectEyeVertices, 6),
    (Pass::SplatLightVertices, 7),
];

impl Renderer {
    /// Waits for the submitted work, and fails if the device was lost or reported an error
    /// meanwhile (the work's results cannot be trusted then).
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn wait_for_gpu(&self) -> Result<()> {
        use anyhow::Context;
        let polled = self.device.poll(wgpu::PollType::wait_indefinitely());
        self.health.check()?;
        polled.context("waiting for the GPU")?;
        Ok(())
    }

    /// Copies the counters into the staging buffer and clears them.
    fn encode_counter_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_buffer_to_buffer(
            &self.counters,
            0,
            &self.counters_staging,
            0,
            COUNTER_SLOTS * 4,
        );
        encoder.clear_buffer(&self.counters, 0, None);
    }

    /// Adds one readback of the counter slots to the totals.
    fn add_counts(&mut self, c: &[u32]) {
        let totals = &mut self.counter_totals;
        totals.non_finite += c[0] as u64 + c[1] as u64;
        totals.splat_overflow += c[2] as u64;
        for (slot, (_, rays)) in RAY_COUNTERS.iter().zip(&mut totals.rays_by_pass) {
            *rays += c[slot.1] as u64;
            totals.rays += c[slot.1] as u64;
        }
    }

    /// In a browser: submits `encoder` without waiting. The counters are copied out and
    /// cleared only when the staging buffer is free; its mapping is collected by a later
    /// submission (the browser completes it between frames). No pass times: the timer needs
    /// a wait.
    #[cfg(target_arch = "wasm32")]
    pub(super) fn finish_submission(&mut self, mut encoder: wgpu::CommandEncoder) -> Result<()> {
        use crate::gpu::readback::MapRequest;
        if let Some(request) = &self.counters_mapping {
            match request.take(&self.counters_staging) {
                None => {}
                Some(Ok(bytes)) => {
                    // A Vec<u8> need not be aligned for u32s: copy, not cast.
                    self.add_counts(&bytemuck::pod_collect_to_vec::<u8, u32>(&bytes));
                    self.counters_mapping = None;
                }
                Some(Err(e)) => return Err(e.context("reading the GPU counters back")),
            }
        }
        let copy = self.counters_mapping.is_none();
        if copy {
            self.encode_counter_copy(&mut encoder);
        }
        self.queue.submit([encoder.finish()]);
        if copy {
            self.counters_mapping = Some(MapRequest::new(&self.counters_staging));
        }
        self.health.check()
    }

    /// Resolves the timestamps, copies and clears the counters, submits `encoder`, waits for
    /// it, and adds its pass times and counters to the totals.
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn finish_submission(&mut self, mut encoder: wgpu::CommandEncoder) -> Result<()> {
        if let Some(timer) = &self.timer {
            timer.resolve(&mut encoder);
        }
        self.encode_counter_copy(&mut encoder);
        self.queue.submit([encoder.finish()]);
        self.wait_for_gpu()?;
        if let Some(timer) = &mut self.timer {
            timer.collect(&self.device)?;
        }
        let slice = self.counters_staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        self.wait_for_gpu()?;
        let counts: Vec<u32> = bytemuck::cast_slice(&slice.get_mapped_range()?).to_vec();
        self.counters_staging.unmap();
        self.add_counts(&counts);
        Ok(())
    }
}
