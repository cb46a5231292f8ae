//! The render settings that both front ends edit alike, the native viewer's panel
//! (`panels.rs`) and the web page's (`web/app_controls.rs`): the algorithm and the maximum
//! depth and the sampler, so that the two cannot drift apart.

use crate::render::{Algorithm, RenderSettings, Sampler};

/// The algorithm selector (PT, LT, BPT), the max-depth slider and the sampler, editing `s`.
pub fn algorithm_and_depth(ui: &mut egui::Ui, s: &mut RenderSettings) {
    ui.horizontal(|ui| {
        ui.label("Algorithm");
        for (algo, label) in [
            (Algorithm::Pt, "PT"),
            (Algorithm::Lt, "LT"),
            (Algorithm::Bpt, "BPT"),
        ] {
            ui.selectable_value(&mut s.algorithm, algo, label);
        }
    });
    ui.add(egui::Slider::new(&mut s.max_depth, 1..=32).text("max depth"));
    ui.horizontal(|ui| {
        ui.label("Sampler");
        for sampler in [Sampler::Independent, Sampler::Sobol] {
            ui.selectable_value(&mut s.sampler, sampler, sampler.name());
        }
    });
}
