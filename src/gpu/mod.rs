//! Everything that touches wgpu below the passes: the device, the shared struct layouts,
//! shader assembly, pipelines and their disk cache, the packed scene buffers and readback.

pub mod binding_parts;
pub mod context;
pub mod environment_buffer;
pub mod layout;
pub mod pass_bindings;
pub mod pipeline_cache;
pub mod pipelines;
pub mod readback;
pub mod scene_buffers;
pub mod scene_tables;
pub mod shaders;
pub mod texture_buffers;

pub use context::GpuContext;
