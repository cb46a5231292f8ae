//! Unit tests of setup.rs: the memory plan at 4K, the light subpath default, and the error of strategy images that do not fit.

use super::*;
use crate::render::Algorithm;
use crate::render::strategies::StrategyImages;

fn limits_of(mib: u64) -> wgpu::Limits {
    wgpu::Limits {
        max_storage_buffer_binding_size: mib << 20,
        max_buffer_size: mib << 20,
        ..Default::default()
    }
}

fn settings(width: u32, height: u32, algorithm: Algorithm) -> RenderSettings {
    RenderSettings {
        width,
        height,
        algorithm,
        ..Default::default()
    }
}

#[test]
fn a_4k_image_fits_bindings_of_128_mib() {
    for (algo, splat) in [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt]
        .into_iter()
        .flat_map(|a| [(a, SplatMode::Float), (a, SplatMode::Fixed)])
    {
        let plan = plan_memory(&settings(3840, 2160, algo), splat, &limits_of(128), 64)
            .unwrap_or_else(|e| panic!("3840×2160 with {splat:?} splats: {e}"));
        assert!(plan.accumulation_bytes <= 128 << 20);
        assert!(plan.splat_bytes.iter().all(|&b| b <= 128 << 20));
        assert_eq!(
            plan.splat_bytes.iter().sum::<u64>(),
            3840 * 2160 * splat.entry_bytes()
        );
        // PT stores no subpath vertices, so its image is one wave.
        assert_eq!(
            plan.waves.len() > 1,
            algo != Algorithm::Pt,
            "{algo:?}: {} waves at 4K",
            plan.waves.len()
        );
    }
}

#[test]
fn bpt_traces_a_quarter_as_many_light_subpaths_unless_a_delta_light_makes_caustics() {
    let full = FeatureSet::full();
    let area_light_only = FeatureSet { lights: 1, ..full };
    let lambert_only = FeatureSet { bsdfs: 1, ..full };
    let background_only = FeatureSet {
        lights: 1 << 4,
        ..full
    };
    let open = |algorithm, features: &FeatureSet| {
        default_light_paths(settings(30, 10, algorithm), features, "test").light_paths
    };
    assert!(full.has_delta_lights() && lambert_only.has_delta_lights());
    assert_eq!(open(Algorithm::Bpt, &full), Some(300));
    // Delta lights over nothing specular: eye subpaths sample every path as well.
    assert!(!lambert_only.has_delta_light_caustics());
    assert_eq!(open(Algorithm::Bpt, &lambert_only), Some(75));
    assert!(!area_light_only.has_delta_lights() && !background_only.has_delta_lights());
    assert_eq!(open(Algorithm::Bpt, &area_light_only), Some(75));
    assert_eq!(open(Algorithm::Bpt, &background_only), Some(75));
    // Rounded up, never 0.
    let one_pixel = default_light_paths(settings(1, 1, Algorithm::Bpt), &area_light_only, "test");
    assert_eq!(one_pixel.light_paths, Some(1));
    // LT and PT keep theirs (one per pixel, or none), and an explicit count stands.
    assert_eq!(open(Algorithm::Lt, &area_light_only), None);
    assert_eq!(open(Algorithm::Pt, &area_light_only), None);
    let explicit = RenderSettings {
        light_paths: Some(7),
        ..settings(30, 10, Algorithm::Bpt)
    };
    let kept = default_light_paths(explicit, &area_light_only, "test");
    assert_eq!(kept.light_paths, Some(7));
}

#[test]
fn strategies_that_do_not_fit_say_what_does() {
    let s = RenderSettings {
        strategies: StrategyImages::All,
        ..settings(1920, 1080, Algorithm::Bpt)
    };
    let e = plan_memory(&s, SplatMode::Float, &limits_of(128), 64)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--strategies at 1920×1080") && e.contains("fits"),
        "{e}"
    );
    let fits = e.rsplit(' ').nth(1).unwrap();
    let (w, h) = fits.split_once('×').unwrap();
    let (w, h): (u32, u32) = (w.parse().unwrap(), h.parse().unwrap());
    plan_memory(
        &RenderSettings {
            width: w,
            height: h,
            ..s
        },
        SplatMode::Float,
        &limits_of(128),
        64,
    )
    .expect("the size the error names fits");
}
