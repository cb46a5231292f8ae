//! The passes and integrators: one progressive iteration is a list of compute passes
//! (see `renderer::Renderer::encode_iteration`). PT is the eye-subpath machinery with s ∈ {0, 1}.

pub mod camera;
pub mod renderer;
pub mod timing;

pub use renderer::{Counters, RenderSettings, Renderer};

/// The light-transport algorithm. Only path tracing exists so far; light tracing and BPT
/// arrive with the connection pass for s ≥ 2 and t = 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Path tracing with next-event estimation (MIS of s = 0 and s = 1).
    Pt,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Pt => "pt",
        }
    }
}
