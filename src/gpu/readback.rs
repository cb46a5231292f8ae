//! Copying a GPU buffer back to the CPU (tests, the final image, counters).

use anyhow::{Context, Result};

/// Copies `size` bytes of `buffer` (which needs COPY_SRC) into a new Vec, blocking.
pub fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>> {
    read_buffer_range(device, queue, buffer, 0, size)
}

/// Copies `size` bytes of `buffer` from byte `offset` (both multiples of 4).
pub fn read_buffer_range(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> Result<Vec<u8>> {
    let staging = copy_to_staging(device, queue, buffer, offset, size);
    let slice = staging.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .context("waiting for a readback")?;
    rx.recv()
        .context("readback callback never ran")?
        .context("mapping a readback buffer")?;
    let data = slice.get_mapped_range()?.to_vec();
    staging.unmap();
    Ok(data)
}

/// Submits a copy of `size` bytes of `buffer` from `offset` into a new mappable buffer.
fn copy_to_staging(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> wgpu::Buffer {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
    queue.submit([encoder.finish()]);
    staging
}

/// A copy of a buffer on its way back to the CPU, for a front end that must not wait (the
/// web page: a browser completes the mapping between frames; natively, `device.poll` does).
/// [`PendingReadback::start`] copies and asks for the mapping; [`PendingReadback::take`]
/// hands the bytes over once the mapping is complete.
pub struct PendingReadback {
    staging: wgpu::Buffer,
    state: std::sync::Arc<std::sync::atomic::AtomicU8>,
}

const READBACK_PENDING: u8 = 0;
const READBACK_MAPPED: u8 = 1;
const READBACK_FAILED: u8 = 2;

impl PendingReadback {
    /// Copies `size` bytes of `buffer` from byte `offset` (both multiples of 4) and submits.
    pub fn start(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        offset: u64,
        size: u64,
    ) -> PendingReadback {
        use std::sync::atomic::{AtomicU8, Ordering};
        let staging = copy_to_staging(device, queue, buffer, offset, size);
        let state = std::sync::Arc::new(AtomicU8::new(READBACK_PENDING));
        let done = state.clone();
        staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let s = if r.is_ok() {
                READBACK_MAPPED
            } else {
                READBACK_FAILED
            };
            done.store(s, Ordering::Release);
        });
        PendingReadback { staging, state }
    }

    /// The bytes, once the mapping is complete; None while it is not.
    pub fn take(&self) -> Option<Result<Vec<u8>>> {
        match self.state.load(std::sync::atomic::Ordering::Acquire) {
            READBACK_PENDING => None,
            READBACK_MAPPED => {
                let bytes = self
                    .staging
                    .slice(..)
                    .get_mapped_range()
                    .map(|d| d.to_vec())
                    .context("reading a mapped buffer");
                self.staging.unmap();
                Some(bytes)
            }
            _ => Some(Err(anyhow::anyhow!("mapping a readback buffer failed"))),
        }
    }
}
