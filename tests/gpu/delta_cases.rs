//! Hard cases with delta lights and delta (specular) surfaces (issue 6, cases 4, 5 and 7):
//! - an emitter covering the whole ceiling: PT = LT = BPT;
//! - a spot light with a 1° cone: PT = LT = BPT;
//! - a point light inside a glass sphere: all its light is caustic, which PT cannot sample;
//!   LT = BPT, and PT is black;
//! - glass in glass (IOR 1.5 inside 1.33) and a prism under a constant background: lossless
//!   dielectrics, so every pixel sees the background exactly (a white furnace), in PT and BPT.

use crate::convergence::{assert_same_image, render_chunks};
use crate::hard_cases::{area_lit_box, away_from_projection};
use crate::harness::ctx;
use crate::scenes;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::{BsdfKind, PunctualLight, Scene};
use glam::Vec3;

/// The area-lit box with its small light replaced by an emitter spanning the whole ceiling.
fn box_with_glowing_ceiling() -> Scene {
    let mut s = area_lit_box();
    let light = s.materials.len() - 1;
    s.triangles.retain(|t| t.material as usize != light);
    let ceiling = s.materials.len() as u32;
    s.materials.push(scenes::material(
        BsdfKind::Lambert,
        Vec3::ZERO,
        Vec3::splat(1.5),
    ));
    let quad = scenes::quad(
        Vec3::new(-1.0, 0.999, -1.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 2.0),
    );
    scenes::add_triangles(&mut s, quad, ceiling);
    s
}

#[test]
fn an_emitter_covering_the_ceiling_pt_lt_and_bpt_agree() {
    let scene = box_with_glowing_ceiling();
    let pt = render_chunks(&scene, Algorithm::Pt, 24, 4, 8, 16);
    let lt = render_chunks(&scene, Algorithm::Lt, 24, 4, 8, 32);
    let bpt = render_chunks(&scene, Algorithm::Bpt, 24, 4, 8, 16);
    assert_same_image("glowing ceiling: BPT vs PT", &bpt, &pt, &|_| true);
    assert_same_image("glowing ceiling: LT vs PT", &lt, &pt, &|_| true);
}

#[test]
fn a_point_light_inside_a_glass_sphere_lt_equals_bpt_and_pt_is_black() {
    let mut scene = area_lit_box();
    let light = scene.materials.len() - 1;
    scene.triangles.retain(|t| t.material as usize != light);
    let centre = Vec3::new(-0.3, 0.2, 0.0);
    let glass = scene.materials.len() as u32;
    scene.materials.push(scenes::material(
        BsdfKind::SmoothDielectric,
        Vec3::ONE,
        Vec3::ZERO,
    ));
    scenes::add_triangles(&mut scene, scenes::icosphere(centre, 0.3, 3, false), glass);
    scene.lights.push(PunctualLight::Point {
        position: centre,
        intensity: Vec3::splat(2.0),
    });
    let lt = render_chunks(&scene, Algorithm::Lt, 24, 6, 8, 32);
    let bpt = render_chunks(&scene, Algorithm::Bpt, 24, 6, 8, 16);
    let pt = render_chunks(&scene, Algorithm::Pt, 24, 6, 2, 4);
    // Pixels that see the glass itself are out of LT's reach: compare the others.
    let off_sphere = away_from_projection(&scene, 24, centre, 0.3);
    assert_same_image("point light in glass: BPT vs LT", &bpt, &lt, &|i| {
        off_sphere[i]
    });
    let lit: f64 = bpt.mean_image().iter().map(|p| p[0]).sum();
    assert!(lit > 0.0, "the caustics should light the box");
    assert!(
        pt.mean_image().iter().all(|p| *p == [0.0; 3]),
        "PT cannot sample caustics from a point light"
    );
}

/// Lossless glass under a constant background L: every ray leaves the glass eventually, so
/// every pixel sees L (radiance is scaled by 1/η² entering and η² leaving).
#[test]
fn glass_in_glass_and_a_prism_conserve_energy_in_a_furnace() {
    let mut outer = scenes::material(BsdfKind::SmoothDielectric, Vec3::ONE, Vec3::ZERO);
    outer.ior = 1.33;
    // The inner sphere's surfaces face out into the water: their IOR is the ratio.
    let mut inner = outer.clone();
    inner.ior = 1.5 / 1.33;
    let mut prism_glass = outer.clone();
    prism_glass.ior = 1.5;
    let prism = prism_triangles(Vec3::new(0.9, -0.2, 0.0), 0.5, 1.0);
    let background = Vec3::new(0.6, 0.5, 0.4);
    let scene = scenes::build(
        vec![
            (
                scenes::icosphere(Vec3::new(-0.4, 0.0, 0.0), 0.8, 3, false),
                outer,
            ),
            (
                scenes::icosphere(Vec3::new(-0.4, 0.0, 0.0), 0.4, 3, false),
                inner,
            ),
            (prism, prism_glass),
        ],
        vec![],
        scenes::camera(Vec3::new(0.0, 0.3, 3.5), Vec3::new(0.1, 0.0, 0.0), 0.9),
        Some(background),
    );
    for algorithm in [Algorithm::Pt, Algorithm::Bpt] {
        let mut r = Renderer::new(
            ctx(),
            &scene,
            RenderSettings {
                width: 24,
                height: 24,
                max_depth: 48,
                algorithm,
                ..Default::default()
            },
        )
        .unwrap();
        r.render_samples(32).unwrap();
        assert_eq!(r.counters().non_finite, 0);
        let img = r.read_image().unwrap();
        for c in 0..3 {
            let v: Vec<f64> = img.iter().map(|p| p[c] as f64).collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
            let want = background[c] as f64;
            eprintln!("{algorithm:?} furnace channel {c}: {mean:.5} ± {se:.5}, expected {want}");
            // Paths cut at depth 48 lose a little: allow 1e-3 for that.
            assert!(
                (mean - want).abs() <= 4.0 * se + 1e-3 * want,
                "{algorithm:?} channel {c}: {mean} ± {se}"
            );
        }
    }
}

/// A triangular prism along z: a triangle of side `side` in the xy-plane around `centre`,
/// extruded by `length`, with outward faces.
fn prism_triangles(centre: Vec3, side: f32, length: f32) -> Vec<[Vec3; 3]> {
    let h = side * 3f32.sqrt() / 2.0;
    let tri = [
        centre + Vec3::new(-side / 2.0, -h / 3.0, 0.0),
        centre + Vec3::new(side / 2.0, -h / 3.0, 0.0),
        centre + Vec3::new(0.0, 2.0 * h / 3.0, 0.0),
    ];
    let (z0, z1) = (
        Vec3::new(0.0, 0.0, -length / 2.0),
        Vec3::new(0.0, 0.0, length / 2.0),
    );
    let mut t = vec![
        [tri[0] + z1, tri[1] + z1, tri[2] + z1],
        [tri[0] + z0, tri[2] + z0, tri[1] + z0],
    ];
    for i in 0..3 {
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        t.push([a + z0, b + z0, b + z1]);
        t.push([a + z0, b + z1, a + z1]);
    }
    t
}

const SPOT_POSITION: Vec3 = Vec3::new(-0.2, 0.9, 0.0);
const SPOT_INTENSITY: f32 = 400.0;

/// The area-lit box lit instead by a spot light with a 1° cone (0.5° inner).
fn box_under_a_narrow_spot() -> Scene {
    let mut scene = area_lit_box();
    let light = scene.materials.len() - 1;
    scene.triangles.retain(|t| t.material as usize != light);
    scene.lights.push(PunctualLight::Spot {
        position: SPOT_POSITION,
        direction: spot_direction(),
        intensity: Vec3::splat(SPOT_INTENSITY),
        cos_inner: 0.5f32.to_radians().cos(),
        cos_outer: 1.0f32.to_radians().cos(),
    });
    scene
}

fn spot_direction() -> Vec3 {
    Vec3::new(0.15, -1.0, -0.1).normalize()
}

/// The image sum (red channel) of the spot's direct light, in f64 on the CPU: 64² stratified
/// rays per pixel, each lit pixel's radiance ρ/π · I·falloff·cosθ/d² with a shadow ray.
fn narrow_spot_direct_reference(scene: &Scene, size: u32) -> f64 {
    use bidir::scene::bvh::Bvh;
    let (pos, dir) = (SPOT_POSITION.as_dvec3(), spot_direction().as_dvec3());
    let (ci, co) = (0.5f64.to_radians().cos(), 1.0f64.to_radians().cos());
    let tris: Vec<[Vec3; 3]> = (0..scene.triangles.len())
        .map(|i| scene.triangle_positions(i))
        .collect();
    let bvh = Bvh::build(&tris);
    let m = scene.camera.camera_to_world;
    let tan = (0.5 * scene.camera.yfov as f64).tan();
    let right = m.x_axis.truncate().normalize().as_dvec3() * tan;
    let up = m.y_axis.truncate().normalize().as_dvec3() * tan;
    let fwd = -m.z_axis.truncate().normalize().as_dvec3();
    let org = m.w_axis.truncate().as_dvec3();
    let n = 64;
    let mut total = 0.0;
    for i in 0..size * size {
        let (px, py) = ((i % size) as f64, (i / size) as f64);
        let mut sum = 0.0;
        for s in 0..n * n {
            let (jx, jy) = (
                ((s % n) as f64 + 0.5) / n as f64,
                ((s / n) as f64 + 0.5) / n as f64,
            );
            let nx = 2.0 * (px + jx) / size as f64 - 1.0;
            let ny = 1.0 - 2.0 * (py + jy) / size as f64;
            let d = (fwd + nx * right + ny * up).normalize();
            let Some((tri, t, _, _)) = bvh.intersect(&tris, org, d, 0.0, f64::INFINITY) else {
                continue;
            };
            let p = org + d * t;
            let [a, b, c] = tris[tri as usize].map(|v| v.as_dvec3());
            let ng = (b - a).cross(c - a).normalize();
            let l = pos - p;
            let dist = l.length();
            let wl = l / dist;
            let cos = ng.dot(wl);
            if ng.dot(-d) <= 0.0 || cos <= 0.0 {
                continue;
            }
            if bvh
                .intersect(&tris, p + ng * 1e-7, wl, 0.0, dist * (1.0 - 1e-7))
                .is_some()
            {
                continue;
            }
            let falloff = ((((-wl).dot(dir) - co) / (ci - co)).clamp(0.0, 1.0)).powi(2);
            let rho = scene.materials[scene.triangles[tri as usize].material as usize]
                .base_color
                .x as f64;
            sum +=
                rho / std::f64::consts::PI * SPOT_INTENSITY as f64 * falloff * cos / (dist * dist);
        }
        total += sum / (n * n) as f64;
    }
    total
}

/// The image sum of channel 0 and its standard error.
fn image_sum(c: &crate::convergence::Chunked) -> (f64, f64) {
    let sum = c.mean_image().iter().map(|p| p[0]).sum();
    (
        sum,
        c.var_of_mean_image()
            .iter()
            .map(|v| v[0])
            .sum::<f64>()
            .sqrt(),
    )
}

/// pbrt's issue tracker reports noisy or wrong splats for narrow spots. LT and BPT match the
/// f64 reference for the direct light of a 1° spot, and each other with the indirect light.
#[test]
fn a_one_degree_spot_light_lt_and_bpt_match_an_f64_reference() {
    let scene = box_under_a_narrow_spot();
    let reference = narrow_spot_direct_reference(&scene, 24);
    for algo in [Algorithm::Lt, Algorithm::Bpt] {
        let (sum, se) = image_sum(&render_chunks(&scene, algo, 24, 2, 8, 32));
        eprintln!(
            "1° spot, direct, {}: image sum {sum:.5} ± {se:.5}, f64 reference {reference:.5}",
            algo.name()
        );
        assert!(
            (sum - reference).abs() <= 4.0 * se + 2e-3 * reference,
            "{algo:?}: {sum} ± {se} against {reference}"
        );
    }
    let lt = render_chunks(&scene, Algorithm::Lt, 24, 4, 8, 32);
    let bpt = render_chunks(&scene, Algorithm::Bpt, 24, 4, 8, 16);
    assert_same_image("1° spot, indirect: BPT vs LT", &bpt, &lt, &|_| true);
}

/// PT reaches the same direct light through next-event estimation, but an eye ray must land
/// in the spot's sub-pixel footprint first, so its noise is large (the standard error of the
/// image sum is about 20% at 8×64 spp): it agrees with the reference within that noise.
#[test]
fn a_one_degree_spot_light_pt_matches_the_f64_reference_within_its_noise() {
    let scene = box_under_a_narrow_spot();
    let reference = narrow_spot_direct_reference(&scene, 24);
    let (sum, se) = image_sum(&render_chunks(&scene, Algorithm::Pt, 24, 2, 8, 64));
    eprintln!("1° spot, direct, PT: image sum {sum:.5} ± {se:.5}, f64 reference {reference:.5}");
    assert!(
        (sum - reference).abs() <= 4.0 * se + 2e-3 * reference,
        "PT: {sum} ± {se} against {reference}"
    );
}

/// How many zero-area emitters `box_with_degenerate_glows` adds.
pub const DEGENERATE_GLOWS: usize = 3;

/// The area-lit box with three zero-area emissive triangles: collinear corners, one point,
/// and two coincident corners.
pub fn box_with_degenerate_glows() -> Scene {
    let mut scene = area_lit_box();
    let glow = scene.materials.len() as u32;
    scene.materials.push(scenes::material(
        BsdfKind::Lambert,
        Vec3::ZERO,
        Vec3::splat(50.0),
    ));
    let (a, b) = (Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.2, 0.5, 0.0));
    let degenerate = vec![[a, b, a + 2.0 * (b - a)], [a, a, a], [b, b, a]];
    scenes::add_triangles(&mut scene, degenerate, glow);
    scene
}

/// Zero-area emissive triangles (collinear and coincident corners) are left out of the
/// light distribution, counted (the loader warns with that count), and the rest of the
/// scene renders finite in every algorithm.
#[test]
fn degenerate_emissive_triangles_are_left_out() {
    let scene = box_with_degenerate_glows();
    let lights = bidir::scene::lights::LightSet::build(&scene);
    assert_eq!(lights.skipped_degenerate, DEGENERATE_GLOWS);
    assert!(
        lights
            .lights
            .iter()
            .all(|l| l.pick_probability > 0.0 && l.pick_probability.is_finite())
    );
    for algorithm in [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt] {
        let mut r = Renderer::new(
            ctx(),
            &scene,
            RenderSettings {
                width: 16,
                height: 16,
                max_depth: 4,
                algorithm,
                ..Default::default()
            },
        )
        .unwrap();
        r.render_samples(4).unwrap();
        assert_eq!(r.counters().non_finite, 0, "{algorithm:?}");
        let img = r.read_image().unwrap();
        assert!(img.iter().all(|p| p.iter().all(|v| v.is_finite())));
        assert!(
            img.iter().any(|p| p[0] > 0.0),
            "{algorithm:?}: the box's own light is gone"
        );
    }
}

/// Two techniques of BPT that each sample every 2-bounce path of the 1° spot's box alone, the
/// connection s = 2, t = 2 and light tracing s = 3, t = 1, estimate the same image unweighted
/// (strategy images, max depth 3). In this convex box every connection is unoccluded, yet
/// shadow rays that ended exactly at their offset target found the target's own surface in
/// front of them (intersect.wgsl, SHADOW_RAY_END): the connection's estimate was 3.5% below
/// light tracing's (0.4994 ± 0.0006 against 0.5203 ± 0.0009 with the connection roulette off),
/// and BPT's indirect light 0.5% below LT's, 1.4% with a quarter as many light subpaths.
#[test]
fn connections_and_light_tracing_agree_on_a_narrow_spots_indirect_light() {
    use bidir::render::strategies::{StrategyImages, Technique};
    let scene = box_under_a_narrow_spot();
    let k = 3;
    let mut r = Renderer::new(
        ctx(),
        &scene,
        RenderSettings {
            width: 24,
            height: 24,
            max_depth: k,
            algorithm: Algorithm::Bpt,
            strategies: StrategyImages::PathLength(k),
            ..Default::default()
        },
    )
    .unwrap();
    let techniques = [Technique { s: 2, t: 2 }, Technique { s: 3, t: 1 }];
    let mut sums = [Vec::new(), Vec::new()];
    for chunk in 0..8 {
        r.restart(500 + chunk);
        r.render_samples(32).unwrap();
        for (technique, sums) in techniques.iter().zip(&mut sums) {
            let image = r.read_strategy(*technique, true).unwrap();
            sums.push(image.iter().map(|p| p[0] as f64).sum::<f64>());
        }
    }
    let mean_and_error = |v: &[f64]| {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
        (m, (var / n).sqrt())
    };
    let (connection, e1) = mean_and_error(&sums[0]);
    let (light_tracing, e2) = mean_and_error(&sums[1]);
    eprintln!(
        "unweighted k = 3: connection {connection:.5} ± {e1:.5}, light tracing {light_tracing:.5} ± {e2:.5}"
    );
    assert!(
        (connection - light_tracing).abs() <= 4.0 * (e1 * e1 + e2 * e2).sqrt(),
        "connection {connection} ± {e1} against light tracing {light_tracing} ± {e2}"
    );
}
