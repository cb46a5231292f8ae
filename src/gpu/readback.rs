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

/// A read mapping of a whole buffer, asked for and not waited on: in a browser the mapping
/// completes between frames, natively at `device.poll`. Used by [`PendingReadback`] and by
/// the renderer's counters in a browser (render/counters.rs).
pub struct MapRequest {
    state: std::sync::Arc<std::sync::atomic::AtomicU8>,
}

const MAP_PENDING: u8 = 0;
const MAP_DONE: u8 = 1;
const MAP_FAILED: u8 = 2;

impl MapRequest {
    /// Asks for `buffer` (MAP_READ) to be mapped once the work submitted so far is done.
    pub fn new(buffer: &wgpu::Buffer) -> MapRequest {
        let state = std::sync::Arc::new(std::sync::atomic::AtomicU8::new(MAP_PENDING));
        let done = state.clone();
        buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let s = if r.is_ok() { MAP_DONE } else { MAP_FAILED };
            done.store(s, std::sync::atomic::Ordering::Release);
        });
        MapRequest { state }
    }

    /// `buffer`'s bytes once the mapping is complete (and the buffer unmapped again); None
    /// while it is not.
    pub fn take(&self, buffer: &wgpu::Buffer) -> Option<Result<Vec<u8>>> {
        match self.state.load(std::sync::atomic::Ordering::Acquire) {
            MAP_PENDING => None,
            MAP_DONE => {
                let bytes = buffer
                    .slice(..)
                    .get_mapped_range()
                    .map(|d| d.to_vec())
                    .context("reading a mapped buffer");
                buffer.unmap();
                Some(bytes)
            }
            _ => Some(Err(anyhow::anyhow!("mapping a readback buffer failed"))),
        }
    }
}

/// A copy of a buffer on its way back to the CPU, for a front end that must not wait (the
/// web page). [`PendingReadback::start`] copies and asks for the mapping;
/// [`PendingReadback::take`] hands the bytes over once the mapping is complete.
pub struct PendingReadback {
    staging: wgpu::Buffer,
    request: MapRequest,
}

impl PendingReadback {
    /// Copies `size` bytes of `buffer` from byte `offset` (both multiples of 4) and submits.
    pub fn start(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        offset: u64,
        size: u64,
    ) -> PendingReadback {
        let staging = copy_to_staging(device, queue, buffer, offset, size);
        let request = MapRequest::new(&staging);
        PendingReadback { staging, request }
    }

    /// The bytes, once the mapping is complete; None while it is not.
    pub fn take(&self) -> Option<Result<Vec<u8>>> {
        self.request.take(&self.staging)
    }
}
