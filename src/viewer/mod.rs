//! `bidir view`: the interactive progressive viewer, an eframe window on the renderer's own
//! wgpu device (egui-wgpu takes the existing instance, adapter, device and queue).
//!
//! - `window`: opening the window, and a new one on a new device after a device loss.
//! - `app`: the frame loop; `panels` and `image_view`: the UI; `files`: open, drop, save.
//! - `session`: the scene, renderer builds on a worker thread, and the accumulation;
//!   `render_thread`: renders it chunk by chunk beside the UI.
//! - `budget`: how many pixels one submission may take so a frame stays in budget.
//! - `display`: the tonemap pass into the texture egui draws; `orbit`: the camera controller.
//! - `stats`: frame times; `device_loss`: a lost device, and the window on a new one.
//!
//! - `settings_ui`: the settings widgets the viewer and the web page share.
//!
//! `budget`, `display`, `orbit` and `settings_ui` build for wasm32 too: the web page
//! (`crate::web`) shares them. The rest needs threads, files and a native window.

pub mod budget;
pub mod display;
pub mod orbit;
pub mod settings_ui;

#[cfg(not(target_arch = "wasm32"))]
pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod device_loss;
#[cfg(not(target_arch = "wasm32"))]
pub mod files;
#[cfg(not(target_arch = "wasm32"))]
pub mod image_view;
#[cfg(not(target_arch = "wasm32"))]
pub mod panels;
#[cfg(not(target_arch = "wasm32"))]
pub mod render_thread;
#[cfg(not(target_arch = "wasm32"))]
pub mod session;
#[cfg(not(target_arch = "wasm32"))]
pub mod stats;
#[cfg(not(target_arch = "wasm32"))]
mod window;

#[cfg(not(target_arch = "wasm32"))]
pub use app::{ViewerApp, ViewerOptions};
#[cfg(not(target_arch = "wasm32"))]
pub use window::{run, wgpu_setup};
