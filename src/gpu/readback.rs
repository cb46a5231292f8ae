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
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
    queue.submit([encoder.finish()]);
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
