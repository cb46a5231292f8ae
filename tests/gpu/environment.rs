//! Environment maps on the GPU: the orientation of DESIGN.md ("Real assets") and the rotation,
//! a Lambert sphere against the irradiance integral computed on the CPU, the GPU samplers
//! (plain and compensated) against the Rust distributions (chi-square, and the pdf and
//! radiance compared per direction), the background light's MIS pdfs (next-event estimation
//! compensated, emission plain), PT = LT = BPT under a non-uniform map, and the committed real
//! map. furnace.rs has the exact furnace under a non-uniform map.

use crate::chi2::chi2_p_value;
use crate::convergence::{Chunked, assert_same_image, primary_hits, render_chunks};
use crate::harness::{TestRng, run_with_scene, scene_renderer};
use crate::scenes;
use bidir::render::Algorithm;
use bidir::scene::environment::{EnvironmentMap, EnvironmentOptions};
use bidir::scene::{BsdfKind, Scene};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// A black `w` × `h` map with one texel of radiance `le`.
fn patch_map(w: usize, h: usize, col: usize, row: usize, le: f32, rotation: f32) -> EnvironmentMap {
    let mut t = vec![[0.0f32; 3]; w * h];
    t[row * w + col] = [le; 3];
    EnvironmentMap::from_texels("patch".into(), w, h, t, 1.0, rotation)
}

/// A non-uniform map: a coloured gradient, stripes, a bright patch and a dim lower half.
pub fn gradient_map(w: usize, h: usize, patch: f32, rotation: f32) -> EnvironmentMap {
    let t = (0..w * h)
        .map(|i| {
            let (col, row) = ((i % w) as f32, (i / w) as f32);
            let ground = if row >= h as f32 / 2.0 { 0.2 } else { 1.0 };
            let stripe = if (i % w).is_multiple_of(3) { 1.5 } else { 0.0 };
            [
                ground * (0.3 + 0.1 * col),
                ground * (0.5 + 0.2 * row),
                ground * (0.4 + stripe),
            ]
        })
        .collect::<Vec<_>>();
    let mut m = EnvironmentMap::from_texels("gradient".into(), w, h, t, 1.0, rotation);
    let p = (h / 4) * w + w / 3;
    m.texels[p] = [patch, 0.8 * patch, 0.6 * patch];
    // Rebuild the distribution with the patch in it.
    EnvironmentMap::from_texels(m.name, w, h, m.texels, 1.0, rotation)
}

fn lambert(albedo: f32) -> bidir::scene::Material {
    scenes::material(BsdfKind::Lambert, Vec3::splat(albedo), Vec3::ZERO)
}

/// A Lambert sphere of radius 1 at the origin seen from +Z, under `map`.
pub fn sphere_under(map: EnvironmentMap, subdivisions: u32) -> Scene {
    let mut s = scenes::build(
        vec![(
            scenes::icosphere(Vec3::ZERO, 1.0, subdivisions, false),
            lambert(0.7),
        )],
        vec![],
        scenes::camera(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, 0.7),
        None,
    );
    s.environment = Some(Arc::new(map));
    s
}

/// The RGB image of `spp` samples (furnace.rs's render, which also checks every sample finite).
fn render(scene: &Scene, algorithm: Algorithm, size: u32, spp: u32, depth: u32) -> Vec<[f32; 3]> {
    let (img, _) = crate::furnace::render(scene, size, spp, depth, algorithm);
    img.iter().map(|p| [p[0], p[1], p[2]]).collect()
}

/// Mean luminance of the image columns [x0, x1).
fn columns_mean(img: &[[f32; 3]], size: usize, x0: usize, x1: usize) -> f64 {
    let mut sum = 0.0;
    for y in 0..size {
        for x in x0..x1 {
            sum += img[y * size + x].iter().map(|&v| v as f64).sum::<f64>() / 3.0;
        }
    }
    sum / (size * (x1 - x0)) as f64
}

/// A bright texel at u = 0.25, just above the horizon, is +X: it lights the sphere's right
/// side (the camera looks down −Z, so +X is to the right) and leaves the left exactly black.
/// Turned by --environment-rotation 180 it is −X; by 270 (counter-clockwise seen from above)
/// +Z, towards the camera; by 90, −Z, behind the sphere.
#[test]
fn a_bright_texel_at_u_quarter_lights_from_plus_x_and_the_rotation_turns_it() {
    let size = 24;
    let (w, h) = (64, 32);
    let lit = |rotation: f32| {
        let scene = sphere_under(patch_map(w, h, w / 4, h / 2 - 1, 500.0, rotation), 2);
        let img = render(&scene, Algorithm::Pt, size as u32, 8, 2);
        let third = size / 3;
        let left = columns_mean(&img, size, 0, third);
        let right = columns_mean(&img, size, size - third, size);
        let centre = columns_mean(&img, size, size / 2 - 1, size / 2 + 1);
        eprintln!("rotation {rotation}: left {left:.4}, centre {centre:.4}, right {right:.4}");
        (left, centre, right)
    };
    let (left, _, right) = lit(0.0);
    assert!(right > 0.05, "+X side should be lit: {right}");
    assert_eq!(left, 0.0, "the −X side sees no light");
    let (left, _, right) = lit(180.0);
    assert!(left > 0.05, "turned 180°, the −X side is lit: {left}");
    assert_eq!(right, 0.0, "turned 180°, +X sees no light");
    let (_, towards_camera, _) = lit(270.0);
    let (_, behind, _) = lit(90.0);
    assert!(
        towards_camera > 0.1 && behind < 0.1 * towards_camera,
        "270° turns +X to +Z (towards the camera), 90° to −Z: {towards_camera} vs {behind}"
    );
}

/// Irradiance on a plane of normal n under the map, in f64: midpoints of `sub`² cells per texel.
fn irradiance(map: &EnvironmentMap, n: DVec3, sub: usize) -> DVec3 {
    let (w, h) = (map.width, map.height);
    let mut e = DVec3::ZERO;
    for row in 0..h {
        for i in 0..sub {
            let v = (row as f64 + (i as f64 + 0.5) / sub as f64) / h as f64;
            let d_omega = (2.0 * PI / (w * sub) as f64) * (PI / (h * sub) as f64) * (PI * v).sin();
            for col in 0..w {
                let le = Vec3::from_array(map.texels[row * w + col]).as_dvec3();
                if le == DVec3::ZERO {
                    continue;
                }
                for j in 0..sub {
                    let u = (col as f64 + (j as f64 + 0.5) / sub as f64) / w as f64;
                    let c = n.dot(map.direction(u, v));
                    if c > 0.0 {
                        e += le * c * d_omega;
                    }
                }
            }
        }
    }
    e * map.intensity as f64
}

/// Each pixel that sees one facet of a Lambert polyhedron (convex, so nothing else shadows
/// it) measures albedo/π × the facet's irradiance, which the CPU integrates in f64 over the
/// map; the GPU's estimate must agree within its noise.
#[test]
fn a_lambert_sphere_matches_the_irradiance_integral_per_pixel() {
    let map = gradient_map(16, 8, 40.0, 30.0);
    let scene = sphere_under(map.clone(), 1);
    let size = 24;
    let pt = render_chunks(&scene, Algorithm::Pt, size, 2, 8, 16);
    assert_facets_match_irradiance("PT", &scene, &map, size, &pt);
}

/// For a scene of [`sphere_under`] (albedo 0.7) rendered at `size`²: every pixel that sees
/// one facet only agrees with albedo/π × the facet's irradiance under `map` within the
/// image's noise (the summed difference within 4 standard errors, at most 6% of the
/// channels off by more than 4).
pub fn assert_facets_match_irradiance(
    name: &str,
    scene: &Scene,
    map: &EnvironmentMap,
    size: u32,
    img: &Chunked,
) {
    let hits = primary_hits(scene, size);
    let mut facet_value = std::collections::HashMap::new();
    let (mut z_sum, mut var_sum, mut outliers, mut kept) = (0.0, 0.0, 0, 0);
    for (i, h) in hits.iter().enumerate() {
        let Some(tri) = h[0] else { continue };
        if h.iter().any(|t| *t != Some(tri)) {
            continue;
        }
        let expected = *facet_value.entry(tri).or_insert_with(|| {
            let [a, b, c] = scene.triangle_positions(tri as usize).map(|p| p.as_dvec3());
            let n = (b - a).cross(c - a).normalize();
            irradiance(map, n, 12) * (0.7 / PI)
        });
        kept += 1;
        for c in 0..3 {
            let d = img.mean_image()[i][c] - expected[c];
            let var = img.var_of_mean_image()[i][c];
            z_sum += d;
            var_sum += var;
            if d.abs() > 4.0 * var.sqrt() + 1e-6 {
                outliers += 1;
            }
        }
    }
    assert!(kept > 100, "{name}: too few single-facet pixels: {kept}");
    let z = z_sum / var_sum.sqrt();
    eprintln!(
        "{name}: {kept} pixels: summed difference {z:.2} standard errors, {outliers} outliers"
    );
    assert!(z.abs() < 4.0, "{name}: biased by {z:.1} standard errors");
    assert!(
        outliers <= kept * 3 / 50 + 1,
        "{name}: {outliers} of {} channels off",
        3 * kept
    );
}

/// The map of the sampler tests: gradient_map's with a sun 3·10⁴ times brighter than its sky.
fn sun_map() -> EnvironmentMap {
    let (w, h) = (32, 16);
    let mut t = gradient_map(w, h, 1.0, 0.0).texels;
    t[5 * w + 20] = [3e4, 2.9e4, 2.5e4];
    EnvironmentMap::from_texels("sun".into(), w, h, t, 1.5, 45.0)
}

/// The WGSL sampler draws directions from the Rust distribution: a chi-square test over
/// half-texel cells of (u, v), and per direction the GPU's pdf and radiance equal the Rust
/// ones.
#[test]
fn gpu_environment_sampling_follows_the_rust_pdf() {
    check_gpu_sampler(&sun_map(), false, Some((20, 5)));
}

/// The same for the compensated distribution (next-event estimation's): its samples follow
/// the Rust twin's pdf, which is exactly 0 on the texels at or below the mean, as the GPU's
/// pdf of random directions there must be. Under the sun map it keeps the sun alone; under
/// the gradient map, a third of the sky, spread over many cells.
#[test]
fn gpu_compensated_environment_sampling_follows_the_rust_pdf() {
    for (map, sun) in [
        (sun_map(), Some((20, 5))),
        (gradient_map(32, 16, 40.0, 45.0), None),
    ] {
        let c = map
            .compensated
            .as_ref()
            .expect("the map has a compensated distribution");
        let zero = (0..map.width * map.height)
            .filter(|&i| c.texel_pdf(i % map.width, i / map.width) == 0.0)
            .count();
        eprintln!("{}: {zero} texels at or below the mean", map.name);
        assert!(
            zero > map.width * map.height / 2 && zero < map.width * map.height,
            "{zero} texels at or below the mean"
        );
        check_gpu_sampler(&map, true, sun);
    }
}

/// A constant map has no compensated distribution: the header points next-event estimation
/// at the plain CDFs, and the GPU samples and evaluates it exactly as the plain one.
#[test]
fn a_constant_map_samples_the_plain_distribution_for_next_event_estimation() {
    let map = EnvironmentMap::from_texels("flat".into(), 8, 4, vec![[0.6, 0.5, 0.4]; 32], 2.0, 0.0);
    assert!(map.compensated.is_none());
    let renderer = scene_renderer(&sphere_under(map, 0));
    let kernel = "fn test_kernel(i: u32, x: vec4<f32>) {
        let a = env_sample(x.xy);
        let b = env_sample_compensated(x.xy);
        t_write(i, 0u, vec4<f32>(a.dir - b.dir, a.pdf - b.pdf));
        t_write(i, 1u, vec4<f32>(env_pdf_w(a.dir), env_compensated_pdf_w(a.dir), a.pdf, 0.0));
    }";
    let mut rng = TestRng(0xf1a7);
    let inputs: Vec<[f32; 4]> = (0..1000)
        .map(|_| [rng.unit(), rng.unit(), 0.0, 0.0])
        .collect();
    for o in run_with_scene(&renderer, kernel, &inputs, 2).chunks(2) {
        assert_eq!(o[0], [0.0; 4], "the two samplers differ");
        assert_eq!(o[1][0], o[1][1], "the two pdfs differ: {:?}", o[1]);
        assert!(o[1][2] > 0.0, "no density: {:?}", o[1]);
    }
}

/// The background light's MIS quantities under a non-uniform map, against the Rust twin: what
/// means "next-event estimation picks ω" is pick × p_comp(ω) (sample_light's pdf,
/// background_light_pdf, sample_emission's direct pdf), what means "a light subpath leaves
/// from ω" is pick × p_plain(ω) × the disk's pdf (background_emission_pdf_w, sample_emission's
/// emission pdf, and sample_light's emission_pdf_ratio divided by the former). Light subpaths
/// that leave from a texel below the mean start with dvcm = 0: no s = 1 alternative.
#[test]
fn the_background_light_pdfs_are_compensated_for_nee_and_plain_for_emission() {
    let map = sun_map();
    let renderer = scene_renderer(&sphere_under(map.clone(), 0));
    let kernel = "fn test_kernel(i: u32, x: vec4<f32>) {
        let light = load_light(params.background_light);
        let pick = light.radiance.w;
        if x.w < 0.5 {
            let ls = sample_light(vec3<f32>(0.0), vec3<f32>(0.5, x.x, x.y));
            t_write(i, 0u, vec4<f32>(ls.wi, ls.pdf));
            t_write(i, 1u, vec4<f32>(ls.emission_pdf_ratio, background_light_pdf(ls.wi), pick, disk_pdf(light)));
            t_write(i, 2u, vec4<f32>(background_emission_pdf_w(ls.wi), f32(ls.is_delta), 0.0, 0.0));
        } else {
            let e = sample_emission(vec3<f32>(0.5, 0.25, 0.75), vec3<f32>(x.x, x.y, 0.5), MIS_BALANCE);
            t_write(i, 0u, vec4<f32>(e.dir, select(0.0, 1.0, e.valid)));
            t_write(i, 1u, vec4<f32>(e.mis.dvcm, e.mis.dvc, pick, disk_pdf(light)));
            t_write(i, 2u, vec4<f32>(e.beta, select(0.0, 1.0, e.from_infinity)));
        }
    }";
    let n = 20_000;
    let mut rng = TestRng(0xd15c);
    let mut inputs: Vec<[f32; 4]> = (0..n).map(|_| [rng.unit(), rng.unit(), 0.0, 0.0]).collect();
    inputs.extend((0..n).map(|_| [rng.unit(), rng.unit(), 0.0, 1.0]));
    let out = run_with_scene(&renderer, kernel, &inputs, 3);
    let close = |gpu: f32, cpu: f64| (gpu as f64 - cpu).abs() <= 1e-3 * cpu.abs();
    let (mut nee_off, mut emit_off, mut no_nee) = (0, 0, 0);
    for k in 0..2 * n {
        let o = &out[3 * k..3 * k + 3];
        assert!(
            o.iter().flatten().all(|v| v.is_finite()),
            "non-finite {o:?}"
        );
        let (pick, disk) = (o[1][2] as f64, o[1][3] as f64);
        if k < n {
            let wi = DVec3::new(o[0][0] as f64, o[0][1] as f64, o[0][2] as f64);
            let (p_comp, p_plain) = (map.compensated_pdf(wi), map.pdf(wi));
            assert!(
                o[0][3] > 0.0 && o[2][1] == 0.0,
                "NEE found no direction: {o:?}"
            );
            let good = close(o[0][3], pick * p_comp)
                && close(o[1][0], disk * p_plain / p_comp)
                && close(o[1][1], pick * p_comp)
                && close(o[2][0], pick * p_plain * disk);
            nee_off += usize::from(!good);
        } else {
            assert!(
                o[0][3] == 1.0 && o[2][3] == 1.0,
                "no emitted ray from infinity: {o:?}"
            );
            // The ray travels away from the environment direction it was sampled at.
            let from = -DVec3::new(o[0][0] as f64, o[0][1] as f64, o[0][2] as f64);
            let (p_comp, p_plain) = (map.compensated_pdf(from), map.pdf(from));
            let emission = pick * p_plain * disk;
            let beta = map.radiance(from).x as f64 / emission;
            let good = close(o[1][0], p_comp / (p_plain * disk))
                && close(o[1][1], 1.0 / emission)
                && close(o[2][0], beta);
            emit_off += usize::from(!good);
            no_nee += usize::from(o[1][0] == 0.0);
        }
    }
    eprintln!("NEE: {nee_off} of {n} off; emission: {emit_off} of {n} off, {no_nee} with dvcm = 0");
    // Only on a texel's edge may f32 rounding put the direction in the neighbouring texel.
    assert!(
        nee_off <= n / 500,
        "{nee_off} NEE samples whose pdfs differ from the CPU's"
    );
    assert!(
        emit_off <= n / 500,
        "{emit_off} emitted rays whose pdfs differ from the CPU's"
    );
    // As many as the plain distribution's mass on the texels of compensated pdf 0.
    let c = map.nee_distribution();
    let (w, h) = (map.width, map.height);
    let share: f64 = (0..w * h)
        .filter(|&i| c.texel_pdf(i % w, i / w) == 0.0)
        .map(|i| map.distribution.texel_pdf(i % w, i / w) as f64 / (w * h) as f64)
        .sum();
    let expected = n as f64 * share;
    eprintln!("{no_nee} emitted rays with dvcm = 0, {expected:.1} expected");
    assert!(expected > 100.0);
    assert!(
        (no_nee as f64 - expected).abs() < 5.0 * expected.sqrt() + 0.002 * n as f64,
        "{no_nee} emitted rays from texels NEE cannot pick, {expected:.1} expected"
    );
}

/// `map`'s plain (or compensated) distribution: the GPU sampler against the Rust twin. With
/// `sun`, that texel must take over 90% of the samples.
fn check_gpu_sampler(map: &EnvironmentMap, compensated: bool, sun_texel: Option<(usize, usize)>) {
    let (w, h) = (map.width, map.height);
    let scene = sphere_under(map.clone(), 0);
    let renderer = scene_renderer(&scene);
    let (sample, pdf) = if compensated {
        ("env_sample_compensated", "env_compensated_pdf_w")
    } else {
        ("env_sample", "env_pdf_w")
    };
    let (cpu_pdf, cpu_distribution) = if compensated {
        (
            EnvironmentMap::compensated_pdf as fn(&EnvironmentMap, DVec3) -> f64,
            map.nee_distribution(),
        )
    } else {
        (
            EnvironmentMap::pdf as fn(&EnvironmentMap, DVec3) -> f64,
            &map.distribution,
        )
    };
    let kernel = format!(
        "fn test_kernel(i: u32, x: vec4<f32>) {{
        if x.w < 0.5 {{
            let s = {sample}(x.xy);
            t_write(i, 0u, vec4<f32>(s.dir, s.pdf));
            t_write(i, 1u, vec4<f32>(s.radiance, 0.0));
        }} else {{
            t_write(i, 0u, vec4<f32>(x.xyz, {pdf}(x.xyz)));
            t_write(i, 1u, vec4<f32>(env_radiance(x.xyz), 0.0));
        }}
    }}"
    );
    let kernel = kernel.as_str();
    let n = 200_000;
    let mut rng = TestRng(0xe57);
    let mut inputs: Vec<[f32; 4]> = (0..n).map(|_| [rng.unit(), rng.unit(), 0.0, 0.0]).collect();
    for _ in 0..4000 {
        let d = DVec3::new(
            2.0 * rng.unit() as f64 - 1.0,
            2.0 * rng.unit() as f64 - 1.0,
            2.0 * rng.unit() as f64 - 1.0,
        )
        .normalize();
        inputs.push([d.x as f32, d.y as f32, d.z as f32, 1.0]);
    }
    let out = run_with_scene(&renderer, kernel, &inputs, 2);
    let (cells_u, cells_v) = (2 * w, 2 * h);
    let mut observed = vec![0.0; cells_u * cells_v];
    let mut mismatched = 0;
    let mut sun = 0usize;
    for k in 0..n {
        let (o, rad) = (out[2 * k], out[2 * k + 1]);
        assert!(
            o.iter().chain(&rad).all(|v| v.is_finite()),
            "non-finite sample {o:?}"
        );
        assert!(o[3] > 0.0, "a sample without density: {o:?}");
        let d = DVec3::new(o[0] as f64, o[1] as f64, o[2] as f64);
        let cpu = cpu_pdf(map, d);
        let radiance = map.radiance(d);
        if (o[3] as f64 / cpu - 1.0).abs() > 1e-3 || (rad[0] - radiance.x).abs() > 1e-3 * radiance.x
        {
            mismatched += 1; // only on a texel's edge, where f32 rounding picks the neighbour
        }
        let (u, v) = map.uv(d);
        let (cu, cv) = (
            ((u * cells_u as f64) as usize).min(cells_u - 1),
            ((v * cells_v as f64) as usize).min(cells_v - 1),
        );
        observed[cv * cells_u + cu] += 1.0;
        sun += (Some(map.texel_of(d)) == sun_texel) as usize;
    }
    assert!(
        mismatched <= n / 1000,
        "{mismatched} samples whose GPU pdf or radiance differs from the CPU's"
    );
    let expected: Vec<f64> = (0..cells_u * cells_v)
        .map(|c| {
            let (col, row) = ((c % cells_u) / 2, (c / cells_u) / 2);
            n as f64 * cpu_distribution.texel_pdf(col, row) as f64 / (cells_u * cells_v) as f64
        })
        .collect();
    let name = if compensated {
        "compensated environment"
    } else {
        "environment"
    };
    let p = chi2_p_value(name, &observed, &expected);
    assert!(
        p > 1e-3,
        "the GPU samples do not follow the distribution (p = {p:.2e})"
    );
    if let Some((col, row)) = sun_texel {
        let sun_share = cpu_distribution.texel_pdf(col, row) as f64 / (w * h) as f64;
        eprintln!("sun: {sun} of {n} samples, expected share {sun_share:.4}");
        assert!(
            sun_share > 0.9,
            "the sun should take most of the samples: {sun_share}"
        );
    }

    let mut off = 0;
    for k in n..inputs.len() {
        let (o, rad) = (out[2 * k], out[2 * k + 1]);
        let d = DVec3::new(o[0] as f64, o[1] as f64, o[2] as f64);
        let (cpu, radiance) = (cpu_pdf(map, d), map.radiance(d));
        if (o[3] as f64 - cpu).abs() > 1e-4 * cpu || (rad[0] - radiance.x).abs() > 1e-4 * radiance.x
        {
            off += 1;
        }
    }
    assert!(
        off <= 4,
        "{off} of 4000 directions where the GPU's pdf or radiance differs"
    );
}

/// A floor and a sphere lit only by a non-uniform map (no pixel sees the map directly):
/// path tracing, light tracing and BPT estimate the same image.
#[test]
fn pt_lt_and_bpt_agree_under_a_non_uniform_environment() {
    let mut scene = scenes::build(
        vec![
            (
                scenes::quad(
                    Vec3::new(-3.0, 0.0, 3.0),
                    Vec3::new(6.0, 0.0, 0.0),
                    Vec3::new(0.0, 0.0, -6.0),
                ),
                lambert(0.6),
            ),
            (
                scenes::icosphere(Vec3::new(0.0, 0.5, 0.0), 0.5, 1, false),
                scenes::material(BsdfKind::Lambert, Vec3::new(0.8, 0.5, 0.3), Vec3::ZERO),
            ),
        ],
        vec![],
        scenes::camera(Vec3::new(0.0, 2.2, 2.2), Vec3::new(0.0, 0.3, 0.0), 0.6),
        None,
    );
    scene.environment = Some(Arc::new(gradient_map(16, 8, 30.0, 20.0)));
    let (size, depth) = (24, 3);
    let hits = primary_hits(&scene, size);
    let keep = |i: usize| hits[i].iter().all(Option::is_some);
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, 8, 16);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, 16, 128);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, 8, 16);
    assert_same_image("environment BPT vs PT", &bpt, &pt, &keep);
    assert_same_image("environment LT vs PT", &lt, &pt, &keep);
    assert_same_image("environment LT vs BPT", &lt, &bpt, &keep);
}

/// The committed real map (half-float RGB OpenEXR, CC0) loads, and PT, LT and BPT render a
/// sphere under it with no non-finite sample and a lit image.
#[test]
fn the_studio_map_renders_finite_and_lit() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/environments/studio.exr"
    );
    let map = EnvironmentMap::load(&EnvironmentOptions {
        path: path.into(),
        intensity: 1.0,
        rotation_deg: 0.0,
    })
    .unwrap();
    assert_eq!((map.width, map.height), (512, 256));
    let scene = sphere_under(map, 2);
    for algo in [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt] {
        let img = render(&scene, algo, 16, 4, 4);
        let mean = columns_mean(&img, 16, 0, 16);
        eprintln!("studio {algo:?}: mean {mean:.4}");
        assert!(
            mean > 1e-3 && mean.is_finite(),
            "{algo:?}: image mean {mean}"
        );
    }
}
