//! The passes and integrators: one progressive iteration is a list of compute passes
//! (see `iterations.rs`, `Renderer::encode_wave`). PT, LT and BPT run on the same passes: PT is the
//! eye-subpath machinery with s ∈ {0, 1}, LT the light-subpath machinery with t = 1, and BPT
//! every (s,t) with MIS.

pub mod camera;
pub mod counters;
mod iterations;
pub mod outputs;
pub mod renderer;
pub mod sampler;
mod setup;
pub mod stepping;
pub mod strategies;
pub mod timing;
pub mod waves;

pub use renderer::{Counters, RenderSettings, Renderer};
pub use sampler::Sampler;

/// The light-transport algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Path tracing with next-event estimation (MIS of s = 0 and s = 1).
    Pt,
    /// Light tracing: light subpaths connected to the camera (t = 1), no MIS.
    Lt,
    /// Bidirectional path tracing: every (s,t), MIS-weighted.
    Bpt,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Pt => "pt",
            Algorithm::Lt => "lt",
            Algorithm::Bpt => "bpt",
        }
    }

    /// `ALGORITHM_*` in common.wgsl.
    pub fn gpu_code(self) -> u32 {
        match self {
            Algorithm::Pt => 0,
            Algorithm::Lt => 1,
            Algorithm::Bpt => 2,
        }
    }

    pub fn traces_eye_subpaths(self) -> bool {
        self != Algorithm::Lt
    }

    pub fn traces_light_subpaths(self) -> bool {
        self != Algorithm::Pt
    }

    /// Whether the connection and sum passes run: the techniques s ≥ 2, t ≥ 2 (s = 0 and
    /// s = 1 are evaluated in the eye pass, which for PT completes the sample).
    pub fn connects_subpaths(self) -> bool {
        self == Algorithm::Bpt
    }
}

/// The MIS heuristic (Veach 1997, §9.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum MisHeuristic {
    /// Weights proportional to the pdfs.
    Balance,
    /// Weights proportional to the squared pdfs (β = 2).
    #[default]
    Power,
}

impl MisHeuristic {
    pub fn name(self) -> &'static str {
        match self {
            MisHeuristic::Balance => "balance",
            MisHeuristic::Power => "power",
        }
    }

    /// `MIS_*` in mis.wgsl.
    pub fn gpu_code(self) -> u32 {
        match self {
            MisHeuristic::Balance => 0,
            MisHeuristic::Power => 1,
        }
    }
}
