//! `bidir view` for real: the eframe window under Xvfb, on lavapipe. It renders some frames,
//! saves a screenshot of its own window, prints its frame statistics and exits cleanly.
//! Without Xvfb the test says so and passes, unless BIDIR_REQUIRE_XVFB is set (CI sets it
//! after installing Xvfb).

use super::{assert_clean_failure, bidir, stderr};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts Xvfb on a free display (it writes the number to the pipe given by -displayfd).
fn start_xvfb() -> Option<Xvfb> {
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1100x760x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut line = String::new();
    BufReader::new(child.stdout.take()?)
        .read_line(&mut line)
        .ok()?;
    let n: u32 = line.trim().parse().ok()?;
    Some(Xvfb {
        child,
        display: format!(":{n}"),
    })
}

/// Xvfb, or None after saying why the test did not run (a failure where CI requires it).
fn xvfb_or_skip() -> Option<Xvfb> {
    let x = start_xvfb();
    if x.is_none() {
        assert!(
            std::env::var_os("BIDIR_REQUIRE_XVFB").is_none(),
            "BIDIR_REQUIRE_XVFB is set but Xvfb did not start"
        );
        eprintln!(
            "SKIPPED: Xvfb is not installed (apt-get install xvfb), so the window test did not run"
        );
    }
    x
}

/// Runs `bidir view ARGS` on the Xvfb display in `dir`, within 240 s.
fn view(x: &Xvfb, dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bidir"))
        .arg("view")
        .args(args)
        .current_dir(dir)
        .env("DISPLAY", &x.display)
        .env("XDG_RUNTIME_DIR", dir)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start bidir view");
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(240) {
            let _ = child.kill();
            panic!("bidir view did not exit within 240 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    child.wait_with_output().unwrap()
}

/// The spp of the summary line "BPT at 128x128: N spp in T s, …".
fn summary_spp(stdout: &str) -> u32 {
    let summary = stdout.lines().last().unwrap_or_default();
    summary
        .split(": ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no spp in the summary: {stdout}"))
}

#[test]
fn the_viewer_window_renders_screenshots_and_exits_cleanly() {
    let Some(x) = xvfb_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = view(
        &x,
        dir.path(),
        &[
            "--width",
            "128",
            "--height",
            "128",
            "--max-depth",
            "4",
            // 40 frames sometimes ended before the first BPT iteration at 128² completed
            // when the other CLI tests loaded the two cores (0 spp after 59 frames, 3.3 s).
            "--exit-after-frames",
            "100",
            "--screenshot",
            "shot.png",
        ],
    );
    let status = out.status;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let err = stderr(&out);
    assert!(status.success(), "bidir view failed: {err}");
    assert!(!err.contains("panicked"), "{err}");
    // "BPT at 128x128: N spp in T s, R M samples/s; F frames, frame time …"
    let summary = stdout.lines().last().unwrap_or_default();
    eprintln!("{summary}");
    let spp = summary_spp(&stdout);
    assert!(spp >= 1, "nothing accumulated: {summary}");
    assert!(summary.contains("frame time while rendering"), "{summary}");

    let shot = image::open(dir.path().join("shot.png"))
        .expect("the screenshot was written")
        .to_rgb8();
    assert!(
        shot.width() >= 600 && shot.height() >= 400,
        "{:?}",
        shot.dimensions()
    );
    // Not blank: the UI draws text and widgets, and the image area holds the lit box.
    let lum: Vec<f64> = shot
        .pixels()
        .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    assert!(
        var.sqrt() > 10.0,
        "the screenshot is almost uniform: σ = {}",
        var.sqrt()
    );
    // The red wall of the Cornell box, in the left part of the window.
    let reds = shot
        .enumerate_pixels()
        .filter(|(x, _, p)| {
            *x < shot.width() * 2 / 3 && p[0] > 2 * p[1] + 10 && p[0] > 2 * p[2] + 10
        })
        .count();
    assert!(
        reds > 200,
        "no red wall in the screenshot ({reds} red pixels)"
    );
}

/// A lost device (`Device::destroy` standing in for a driver reset), detected by the UI before
/// it paints, and with egui painting on the lost device (egui-wgpu 0.37 may panic then, and the
/// viewer catches it): either way the window closes, one opens on a new device, renders there
/// and exits cleanly.
#[test]
fn after_a_device_loss_the_viewer_starts_again_on_a_new_device() {
    let Some(x) = xvfb_or_skip() else {
        return;
    };
    for mid_frame in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec![
            "--width",
            "32",
            "--height",
            "32",
            "--max-depth",
            "3",
            "--exit-after-seconds",
            "2",
            "--lose-device-after-spp",
            "2",
        ];
        if mid_frame {
            args.push("--lose-device-mid-frame");
        }
        let out = view(&x, dir.path(), &args);
        let err = stderr(&out);
        assert!(out.status.success(), "mid-frame {mid_frame}: {err}");
        for w in [
            "destroying the GPU device at 2 spp",
            "the GPU device was lost (Destroyed): a new window opens on a new device",
            "starting again on",
        ] {
            assert!(
                err.contains(w),
                "mid-frame {mid_frame}: '{w}' missing: {err}"
            );
        }
        if !mid_frame {
            assert!(
                !err.contains("the window stopped after"),
                "a loss seen by the UI reached egui's painter: {err}"
            );
        }
        eprintln!(
            "mid-frame {mid_frame}: egui's painter {} on the lost device",
            if err.contains("the window stopped after") {
                "panicked (caught)"
            } else {
                "did not panic"
            }
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let spp = summary_spp(&stdout);
        assert!(
            spp >= 1,
            "mid-frame {mid_frame}: nothing accumulated on the new device: {stdout}"
        );
    }
}

#[test]
fn the_viewer_rejects_bad_input_before_opening_a_window() {
    let dir = tempfile::tempdir().unwrap();
    let o = bidir(&["view", "missing.gltf"], dir.path());
    assert_clean_failure(&o, &["missing.gltf"]);
    let o = bidir(&["view", "--frame-budget-ms", "0"], dir.path());
    assert_clean_failure(&o, &["--frame-budget-ms"]);
    let o = bidir(&["view", "--screenshot", "a.png"], dir.path());
    assert_clean_failure(&o, &["--exit-after-frames"]);
}
