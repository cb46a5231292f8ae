//! bidir: a GPU light-transport renderer on wgpu.
//!
//! Data flow (DESIGN.md): `scene` (CPU: glTF import, BVH, lights) → `gpu` (device, packed
//! buffers, pipelines) → `render` (the passes of one progressive iteration) → `image` (EXR /
//! PNG, metrics, merging) → `converge` (speed against error). The front ends (`cli`, and
//! `viewer`, the egui window, and `web`, the page on WebGPU) depend on the core; the core
//! never depends on them. `bench`
//! times the renderer's ray queries on their own (`bidir bench-rays`).

pub mod bench;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod converge;
pub mod gpu;
pub mod image;
pub mod render;
pub mod scene;
pub mod viewer;
pub mod web;
