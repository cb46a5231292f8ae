//! The viewer's panels: the menu bar, the control panel (rendering, display, strategy view,
//! camera, readouts) and the status bar.

use super::app::ViewerApp;
use super::display::{Tonemapper, View};
use super::session::Session;
use crate::render::strategies::Technique;
use crate::render::{MisHeuristic, RenderSettings};

pub fn menu_bar(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    egui::Panel::top("menu").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open scene…").clicked() {
                    super::files::open_dialog(app, session);
                }
                if ui.button("Open environment map…").clicked() {
                    super::files::environment_dialog(app, session);
                }
                if ui.button("Save image…").clicked() {
                    super::files::save_dialog(app, session);
                }
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.separator();
            let paused = session.paused();
            if ui
                .button(if paused { "Resume" } else { "Pause" })
                .on_hover_text("Space")
                .clicked()
            {
                session.set_paused(!paused);
            }
            if ui.button("Restart").clicked() {
                session.restart();
            }
        });
    });
}

pub fn status_bar(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    egui::Panel::bottom("status").show(ui, |ui| {
        ui.horizontal(|ui| {
            if let Some(what) = session.building() {
                ui.spinner();
                ui.label(format!("building the renderer for {what}…"));
            } else if let Some(e) = &session.error {
                ui.colored_label(ui.visuals().error_fg_color, e);
            } else if let Some((text, at)) = &app.notice {
                if at.elapsed().as_secs() < 8 {
                    ui.label(text);
                }
            } else {
                ui.label(session.scene().name.clone());
            }
        });
    });
}

pub fn controls(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    egui::Panel::right("controls")
        .resizable(false)
        .default_size(250.0)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                rendering(app, session, ui);
                ui.separator();
                display(app, ui);
                ui.separator();
                strategy_view(app, session, ui);
                ui.separator();
                camera(session, ui);
                ui.separator();
                readouts(app, session, ui);
            });
        });
}

fn rendering(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    ui.heading("Rendering");
    let mut s: RenderSettings = app
        .pending_settings
        .clone()
        .unwrap_or_else(|| session.settings().clone());
    super::settings_ui::algorithm_and_depth(ui, &mut s);
    ui.horizontal(|ui| {
        ui.label("MIS");
        ui.selectable_value(&mut s.mis, MisHeuristic::Power, "power");
        ui.selectable_value(&mut s.mis, MisHeuristic::Balance, "balance");
    });
    let pixels = s.width * s.height;
    // Left open, the renderer picks the count (one per pixel, or for BPT a quarter unless a
    // delta light makes caustics): show what it picked.
    let picked = session
        .renderer()
        .map(|r| r.setup.light_paths)
        .filter(|&n| n > 0);
    let mut per_pixel = s
        .light_paths
        .or(picked)
        .map_or(1.0, |n| n as f64 / pixels as f64);
    let changed = ui
        .add(
            egui::Slider::new(&mut per_pixel, 1.0 / 64.0..=4.0)
                .logarithmic(true)
                .text("light paths / pixel"),
        )
        .on_hover_text("Light subpaths per iteration, per pixel (LT and BPT)")
        .changed();
    if changed {
        s.light_paths = Some((per_pixel * pixels as f64).round().max(1.0) as u32);
    }
    // Sliders report every intermediate value while dragged: rebuild once it is let go.
    if s != *session.settings() {
        app.pending_settings = Some(s);
    }
    if !ui.ctx().input(|i| i.pointer.any_down())
        && let Some(s) = app.pending_settings.take()
    {
        session.set_settings(s);
    }
}

fn display(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Display");
    ui.add(
        egui::Slider::new(&mut app.exposure, -10.0..=10.0)
            .text("exposure (EV)")
            .step_by(0.1),
    );
    egui::ComboBox::from_label("tonemapper")
        .selected_text(app.tonemapper.label())
        .show_ui(ui, |ui| {
            for t in Tonemapper::ALL {
                ui.selectable_value(&mut app.tonemapper, t, t.label());
            }
        });
}

fn strategy_view(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    ui.heading("Strategy view");
    let mut view = app.view;
    let (mut k, mut s, mut unweighted) = match view {
        View::Image => (3, 1, false),
        View::Technique {
            technique,
            unweighted,
        } => (technique.k(), technique.s, unweighted),
        View::PathLength { k, unweighted } => (k, 0, unweighted),
    };
    ui.horizontal(|ui| {
        if ui
            .selectable_label(matches!(view, View::Image), "image")
            .clicked()
        {
            view = View::Image;
        }
        if ui
            .selectable_label(matches!(view, View::Technique { .. }), "one (s,t)")
            .clicked()
        {
            view = View::Technique {
                technique: Technique {
                    s: s.min(k),
                    t: k + 1 - s.min(k),
                },
                unweighted,
            };
        }
        if ui
            .selectable_label(matches!(view, View::PathLength { .. }), "path length k")
            .clicked()
        {
            view = View::PathLength { k, unweighted };
        }
    });
    if !matches!(view, View::Image) {
        ui.add(egui::Slider::new(&mut k, Technique::MIN_K..=Technique::MAX_K).text("k (segments)"));
        if let View::Technique { .. } = view {
            s = s.min(k);
            ui.add(egui::Slider::new(&mut s, 0..=k).text("s (light vertices)"));
            ui.label(format!("t = {} eye vertices", k + 1 - s));
        }
        ui.checkbox(&mut unweighted, "unweighted (no MIS)");
        view = match view {
            View::Technique { .. } => View::Technique {
                technique: Technique { s, t: k + 1 - s },
                unweighted,
            },
            _ => View::PathLength { k, unweighted },
        };
    }
    if view != app.view {
        app.set_view(session, view);
    }
}

fn camera(session: &mut Session, ui: &mut egui::Ui) {
    ui.heading("Camera");
    ui.label("Drag: orbit · Shift/right drag: pan · Wheel: dolly · WASD/QE: fly");
    let mut cam = session.camera().clone();
    let mut fov = cam.yfov.to_degrees();
    if ui
        .add(egui::Slider::new(&mut fov, 5.0..=120.0).text("vertical FOV (°)"))
        .changed()
    {
        cam.yfov = fov.to_radians();
        session.set_camera(cam);
    }
    if ui.button("Reset to the scene's camera (R)").clicked() {
        session.reset_camera();
    }
}

fn readouts(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    egui::CollapsingHeader::new("Progress")
        .default_open(true)
        .show(ui, |ui| progress(app, session, ui));
}

fn progress(app: &ViewerApp, session: &Session, ui: &mut egui::Ui) {
    let s = session;
    egui::Grid::new("readouts").num_columns(2).show(ui, |ui| {
        ui.label("spp");
        ui.label(s.spp().to_string());
        ui.end_row();
        ui.label("elapsed");
        ui.label(format!("{:.1} s", s.elapsed().as_secs_f64()));
        ui.end_row();
        ui.label("samples/s");
        ui.label(format!("{:.3} M", s.samples_per_second() * 1e-6));
        ui.end_row();
        ui.label("frame interval");
        ui.label(
            app.stats
                .last_ms()
                .map_or("–".to_string(), |ms| format!("{ms:.0} ms")),
        );
        ui.end_row();
        if let Some(rate) = s.budget.pixels_per_second() {
            ui.label("chunk");
            let px = rate * s.budget.target.as_secs_f64();
            ui.label(format!("{:.0} px / {} ms", px, s.budget.target.as_millis()));
            ui.end_row();
        }
        if let Some(r) = s.renderer() {
            let c = r.counters();
            ui.label("non-finite");
            ui.label(c.non_finite.to_string());
            ui.end_row();
            if c.splat_overflow > 0 {
                ui.label("splat overflows");
                ui.label(c.splat_overflow.to_string());
                ui.end_row();
            }
        }
    });
    if let Some(r) = s.renderer() {
        let times = r.pass_times_ms();
        if !r.has_pass_timer() {
            ui.label("(no timestamp queries on this adapter)");
        } else if !times.is_empty() {
            ui.label("GPU ms per iteration:");
            egui::Grid::new("pass times").num_columns(2).show(ui, |ui| {
                for (pass, ms) in times {
                    ui.label(pass);
                    ui.label(format!("{ms:.1}"));
                    ui.end_row();
                }
            });
        }
    }
}
