//! Image files: linear float EXR (with render metadata in the header), tonemapped sRGB PNG,
//! and reading EXR back for comparisons.

pub mod io;
pub mod metrics;

pub use io::{ImageRgb, RenderMetadata, read_exr, write_exr, write_image, write_png};
