//! `bidir` in a browser tab: the viewer as a web page on the browser's WebGPU (issue 16),
//! built by `web/build.sh` into `web/dist/`.
//!
//! - `chunk_pacing`: how many pixels a frame submits, from how long chunks take to come back.
//! - `page_options`: what the page's address asks for (`?spp=&width=&height=&algo=&seed=`).
//! - `entry` (wasm32): the page's start, and its message where the browser has no WebGPU.
//! - `app` (wasm32): the eframe app. It renders one chunk of an iteration per frame, from the
//!   frame callback and sized to the frame budget, never waiting for the GPU; opens dropped
//!   or picked `.glb`/`.gltf` files; saves PNG and EXR as downloads; and, when the address
//!   asks for N spp, publishes the image for automation (`window.bidirImage`). Its side
//!   panel is `app_controls.rs`, a child module.
//! - `browser` (wasm32): what the app asks of the page (title, downloads, the file picker).
//!
//! The renderer core is the native one, unchanged: in a browser its submissions do not wait
//! (`render/counters.rs`), and its splats use fixed point (WebGPU has no float atomics).

pub mod chunk_pacing;
pub mod page_options;

#[cfg(target_arch = "wasm32")]
mod app;
#[cfg(target_arch = "wasm32")]
mod browser;
#[cfg(target_arch = "wasm32")]
mod entry;
#[cfg(target_arch = "wasm32")]
pub use entry::start;
