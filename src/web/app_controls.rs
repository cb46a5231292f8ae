//! The web app's side panel (a child module of `app.rs`): algorithm, depth and size, pause,
//! restart and the spp limit, the display's tonemapper and exposure, opening scenes, saving
//! PNG and EXR, and the running figures.

use super::{Purpose, WebApp, browser};
use crate::render::Renderer;
use crate::viewer::display::Tonemapper;

impl WebApp {
    pub(super) fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("bidir");
        ui.label(format!(
            "{} — {}",
            self.scene.name,
            self.gpu.adapter_label()
        ));
        ui.separator();
        let mut s = self.settings.clone();
        crate::viewer::settings_ui::algorithm_and_depth(ui, &mut s);
        ui.horizontal(|ui| {
            ui.label("Size");
            ui.add(egui::DragValue::new(&mut s.width).range(16..=4096));
            ui.label("×");
            ui.add(egui::DragValue::new(&mut s.height).range(16..=4096));
        });
        if s != self.settings && !ui.ctx().input(|i| i.pointer.any_down()) {
            self.settings = s;
            self.rebuild();
        }
        ui.separator();
        ui.horizontal(|ui| {
            let label = if self.paused { "Resume" } else { "Pause" };
            if ui.button(label).clicked() {
                self.paused = !self.paused;
            }
            if ui.button("Restart").clicked()
                && let Some(r) = &mut self.renderer
            {
                r.restart(self.settings.seed);
                self.chunk = None;
                self.published = false;
                self.restart_clock();
            }
        });
        let mut limit = self.stop_at.is_some();
        ui.horizontal(|ui| {
            ui.checkbox(&mut limit, "stop at");
            let mut n = self.stop_at.unwrap_or(256);
            ui.add_enabled(limit, egui::DragValue::new(&mut n).range(1..=1 << 20));
            ui.label("spp");
            self.stop_at = limit.then_some(n);
        });
        ui.separator();
        ui.heading("Display");
        egui::ComboBox::from_label("tonemapper")
            .selected_text(self.tonemapper.label())
            .show_ui(ui, |ui| {
                for t in Tonemapper::ALL {
                    ui.selectable_value(&mut self.tonemapper, t, t.label());
                }
            });
        ui.add(egui::Slider::new(&mut self.exposure, -8.0..=8.0).text("exposure (EV)"));
        ui.separator();
        ui.heading("Camera");
        ui.label("Drag on the image to orbit, scroll to dolly.");
        ui.separator();
        ui.heading("Files");
        if ui
            .button("Open a scene…")
            .on_hover_text("a .glb, or a .gltf with its files; or drop them on the page")
            .clicked()
            && let Err(e) = browser::pick_files(&self.inbox, ui.ctx())
        {
            self.fail(e);
        }
        ui.horizontal(|ui| {
            let idle = self.readback.is_none() && self.renderer.is_some();
            if ui
                .add_enabled(idle, egui::Button::new("Save PNG"))
                .clicked()
            {
                self.start_readback(Purpose::SavePng);
            }
            if ui
                .add_enabled(idle, egui::Button::new("Save EXR"))
                .clicked()
            {
                self.start_readback(Purpose::SaveExr);
            }
        });
        ui.separator();
        let spp = self.renderer.as_ref().map_or(0, Renderer::samples);
        ui.label(format!("{spp} spp in {:.1} s", self.seconds()));
        ui.label(format!(
            "{:.3} M samples/s",
            self.samples_per_second() * 1e-6
        ));
        if let Some(n) = &self.notice {
            ui.label(n.as_str());
        }
        if let Some(e) = &self.error {
            ui.colored_label(egui::Color32::LIGHT_RED, e.as_str());
        }
    }
}
