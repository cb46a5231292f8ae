//! What lights a scene from infinity, decided once when a scene is loaded (every command and
//! the viewer load through `load_gltf` / `load_gltf_from_memory`): the `--environment` map or
//! the `--background` colour of the options, or, for a scene with no light of positive power
//! and neither option, a uniform white sky of radiance 1 with one warning (DESIGN.md).

use super::environment::EnvironmentMap;
use super::lights::LightSet;
use super::{LoadOptions, Scene};
use anyhow::Result;
use glam::Vec3;
use std::sync::Arc;

/// The radiance of the sky a lightless scene gets.
pub const DEFAULT_SKY: Vec3 = Vec3::ONE;

/// Attaches the options' environment map, or the default sky to a lightless scene.
pub fn apply(mut scene: Scene, opts: &LoadOptions) -> Result<Scene> {
    if let Some(env) = &opts.environment {
        scene.environment = Some(Arc::new(EnvironmentMap::load(env)?));
    } else if scene.background.is_none() && LightSet::collect(&scene).lights.is_empty() {
        log::warn!(
            "{}: the scene has no light; lighting it with a uniform white sky of radiance 1 \
             (give --background 0,0,0 for black)",
            scene.name
        );
        scene.background = Some(DEFAULT_SKY);
    }
    Ok(scene)
}
