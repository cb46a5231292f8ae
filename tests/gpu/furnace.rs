//! Analytic scenes rendered end to end with PT, LT and BPT: the estimate must match
//! closed-form radiance within a statistical bound from the per-pixel spread (each pixel is an
//! independent estimate of the same value, so the image mean has standard error
//! σ_pixel / √pixels).

use crate::harness::ctx;
use crate::scenes;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::{BsdfKind, PunctualLight};
use glam::Vec3;

const ALL: [Algorithm; 3] = [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt];

/// Renders `spp` samples at seed 7 and checks that every sample was finite.
pub fn render(
    scene: &bidir::scene::Scene,
    size: u32,
    spp: u32,
    max_depth: u32,
    algorithm: Algorithm,
) -> (Vec<[f32; 4]>, Renderer) {
    let mut r = Renderer::new(
        ctx(),
        scene,
        RenderSettings {
            width: size,
            height: size,
            max_depth,
            seed: 7,
            algorithm,
            ..Default::default()
        },
    )
    .unwrap();
    r.render_samples(spp).unwrap();
    assert_eq!(r.samples(), spp);
    assert_eq!(r.counters().non_finite, 0, "non-finite samples");
    (r.read_image().unwrap(), r)
}

/// Origin and unit direction of the ray through the centre of pixel `i` of a square image.
fn pixel_centre_ray(cam: &bidir::scene::Camera, size: u32, i: usize) -> (Vec3, Vec3) {
    let tan = (0.5 * cam.yfov).tan();
    let (x, y) = ((i as u32 % size) as f32, (i as u32 / size) as f32);
    let ndc = Vec3::new(
        (2.0 * (x + 0.5) / size as f32 - 1.0) * tan,
        (1.0 - 2.0 * (y + 0.5) / size as f32) * tan,
        -1.0,
    );
    let d = cam.camera_to_world.transform_vector3(ndc).normalize();
    (cam.camera_to_world.w_axis.truncate(), d)
}

/// Mean and standard error of channel `c` over the pixels where `keep` holds.
fn mean_and_error(img: &[[f32; 4]], c: usize, keep: impl Fn(usize) -> bool) -> (f64, f64, usize) {
    let v: Vec<f64> = img
        .iter()
        .enumerate()
        .filter(|(i, _)| keep(*i))
        .map(|(_, p)| p[c] as f64)
        .collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt(), v.len())
}

fn assert_close(name: &str, mean: f64, err: f64, expected: f64, bias_tolerance: f64) {
    let bound = 4.0 * err + bias_tolerance * expected;
    assert!(
        (mean - expected).abs() <= bound,
        "{name}: {mean:.5} ± {err:.5}, expected {expected:.5} (bound {bound:.5})"
    );
    eprintln!("{name}: {mean:.5} ± {err:.5}, expected {expected:.5}");
}

/// A closed Lambertian sphere of albedo ρ and emission 1, seen from inside.
fn emissive_furnace(rho: f32) -> bidir::scene::Scene {
    let mut m = scenes::material(BsdfKind::Lambert, Vec3::splat(rho), Vec3::splat(1.0));
    m.name = "glowing wall".into();
    let tris = scenes::icosphere(Vec3::ZERO, 1.0, 2, true);
    scenes::build(
        vec![(tris, m)],
        vec![],
        scenes::camera(Vec3::new(0.1, 0.05, 0.0), Vec3::new(0.0, 0.0, -1.0), 1.2),
        None,
    )
}

/// Inside a closed emissive Lambertian sphere (emission Le, albedo ρ) every ray sees
/// L = Le · Σ_{k<D} ρ^k exactly, whatever the shape. NEE and emitter hits both contribute,
/// so this checks the MIS weights sum to one and the area-light pdf.
#[test]
fn white_furnace_inside_an_emissive_sphere() {
    let rho = 0.6f32;
    let scene = emissive_furnace(rho);
    for algo in ALL {
        for depth in [1u32, 2, 5] {
            let (img, _) = render(&scene, 24, 16, depth, algo);
            let expected: f64 = (0..depth).map(|k| (rho as f64).powi(k as i32)).sum();
            let (mean, err, _) = mean_and_error(&img, 1, |_| true);
            let name = format!("{} furnace depth {depth}", algo.name());
            assert_close(&name, mean, err, expected, 1e-4);
        }
    }
}

/// The same furnace, albedo 0.95 and depth 24: BPT's paths run far past one batch of the
/// connection pass's shadow queries (SHADOW_BATCH = 8 in pass_connect_eye_vertices.wgsl), and
/// the MIS weights of every (s, t) must still sum to one at every length. (Dropping the
/// queries past the first batch costs only about 0.3% here, under this test's resolution; that
/// was checked instead by a build with batches of 32, whose image was the same bit for bit.)
#[test]
fn a_deep_bpt_furnace_stays_exact() {
    let rho = 0.95f32;
    let scene = emissive_furnace(rho);
    let depth = 24u32;
    let (img, _) = render(&scene, 24, 16, depth, Algorithm::Bpt);
    let expected: f64 = (0..depth).map(|k| (rho as f64).powi(k as i32)).sum();
    let (mean, err, _) = mean_and_error(&img, 1, |_| true);
    assert_close("BPT furnace depth 24", mean, err, expected, 1e-4);
}

/// A convex diffuse sphere of albedo ρ under a constant background L: pixels on the sphere
/// see ρ·L (one bounce, no self-occlusion), the others see L. Light tracing cannot see the
/// background itself (no technique splats a direction at infinity): those pixels are black.
#[test]
fn diffuse_sphere_under_a_constant_background() {
    let rho = 0.5f32;
    let m = scenes::material(BsdfKind::Lambert, Vec3::splat(rho), Vec3::ZERO);
    let tris = scenes::icosphere(Vec3::ZERO, 1.0, 3, false);
    let bg = Vec3::new(0.8, 0.6, 0.4);
    let scene = scenes::build(
        vec![(tris, m)],
        vec![],
        scenes::camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 0.9),
        Some(bg),
    );
    let size = 32u32;
    // Classify pixels by their centre ray (exact sphere, radius slightly inside the mesh's
    // circumradius; pixels near the silhouette are left out).
    let cam = &scene.camera;
    let classify = |i: usize| -> Option<bool> {
        let (o, d) = pixel_centre_ray(cam, size, i);
        let b = o.dot(d);
        let miss_distance = (o.length_squared() - b * b).max(0.0).sqrt();
        if miss_distance < 0.9 {
            Some(true)
        } else if miss_distance > 1.1 {
            Some(false)
        } else {
            None
        }
    };
    for algo in ALL {
        let (img, _) = render(&scene, size, 32, 4, algo);
        for c in 0..3 {
            let (m_on, e_on, n_on) = mean_and_error(&img, c, |i| classify(i) == Some(true));
            let (m_off, e_off, n_off) = mean_and_error(&img, c, |i| classify(i) == Some(false));
            assert!(n_on > 100 && n_off > 100);
            let name = algo.name();
            assert_close(
                &format!("{name} sphere channel {c}"),
                m_on,
                e_on,
                (rho * bg[c]) as f64,
                2e-3,
            );
            let seen = if algo == Algorithm::Lt { 0.0 } else { bg[c] };
            assert_close(
                &format!("{name} background channel {c}"),
                m_off,
                e_off.max(1e-7),
                seen as f64,
                1e-5,
            );
        }
    }
}

/// The environment-lit furnace: a convex Lambert polyhedron (albedo 0.7) under a non-uniform
/// map, where every path has exactly one bounce, so each pixel that sees one facet measures
/// albedo/π × the facet's irradiance (integrated on the CPU in f64), at any depth. PT (BSDF
/// sampling against next-event estimation of the compensated distribution), LT (the plain
/// distribution alone) and BPT (both of those and the light subpaths, s = 0, 1, 2) must all
/// be exact: a background pdf of the wrong distribution in any MIS weight shows as bias over
/// the texels below the map's mean luminance, which next-event estimation never samples.
#[test]
fn a_lambert_sphere_under_a_non_uniform_environment_is_exact() {
    use crate::environment::{assert_facets_match_irradiance, gradient_map, sphere_under};
    let map = gradient_map(16, 8, 40.0, 30.0);
    let zero = map.compensated.as_ref().map(|c| {
        (0..map.width * map.height)
            .filter(|&i| c.texel_pdf(i % map.width, i / map.width) == 0.0)
            .count()
    });
    assert!(
        zero.is_some_and(|z| z > map.width * map.height / 3),
        "the map should leave many texels to BSDF sampling: {zero:?}"
    );
    let scene = sphere_under(map.clone(), 1);
    let size = 24;
    for (algo, chunks, spp) in [
        (Algorithm::Pt, 8, 16),
        (Algorithm::Lt, 12, 64),
        (Algorithm::Bpt, 8, 16),
    ] {
        let img = crate::convergence::render_chunks(&scene, algo, size, 5, chunks, spp);
        assert_facets_match_irradiance(
            &format!("{} environment furnace", algo.name()),
            &scene,
            &map,
            size,
            &img,
        );
    }
}

/// A point light of intensity I at the centre of a diffuse sphere of radius R and albedo ρ:
/// the direct irradiance is I/R², and a sphere spreads each reflected bounce uniformly over
/// its inside, so L = ρ I / (π R²) · Σ_{k=0}^{D−2} ρ^k.
#[test]
fn point_light_at_the_centre_of_a_diffuse_sphere() {
    let (rho, intensity, radius) = (0.5f32, 2.0f32, 1.5f32);
    let m = scenes::material(BsdfKind::Lambert, Vec3::splat(rho), Vec3::ZERO);
    let tris = scenes::icosphere(Vec3::ZERO, radius, 4, true);
    let light = PunctualLight::Point {
        position: Vec3::ZERO,
        intensity: Vec3::splat(intensity),
    };
    let scene = scenes::build(
        vec![(tris, m)],
        vec![light],
        scenes::camera(Vec3::new(0.0, 0.0, 0.3), Vec3::new(0.0, 0.0, -1.0), 0.8),
        None,
    );
    let depth = 6u32;
    let series: f64 = (0..depth - 1).map(|k| (rho as f64).powi(k as i32)).sum();
    let expected =
        rho as f64 * intensity as f64 / (std::f64::consts::PI * (radius as f64).powi(2)) * series;
    for algo in ALL {
        let (img, _) = render(&scene, 24, 32, depth, algo);
        let (mean, err, _) = mean_and_error(&img, 0, |_| true);
        // The icosphere's faces sit up to 0.2% inside the sphere: allow 1% for tessellation.
        let name = format!("{} point light in a sphere", algo.name());
        assert_close(&name, mean, err, expected, 1e-2);
    }
}

/// Direct lighting (max depth 2) of a Lambertian floor by each punctual light kind against
/// the closed form per pixel: L = ρ/π · E, with E = I·falloff·cosθ/d² for point and spot
/// lights and E = E⊥·cosθ for a directional light.
#[test]
fn punctual_lights_on_a_diffuse_floor_match_the_closed_form() {
    let rho = 0.7f32;
    let floor = scenes::quad(
        Vec3::new(-6.0, 0.0, 6.0),
        Vec3::new(12.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -12.0),
    );
    let (ci, co) = (20f32.to_radians().cos(), 35f32.to_radians().cos());
    let spot_dir = Vec3::new(0.3, -1.0, 0.1).normalize();
    let sun_dir = Vec3::new(0.4, -1.0, -0.3).normalize();
    let lights = [
        PunctualLight::Point {
            position: Vec3::new(0.5, 1.5, -0.3),
            intensity: Vec3::splat(3.0),
        },
        PunctualLight::Spot {
            position: Vec3::new(-0.4, 2.0, 0.2),
            direction: spot_dir,
            intensity: Vec3::splat(5.0),
            cos_inner: ci,
            cos_outer: co,
        },
        PunctualLight::Directional {
            direction: sun_dir,
            irradiance: Vec3::splat(1.5),
        },
    ];
    for (light, algo) in lights
        .into_iter()
        .flat_map(|l| ALL.into_iter().map(move |a| (l, a)))
    {
        let m = scenes::material(BsdfKind::Lambert, Vec3::splat(rho), Vec3::ZERO);
        let cam = scenes::camera(Vec3::new(0.0, 4.0, 0.01), Vec3::ZERO, 1.0);
        let scene = scenes::build(vec![(floor.clone(), m)], vec![light], cam.clone(), None);
        let size = 32u32;
        let (img, _) = render(&scene, size, 16, 2, algo);
        let (mut got, mut want) = (0.0f64, 0.0f64);
        let mut residuals = Vec::with_capacity(img.len());
        for (i, px) in img.iter().enumerate() {
            let (o, d) = pixel_centre_ray(&cam, size, i);
            let p = o + d * (-o.y / d.y);
            let e = match light {
                PunctualLight::Point {
                    position,
                    intensity,
                } => {
                    let l = position - p;
                    intensity.x * l.normalize().y / l.length_squared()
                }
                PunctualLight::Spot {
                    position,
                    direction,
                    intensity,
                    cos_inner,
                    cos_outer,
                } => {
                    let l = position - p;
                    let t = ((-l.normalize().dot(direction) - cos_outer) / (cos_inner - cos_outer))
                        .clamp(0.0, 1.0);
                    intensity.x * t * t * l.normalize().y / l.length_squared()
                }
                PunctualLight::Directional {
                    direction,
                    irradiance,
                } => irradiance.x * (-direction.y).max(0.0),
            };
            let expected = (rho / std::f32::consts::PI * e) as f64;
            want += expected;
            got += px[0] as f64;
            residuals.push(px[0] as f64 - expected);
        }
        // The spread of the residuals bounds the noise of the sum: 4 standard errors, plus
        // 5e-3 for evaluating the closed form at pixel centres.
        let n = residuals.len() as f64;
        let r_mean = residuals.iter().sum::<f64>() / n;
        let r_var = residuals.iter().map(|r| (r - r_mean).powi(2)).sum::<f64>() / (n - 1.0);
        let noise = 4.0 * (r_var * n).sqrt();
        let name = algo.name();
        eprintln!(
            "{name} {light:?}: image mean {:.5}, closed form {:.5}",
            got / 1024.0,
            want / 1024.0
        );
        let bound = noise + 5e-3 * want;
        assert!(
            (got - want).abs() <= bound,
            "{name} {light:?}: image sum {got} against the closed form {want} (bound {bound:.3e})"
        );
    }
}
