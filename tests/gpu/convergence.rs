//! PT, LT and BPT converge to the same image, tested statistically: each algorithm renders
//! several independent chunks (different seeds), which give every pixel a mean and the
//! standard error of that mean. Two algorithms agree when
//!   - the image means differ by less than 4 standard errors (global bias),
//!   - every 4×4 block differs by less than 5 standard errors (local bias),
//!   - fewer than 2% of the pixels differ by more than 4 standard errors.
//!
//! Scenes: a diffuse box lit by an area, a point and a spot light (every technique can sample
//! every path), and the mirror/glass Cornell box of assets/ (LT cannot see the spheres).

use crate::harness::ctx;
use crate::scenes;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::bvh::Bvh;
use bidir::scene::{BsdfKind, LoadOptions, PunctualLight, Scene, load_gltf};
use glam::{DVec3, Vec3};

/// Per-pixel mean over chunks and the variance of that mean, per channel.
pub struct Chunked {
    size: u32,
    mean: Vec<[f64; 3]>,
    var_of_mean: Vec<[f64; 3]>,
    peak: Vec<[f64; 3]>,
}

impl Chunked {
    /// The per-pixel mean over the chunks.
    pub fn mean_image(&self) -> &[[f64; 3]] {
        &self.mean
    }

    /// The variance of each pixel's mean.
    pub fn var_of_mean_image(&self) -> &[[f64; 3]] {
        &self.var_of_mean
    }

    /// Each pixel's largest value over the chunks (where a rare huge sample shows).
    pub fn peak_image(&self) -> &[[f64; 3]] {
        &self.peak
    }
}

pub fn render_chunks(
    scene: &Scene,
    algorithm: Algorithm,
    size: u32,
    depth: u32,
    chunks: u32,
    spp: u32,
) -> Chunked {
    let settings = RenderSettings {
        width: size,
        height: size,
        max_depth: depth,
        algorithm,
        ..Default::default()
    };
    render_chunks_with(scene, settings, chunks, spp)
}

/// [`render_chunks`] with any settings (the image is settings.width², which must be square).
pub fn render_chunks_with(
    scene: &Scene,
    settings: RenderSettings,
    chunks: u32,
    spp: u32,
) -> Chunked {
    let (size, algorithm) = (settings.width, settings.algorithm);
    assert_eq!(
        settings.height, size,
        "render_chunks_with renders square images"
    );
    let mut r = Renderer::new(ctx(), scene, settings).unwrap();
    let n = (size * size) as usize;
    let (mut sum, mut sum2) = (vec![[0.0f64; 3]; n], vec![[0.0f64; 3]; n]);
    let mut peak = vec![[f64::NEG_INFINITY; 3]; n];
    for chunk in 0..chunks {
        r.restart(1000 + chunk);
        r.render_samples(spp).unwrap();
        assert_eq!(
            r.counters().non_finite,
            0,
            "{algorithm:?}: non-finite samples"
        );
        for (i, p) in r.read_image().unwrap().iter().enumerate() {
            for c in 0..3 {
                sum[i][c] += p[c] as f64;
                sum2[i][c] += (p[c] as f64).powi(2);
                peak[i][c] = peak[i][c].max(p[c] as f64);
            }
        }
    }
    let c = chunks as f64;
    let mean: Vec<[f64; 3]> = sum.iter().map(|s| s.map(|v| v / c)).collect();
    let var_of_mean = sum2
        .iter()
        .zip(&mean)
        .map(|(s2, m)| {
            std::array::from_fn(|k| ((s2[k] / c - m[k] * m[k]) * c / (c - 1.0)).max(0.0) / c)
        })
        .collect();
    Chunked {
        size,
        mean,
        var_of_mean,
        peak,
    }
}

/// Asserts that `a` and `b` estimate the same image on the pixels where `keep` holds.
pub fn assert_same_image(name: &str, a: &Chunked, b: &Chunked, keep: &dyn Fn(usize) -> bool) {
    let size = a.size as usize;
    let kept: Vec<usize> = (0..size * size).filter(|&i| keep(i)).collect();
    assert!(
        kept.len() > size * size / 4,
        "{name}: too few pixels to compare"
    );
    for c in 0..3 {
        let n = kept.len() as f64;
        let delta: f64 = kept
            .iter()
            .map(|&i| a.mean[i][c] - b.mean[i][c])
            .sum::<f64>()
            / n;
        let se = (kept
            .iter()
            .map(|&i| a.var_of_mean[i][c] + b.var_of_mean[i][c])
            .sum::<f64>())
        .sqrt()
            / n;
        let level: f64 = kept.iter().map(|&i| b.mean[i][c]).sum::<f64>() / n;
        eprintln!(
            "{name} channel {c}: mean difference {delta:.2e} ± {se:.2e} (image mean {level:.4})"
        );
        assert!(
            delta.abs() <= 4.0 * se,
            "{name} channel {c}: image means differ by {delta:.3e}, {:.1} standard errors",
            delta / se
        );

        let mut outliers = 0;
        for &i in &kept {
            let s = (a.var_of_mean[i][c] + b.var_of_mean[i][c]).sqrt();
            let d = a.mean[i][c] - b.mean[i][c];
            if s > 0.0 && d.abs() > 4.0 * s || s == 0.0 && d.abs() > 1e-6 {
                outliers += 1;
            }
        }
        assert!(
            (outliers as f64) < 0.02 * n + 1.0,
            "{name} channel {c}: {outliers} of {} pixels differ by more than 4 standard errors",
            kept.len()
        );

        for by in (0..size).step_by(4) {
            for bx in (0..size).step_by(4) {
                let block: Vec<usize> = (by..by + 4)
                    .flat_map(|y| (bx..bx + 4).map(move |x| y * size + x))
                    .filter(|&i| keep(i))
                    .collect();
                if block.len() < 8 {
                    continue;
                }
                let m = block.len() as f64;
                let d: f64 = block
                    .iter()
                    .map(|&i| a.mean[i][c] - b.mean[i][c])
                    .sum::<f64>()
                    / m;
                let s = block
                    .iter()
                    .map(|&i| a.var_of_mean[i][c] + b.var_of_mean[i][c])
                    .sum::<f64>()
                    .sqrt()
                    / m;
                assert!(
                    d.abs() <= 5.0 * s + 1e-7,
                    "{name} channel {c}: block at ({bx}, {by}) differs by {d:.3e} ± {s:.3e}"
                );
            }
        }
    }
}

/// An open diffuse box with coloured side walls, a coarse diffuse sphere with smooth normals
/// (so the adjoint shading-normal correction matters), a small area light on the ceiling, a
/// point light and a spot light.
pub fn diffuse_box() -> Scene {
    let lambert = |c: Vec3| scenes::material(BsdfKind::Lambert, c, Vec3::ZERO);
    let white = Vec3::splat(0.7);
    let groups = vec![
        (
            scenes::quad(
                Vec3::new(-1.0, -1.0, 1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, -2.0),
            ),
            lambert(white),
        ),
        (
            scenes::quad(
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 2.0),
            ),
            lambert(white),
        ),
        (
            scenes::quad(
                Vec3::new(-1.0, -1.0, -1.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            lambert(white),
        ),
        (
            scenes::quad(
                Vec3::new(-1.0, -1.0, 1.0),
                Vec3::new(0.0, 0.0, -2.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            lambert(Vec3::new(0.7, 0.15, 0.1)),
        ),
        (
            scenes::quad(
                Vec3::new(1.0, -1.0, -1.0),
                Vec3::new(0.0, 0.0, 2.0),
                Vec3::new(0.0, 2.0, 0.0),
            ),
            lambert(Vec3::new(0.1, 0.6, 0.15)),
        ),
        (
            scenes::icosphere(SPHERE_CENTRE, 0.5, 0, false),
            lambert(Vec3::new(0.5, 0.5, 0.8)),
        ),
        (
            scenes::quad(
                Vec3::new(-0.25, 0.98, -0.25),
                Vec3::new(0.5, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 0.5),
            ),
            scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::new(6.0, 5.0, 4.0)),
        ),
    ];
    let lights = vec![
        PunctualLight::Point {
            position: Vec3::new(0.5, 0.3, 0.3),
            intensity: Vec3::new(0.4, 0.5, 0.6),
        },
        PunctualLight::Spot {
            position: Vec3::new(-0.6, 0.8, 0.2),
            direction: Vec3::new(0.4, -1.0, -0.2).normalize(),
            intensity: Vec3::new(2.0, 1.5, 1.0),
            cos_inner: 15f32.to_radians().cos(),
            cos_outer: 30f32.to_radians().cos(),
        },
    ];
    let mut scene = scenes::build(
        groups,
        lights,
        scenes::camera(Vec3::new(0.0, 0.0, 3.2), Vec3::ZERO, 0.75),
        None,
    );
    scenes::smooth_sphere_normals(&mut scene, 5, SPHERE_CENTRE);
    scene
}

const SPHERE_CENTRE: Vec3 = Vec3::new(0.2, -0.45, -0.1);

#[test]
fn pt_lt_and_bpt_agree_on_a_diffuse_scene_with_area_point_and_spot_lights() {
    assert_pt_lt_and_bpt_agree(&diffuse_box(), 24, 4);
}

/// BPT's connection subsampling: one, two or every connection per eye vertex, the same image
/// as PT each time. Omitting the subsampled connections' weight (slots / connections) fails
/// it: one connection came out 6.5 standard errors darker than PT.
#[test]
fn bpt_with_one_two_or_every_connection_per_eye_vertex_agrees_with_pt() {
    let scene = diffuse_box();
    let (size, depth) = (24, 5);
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, 8, 16);
    let bpt = |connections| {
        let settings = RenderSettings {
            width: size,
            height: size,
            max_depth: depth,
            algorithm: Algorithm::Bpt,
            connections,
            ..Default::default()
        };
        render_chunks_with(&scene, settings, 8, 16)
    };
    let all = |_: usize| true;
    assert_same_image("BPT, one connection, vs PT", &bpt(1), &pt, &all);
    assert_same_image("BPT, two connections, vs PT", &bpt(2), &pt, &all);
    assert_same_image("BPT, every connection, vs PT", &bpt(0), &pt, &all);
}

/// PT, LT and BPT at `size`², depth `depth`: 8 chunks of 16 spp (LT 32), every pixel compared.
pub fn assert_pt_lt_and_bpt_agree(scene: &Scene, size: u32, depth: u32) {
    let pt = render_chunks(scene, Algorithm::Pt, size, depth, 8, 16);
    let lt = render_chunks(scene, Algorithm::Lt, size, depth, 8, 32);
    let bpt = render_chunks(scene, Algorithm::Bpt, size, depth, 8, 16);
    let all = |_: usize| true;
    assert_same_image("BPT vs PT", &bpt, &pt, &all);
    assert_same_image("LT vs PT", &lt, &pt, &all);
    assert_same_image("LT vs BPT", &lt, &bpt, &all);
}

/// For each pixel of a `size`² image, the triangle that each of 4×4 sub-pixel camera rays
/// hits first (f64, on the CPU BVH), or None where the ray escapes.
pub fn primary_hits(scene: &Scene, size: u32) -> Vec<[Option<u32>; 16]> {
    let tris: Vec<[Vec3; 3]> = (0..scene.triangles.len())
        .map(|i| scene.triangle_positions(i))
        .collect();
    let bvh = Bvh::build(&tris);
    let m = scene.camera.camera_to_world;
    let tan = (0.5 * scene.camera.yfov).tan() as f64;
    let right = m.x_axis.truncate().normalize().as_dvec3() * tan;
    let up = m.y_axis.truncate().normalize().as_dvec3() * tan;
    let forward = -m.z_axis.truncate().normalize().as_dvec3();
    let origin = m.w_axis.truncate().as_dvec3();
    (0..size * size)
        .map(|i| {
            let (px, py) = ((i % size) as f64, (i / size) as f64);
            std::array::from_fn(|s| {
                let (jx, jy) = ((s % 4) as f64 * 0.25 + 0.125, (s / 4) as f64 * 0.25 + 0.125);
                let nx = 2.0 * (px + jx) / size as f64 - 1.0;
                let ny = 1.0 - 2.0 * (py + jy) / size as f64;
                let d: DVec3 = (forward + nx * right + ny * up).normalize();
                bvh.intersect(&tris, origin, d, 0.0, f64::INFINITY)
                    .map(|(tri, ..)| tri)
            })
        })
        .collect()
}

/// For each pixel of a `size`² image, whether 4×4 sub-pixel rays see a specular surface
/// first: (none do, all do).
pub fn specular_coverage(scene: &Scene, size: u32) -> Vec<(bool, bool)> {
    primary_hits(scene, size)
        .iter()
        .map(|hits| {
            let specular = hits
                .iter()
                .flatten()
                .filter(|&&tri| {
                    matches!(
                        scene.materials[scene.triangles[tri as usize].material as usize].kind,
                        BsdfKind::SmoothConductor
                            | BsdfKind::SmoothDielectric
                            | BsdfKind::ThinDielectric
                    )
                })
                .count();
            (specular == 0, specular == 16)
        })
        .collect()
}

/// The mirror and glass spheres: BPT = PT everywhere; LT = PT where no specular surface is
/// seen directly, and LT is exactly black where only specular surfaces are.
#[test]
fn mirror_and_glass_cornell_box_bpt_equals_pt_and_lt_equals_pt_off_the_spheres() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/cornell_spheres/scene.gltf"
    );
    let scene = load_gltf(std::path::Path::new(path), &LoadOptions::default()).unwrap();
    let (size, depth) = (32, 6);
    let coverage = specular_coverage(&scene, size);
    // PT's caustics through the glass sphere are heavy-tailed: with few samples the chunk
    // spread underestimates their variance, so PT gets more.
    let pt = render_chunks(&scene, Algorithm::Pt, size, depth, 16, 64);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, 8, 32);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, 8, 16);
    assert_same_image("cornell BPT vs PT", &bpt, &pt, &|_| true);
    assert_same_image("cornell LT vs PT", &lt, &pt, &|i| coverage[i].0);
    // Pixels well inside a sphere's silhouette: they and their four neighbours see only
    // specular surfaces at every sub-pixel sample.
    let n = size as usize;
    let interior = |i: usize| {
        let (x, y) = (i % n, i / n);
        x > 0
            && y > 0
            && x + 1 < n
            && y + 1 < n
            && [i, i - 1, i + 1, i - n, i + n]
                .iter()
                .all(|&j| coverage[j].1)
    };
    let inside: Vec<usize> = (0..n * n).filter(|&i| interior(i)).collect();
    assert!(inside.len() > 10, "the spheres should cover some pixels");
    for i in inside {
        assert_eq!(
            lt.mean[i], [0.0; 3],
            "LT pixel {i} sees only specular surfaces and must be black"
        );
    }
}

/// A point light and a glass sphere: the caustic (point light → glass → floor → eye) is out of
/// PT's reach, but LT and BPT both sample it, and agree where no specular surface is seen.
#[test]
fn point_light_caustics_lt_equals_bpt() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/cornell_point_glass/scene.gltf"
    );
    let scene = load_gltf(std::path::Path::new(path), &LoadOptions::default()).unwrap();
    let (size, depth) = (32, 6);
    let coverage = specular_coverage(&scene, size);
    let lt = render_chunks(&scene, Algorithm::Lt, size, depth, 8, 16);
    let bpt = render_chunks(&scene, Algorithm::Bpt, size, depth, 8, 16);
    assert_same_image("point light BPT vs LT", &bpt, &lt, &|i| coverage[i].0);
}
