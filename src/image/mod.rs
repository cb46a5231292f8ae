//! Image files: linear float EXR (with render metadata in the header), tonemapped sRGB PNG,
//! reading EXR back for comparisons, and merging independent renders.

pub mod io;
pub mod merge;
pub mod metrics;

pub use io::{
    ImageRgb, RenderMetadata, read_exr, read_exr_with_metadata, write_exr, write_image, write_png,
};
