//! The samplers on the GPU (shaders/rng.wgsl) against their Rust twin
//! (`bidir::render::sampler`), bit for bit: both samplers, many keys and dimension groups,
//! sample indices from 0 to 2^32 − 1, and the light subpaths' swapped key; and what the
//! sobol sampler renders: the same image as independent samples, and per pixel the same as
//! a reference of independent samples.

use super::convergence::{Chunked, assert_same_image, diffuse_box, render_chunks_with};
use super::harness::run_pure;
use bidir::render::sampler::pcg4d;
use bidir::render::{Algorithm, RenderSettings, Sampler};
use bidir::scene::{LoadOptions, Scene, load_gltf};
use std::path::Path;

const KERNEL: &str = r#"
fn test_kernel(i: u32, x: vec4<f32>) {
    let k = bitcast<vec4<u32>>(x);
    // k.w: the group in the low 16 bits, the stream above.
    var independent = rng_at(k.x, k.y, k.z, k.w >> 16u, k.w & 0xffffu, SAMPLER_INDEPENDENT);
    var sobol = rng_at(k.x, k.y, k.z, k.w >> 16u, k.w & 0xffffu, SAMPLER_SOBOL);
    t_write(i, 0u, bitcast<vec4<f32>>(rng_next4(&independent)));
    t_write(i, 1u, bitcast<vec4<f32>>(rng_next4(&sobol)));
    // The next group of the same generator.
    t_write(i, 2u, bitcast<vec4<f32>>(rng_next4(&sobol)));
    // A light subpath's generator: entity k.x as the light subpath, k.y as the iteration.
    var light = rng_light_subpath(k.x, k.y, k.z, SAMPLER_SOBOL);
    t_write(i, 3u, bitcast<vec4<f32>>(rng_next4(&light)));
}
"#;

#[test]
fn the_gpu_samplers_equal_the_rust_twin_bit_for_bit() {
    let mut keys = Vec::new();
    for n in 0..2048u32 {
        let h = pcg4d([n, 17, 4, 1]);
        let index = match n % 4 {
            0 => n,
            1 => h[1],
            2 => u32::MAX - n,
            _ => h[1] >> 20,
        };
        let stream = 1 + n % 4;
        keys.push([h[0], index, h[2] % 7, (stream << 16) | (n % 40)]);
    }
    let inputs: Vec<[f32; 4]> = keys.iter().map(|k| k.map(f32::from_bits)).collect();
    let out = run_pure(KERNEL, &inputs, 4);
    let bits = |v: [f32; 4]| v.map(f32::to_bits);
    for (n, k) in keys.iter().enumerate() {
        let (key, counter) = ([k[0], k[1], k[2]], k[3]);
        assert_eq!(
            bits(out[4 * n]),
            Sampler::Independent.values4(key, counter),
            "independent, key {k:?}"
        );
        assert_eq!(
            bits(out[4 * n + 1]),
            Sampler::Sobol.values4(key, counter),
            "sobol, key {k:?}"
        );
        assert_eq!(
            bits(out[4 * n + 2]),
            Sampler::Sobol.values4(key, counter + 1),
            "sobol's next group, key {k:?}"
        );
        assert_eq!(
            bits(out[4 * n + 3]),
            Sampler::Sobol.values4([k[1], k[0], k[2]], 3 << 16),
            "a light subpath's key {k:?}"
        );
    }
}

/// `chunks` independent-seed chunks of `spp` samples of `scene` at `size`², depth `depth`.
fn render(
    scene: &Scene,
    (size, depth): (u32, u32),
    algorithm: Algorithm,
    sampler: Sampler,
    (chunks, spp): (u32, u32),
) -> Chunked {
    let settings = RenderSettings {
        width: size,
        height: size,
        max_depth: depth,
        algorithm,
        sampler,
        ..Default::default()
    };
    render_chunks_with(scene, settings, chunks, spp)
}

/// Both samplers converge to the same image (PT, LT and BPT on the diffuse box, every pixel
/// compared by its chunks' standard errors). Leaving the seed out of the Sobol scrambles,
/// which makes every chunk the same, fails it.
#[test]
fn sobol_and_independent_samples_converge_to_the_same_image() {
    let scene = diffuse_box();
    let (size, depth) = (24, 4);
    let all = |_: usize| true;
    for (algorithm, spp) in [
        (Algorithm::Pt, 16),
        (Algorithm::Lt, 32),
        (Algorithm::Bpt, 16),
    ] {
        let with = |sampler| render(&scene, (size, depth), algorithm, sampler, (8, spp));
        assert_same_image(
            &format!("{algorithm:?}, sobol vs independent"),
            &with(Sampler::Sobol),
            &with(Sampler::Independent),
            &all,
        );
    }
}

/// Per pixel, sobol BPT against a reference of independent PT samples (the diffuse box at
/// 32², depth 4, whose paths every technique samples with light tails): each pixel's 16
/// independent-seed chunks give it a mean and a standard error, and a pixel passes where its
/// difference to the reference is within 4.5 standard errors of both (a t-statistic with 15
/// degrees of freedom: 0.04% of unbiased pixels fail). At least 99.8% must pass.
/// (Mitsuba's reference of the mirror and glass box cannot be the reference here: there its
/// caustics' rare samples make 1.2% of the pixels fail even with independent samples at 128
/// spp, as the chunks underestimate their variance.)
#[test]
fn sobol_bpt_matches_an_independent_reference_per_pixel() {
    let scene = diffuse_box();
    let (size, depth) = (32u32, 4u32);
    let reference = render(
        &scene,
        (size, depth),
        Algorithm::Pt,
        Sampler::Independent,
        (16, 64),
    );
    let bpt = render(
        &scene,
        (size, depth),
        Algorithm::Bpt,
        Sampler::Sobol,
        (16, 16),
    );
    let (mean, var) = (bpt.mean_image(), bpt.var_of_mean_image());
    let (r_mean, r_var) = (reference.mean_image(), reference.var_of_mean_image());
    let mut failed = 0;
    let mut worst = 0.0f64;
    for i in 0..(size * size) as usize {
        let fails = (0..3).any(|c| {
            let d = (mean[i][c] - r_mean[i][c]).abs();
            let s = (var[i][c] + r_var[i][c]).sqrt();
            if s == 0.0 {
                return d > 1e-6;
            }
            worst = worst.max(d / s);
            d > 4.5 * s
        });
        failed += fails as u32;
    }
    let share = failed as f64 / (size * size) as f64;
    eprintln!(
        "{failed} of {} pixels beyond 4.5 standard errors (largest z {worst:.2})",
        size * size
    );
    assert!(
        share <= 0.002,
        "{failed} pixels ({:.2}%) differ from the reference by more than 4.5 standard errors",
        share * 100.0
    );
}

/// Many samples per chunk, where a sobol-specific bias would outgrow the noise: BPT on the
/// mirror and glass box with sobol samples against BPT with independent ones, 8 chunks of
/// 128 spp each. (It does not catch what docs/sampler.sh's seed check found at 512²: the
/// connections' roulette drawing its number from the sequence made BPT's images of different
/// seeds converge to each other, 20 times closer at 64 spp than their error against the
/// reference; here both versions pass.)
#[test]
fn sobol_bpt_stays_unbiased_at_many_samples_per_pixel() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/cornell_spheres/scene.gltf"
    );
    let scene = load_gltf(Path::new(path), &LoadOptions::default()).unwrap();
    let with = |sampler| render(&scene, (32, 6), Algorithm::Bpt, sampler, (8, 128));
    assert_same_image(
        "BPT sobol vs independent, 128 spp chunks",
        &with(Sampler::Sobol),
        &with(Sampler::Independent),
        &|_| true,
    );
}
