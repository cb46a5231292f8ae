//! Per-pass GPU times from timestamp queries written at the start and end of each compute
//! pass. Adapters without TIMESTAMP_QUERY report none.

use crate::gpu::shaders::Pass;

pub struct PassTimer {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    capacity: u32,
    /// (pass, index of its begin query) recorded in the current batch.
    recorded: Vec<(Pass, u32)>,
    period_ns: f64,
    /// Accumulated GPU nanoseconds per pass, over all batches.
    pub totals_ns: Vec<(Pass, f64, u64)>,
}

impl PassTimer {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, max_passes: u32) -> PassTimer {
        let capacity = 2 * max_passes;
        let query_set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: capacity,
        });
        let size = capacity as u64 * 8;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        PassTimer {
            query_set,
            resolve,
            readback,
            capacity,
            recorded: Vec::new(),
            period_ns: queue.get_timestamp_period() as f64,
            totals_ns: Pass::ALL.iter().map(|&p| (p, 0.0, 0)).collect(),
        }
    }

    /// Timestamp writes for the next pass, or None when the batch's queries are used up.
    pub fn writes(&mut self, pass: Pass) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let begin = 2 * self.recorded.len() as u32;
        if begin + 2 > self.capacity {
            return None;
        }
        self.recorded.push((pass, begin));
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.query_set,
            beginning_of_pass_write_index: Some(begin),
            end_of_pass_write_index: Some(begin + 1),
        })
    }

    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        let n = 2 * self.recorded.len() as u32;
        if n == 0 {
            return;
        }
        encoder.resolve_query_set(&self.query_set, 0..n, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, n as u64 * 8);
    }

    /// After the batch's submission completed: adds its pass times to the totals.
    pub fn collect(&mut self, device: &wgpu::Device) -> anyhow::Result<()> {
        let n = 2 * self.recorded.len() as u64;
        if n == 0 {
            return Ok(());
        }
        let slice = self.readback.slice(0..n * 8);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        device.poll(wgpu::PollType::wait_indefinitely())?;
        {
            let data = slice.get_mapped_range()?;
            let stamps: &[u64] = bytemuck::cast_slice(&data);
            for &(pass, begin) in &self.recorded {
                let (b, e) = (stamps[begin as usize], stamps[begin as usize + 1]);
                let dt = e.saturating_sub(b) as f64 * self.period_ns;
                if let Some(t) = self.totals_ns.iter_mut().find(|t| t.0 == pass) {
                    t.1 += dt;
                    t.2 += 1;
                }
            }
        }
        self.readback.unmap();
        self.recorded.clear();
        Ok(())
    }
}
