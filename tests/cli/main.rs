//! The `bidir` binary as a user runs it: the default scene renders, bad input fails with a
//! clear message and a non-zero exit (never a panic), and Ctrl-C and a lost GPU device keep
//! the work done. The
//! image tools (`compare`, `merge`, `converge`) are in `tools`, `bench-rays` in `bench_rays`,
//! the OpenGL fallback in `gl_fallback`, and the web page in a real browser in `web_page`.

mod bench_rays;
mod environment;
mod gl_fallback;
mod tools;
mod viewer_smoke;
mod web_page;

use std::path::Path;
use std::process::{Command, Output};

pub fn bidir(args: &[&str], dir: &Path) -> Output {
    bidir_with_env(args, dir, &[])
}

/// `bidir ARGS` in `dir` with these environment variables set.
pub fn bidir_with_env(args: &[&str], dir: &Path, vars: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bidir"))
        .args(args)
        .envs(vars.iter().copied())
        .current_dir(dir)
        .output()
        .expect("run bidir")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn assert_clean_failure(o: &Output, must_contain: &[&str]) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, got success: {err}");
    assert!(
        !err.contains("panicked"),
        "panic instead of an error: {err}"
    );
    for s in must_contain {
        assert!(err.contains(s), "error message lacks '{s}': {err}");
    }
}

#[test]
fn default_scene_renders_finite_and_lit_with_stats() {
    let dir = tempfile::tempdir().unwrap();
    let o = bidir(
        &[
            "render", "--width", "32", "--height", "32", "--spp", "4", "-o", "out.exr", "-o",
            "out.png", "--stats", "s.json", "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = bidir::image::read_exr(&dir.path().join("out.exr")).unwrap();
    assert_eq!((img.width, img.height), (32, 32));
    assert!(
        img.pixels
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0))
    );
    let mean = img.mean();
    assert!(
        mean.iter().all(|m| *m > 0.01),
        "the image is black: {mean:?}"
    );
    assert!(dir.path().join("out.png").exists());
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).unwrap()).unwrap();
    for key in [
        "spp",
        "seconds",
        "samples_per_second",
        "width",
        "height",
        "algo",
        "max_depth",
        "adapter",
        "driver",
    ] {
        assert!(stats.get(key).is_some(), "stats lack {key}: {stats}");
    }
    assert_eq!(stats["spp"], 4);
    assert_eq!(stats["non_finite_samples"], 0);
    assert_eq!(stats["algo"], "bpt", "BPT is the default algorithm");
    assert_eq!(stats["mis"], "power");
}

/// `--strategies DIR` writes one weighted and one unweighted EXR per (s,t) of k = 2..5 and
/// the two pyramid PNGs; the weighted techniques of the pyramid sum to the image's k = 2..5
/// part, so their sum cannot exceed the image.
#[test]
fn strategies_writes_the_pyramid_and_one_exr_per_technique() {
    let dir = tempfile::tempdir().unwrap();
    let o = bidir(
        &[
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "4",
            "--max-depth",
            "6",
            "-o",
            "out.exr",
            "--strategies",
            "st",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let st = dir.path().join("st");
    for name in ["pyramid_weighted.png", "pyramid_unweighted.png"] {
        let png = image::open(st.join(name)).unwrap();
        assert_eq!((png.width(), png.height()), (6 * 16 + 7, 4 * 16 + 5));
    }
    let image = bidir::image::read_exr(&dir.path().join("out.exr")).unwrap();
    let mut sum = [0.0f64; 3];
    for k in 2..=5u32 {
        for s in 0..=k {
            let stem = format!("k{k}_s{s}_t{}", k + 1 - s);
            let w = bidir::image::read_exr(&st.join(format!("{stem}.exr"))).unwrap();
            let u = bidir::image::read_exr(&st.join(format!("{stem}_unweighted.exr"))).unwrap();
            assert_eq!((w.width, w.height), (16, 16));
            for ((total, wm), um) in sum.iter_mut().zip(w.mean()).zip(u.mean()) {
                *total += wm;
                assert!(wm <= um + 1e-6, "{stem}: weighted above unweighted");
            }
        }
    }
    let mean = image.mean();
    for c in 0..3 {
        assert!(
            sum[c] > 0.2 * mean[c],
            "the strategies hold almost nothing: {sum:?}"
        );
        assert!(
            sum[c] <= mean[c] * 1.0001,
            "k = 2..5 exceeds the image: {sum:?} > {mean:?}"
        );
    }
}

#[test]
fn malformed_and_missing_scenes_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("broken.gltf"), "{ this is not json").unwrap();
    let o = bidir(
        &[
            "render",
            "broken.gltf",
            "--width",
            "8",
            "--height",
            "8",
            "--spp",
            "1",
        ],
        dir.path(),
    );
    assert_clean_failure(&o, &["broken.gltf"]);
    let o = bidir(&["render", "nowhere.glb", "--spp", "1"], dir.path());
    assert_clean_failure(&o, &["nowhere.glb"]);
    std::fs::write(
        dir.path().join("nobin.gltf"),
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"missing.bin","byteLength":12}]}"#,
    )
    .unwrap();
    let o = bidir(&["render", "nobin.gltf", "--spp", "1"], dir.path());
    assert_clean_failure(&o, &["nobin.gltf", "missing.bin"]);
}

#[test]
fn unsupported_options_are_errors_not_fallbacks() {
    let dir = tempfile::tempdir().unwrap();
    let o = bidir(&["render", "--algo", "vcm", "--spp", "1"], dir.path());
    assert_clean_failure(&o, &["vcm"]);
    let o = bidir(&["render", "--light-paths", "0", "--spp", "1"], dir.path());
    assert_clean_failure(&o, &["--light-paths"]);
    let o = bidir(&["render", "--spp", "1", "-o", "out.jpg"], dir.path());
    assert_clean_failure(&o, &["out.jpg"]);
    let o = bidir(&["render", "--background", "1,2", "--spp", "1"], dir.path());
    assert_clean_failure(&o, &["R,G,B"]);
    let o = bidir(
        &["render", "--adapter", "no-such-gpu-anywhere", "--spp", "1"],
        dir.path(),
    );
    assert_clean_failure(&o, &["no-such-gpu-anywhere"]);
}

/// SIGINT during a long render stops it cleanly and writes what was accumulated.
#[cfg(unix)]
#[test]
fn interrupt_writes_the_accumulated_image() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_bidir"))
        .args([
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--time",
            "120",
            "-o",
            "partial.exr",
            "--stats",
            "s.json",
            "--quiet",
        ])
        .current_dir(dir.path())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(4));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "bidir did not stop after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(
        status.success(),
        "an interrupted render should exit 0 after writing"
    );
    let img = bidir::image::read_exr(&dir.path().join("partial.exr")).unwrap();
    assert!(img.mean()[0] > 0.0);
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).unwrap()).unwrap();
    assert_eq!(stats["interrupted"], true);
    assert!(stats["spp"].as_u64().unwrap() >= 1);
}

/// A GPU device lost mid-render (destroyed, as a driver reset would): the render writes the
/// last image it copied back, says what happened, and exits non-zero.
#[test]
fn a_lost_device_writes_the_last_image_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let o = bidir(
        &[
            "render",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "64",
            "--checkpoint-seconds",
            "0",
            "--lose-device-after-spp",
            "2",
            "-o",
            "partial.exr",
            "-o",
            "partial.png",
            "--quiet",
        ],
        dir.path(),
    );
    assert_clean_failure(
        &o,
        &["device was lost", "wrote the last image", "partial.exr"],
    );
    let img = bidir::image::read_exr(&dir.path().join("partial.exr")).unwrap();
    assert!(img.mean()[0] > 0.0, "the partial image is black");
    assert!(dir.path().join("partial.png").exists());
}

/// With no usable adapter the error says how to get one.
#[test]
fn no_adapter_explains_how_to_get_one() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_bidir"))
        .args(["render", "--width", "8", "--height", "8", "--spp", "1"])
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_clean_failure(&o, &["no GPU adapter", "mesa-vulkan-drivers"]);
}

/// A triangle in `dir/scene/tri.gltf` whose buffer is `dir/tri.bin`, outside its folder.
fn scene_reading_outside_its_folder(dir: &Path) -> &'static str {
    let bin: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    std::fs::write(dir.join("tri.bin"), bin).unwrap();
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    let json = r#"{"asset":{"version":"2.0"},
        "buffers":[{"uri":"../tri.bin","byteLength":36}],
        "bufferViews":[{"buffer":0,"byteLength":36}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#;
    std::fs::write(dir.join("scene/tri.gltf"), json).unwrap();
    "scene/tri.gltf"
}

#[test]
fn scenes_reading_outside_their_folder_need_allow_outside_paths() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = scene_reading_outside_its_folder(d);
    let tiny = ["--width", "8", "--height", "8", "--background", "1,1,1"];
    let o = bidir(&[&["render", scene, "--spp", "1"][..], &tiny].concat(), d);
    let words = ["tri.gltf", "uri '../tri.bin'", "--allow-outside-paths"];
    assert_clean_failure(&o, &words);
    let o = bidir(&["converge", scene, "--out", "conv", "--time", "1"], d);
    assert_clean_failure(&o, &words);

    let allowed = [
        &["render", scene, "--spp", "1", "--allow-outside-paths"][..],
        &tiny,
        &["-o", "out.exr", "--quiet"],
    ]
    .concat();
    let o = bidir(&allowed, d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("out.exr").exists());
    // converge with the flag loads the scene and goes on to the (missing) reference.
    let o = bidir(
        &[
            "converge",
            scene,
            "--out",
            "conv",
            "--time",
            "1",
            "--reference",
            "nowhere.exr",
            "--allow-outside-paths",
        ],
        d,
    );
    assert_clean_failure(&o, &["nowhere.exr"]);
    assert!(!stderr(&o).contains("outside"), "{}", stderr(&o));
}
