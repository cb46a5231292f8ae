//! The flags that `render`, `converge` and `view` share: which scene to load and how, and the
//! light-transport settings each passes to the renderer. Flattened into each command's
//! arguments, so a flag means the same thing, with the same help, everywhere.

use crate::render::{MisHeuristic, Sampler};
use crate::scene::environment::EnvironmentOptions;
use crate::scene::{LoadOptions, Scene};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// A .gltf or .glb scene; the built-in Cornell box when omitted.
    pub scene: Option<PathBuf>,
    /// The glTF camera to render (camera or node name); the first one when omitted.
    #[arg(long)]
    pub camera: Option<String>,
    /// A constant environment of this radiance, e.g. 0.5,0.5,0.5.
    #[arg(long, value_parser = super::parse_rgb, conflicts_with = "environment")]
    pub background: Option<glam::Vec3>,
    /// An equirectangular environment map (.exr or .hdr) lighting the scene from infinity:
    /// top row up (+Y), u = 0.5 towards +Z, u = 0.25 towards +X.
    #[arg(long, value_name = "FILE")]
    pub environment: Option<PathBuf>,
    /// Radiance = texel × this.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub environment_intensity: f32,
    /// Turns the environment about +Y by this many degrees, counter-clockwise seen from above.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG",
        allow_hyphen_values = true
    )]
    pub environment_rotation: f32,
    /// Let the scene read buffer and image files outside its own folder (absolute paths,
    /// `..`, symlinks to elsewhere). Refused by default: only for scenes you trust.
    #[arg(long)]
    pub allow_outside_paths: bool,
}

impl SceneArgs {
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            camera: self.camera.clone(),
            background: self.background,
            environment: self.environment.as_ref().map(|path| EnvironmentOptions {
                path: path.clone(),
                intensity: self.environment_intensity,
                rotation_deg: self.environment_rotation,
            }),
            allow_outside_paths: self.allow_outside_paths,
        }
    }

    /// The scene file given, or the built-in Cornell box.
    pub fn load(&self) -> Result<Scene> {
        super::load_scene(self.scene.as_deref(), &self.load_options())
    }
}

#[derive(Args, Debug, Clone)]
pub struct TransportArgs {
    /// MIS heuristic for PT and BPT.
    #[arg(long, value_enum, default_value_t = MisHeuristic::Power)]
    pub mis: MisHeuristic,
    /// The random numbers: Owen-scrambled Sobol points (stratified per pixel) or independent
    /// ones. Both are unbiased; sobol converges faster where few dimensions carry the noise.
    #[arg(long, value_enum, default_value_t = Sampler::default())]
    pub sampler: Sampler,
    /// Light subpaths per iteration (LT and BPT). When omitted: one per pixel, except for BPT
    /// unless a point, spot or directional light shines on a mirror, glass or smooth coat
    /// (caustics only light tracing samples): one per 4 pixels.
    #[arg(long)]
    pub light_paths: Option<u32>,
    /// BPT: connections per eye vertex, to light vertices of its light subpath drawn at random
    /// (stratified) and weighted by their number; 0 = to every light vertex. Fewer make the
    /// connection pass cheaper; they paid at equal time only where connections carry little
    /// of the error (README).
    #[arg(long, default_value_t = 0)]
    pub connections: u32,
    /// Maximum path segments (1 = emitters seen directly, 2 = direct lighting).
    #[arg(long, default_value_t = 8)]
    pub max_depth: u32,
    /// Russian roulette starts after this many path vertices (Mitsuba's rr_depth).
    #[arg(long, default_value_t = 5)]
    pub rr_depth: u32,
    /// Pick the GPU adapter whose name contains this (case-insensitive).
    #[arg(long)]
    pub adapter: Option<String>,
}
