//! Hard cases for float32 on the GPU (issue 6), each against an expected result:
//! - scale invariance: an area-lit box scaled by 1e-3 and 1e3, and moved 1e4 from the origin,
//!   renders like the box at scale 1 (radiance does not depend on units);
//! - thin walls: a closed box whose walls are two surfaces 1e-4 apart, lit from outside, is
//!   exactly black inside for every algorithm;
//! - a tiny emitter: a glowing sphere of radius 1e-3 renders like the point light of the same
//!   intensity.
//!
//! The comparisons are statistical (convergence.rs: per-pixel standard errors from
//! independent chunks).

use crate::convergence::{assert_same_image, render_chunks};
use crate::harness::ctx;
use crate::scenes;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::{BsdfKind, PunctualLight, Scene};
use glam::{Mat4, Vec3};

/// An open box lit only by an area light, so its image does not depend on its scale.
pub fn area_lit_box() -> Scene {
    let lambert = |c: Vec3| scenes::material(BsdfKind::Lambert, c, Vec3::ZERO);
    let q = scenes::quad;
    let groups = vec![
        (
            q(
                Vec3::new(-1.0, -1.0, 1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, -2.0),
            ),
            lambert(Vec3::splat(0.7)),
        ),
        (
            q(
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 2.0),
            ),
            lambert(Vec3::splat(0.7)),
        ),
        (
            q(
                Vec3::new(-1.0, -1.0, -1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            lambert(Vec3::splat(0.7)),
        ),
        (
            q(
                Vec3::new(-1.0, -1.0, 1.0),
                Vec3::new(0.0, 0.0, -2.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            lambert(Vec3::new(0.7, 0.15, 0.1)),
        ),
        (
            q(
                Vec3::new(1.0, -1.0, -1.0),
                Vec3::new(0.0, 0.0, 2.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            lambert(Vec3::new(0.1, 0.6, 0.15)),
        ),
        (
            scenes::icosphere(Vec3::new(0.3, -0.6, -0.2), 0.35, 2, false),
            lambert(Vec3::new(0.5, 0.5, 0.8)),
        ),
        (
            q(
                Vec3::new(-0.3, 0.99, -0.3),
                Vec3::new(0.6, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 0.6),
            ),
            scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::new(8.0, 7.0, 6.0)),
        ),
    ];
    scenes::build(
        groups,
        vec![],
        scenes::camera(Vec3::new(0.0, 0.0, 3.2), Vec3::ZERO, 0.75),
        None,
    )
}

/// For each pixel of a `size`² image of `scene`, whether it is clear of the projection of a
/// sphere at `centre` of `radius` (with a margin of 1.5 pixels).
pub fn away_from_projection(scene: &Scene, size: u32, centre: Vec3, radius: f32) -> Vec<bool> {
    let cam = &scene.camera;
    let v = cam.camera_to_world.inverse().transform_point3(centre);
    let tan = (0.5 * cam.yfov).tan();
    let half = 0.5 * size as f32;
    let (px, py) = (
        (v.x / (-v.z * tan) + 1.0) * half,
        (1.0 - v.y / (-v.z * tan)) * half,
    );
    let r = radius / (-v.z * tan) * half + 1.5;
    (0..size * size)
        .map(|i| {
            let (x, y) = ((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
            (x - px).hypot(y - py) > r
        })
        .collect()
}

/// Scales positions and the camera by `scale` about the origin, then moves everything by
/// `offset`.
pub fn transformed(scene: &Scene, scale: f32, offset: Vec3) -> Scene {
    let mut s = scene.clone();
    let m = Mat4::from_translation(offset) * Mat4::from_scale(Vec3::splat(scale));
    for p in &mut s.positions {
        *p = m.transform_point3(*p);
    }
    // The camera keeps its orientation; only its position moves.
    let c = &mut s.camera.camera_to_world;
    let eye = m.transform_point3(c.w_axis.truncate());
    c.w_axis = eye.extend(1.0);
    s.bounds = bidir::scene::Aabb::EMPTY;
    for &p in &s.positions {
        s.bounds.grow(p);
    }
    s
}

#[test]
fn the_image_does_not_depend_on_scale_or_distance_from_the_origin() {
    let base = area_lit_box();
    let (size, depth, chunks, spp) = (24, 4, 8, 16);
    for algo in [Algorithm::Pt, Algorithm::Bpt] {
        let reference = render_chunks(&base, algo, size, depth, chunks, spp);
        for (scale, offset) in [
            (1e-3, Vec3::ZERO),
            (1e3, Vec3::ZERO),
            (1.0, Vec3::new(1e4, -1e4, 1e4)),
        ] {
            let s = transformed(&base, scale, offset);
            let img = render_chunks(&s, algo, size, depth, chunks, spp);
            let name = format!("{} at scale {scale:e}, offset {offset}", algo.name());
            assert_same_image(&name, &img, &reference, &|_| true);
        }
    }
}

/// A closed box whose every wall is two surfaces 1e-4 apart (inner faces inward, outer faces
/// outward), under a bright background and a sun: inside, every pixel must be exactly 0.
#[test]
fn nothing_leaks_through_thin_double_walls() {
    let white = scenes::material(BsdfKind::Lambert, Vec3::splat(0.8), Vec3::ZERO);
    let mut inner = Vec::new();
    let mut outer = Vec::new();
    for (h, out) in [(1.0f32, &mut inner), (1.0 + 1e-4, &mut outer)] {
        let tris = box_faces(h);
        if h > 1.0 {
            out.extend(tris.into_iter().map(|[a, b, c]| [a, c, b]));
        } else {
            out.extend(tris);
        }
    }
    let scene = scenes::build(
        vec![(inner, white.clone()), (outer, white)],
        vec![PunctualLight::Directional {
            direction: Vec3::new(0.3, -1.0, 0.2).normalize(),
            irradiance: Vec3::splat(50.0),
        }],
        scenes::camera(Vec3::new(0.2, 0.1, 0.5), Vec3::new(-0.5, -0.3, -1.0), 1.4),
        Some(Vec3::splat(20.0)),
    );
    for algorithm in [Algorithm::Pt, Algorithm::Lt, Algorithm::Bpt] {
        let mut r = Renderer::new(
            ctx(),
            &scene,
            RenderSettings {
                width: 24,
                height: 24,
                max_depth: 6,
                algorithm,
                ..Default::default()
            },
        )
        .unwrap();
        r.render(16).unwrap();
        let img = r.read_image().unwrap();
        let max = img
            .iter()
            .flat_map(|p| p[..3].to_vec())
            .fold(0.0f32, f32::max);
        assert_eq!(max, 0.0, "{algorithm:?}: light leaked into the closed box");
        assert_eq!(r.counters().non_finite, 0);
    }
}

/// The twelve triangles of the cube [−h, h]³ with inward-facing fronts.
pub fn box_faces(h: f32) -> Vec<[Vec3; 3]> {
    let q = scenes::quad;
    let d = 2.0 * h;
    [
        q(
            Vec3::new(-h, -h, h),
            Vec3::new(d, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -d),
        ), // floor, up
        q(
            Vec3::new(-h, h, -h),
            Vec3::new(d, 0.0, 0.0),
            Vec3::new(0.0, 0.0, d),
        ), // ceiling, down
        q(
            Vec3::new(-h, -h, -h),
            Vec3::new(d, 0.0, 0.0),
            Vec3::new(0.0, d, 0.0),
        ), // back, +z
        q(
            Vec3::new(h, -h, h),
            Vec3::new(-d, 0.0, 0.0),
            Vec3::new(0.0, d, 0.0),
        ), // front, −z
        q(
            Vec3::new(-h, -h, h),
            Vec3::new(0.0, 0.0, -d),
            Vec3::new(0.0, d, 0.0),
        ), // left, +x
        q(
            Vec3::new(h, -h, -h),
            Vec3::new(0.0, 0.0, d),
            Vec3::new(0.0, d, 0.0),
        ), // right, −x
    ]
    .concat()
}

/// A sphere of radius 1e-3 and radiance L has, on average over directions, the intensity
/// L·A/4 (a convex body's mean projected area is a quarter of its surface area). The box it
/// lights must look as it does under a point light of that intensity at its centre.
#[test]
fn a_tiny_emitter_renders_like_the_point_light_it_approximates() {
    let centre = Vec3::new(0.1, 0.4, -0.1);
    let radius = 1e-3f32;
    let glow = scenes::icosphere(centre, radius, 3, false);
    let area: f32 = glow
        .iter()
        .map(|[a, b, c]| 0.5 * (*b - *a).cross(*c - *a).length())
        .sum();
    let radiance = 1e5f32;
    let intensity = radiance * area / 4.0;
    let base = area_lit_box();
    let walls: Scene = {
        // The box without its ceiling light.
        let mut s = base.clone();
        let light_material = (s.materials.len() - 1) as u32;
        s.triangles.retain(|t| t.material != light_material);
        s
    };
    let mut with_sphere = walls.clone();
    let m = with_sphere.materials.len() as u32;
    with_sphere.materials.push(scenes::material(
        BsdfKind::Lambert,
        Vec3::ZERO,
        Vec3::splat(radiance),
    ));
    scenes::add_triangles(&mut with_sphere, glow, m);
    let mut with_point = walls;
    with_point.lights.push(PunctualLight::Point {
        position: centre,
        intensity: Vec3::splat(intensity),
    });
    let (size, depth, chunks, spp) = (24, 4, 8, 16);
    // The sphere itself is visible (the point light is not): leave out the pixels around
    // its projection.
    let away = away_from_projection(&with_point, size, centre, radius);
    for algo in [Algorithm::Pt, Algorithm::Bpt] {
        let a = render_chunks(&with_sphere, algo, size, depth, chunks, spp);
        let b = render_chunks(&with_point, algo, size, depth, chunks, spp);
        assert_same_image(
            &format!("{}: tiny sphere vs point light", algo.name()),
            &a,
            &b,
            &|i| away[i],
        );
    }
}

/// An icosahedron (20 faces) with the smooth normals of a sphere, so shading and geometric
/// normals differ by up to 37°, on a floor, lit by a large area light and filling the frame
/// (grazing angles at its silhouette). Light tracing carries importance through Veach's adjoint
/// correction; without it LT and BPT disagree with PT here.
#[test]
fn smooth_normals_on_a_coarse_sphere_agree_in_pt_lt_and_bpt() {
    let lambert = scenes::material(BsdfKind::Lambert, Vec3::new(0.8, 0.6, 0.4), Vec3::ZERO);
    let light = scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::splat(4.0));
    let sphere = scenes::icosphere(Vec3::ZERO, 1.0, 0, false);
    let panel = scenes::quad(
        Vec3::new(-2.0, 2.0, -2.0),
        Vec3::new(4.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 4.0),
    );
    let floor = scenes::quad(
        Vec3::new(-3.0, -1.0, 3.0),
        Vec3::new(6.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -6.0),
    );
    let grey = scenes::material(BsdfKind::Lambert, Vec3::splat(0.7), Vec3::ZERO);
    let mut scene = scenes::build(
        vec![(sphere, lambert), (panel, light), (floor, grey)],
        vec![],
        scenes::camera(Vec3::new(0.3, 0.2, 2.6), Vec3::ZERO, 0.9),
        None,
    );
    scenes::smooth_sphere_normals(&mut scene, 0, Vec3::ZERO);
    // Depth 3: light → sphere → floor → eye scatters a light subpath at a smooth normal.
    let (size, depth, chunks, spp) = (24, 3, 8, 16);
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, chunks, spp);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, chunks, 2 * spp);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, chunks, spp);
    assert_same_image("smooth normals: LT vs PT", &lt, &pt, &|_| true);
    assert_same_image("smooth normals: BPT vs PT", &bpt, &pt, &|_| true);
}
