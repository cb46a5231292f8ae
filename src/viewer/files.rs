//! Files in and out of the viewer: opening a scene (menu or drag and drop) or an environment
//! map (menu or drag and drop; the scene is loaded again under it), saving the
//! current image as PNG or EXR with the batch renderer's writer, and the automation
//! screenshot. The file dialog is egui_file's, drawn by egui itself, so it works the same
//! under any window system (and under Xvfb).

use super::app::ViewerApp;
use super::session::Session;
use crate::image::{ImageRgb, RenderMetadata, write_image};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

pub enum Dialog {
    Open(egui_file::FileDialog),
    Environment(egui_file::FileDialog),
    Save(egui_file::FileDialog),
}

fn is_environment(path: &Path) -> bool {
    matches!(
        crate::image::io::extension(path).as_deref(),
        Some("exr") | Some("hdr")
    )
}

fn is_scene(path: &Path) -> bool {
    matches!(
        crate::image::io::extension(path).as_deref(),
        Some("gltf") | Some("glb")
    )
}

fn start_folder(session: &Session) -> PathBuf {
    session
        .scene_path()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_default()
}

pub fn open_dialog(app: &mut ViewerApp, session: &Session) {
    let mut d = egui_file::FileDialog::open_file()
        .initial_path(start_folder(session))
        .title("Open a glTF scene")
        .show_files_filter(Box::new(is_scene));
    d.open();
    app.dialog = Some(Dialog::Open(d));
}

pub fn environment_dialog(app: &mut ViewerApp, session: &Session) {
    let mut d = egui_file::FileDialog::open_file()
        .initial_path(start_folder(session))
        .title("Open an environment map (.exr or .hdr)")
        .show_files_filter(Box::new(is_environment));
    d.open();
    app.dialog = Some(Dialog::Environment(d));
}

/// Lights the current scene with the environment map at `path` (keeping the intensity and
/// rotation given on the command line) by loading the scene again.
pub fn load_environment(app: &mut ViewerApp, session: &mut Session, path: PathBuf) {
    let load = &mut app.options.load;
    let (intensity, rotation_deg) = load
        .environment
        .as_ref()
        .map_or((1.0, 0.0), |e| (e.intensity, e.rotation_deg));
    load.background = None;
    load.environment = Some(crate::scene::environment::EnvironmentOptions {
        path,
        intensity,
        rotation_deg,
    });
    session.load(session.scene_path().map(Path::to_path_buf), load.clone());
}

pub fn save_dialog(app: &mut ViewerApp, session: &Session) {
    let mut d = egui_file::FileDialog::save_file()
        .initial_path(start_folder(session))
        .default_filename(format!("{}.png", session.scene().name))
        .title("Save the image (.png or .exr)");
    d.open();
    app.dialog = Some(Dialog::Save(d));
}

pub fn show_dialog(app: &mut ViewerApp, session: &mut Session, ui: &egui::Ui) {
    let Some(dialog) = &mut app.dialog else {
        return;
    };
    let (d, kind) = match dialog {
        Dialog::Open(d) => (d, 0),
        Dialog::Environment(d) => (d, 1),
        Dialog::Save(d) => (d, 2),
    };
    if !d.show(ui.ctx()).selected() {
        if !d.visible() {
            app.dialog = None;
        }
        return;
    }
    let path = d.path().map(Path::to_path_buf);
    app.dialog = None;
    let Some(path) = path else {
        return;
    };
    match kind {
        0 => load(app, session, path),
        1 => load_environment(app, session, path),
        _ => match save_image(app, session, &path) {
            Ok(()) => app.notify(format!("saved {}", path.display())),
            Err(e) => session.error = Some(format!("{e:#}")),
        },
    }
}

/// Starts loading `path` (the previous scene stays until it has loaded).
pub fn load(app: &ViewerApp, session: &mut Session, path: PathBuf) {
    if !is_scene(&path) {
        session.error = Some(format!(
            "{}: not a glTF scene (.gltf or .glb)",
            path.display()
        ));
        return;
    }
    let opts = app.options.load.clone();
    session.load(Some(path), opts);
}

/// A dropped scene is loaded; a dropped `.exr` / `.hdr` lights the current scene.
pub fn handle_dropped_files(app: &mut ViewerApp, session: &mut Session, ui: &egui::Ui) {
    let dropped: Vec<PathBuf> = ui.input(|i| {
        i.raw
            .dropped_files
            .iter()
            .map(|f| f.path().to_path_buf())
            .collect()
    });
    if let Some(path) = dropped.into_iter().next() {
        if is_environment(&path) {
            load_environment(app, session, path);
        } else {
            load(app, session, path);
        }
    }
}

/// Writes the current image (the full image, whatever the view) with the batch writer:
/// EXR linear with bidir's header, PNG tonemapped by clamp at the viewer's exposure.
pub fn save_image(app: &ViewerApp, session: &Session, path: &Path) -> Result<()> {
    match crate::image::io::extension(path).as_deref() {
        Some("png") | Some("exr") => {}
        _ => bail!("{}: unknown image format; use .png or .exr", path.display()),
    }
    let Some(r) = session.renderer() else {
        bail!("nothing rendered yet");
    };
    if r.samples() == 0 {
        bail!("no sample rendered yet; nothing was written");
    }
    let s = r.settings();
    let image = ImageRgb::from_rgba(s.width, s.height, &r.read_image()?);
    let meta = RenderMetadata {
        spp: r.samples(),
        seed: s.seed,
        algorithm: s.algorithm.name().to_string(),
        scene: session.scene().name.clone(),
        max_depth: s.max_depth,
        ..Default::default()
    };
    write_image(path, &image, &meta, app.exposure)
}

/// The automation screenshot, as PNG.
pub fn save_screenshot(path: &Path, image: &egui::ColorImage) -> Result<()> {
    let [w, h] = image.size;
    let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let img = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
        .context("the screenshot has the wrong size")?;
    img.save(path)
        .with_context(|| format!("writing the screenshot {}", path.display()))?;
    log::info!("wrote the screenshot {}", path.display());
    Ok(())
}
