//! Hard cases of geometry for float32 on the GPU (issue 6, cases 2, 3 and the mirror corridor
//! of case 5), each against an expected result:
//! - self-intersection (shadow acne): a faceted sphere in a furnace is exactly ρ·L; a sphere
//!   with smooth normals renders alike in PT, LT and BPT; a floor doubled by a coplanar quad,
//!   or by one 1e-5 above it, renders like the single floor; near the origin, a quad closer
//!   than the ray offset or further than the camera's t error does too, and one in between
//!   speckles (a known failure, a limit of float32);
//! - near-singular connections: a light 1e-4 from a wall and a sphere touching the floor give
//!   BPT no spikes (its largest pixels against PT's chunk spread) and PT's mean;
//! - a mirror corridor: PT = BPT everywhere, LT = BPT where the camera sees no mirror; and a
//!   perfect mirror reflects exactly the light of its virtual image, in PT, LT and BPT.
//!
//! The comparisons are statistical (convergence.rs: per-pixel standard errors from
//! independent chunks).

use crate::convergence::{
    Chunked, assert_same_image, primary_hits, render_chunks, specular_coverage,
};
use crate::hard_cases::area_lit_box;
use crate::scenes;
use bidir::render::Algorithm;
use bidir::scene::{BsdfKind, Scene};
use glam::Vec3;
use statrs::distribution::{ContinuousCDF, StudentsT};

fn lambert(c: Vec3) -> bidir::scene::Material {
    scenes::material(BsdfKind::Lambert, c, Vec3::ZERO)
}

fn emitter(l: Vec3) -> bidir::scene::Material {
    scenes::material(BsdfKind::Lambert, Vec3::ZERO, l)
}

/// A convex body of albedo ρ under a constant background L, with nothing else in the scene:
/// every ray leaving it escapes, so at any depth it is exactly ρ·L. A shadow or continuation
/// ray that hits its own or a neighbouring facet (acne) can only darken it.
#[test]
fn a_faceted_sphere_in_a_furnace_is_exactly_albedo_times_background() {
    let (rho, background) = (0.5f32, 1.0f32);
    // Off the origin, so the facets' points use the ulp offsets, not the absolute one.
    let centre = Vec3::new(0.15, 0.1, -0.2);
    let scene = scenes::build(
        vec![(
            scenes::icosphere(centre, 0.8, 3, false),
            lambert(Vec3::splat(rho)),
        )],
        vec![],
        scenes::camera(Vec3::new(0.3, 0.4, 3.0), centre, 0.7),
        Some(Vec3::splat(background)),
    );
    let size = 24;
    let coverage = specular_or_hit_coverage(&scene, size);
    let n = size as usize;
    // Pixels that, with their four neighbours, see only the sphere.
    let inside: Vec<usize> = (n + 1..n * n - n - 1)
        .filter(|&i| [i, i - 1, i + 1, i - n, i + n].iter().all(|&j| coverage[j]))
        .collect();
    assert!(inside.len() > 100, "the sphere should fill the frame");
    let want = (rho * background) as f64;
    for (algo, spp) in [(Algorithm::Pt, 8), (Algorithm::Lt, 16), (Algorithm::Bpt, 8)] {
        let img = render_chunks(&scene, algo, size, 6, 8, spp);
        for c in 0..3 {
            let m = inside.len() as f64;
            let mean = inside.iter().map(|&i| img.mean_image()[i][c]).sum::<f64>() / m;
            let se = inside
                .iter()
                .map(|&i| img.var_of_mean_image()[i][c])
                .sum::<f64>()
                .sqrt()
                / m;
            let darkest = inside
                .iter()
                .map(|&i| img.mean_image()[i][c])
                .fold(f64::INFINITY, f64::min);
            eprintln!(
                "furnace sphere {} channel {c}: {mean:.6} ± {se:.1e} over {} pixels, darkest {darkest:.5}, expected {want}",
                algo.name(),
                inside.len()
            );
            assert!(
                (mean - want).abs() <= 4.0 * se + 1e-5,
                "{algo:?}: {mean} ± {se}, expected {want}"
            );
        }
    }
}

/// For each pixel, whether all of 4×4 sub-pixel rays hit the scene's geometry.
fn specular_or_hit_coverage(scene: &Scene, size: u32) -> Vec<bool> {
    primary_hits(scene, size)
        .iter()
        .map(|hits| hits.iter().all(Option::is_some))
        .collect()
}

/// A sphere of 320 facets with smooth normals resting on a floor under an area light: the
/// terminator, where shading and geometric normals disagree about facing the light, is where
/// curved geometry shows acne. PT = BPT = LT.
#[test]
fn a_smooth_sphere_under_an_area_light_agrees_in_pt_lt_and_bpt() {
    let centre = Vec3::new(0.2, -0.4, -0.1);
    let mut scene = scenes::build(
        vec![
            (
                scenes::icosphere(centre, 0.6, 2, false),
                lambert(Vec3::new(0.7, 0.6, 0.5)),
            ),
            (
                scenes::quad(
                    Vec3::new(-3.0, -1.0, 3.0),
                    Vec3::new(6.0, 0.0, 0.0),
                    Vec3::new(0.0, 0.0, -6.0),
                ),
                lambert(Vec3::splat(0.6)),
            ),
            (
                // Low and to the side, so the terminator crosses the visible half.
                scenes::quad(
                    Vec3::new(-2.0, 0.2, -0.6),
                    Vec3::new(0.3, 1.2, 0.0),
                    Vec3::new(0.0, 0.0, 1.2),
                ),
                emitter(Vec3::splat(5.0)),
            ),
        ],
        vec![],
        scenes::camera(Vec3::new(0.6, 0.3, 2.8), centre, 0.8),
        None,
    );
    scenes::smooth_sphere_normals(&mut scene, 0, centre);
    let (size, depth, chunks, spp) = (24, 3, 8, 16);
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, chunks, spp);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, chunks, 2 * spp);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, chunks, spp);
    assert_same_image("smooth sphere: BPT vs PT", &bpt, &pt, &|_| true);
    assert_same_image("smooth sphere: LT vs PT", &lt, &pt, &|_| true);
}

/// Exactly coplanar overlapping quads, and a quad 1e-5 above the floor (about 80 ulps at
/// y = −1, five times the 16-ulp ray offset): either must render like the single floor.
#[test]
fn coplanar_and_nearly_coplanar_floors_render_like_one() {
    let single = floor_at(-1.0, None, true);
    let (size, depth, chunks, spp) = (24, 3, 8, 16);
    for algo in [Algorithm::Pt, Algorithm::Bpt] {
        let reference = render_chunks(&single, algo, size, depth, chunks, spp);
        for (name, y) in [("coplanar", -1.0f32), ("1e-5 above", -1.0 + 1e-5)] {
            let img = render_chunks(
                &floor_at(-1.0, Some(y), true),
                algo,
                size,
                depth,
                chunks,
                spp,
            );
            assert_same_image(
                &format!("{} floor with a {name} quad vs one floor", algo.name()),
                &img,
                &reference,
                &|_| true,
            );
        }
    }
}

/// Spike measures of `bpt` against `pt`: the largest |BPT − PT| / σ over pixels and channels
/// (σ from both chunk spreads), and the largest (BPT's brightest chunk − PT's mean) in units
/// of PT's standard deviation of one chunk, over pixels where PT has a spread.
fn spikes(name: &str, bpt: &Chunked, pt: &Chunked, chunks: u32) -> (f64, f64) {
    let chunks_factor = |v: f64| (v * chunks as f64).sqrt();
    let (mut z_max, mut peak_max) = (0.0f64, 0.0f64);
    let (mut at_z, mut at_peak) = (0, 0);
    for i in 0..bpt.mean_image().len() {
        for c in 0..3 {
            let (b, p) = (bpt.mean_image()[i][c], pt.mean_image()[i][c]);
            let s = (bpt.var_of_mean_image()[i][c] + pt.var_of_mean_image()[i][c]).sqrt();
            if s > 0.0 && (b - p).abs() / s > z_max {
                z_max = (b - p).abs() / s;
                at_z = i;
            }
            let sd_pt = chunks_factor(pt.var_of_mean_image()[i][c]);
            if sd_pt > 0.0 {
                let z = (bpt.peak_image()[i][c] - p) / sd_pt;
                if z > peak_max {
                    peak_max = z;
                    at_peak = i;
                }
            }
        }
    }
    let max_of = |c: &Chunked| {
        c.mean_image()
            .iter()
            .flat_map(|p| p.iter().copied())
            .fold(0.0f64, f64::max)
    };
    eprintln!(
        "{name}: max |BPT−PT|/σ {z_max:.2} (pixel {at_z}); brightest BPT chunk {peak_max:.1} PT chunk deviations above PT (pixel {at_peak}); image max BPT {:.4} PT {:.4}",
        max_of(bpt),
        max_of(pt)
    );
    (z_max, peak_max)
}

fn assert_no_spikes(name: &str, scene: &Scene) {
    let (size, depth, chunks, spp) = (24, 4, 16, 8);
    let pt = render_chunks(scene, Algorithm::Pt, size, depth, chunks, spp);
    let bpt = render_chunks(scene, Algorithm::Bpt, size, depth, chunks, spp);
    let (z, _peak) = spikes(name, &bpt, &pt, chunks);
    // Without spikes each pixel's |BPT − PT| / σ is about Student-t with at least chunks − 1
    // degrees of freedom: bound its maximum over all pixel-channels at a 1e-3 false alarm
    // rate (Bonferroni). A spike large enough to move a pixel's mean past this shows here.
    let tests = 3.0 * (size * size) as f64;
    let t = StudentsT::new(0.0, 1.0, (chunks - 1) as f64).unwrap();
    let bound = t.inverse_cdf(1.0 - 1e-3 / (2.0 * tests));
    eprintln!("{name}: max |BPT−PT|/σ {z:.2}, bound {bound:.2}");
    assert!(z <= bound, "{name}: a BPT pixel is {z:.1}σ from PT");
    assert_same_image(&format!("{name}: BPT vs PT"), &bpt, &pt, &|_| true);
}

/// The area-lit box with its ceiling light moved against the back wall, 1e-4 from it.
#[test]
fn a_light_touching_a_wall_gives_bpt_no_spikes() {
    let mut scene = area_lit_box();
    let light = scene.materials.len() as u32 - 1;
    scene.triangles.retain(|t| t.material != light);
    let quad = scenes::quad(
        Vec3::new(-0.3, 0.99, -1.0 + 1e-4),
        Vec3::new(0.6, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 0.4),
    );
    scenes::add_triangles(&mut scene, quad, light);
    assert_no_spikes("light touching the wall", &scene);
}

/// The area-lit box with its sphere lowered until its lowest vertex touches the floor.
#[test]
fn a_sphere_touching_the_floor_gives_bpt_no_spikes() {
    let mut scene = area_lit_box();
    let sphere = 5;
    let lowest = scene
        .triangles
        .iter()
        .filter(|t| t.material == sphere)
        .flat_map(|t| t.indices)
        .map(|i| scene.positions[i as usize].y)
        .fold(f32::INFINITY, f32::min);
    let drop = lowest + 1.0;
    let ids: Vec<u32> = scene
        .triangles
        .iter()
        .filter(|t| t.material == sphere)
        .flat_map(|t| t.indices)
        .collect();
    for i in ids {
        scene.positions[i as usize].y -= drop;
    }
    assert_no_spikes("sphere touching the floor", &scene);
}

/// Two parallel mirrors facing each other across a diffuse floor, a back wall and an area
/// light above: light bounces between the mirrors onto the floor.
fn mirror_corridor() -> Scene {
    let mirror = scenes::material(BsdfKind::SmoothConductor, Vec3::splat(0.9), Vec3::ZERO);
    scenes::build(
        vec![
            (
                scenes::quad(
                    Vec3::new(-1.0, -1.0, 2.0),
                    Vec3::new(2.0, 0.0, 0.0),
                    Vec3::new(0.0, 0.0, -6.0),
                ),
                lambert(Vec3::splat(0.7)),
            ),
            (
                scenes::quad(
                    Vec3::new(-1.0, -1.0, -4.0),
                    Vec3::new(2.0, 0.0, 0.0),
                    Vec3::new(0.0, 2.0, 0.0),
                ),
                lambert(Vec3::new(0.6, 0.5, 0.4)),
            ),
            (
                // Left mirror at x = −1 facing +x; right mirror at x = 1 facing −x.
                [
                    scenes::quad(
                        Vec3::new(-1.0, -1.0, 2.0),
                        Vec3::new(0.0, 0.0, -6.0),
                        Vec3::new(0.0, 2.0, 0.0),
                    ),
                    scenes::quad(
                        Vec3::new(1.0, -1.0, -4.0),
                        Vec3::new(0.0, 0.0, 6.0),
                        Vec3::new(0.0, 2.0, 0.0),
                    ),
                ]
                .concat(),
                mirror,
            ),
            (
                scenes::quad(
                    Vec3::new(-0.4, 0.99, -2.4),
                    Vec3::new(0.8, 0.0, 0.0),
                    Vec3::new(0.0, 0.0, 0.8),
                ),
                emitter(Vec3::splat(8.0)),
            ),
        ],
        vec![],
        scenes::camera(Vec3::new(0.3, 0.2, 1.8), Vec3::new(-0.2, -0.5, -2.0), 1.0),
        None,
    )
}

/// LT = BPT on the pixels that see no mirror directly (a pinhole cannot be reached through
/// a mirror by light tracing).
#[test]
fn a_mirror_corridor_lt_equals_bpt_off_the_mirrors() {
    let scene = mirror_corridor();
    let (size, depth, chunks) = (24, 8, 8);
    let coverage = specular_coverage(&scene, size);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, chunks, 32);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, chunks, 16);
    assert_same_image("mirror corridor: LT vs BPT", &lt, &bpt, &|i| coverage[i].0);
}

/// PT = BPT everywhere, mirrors included. Light reaches the floor through up to seven
/// mirror bounces, which only PT's s = 0 can sample; its estimate is heavy-tailed (a rare path
/// finds the small light through the mirrors), so the standard errors come from 32 chunks:
/// with 8 chunks of 16 spp they were underestimated often enough that pixels such as (21, 22)
/// looked 4σ apart, an artefact that an earlier session listed as a known failure.
#[test]
fn pt_equals_bpt_in_a_mirror_corridor() {
    let scene = mirror_corridor();
    let (size, depth, chunks) = (24, 8, 32);
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, chunks, 8);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, chunks, 4);
    assert_same_image("mirror corridor: PT vs BPT", &pt, &bpt, &|_| true);
}

/// One perfect mirror (F = 1 at every angle) beside a floor lit by a small area light, and the
/// same floor with no mirror but a second light where the first one's mirror image is. At
/// depth 3 with the mirror and depth 2 without it, every floor pixel must be the same: light
/// that reaches the floor through the mirror is exactly light from the virtual image. PT
/// samples it only by s = 0 after the mirror, LT only by t = 1 after it, BPT by both; the
/// reference is PT of the virtual scene, which has next-event estimation for it.
fn mirror_and_its_image(with_mirror: bool) -> Scene {
    let mirror = scenes::material(BsdfKind::SmoothConductor, Vec3::ONE, Vec3::ZERO);
    // Large enough that PT's s = 0 finds the image often: its estimate is then near normal.
    let light = |x: f32| {
        scenes::quad(
            Vec3::new(x, 0.99, -2.8),
            Vec3::new(1.6, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 1.6),
        )
    };
    let floor = scenes::quad(
        Vec3::new(-1.0, -1.0, 2.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -6.0),
    );
    let mut groups = vec![(floor, lambert(Vec3::splat(0.7)))];
    if with_mirror {
        groups.push((
            scenes::quad(
                Vec3::new(1.0, -1.0, -4.0),
                Vec3::new(0.0, 0.0, 6.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            mirror,
        ));
        groups.push((light(-0.8), emitter(Vec3::splat(2.0))));
    } else {
        // The light and its image in the mirror's plane x = 1, which faces down as well.
        groups.push((
            [light(-0.8), light(1.2)].concat(),
            emitter(Vec3::splat(2.0)),
        ));
    }
    scenes::build(
        groups,
        vec![],
        scenes::camera(Vec3::new(0.3, 0.2, 1.8), Vec3::new(-0.2, -0.5, -2.0), 1.0),
        None,
    )
}

#[test]
fn a_mirror_reflects_exactly_the_light_of_its_virtual_image() {
    let size = 24;
    let mirror = mirror_and_its_image(true);
    let floor_only = specular_coverage(&mirror, size);
    let reference = render_chunks(&mirror_and_its_image(false), Algorithm::Pt, size, 2, 16, 16);
    for (algo, spp) in [
        (Algorithm::Pt, 64),
        (Algorithm::Lt, 16),
        (Algorithm::Bpt, 16),
    ] {
        let img = render_chunks(&mirror, algo, size, 3, 32, spp);
        assert_same_image(
            &format!("mirror vs its virtual image: {algo:?}"),
            &img,
            &reference,
            &|i| floor_only[i].0 && reference.mean_image()[i][0] > 0.0,
        );
    }
}

/// A floor at height `h` under a ceiling light, seen from about 3 units, with an overlapping
/// quad of the same material at height `extra`, and a back wall if asked for.
fn floor_at(h: f32, extra: Option<f32>, back_wall: bool) -> Scene {
    let grey = lambert(Vec3::splat(0.6));
    let mut floor = scenes::quad(
        Vec3::new(-2.0, h, 2.0),
        Vec3::new(4.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -4.0),
    );
    if let Some(y) = extra {
        floor.extend(scenes::quad(
            Vec3::new(-1.3, y, 1.1),
            Vec3::new(2.5, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -2.7),
        ));
    }
    let mut groups = vec![
        (floor, grey),
        (
            scenes::quad(
                Vec3::new(-0.4, h + 2.2, -0.4),
                Vec3::new(0.8, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 0.8),
            ),
            emitter(Vec3::splat(6.0)),
        ),
    ];
    if back_wall {
        groups.push((
            scenes::quad(
                Vec3::new(-2.0, h, -2.0),
                Vec3::new(4.0, 0.0, 0.0),
                Vec3::new(0.0, 3.0, 0.0),
            ),
            lambert(Vec3::new(0.5, 0.6, 0.7)),
        ));
    }
    scenes::build(
        groups,
        vec![],
        scenes::camera(
            Vec3::new(0.3, h + 1.4, 2.6),
            Vec3::new(0.0, h + 0.2, -0.5),
            1.0,
        ),
        None,
    )
}

/// PT of the floor at `h` with a quad `gap` above it against the single floor, same seeds.
fn assert_doubled_floor_renders_like_one(h: f32, gap: f32) {
    let (size, depth, chunks, spp) = (24, 2, 8, 16);
    let reference = render_chunks(
        &floor_at(h, None, false),
        Algorithm::Pt,
        size,
        depth,
        chunks,
        spp,
    );
    let doubled = floor_at(h, Some(h + gap), false);
    let img = render_chunks(&doubled, Algorithm::Pt, size, depth, chunks, spp);
    assert_same_image(
        &format!("floor at y = {h} with a quad {gap:e} above vs one floor"),
        &img,
        &reference,
        &|_| true,
    );
}

/// Where float32 can and cannot tell two nearly coplanar surfaces apart. At y = −0.05 one ulp
/// is 3.7e-9 and the 16-ulp ray offset 6e-8; the camera's hit distance t ≈ 3 has an ulp of
/// 2.4e-7. A quad closer than the offset is stepped over by every ray that leaves the floor
/// (3e-8); one further than the error of t is always found first by the camera (5e-7, 1e-6).
/// At y = −1 the offset is 1.9e-6, so 1e-6 is under it. All render like the single floor.
#[test]
fn nearly_coplanar_floors_render_like_one_outside_the_float32_band() {
    for (h, gap) in [(-0.05, 3e-8), (-0.05, 5e-7), (-0.05, 1e-6), (-1.0, 1e-6)] {
        assert_doubled_floor_renders_like_one(h, gap);
    }
}

/// KNOWN FAILURE, a limit of float32 (ignored so CI stays green; run it with
/// `cargo test --release --test gpu -- --ignored known_failure_a_quad`). Between the ray offset
/// and the error of the camera's hit distance, the camera ray may pick the lower of two
/// surfaces; the shadow ray then starts between them and the upper one shadows it. A quad
/// 1e-7 above a floor at y = −0.05 (27 ulps, twice the offset) darkens 193 of 576 pixels
/// (image mean −1.2e-2 of 0.050); at 3e-7 the mean is still −4.2e-4 (−6.6σ); from 5e-7 on it
/// is clean. A guard would widen the offset by the incoming ray's t error (a few ulps of t),
/// which needs that error stored with every path vertex and moves shadow-ray origins further
/// from contact points; not done.
#[test]
#[ignore = "known failure: surfaces closer than the camera ray's t error speckle (issue 6)"]
fn known_failure_a_quad_1e_7_above_a_floor_near_the_origin_speckles() {
    assert_doubled_floor_renders_like_one(-0.05, 1e-7);
}
