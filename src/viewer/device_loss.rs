//! A lost GPU device in the viewer (a driver reset, a removed GPU, `Device::destroy`).
//!
//! egui's painter draws on the renderer's device, so the window that sees the loss cannot go
//! on drawing either: it hands its scene, settings and camera over as a [`Resume`] and closes.
//! `viewer::run` then opens a new device and a new window on it, which shows what happened and
//! offers to start again there ([`dialog`]); the accumulation starts over from 0 spp, with the
//! same camera. Automated runs (`--exit-after-*`) have nobody to click, so they start again at
//! once.

use super::orbit::OrbitCamera;
use crate::render::RenderSettings;
use crate::scene::Scene;
use std::path::PathBuf;
use std::sync::Arc;

/// What a window whose device was lost hands to the next one.
#[derive(Debug)]
pub struct Resume {
    pub scene: Arc<Scene>,
    pub path: Option<PathBuf>,
    pub settings: RenderSettings,
    pub camera: OrbitCamera,
    pub lost: Lost,
}

/// What was lost, for the new window to say.
#[derive(Clone, Debug)]
pub struct Lost {
    /// What wgpu reported.
    pub problem: String,
    /// Samples per pixel the lost accumulation had.
    pub spp: u32,
}

/// What the user chose in the dialog.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    Undecided,
    StartAgain,
    Quit,
}

/// The dialog of the window opened after a loss, on the device named `adapter`.
pub fn dialog(ctx: &egui::Context, lost: &Lost, adapter: &str) -> Choice {
    let mut choice = Choice::Undecided;
    egui::Window::new("The GPU device was lost")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            ui.colored_label(ui.visuals().error_fg_color, &lost.problem);
            ui.label(format!(
                "The image had {} spp; it was on the lost device and is gone. \
                 A new device is open on {adapter}.",
                lost.spp
            ));
            ui.horizontal(|ui| {
                if ui.button("Start again on the new device").clicked() {
                    choice = Choice::StartAgain;
                }
                if ui.button("Quit").clicked() {
                    choice = Choice::Quit;
                }
            });
        });
    choice
}

/// Runs a window, treating a panic as the device loss it follows from when the device was
/// lost. egui-wgpu 0.37 panics when it paints on a lost device ("Failed to create staging
/// buffer", renderer.rs), and a loss can come between a frame's UI, which would have seen it,
/// and its painting. The panic message is then logged as a warning instead of printed as a
/// crash; any other panic stays a panic.
pub fn run_window(
    health: &crate::gpu::context::DeviceHealth,
    window: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind, set_hook, take_hook};
    let default: Arc<dyn Fn(&std::panic::PanicHookInfo) + Send + Sync> = Arc::from(take_hook());
    let (hook_default, hook_health) = (default.clone(), health.clone());
    set_hook(Box::new(move |info| match hook_health.problem() {
        Some(problem) => log::warn!("the window stopped after '{problem}': {info}"),
        None => hook_default(info),
    }));
    let outcome = catch_unwind(AssertUnwindSafe(window));
    set_hook(Box::new(move |info| default(info)));
    match outcome {
        Ok(result) => result,
        Err(_) if health.problem().is_some() => Ok(()),
        Err(panic) => resume_unwind(panic),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::context::DeviceHealth;

    /// The panic hook is global: one test at a time swaps it.
    static HOOK: std::sync::Mutex<()> = std::sync::Mutex::new(());

    #[test]
    fn a_panic_after_a_device_problem_ends_the_window_quietly() {
        let _one = HOOK.lock().unwrap_or_else(|p| p.into_inner());
        let health = DeviceHealth::default();
        health.record("the GPU device was lost (Destroyed)".into());
        let r = run_window(&health, || panic!("Failed to create staging buffer"));
        assert!(r.is_ok());
    }

    #[test]
    fn any_other_panic_stays_a_panic_and_results_pass_through() {
        let _one = HOOK.lock().unwrap_or_else(|p| p.into_inner());
        let health = DeviceHealth::default();
        let caught = std::panic::catch_unwind(|| {
            let _ = run_window(&health, || panic!("a bug"));
        });
        assert!(caught.is_err(), "a panic on a healthy device was swallowed");
        assert!(run_window(&health, || Ok(())).is_ok());
        let e = run_window(&health, || anyhow::bail!("no window")).unwrap_err();
        assert_eq!(e.to_string(), "no window");
    }
}
