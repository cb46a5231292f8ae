//! GPU tests, all on one shared device (lavapipe in CI). One binary with modules, so wgpu is
//! linked once. A missing adapter fails these tests; it never skips them.

mod gltf_builder;
mod harness;
mod scenes;

mod bsdf;
mod bvh;
mod chi2;
mod convergence;
mod delta_cases;
mod environment;
mod features;
mod furnace;
mod hard_cases;
mod hard_cases_geometry;
mod hard_cases_numeric;
mod hard_cases_scale;
mod many_lights;
mod memory;
mod mis;
mod render;
mod sampler;
mod scene_limits;
mod splats;
mod texture_lighting;
mod textures;
mod transmission;
mod viewer;
