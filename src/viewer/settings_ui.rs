//! The render settings that both front ends edit alike, the native viewer's panel
//! (`panels.rs`) and the web page's (`web/app_controls.rs`): the algorithm and the maximum
//! depth, so that the two cannot drift apart.

use crate::render::{Algorithm, RenderSettings};

/// The algorithm selector (PT, LT, BPT) and the max-depth slider, editing `s`.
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
}
