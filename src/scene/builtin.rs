//! The built-in default scene, embedded in the binary: the Cornell box with an area light,
//! a mirror sphere and a glass sphere (assets/cornell_spheres, with its Mitsuba reference).

use super::{LoadOptions, Scene, load_gltf_from_memory};

const GLTF: &[u8] = include_bytes!("../../assets/cornell_spheres/scene.gltf");
const BIN: &[u8] = include_bytes!("../../assets/cornell_spheres/cornell_spheres.bin");

pub const DEFAULT_SCENE_NAME: &str = "cornell_spheres";

pub fn default_scene(opts: &LoadOptions) -> anyhow::Result<Scene> {
    let resolve = |uri: &str| (uri == "cornell_spheres.bin").then(|| BIN.to_vec());
    load_gltf_from_memory(DEFAULT_SCENE_NAME, GLTF, &resolve, opts)
}
