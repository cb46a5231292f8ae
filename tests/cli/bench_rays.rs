//! `bidir bench-rays` end to end: the JSON it writes, the ray file against its documented
//! layout (README, `src/bench/ray_file.rs`), the CPU check, and bad input.

use super::{assert_clean_failure, bidir, stderr};

fn word(bytes: &[u8], offset: usize) -> u32 {
    u32::from_le_bytes(bytes[offset..offset + 4].try_into().unwrap())
}

fn float(bytes: &[u8], offset: usize) -> f32 {
    f32::from_le_bytes(bytes[offset..offset + 4].try_into().unwrap())
}

#[test]
fn bench_rays_times_three_checked_sets_and_saves_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = bidir(
        &[
            "bench-rays",
            "--width",
            "32",
            "--height",
            "32",
            "--runs",
            "1",
            "--json",
            "out.json",
            "--save-rays",
            "rays.bin",
            "--lane-model",
            "8",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("primary") && table.contains("any-hit"),
        "{table}"
    );

    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("out.json")).unwrap()).unwrap();
    assert_eq!(json["scene"], "cornell_spheres");
    assert!(json["triangles"].as_u64().unwrap() > 100_000, "{json}");
    assert!(!json["adapter"].as_str().unwrap().is_empty());
    assert_eq!(json["runs"], 1);
    assert_eq!(json["check_passed"], true, "{json}");
    let sets = json["sets"].as_array().unwrap();
    let names: Vec<&str> = sets.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["primary", "diffuse", "shadow"]);
    let counts: Vec<u64> = sets.iter().map(|s| s["rays"].as_u64().unwrap()).collect();
    assert_eq!(counts[0], 32 * 32);
    // Rays that miss make no bounce; most of the Cornell box's pixels hit.
    assert!(
        counts[1] <= counts[0] && counts[1] > counts[0] / 2,
        "{counts:?}"
    );
    assert!(
        counts[2] <= counts[1] && counts[2] > counts[0] / 2,
        "{counts:?}"
    );
    for s in sets {
        for query in ["closest", "any_hit"] {
            let q = &s[query];
            assert!(q["rays_per_second"].as_f64().unwrap() > 0.0, "{s}");
            assert_eq!(q["run_seconds"].as_array().unwrap().len(), 1, "{s}");
        }
        let check = &s["check"];
        assert_eq!(
            check["rays"], s["rays"],
            "a set this small is checked whole"
        );
        assert_eq!(check["closest_mismatches"], 0, "{s}");
        assert_eq!(check["any_hit_mismatches"], 0, "{s}");
    }
    // The tallies over whole sets: each primary hit makes one diffuse ray, and a ray without
    // an end (primary, diffuse) is occluded exactly when it hits something; some shadow rays
    // reach the light.
    let tally = |i: usize, key: &str| sets[i][key].as_u64().unwrap();
    assert_eq!(tally(0, "closest_hits"), counts[1], "{json}");
    for i in 0..2 {
        assert_eq!(tally(i, "occluded"), tally(i, "closest_hits"), "{json}");
    }
    assert!(tally(2, "occluded") < counts[2], "{json}");

    // The lane model: both queries of each set, over the whole set, in batches of 8.
    assert!(table.contains("lane model, batches of 8"), "{table}");
    let model = &json["lane_model"];
    assert_eq!(model["lanes"], 8, "{json}");
    let rows = model["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6, "{model}");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row["rays"].as_u64().unwrap(), counts[k / 2], "{row}");
        let e = row["efficiency"].as_f64().unwrap();
        assert!(e > 0.125 && e <= 1.0, "{row}");
        assert!(
            row["batch_nodes"].as_f64() >= row["nodes"].as_f64(),
            "{row}"
        );
    }

    // The ray file: a 32-byte header, then 32 bytes per ray, set after set.
    let bytes = std::fs::read(d.join("rays.bin")).unwrap();
    assert_eq!(&bytes[..8], b"BIDIRRAY");
    assert_eq!(word(&bytes, 8), 1, "version");
    assert_eq!(word(&bytes, 12), 3, "sets");
    let file_counts: Vec<u64> = (0..3)
        .map(|i| u64::from(word(&bytes, 16 + 4 * i)))
        .collect();
    assert_eq!(file_counts, counts);
    assert_eq!(word(&bytes, 28), 32, "bytes per ray");
    let total: u64 = counts.iter().sum();
    assert_eq!(bytes.len() as u64, 32 + 32 * total);
    for k in 0..total as usize {
        let r = 32 + 32 * k;
        assert_eq!(float(&bytes, r + 12), 0.0, "t_min of ray {k}");
        let dir = [0, 1, 2].map(|i| float(&bytes, r + 16 + 4 * i));
        let len = dir.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((len - 1.0).abs() < 1e-5, "ray {k}: direction {dir:?}");
        let t_max = float(&bytes, r + 28);
        let shadow = k as u64 >= counts[0] + counts[1];
        assert!(
            t_max > 0.0 && (t_max < f32::MAX) == shadow,
            "ray {k}: t_max {t_max}"
        );
    }
    // Every primary ray starts at the camera.
    assert_eq!(bytes[32..44], bytes[64..76]);
}

/// `--order sorted` traces and saves the same rays as pixel order, the diffuse and shadow
/// sets permuted (and checked against the CPU BVH like any others), the primary set as made.
#[test]
fn bench_rays_sorted_order_traces_the_same_rays_permuted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |order: &str| {
        let (json, rays) = (format!("{order}.json"), format!("{order}.bin"));
        let o = bidir(
            &[
                "bench-rays",
                "--rays",
                "400",
                "--runs",
                "1",
                "--order",
                order,
                "--json",
                &json,
                "--save-rays",
                &rays,
            ],
            d,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(&json)).unwrap()).unwrap();
        assert_eq!(json["order"], order);
        assert_eq!(json["check_passed"], true, "{json}");
        std::fs::read(d.join(&rays)).unwrap()
    };
    let (pixel, sorted) = (run("pixel"), run("sorted"));
    assert_eq!(pixel.len(), sorted.len());
    assert_eq!(pixel[..32], sorted[..32], "the same header");
    let counts: Vec<usize> = (0..3).map(|i| word(&pixel, 16 + 4 * i) as usize).collect();
    let mut start = 32;
    for (set, &n) in counts.iter().enumerate() {
        let rays = |b: &[u8]| -> Vec<Vec<u8>> {
            b[start..start + 32 * n]
                .chunks(32)
                .map(<[u8]>::to_vec)
                .collect()
        };
        let (p, s) = (rays(&pixel), rays(&sorted));
        if set == 0 {
            assert_eq!(p, s, "primary rays stay in pixel order");
        } else {
            assert_ne!(p, s, "set {set} is reordered");
            let (mut p, mut s) = (p, s);
            p.sort();
            s.sort();
            assert_eq!(p, s, "set {set} holds the same rays");
        }
        start += 32 * n;
    }
}

#[test]
fn bench_rays_rejects_bad_input_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = bidir(&["bench-rays", "nowhere.glb", "--rays", "16"], d);
    assert_clean_failure(&o, &["nowhere.glb"]);
    let o = bidir(&["bench-rays", "--runs", "0"], d);
    assert_clean_failure(&o, &["--runs"]);
    let o = bidir(&["bench-rays", "--rays", "16", "--width", "8"], d);
    assert_clean_failure(&o, &["--rays"]);
    let o = bidir(&["bench-rays", "--rays", "16", "--lane-model", "0"], d);
    assert_clean_failure(&o, &["--lane-model"]);
    let tiny = ["bench-rays", "--rays", "16", "--runs", "1"];
    let o = bidir(
        &[&tiny[..], &["--save-rays", "no/such/dir/r.bin"]].concat(),
        d,
    );
    assert_clean_failure(&o, &["no/such/dir/r.bin"]);
    let o = bidir(
        &[&tiny[..], &["--json", "no/such/dir/out.json"]].concat(),
        d,
    );
    assert_clean_failure(&o, &["no/such/dir/out.json"]);
}
