//! `bidir compare`, `merge` and `converge` end to end.

use super::{assert_clean_failure, bidir, stderr};
use bidir::image::{ImageRgb, RenderMetadata, read_exr, read_exr_with_metadata, write_exr};
use std::path::Path;

fn write(dir: &Path, name: &str, pixels: Vec<[f32; 3]>, width: usize) {
    let img = ImageRgb {
        width,
        height: pixels.len() / width,
        pixels,
    };
    write_exr(&dir.join(name), &img, &RenderMetadata::default()).unwrap();
}

/// Synthetic images with metrics known in closed form; and each kind of bad input.
#[test]
fn compare_reports_known_metrics_and_rejects_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Reference 1 everywhere; the test is 1.1 in every channel of every pixel.
    write(d, "ref.exr", vec![[1.0; 3]; 16], 4);
    write(d, "test.exr", vec![[1.1; 3]; 16], 4);
    let o = bidir(&["compare", "test.exr", "ref.exr", "--json"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let close = |k: &str, v: f64| {
        let got = m[k].as_f64().unwrap();
        assert!(
            (got - v).abs() < 1e-5 * v.max(1.0),
            "{k}: {got} against {v}"
        );
    };
    close("rmse", 0.1);
    close("rel_mse", 0.01 / 1.01);
    close("mape", 0.1 / 1.01);
    assert!((m["mean_ratio"][1].as_f64().unwrap() - 1.1).abs() < 1e-5);
    assert_eq!(m["pixels"], 16);

    write(d, "small.exr", vec![[1.0; 3]; 4], 2);
    assert_clean_failure(
        &bidir(&["compare", "small.exr", "ref.exr"], d),
        &["small.exr", "sizes differ"],
    );
    assert_clean_failure(
        &bidir(&["compare", "missing.exr", "ref.exr"], d),
        &["missing.exr"],
    );
    let mut nan = vec![[1.0; 3]; 16];
    nan[5][2] = f32::NAN;
    write(d, "nan.exr", nan, 4);
    assert_clean_failure(
        &bidir(&["compare", "nan.exr", "ref.exr"], d),
        &["pixel (1, 1)", "not finite"],
    );
}

fn render(d: &Path, seed: &str, spp: &str, out: &str) {
    let o = bidir(
        &[
            "render",
            "--width",
            "24",
            "--height",
            "24",
            "--max-depth",
            "4",
            "--seed",
            seed,
            "--spp",
            spp,
            "-o",
            out,
            "--quiet",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Two half-spp renders merged equal one full-spp render within the noise that the halves'
/// difference measures; the header records the total spp and both seeds.
#[test]
fn merging_two_half_renders_equals_a_full_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    render(d, "1", "8", "a.exr");
    render(d, "2", "8", "b.exr");
    render(d, "3", "16", "full.exr");
    let o = bidir(&["merge", "a.exr", "b.exr", "-o", "merged.exr"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let (m, meta) = read_exr_with_metadata(&d.join("merged.exr")).unwrap();
    let meta = meta.unwrap();
    assert_eq!(meta.spp, 16);
    assert_eq!(meta.merged_seeds, vec![1, 2]);
    let (a, b, full) = (
        read_exr(&d.join("a.exr")).unwrap(),
        read_exr(&d.join("b.exr")).unwrap(),
        read_exr(&d.join("full.exr")).unwrap(),
    );
    for c in 0..3 {
        let (mut diff, mut var) = (0.0f64, 0.0f64);
        for i in 0..m.pixels.len() {
            let (pa, pb) = (a.pixels[i][c] as f64, b.pixels[i][c] as f64);
            assert!((m.pixels[i][c] as f64 - 0.5 * (pa + pb)).abs() <= 1e-6 * pa.max(pb).max(1.0));
            diff += m.pixels[i][c] as f64 - full.pixels[i][c] as f64;
            // Var(one half) ≈ (a − b)²/2; merged and full each have half of it.
            var += (pa - pb).powi(2) / 2.0;
        }
        let n = m.pixels.len() as f64;
        let (diff, se) = (diff / n, var.sqrt() / n);
        assert!(
            diff.abs() <= 4.0 * se,
            "channel {c}: merged − full = {diff:.4} ± {se:.4}"
        );
    }
    // The same seed twice is the same samples, not more of them.
    assert_clean_failure(
        &bidir(&["merge", "a.exr", "a.exr", "-o", "x.exr"], d),
        &["seed 1"],
    );
    assert_clean_failure(
        &bidir(&["merge", "a.exr", "nothere.exr", "-o", "x.exr"], d),
        &["nothere.exr"],
    );
}

/// A few seconds of `converge` on a tiny image: every output exists, the CSV is well formed,
/// and each algorithm's error falls over time.
#[test]
fn a_short_converge_run_writes_a_well_formed_report() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = bidir(
        &[
            "converge",
            "--width",
            "24",
            "--height",
            "24",
            "--max-depth",
            "4",
            "--time",
            "1.5",
            "--reference-time",
            "4",
            "--algos",
            "pt,bpt",
            "--out",
            "conv",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("conv");
    for f in [
        "convergence.csv",
        "error.svg",
        "error.png",
        "crops.png",
        "report.md",
        "reference.exr",
        "pt.exr",
        "bpt.exr",
    ] {
        assert!(out.join(f).exists(), "{f} is missing");
    }
    let csv = std::fs::read_to_string(out.join("convergence.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "algorithm,seconds,spp,rmse,rel_mse,mean_ratio_r,mean_ratio_g,mean_ratio_b"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    for algo in ["pt", "bpt"] {
        let r: Vec<(f64, u32, f64)> = rows
            .iter()
            .filter(|r| r[0] == algo)
            .map(|r| {
                assert_eq!(r.len(), 8, "{r:?}");
                (
                    r[1].parse().unwrap(),
                    r[2].parse().unwrap(),
                    r[3].parse().unwrap(),
                )
            })
            .collect();
        assert!(r.len() >= 4, "{algo}: only {} checkpoints", r.len());
        for w in r.windows(2) {
            assert!(
                w[1].0 > w[0].0 && w[1].1 > w[0].1,
                "{algo}: time and spp must grow: {w:?}"
            );
        }
        let (first, last) = (r[0].2, r[r.len() - 1].2);
        assert!(last < first, "{algo}: RMSE did not fall ({first} → {last})");
        assert!(r[r.len() - 1].0 >= 1.5, "{algo}: stopped before the budget");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("| BPT |") && report.contains("relMSE ≈"),
        "{report}"
    );
}
