//! The image in the middle of the viewer: drawn from the display texture, scaled to fit;
//! mouse and keys move the camera over it, and hovering reads the pixel under the pointer
//! (its linear RGB mean, 16 bytes copied back, only when the pixel or the image changed).

use super::app::ViewerApp;
use super::session::Session;
use crate::gpu::readback::read_buffer_range;

/// The pixel under the pointer and its value.
#[derive(Clone, Debug, Default)]
pub struct Inspector {
    /// (tile, x, y, spp, renderer generation) of the value below.
    key: Option<(u32, u32, u32, u32, u64)>,
    pub value: Option<[f32; 3]>,
    /// (tile, x, y) under the pointer, if it is over the image.
    pub hovered: Option<(u32, u32, u32)>,
}

/// Radians of orbit per point dragged.
const ORBIT_PER_POINT: f32 = 0.008;

pub fn show(app: &mut ViewerApp, session: &mut Session, ui: &mut egui::Ui) {
    let (Some(texture), Some(layout)) = (app.texture, app.layout) else {
        ui.centered_and_justified(|ui| {
            ui.spinner();
        });
        return;
    };
    let (tw, th) = layout.size();
    let avail = ui.available_size() - egui::vec2(0.0, 24.0);
    let scale = (avail.x / tw as f32).min(avail.y / th as f32).max(0.05);
    let size = egui::vec2(tw as f32, th as f32) * scale;
    let response = ui
        .vertical_centered(|ui| {
            ui.add(
                egui::Image::new(egui::load::SizedTexture::new(texture, size))
                    .sense(egui::Sense::click_and_drag()),
            )
        })
        .inner;
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, "viewer image"));
    camera_input(session, ui, &response, size);
    inspect(app, session, &response, scale);
    let text = match (app.inspector.hovered, app.inspector.value) {
        (Some((tile, x, y)), Some(v)) => {
            let tile = if layout.tiles > 1 {
                format!(" s = {tile}")
            } else {
                String::new()
            };
            format!(
                "pixel ({x}, {y}){tile}: R {:.5}  G {:.5}  B {:.5}",
                v[0], v[1], v[2]
            )
        }
        _ => "hover over the image to read a pixel".to_string(),
    };
    ui.vertical_centered(|ui| ui.monospace(text));
}

fn camera_input(session: &mut Session, ui: &egui::Ui, response: &egui::Response, size: egui::Vec2) {
    let mut cam = session.camera().clone();
    let delta = response.drag_delta();
    let shift = ui.input(|i| i.modifiers.shift);
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
        || (response.dragged_by(egui::PointerButton::Primary) && shift)
    {
        cam.pan(delta.x / size.y, delta.y / size.y);
    } else if response.dragged_by(egui::PointerButton::Primary) {
        cam.orbit(-delta.x * ORBIT_PER_POINT, -delta.y * ORBIT_PER_POINT);
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            cam.dolly(scroll / 50.0);
        }
    }
    // Keys act unless a text field or slider has the keyboard.
    if !ui.ctx().egui_wants_keyboard_input() {
        let (fly, dt, reset, pause) = ui.input(|i| {
            let axis = |plus: egui::Key, minus: egui::Key| {
                i.key_down(plus) as i32 as f32 - i.key_down(minus) as i32 as f32
            };
            (
                [
                    axis(egui::Key::W, egui::Key::S),
                    axis(egui::Key::D, egui::Key::A),
                    axis(egui::Key::E, egui::Key::Q),
                ],
                i.stable_dt.min(0.1),
                i.key_pressed(egui::Key::R),
                i.key_pressed(egui::Key::Space),
            )
        });
        if fly != [0.0; 3] {
            cam.fly(fly[0], fly[1], fly[2], dt);
            ui.ctx().request_repaint();
        }
        if reset {
            session.reset_camera();
            return;
        }
        if pause {
            let paused = session.paused();
            session.set_paused(!paused);
        }
    }
    session.set_camera(cam);
}

fn inspect(app: &mut ViewerApp, session: &Session, response: &egui::Response, scale: f32) {
    let (Some(layout), Some(pos)) = (app.layout, response.hover_pos()) else {
        app.inspector.hovered = None;
        return;
    };
    let local = (pos - response.rect.min) / scale;
    let hovered = layout.pixel_at(local.x.max(0.0) as u32, local.y.max(0.0) as u32);
    app.inspector.hovered = hovered;
    let (Some((tile, x, y)), Some(renderer)) = (hovered, session.renderer()) else {
        return;
    };
    let key = (tile, x, y, renderer.samples(), session.generation);
    if app.inspector.key == Some(key) {
        return;
    }
    let pixel = (y * layout.width + x) as u64;
    let (buffer, index) = match layout.regions {
        None => (renderer.accumulation_buffer(), pixel),
        Some((first, stride)) => {
            let pixels = layout.width as u64 * layout.height as u64;
            let region = (first + tile * stride) as u64;
            (renderer.strategy_means_buffer(), region * pixels + pixel)
        }
    };
    let gpu = session.gpu();
    match read_buffer_range(&gpu.device, &gpu.queue, buffer, index * 16, 16) {
        Ok(bytes) => {
            let v: &[f32] = bytemuck::cast_slice(&bytes);
            app.inspector.value = Some([v[0], v[1], v[2]]);
            app.inspector.key = Some(key);
        }
        Err(e) => log::warn!("pixel readback failed: {e:#}"),
    }
}
