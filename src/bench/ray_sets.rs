//! The three ray sets of `bidir bench-rays`, made once on the CPU from a seed: primary camera
//! rays, diffuse bounces from their hits and shadow rays from those hits to the lights.
//!
//! Every random number of ray `k` comes from a generator seeded by (seed, set, k), so the
//! sets do not depend on how many threads make them. The primary rays' hits come from the
//! f64 reference traversal ([`Bvh::intersect`]); a primary ray that misses makes no bounce
//! and no shadow ray, so those two sets may be smaller than the primary one.
//!
//! * **primary**: one ray per pixel of a `width`×`height` image at the scene camera, through
//!   a uniformly jittered point of the pixel (the renderer's pinhole model,
//!   [`crate::render::camera::set_camera`]), `t_max` = `f32::MAX`.
//! * **diffuse**: from each primary hit, a cosine-distributed direction about the geometric
//!   normal on the side the primary ray came from, the origin moved off the surface as
//!   `offset_ray_origin` in `shaders/intersect.wgsl` does (the scale of the hit triangle, as
//!   [`crate::scene::ray_offset`]), `t_max` = `f32::MAX`.
//! * **shadow**: from the same offset origin to a point on a light: uniform over the total
//!   area of the emissive triangles (a triangle picked by area, then a uniform point on it);
//!   in a scene without area lights, a punctual light picked uniformly (towards a
//!   directional light's source, unbounded). `t_max` is the distance times
//!   (1 − [`SHADOW_EPSILON`]), so the light's own surface is never hit. A scene without area
//!   or punctual lights has no shadow rays.
//!
//! With [`RayOrder::Sorted`] the diffuse and shadow sets are then sorted for coherence
//! (`ray_order`); ray k of those sets is then no longer pixel k's.

use super::ray_order::{RayOrder, sort_coherent};
use crate::render::camera::set_camera;
use crate::scene::bvh::Bvh;
use crate::scene::lights::{LightKind, LightSet};
use crate::scene::ray_offset::{offset_ray_origin, offset_scale_bits, offset_scale_decode};
use crate::scene::{PunctualLight, Scene};
use glam::{DVec3, Vec3};

/// One ray as the GPU and the ray file hold it: 32 bytes, 8 little-endian f32.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Ray {
    pub origin: [f32; 3],
    /// Always 0: the queries accept hits at t in (0, t_max).
    pub t_min: f32,
    /// Unit length.
    pub dir: [f32; 3],
    pub t_max: f32,
}

const _: () = assert!(std::mem::size_of::<Ray>() == 32);

impl Ray {
    pub fn origin(&self) -> Vec3 {
        Vec3::from_array(self.origin)
    }

    pub fn dir(&self) -> Vec3 {
        Vec3::from_array(self.dir)
    }
}

/// Which of the three sets, in the order they are timed and stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SetKind {
    Primary,
    Diffuse,
    Shadow,
}

impl SetKind {
    pub const ALL: [SetKind; 3] = [SetKind::Primary, SetKind::Diffuse, SetKind::Shadow];

    pub fn name(self) -> &'static str {
        match self {
            SetKind::Primary => "primary",
            SetKind::Diffuse => "diffuse",
            SetKind::Shadow => "shadow",
        }
    }
}

/// The three sets. `diffuse[k]` and `shadow[k]` need not come from the same primary hit: a
/// hit may make a bounce but no shadow ray (a light point at zero distance).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RaySets {
    pub primary: Vec<Ray>,
    pub diffuse: Vec<Ray>,
    pub shadow: Vec<Ray>,
}

impl RaySets {
    pub fn get(&self, kind: SetKind) -> &[Ray] {
        match kind {
            SetKind::Primary => &self.primary,
            SetKind::Diffuse => &self.diffuse,
            SetKind::Shadow => &self.shadow,
        }
    }
}

/// What to make: the image the primary rays sample and how many of its pixels (row by row
/// from the top left; at most `width * height`).
#[derive(Clone, Copy, Debug)]
pub struct RaySetOptions {
    pub width: u32,
    pub height: u32,
    pub count: u32,
    pub seed: u64,
    /// The order of the diffuse and shadow sets (`ray_order`).
    pub order: RayOrder,
}

/// Shadow rays end this fraction of their length short of the light point.
pub const SHADOW_EPSILON: f32 = 1e-4;

/// Makes the three sets for `scene`, whose triangles are `triangles` under `bvh`.
pub fn generate(
    scene: &Scene,
    triangles: &[[Vec3; 3]],
    bvh: &Bvh,
    opts: &RaySetOptions,
) -> RaySets {
    assert!(opts.count as u64 <= opts.width as u64 * opts.height as u64);
    let camera = CameraRays::new(scene, opts.width, opts.height);
    let lights = LightTargets::new(scene, triangles);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = (opts.count as usize).div_ceil(threads).max(1);
    let parts: Vec<RaySets> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..opts.count as usize)
            .step_by(chunk)
            .map(|start| {
                let end = (start + chunk).min(opts.count as usize);
                let (camera, lights) = (&camera, &lights);
                s.spawn(move || {
                    let mut part = RaySets::default();
                    for k in start..end {
                        trace_pixel(k as u32, opts, camera, lights, triangles, bvh, &mut part);
                    }
                    part
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a ray generation thread panicked"))
            .collect()
    });
    let mut sets = RaySets::default();
    for p in parts {
        sets.primary.extend(p.primary);
        sets.diffuse.extend(p.diffuse);
        sets.shadow.extend(p.shadow);
    }
    if opts.order == RayOrder::Sorted {
        sort_coherent(&mut sets.diffuse);
        sort_coherent(&mut sets.shadow);
    }
    sets
}

/// The primary ray of pixel `k`, and the bounce and shadow rays from its hit.
fn trace_pixel(
    k: u32,
    opts: &RaySetOptions,
    camera: &CameraRays,
    lights: &LightTargets,
    triangles: &[[Vec3; 3]],
    bvh: &Bvh,
    out: &mut RaySets,
) {
    let mut rng = Rng::new(opts.seed, 0, k);
    let (px, py) = (k % opts.width, k / opts.width);
    let primary = camera.ray(px, py, [rng.unit(), rng.unit()]);
    out.primary.push(primary);
    let Some((tri, _, b1, b2)) = bvh.intersect(
        triangles,
        primary.origin().as_dvec3(),
        primary.dir().as_dvec3(),
        0.0,
        f64::from(primary.t_max),
    ) else {
        return;
    };
    let [a, b, c] = triangles[tri as usize].map(|v| v.as_dvec3());
    // Barycentric interpolation, as the renderer's surface_at does.
    let p = ((1.0 - b1 - b2) * a + b1 * b + b2 * c).as_vec3();
    let ng = (b - a).cross(c - a).normalize_or_zero().as_vec3();
    if ng == Vec3::ZERO || !p.is_finite() {
        return;
    }
    let n = if primary.dir().dot(ng) < 0.0 { ng } else { -ng };
    let scale = offset_scale_decode(offset_scale_bits([a, b, c].map(|v| v.as_vec3())));
    let origin = offset_ray_origin(p, n, scale);

    let mut rng = Rng::new(opts.seed, 1, k);
    let local = square_to_cosine_hemisphere([rng.unit(), rng.unit()]);
    let (t, bt) = frame_from_normal(n);
    let dir = (local.x * t + local.y * bt + local.z * n).normalize_or_zero();
    if dir != Vec3::ZERO {
        out.diffuse.push(Ray {
            origin: origin.to_array(),
            t_min: 0.0,
            dir: dir.to_array(),
            t_max: f32::MAX,
        });
    }

    let mut rng = Rng::new(opts.seed, 2, k);
    if let Some(ray) = lights.shadow_ray(origin, &mut rng) {
        out.shadow.push(ray);
    }
}

/// The renderer's pinhole camera (camera.rs / pass_trace_eye_subpaths.wgsl) in f32.
struct CameraRays {
    origin: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    width: f32,
    height: f32,
}

impl CameraRays {
    fn new(scene: &Scene, width: u32, height: u32) -> CameraRays {
        let mut p: crate::gpu::layout::FrameParams = bytemuck::Zeroable::zeroed();
        set_camera(&mut p, &scene.camera, width, height);
        let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
        CameraRays {
            origin: v(p.cam_origin),
            right: v(p.cam_right),
            up: v(p.cam_up),
            forward: v(p.cam_forward),
            width: width as f32,
            height: height as f32,
        }
    }

    fn ray(&self, px: u32, py: u32, jitter: [f32; 2]) -> Ray {
        let ndc_x = 2.0 * (px as f32 + jitter[0]) / self.width - 1.0;
        let ndc_y = 1.0 - 2.0 * (py as f32 + jitter[1]) / self.height;
        let dir = (self.forward + ndc_x * self.right + ndc_y * self.up).normalize();
        Ray {
            origin: self.origin.to_array(),
            t_min: 0.0,
            dir: dir.to_array(),
            t_max: f32::MAX,
        }
    }
}

/// Where shadow rays go: the emissive triangles by area, else the punctual lights.
enum LightTargets {
    Area {
        triangles: Vec<[Vec3; 3]>,
        /// Cumulative area, normalised to end at 1.
        cdf: Vec<f64>,
    },
    Punctual(Vec<PunctualLight>),
    None,
}

impl LightTargets {
    fn new(scene: &Scene, triangles: &[[Vec3; 3]]) -> LightTargets {
        let set = LightSet::collect(scene);
        let mut tris = Vec::new();
        let mut cdf = Vec::new();
        let mut total = 0.0f64;
        let mut punctual = Vec::new();
        for light in &set.lights {
            match light.kind {
                LightKind::Area { triangle, area, .. } => {
                    tris.push(triangles[triangle as usize]);
                    total += f64::from(area);
                    cdf.push(total);
                }
                LightKind::Punctual(p) => punctual.push(p),
                LightKind::Background { .. } => {}
            }
        }
        if !tris.is_empty() {
            cdf.iter_mut().for_each(|c| *c /= total);
            LightTargets::Area {
                triangles: tris,
                cdf,
            }
        } else if !punctual.is_empty() {
            LightTargets::Punctual(punctual)
        } else {
            LightTargets::None
        }
    }

    fn shadow_ray(&self, origin: Vec3, rng: &mut Rng) -> Option<Ray> {
        let (dir, t_max) = match self {
            LightTargets::None => return None,
            LightTargets::Area { triangles, cdf } => {
                let u = f64::from(rng.unit());
                let i = cdf.partition_point(|&c| c <= u).min(cdf.len() - 1);
                let [a, b, c] = triangles[i];
                let s = rng.unit().sqrt();
                let (b1, b2) = (1.0 - s, rng.unit() * s);
                let q = (1.0 - b1 - b2) * a + b1 * b + b2 * c;
                to_point(origin, q)?
            }
            LightTargets::Punctual(lights) => {
                let i = ((rng.unit() * lights.len() as f32) as usize).min(lights.len() - 1);
                match lights[i] {
                    PunctualLight::Point { position, .. }
                    | PunctualLight::Spot { position, .. } => to_point(origin, position)?,
                    PunctualLight::Directional { direction, .. } => {
                        (-direction.normalize_or_zero(), f32::MAX)
                    }
                }
            }
        };
        (dir != Vec3::ZERO && dir.is_finite()).then_some(Ray {
            origin: origin.to_array(),
            t_min: 0.0,
            dir: dir.to_array(),
            t_max,
        })
    }
}

/// The unit direction from `origin` to `q` and a t_max just short of it.
fn to_point(origin: Vec3, q: Vec3) -> Option<(Vec3, f32)> {
    let d = (q.as_dvec3() - origin.as_dvec3()).as_vec3();
    let dist = d.length();
    (dist > 0.0 && dist.is_finite()).then(|| (d / dist, dist * (1.0 - SHADOW_EPSILON)))
}

/// `frame_from_normal` of common.wgsl (Duff et al. 2017): tangent and bitangent of unit n.
fn frame_from_normal(n: Vec3) -> (Vec3, Vec3) {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        Vec3::new(b, s + n.y * n.y * a, -n.y),
    )
}

/// `square_to_cosine_hemisphere` of sampling.wgsl: concentric disk, lifted to +z.
fn square_to_cosine_hemisphere(u: [f32; 2]) -> Vec3 {
    use std::f32::consts::FRAC_PI_4;
    let (ox, oy) = (2.0 * u[0] - 1.0, 2.0 * u[1] - 1.0);
    let (dx, dy) = if ox == 0.0 && oy == 0.0 {
        (0.0, 0.0)
    } else {
        let (r, phi) = if ox.abs() > oy.abs() {
            (ox, FRAC_PI_4 * (oy / ox))
        } else {
            (oy, 2.0 * FRAC_PI_4 - FRAC_PI_4 * (ox / oy))
        };
        (r * phi.cos(), r * phi.sin())
    };
    Vec3::new(dx, dy, (1.0 - dx * dx - dy * dy).max(0.0).sqrt())
}

/// splitmix64, seeded per (seed, set, ray).
struct Rng(u64);

impl Rng {
    fn new(seed: u64, set: u64, ray: u32) -> Rng {
        let mut r = Rng(seed ^ set.wrapping_mul(0xd1b54a32d192ed03));
        let s = r.next_u64() ^ u64::from(ray).wrapping_mul(0x9e3779b97f4a7c15);
        Rng(s)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 24 bits.
    fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / 16_777_216.0
    }
}

/// For the checks: a ray's origin and direction in f64.
pub fn ray_f64(r: &Ray) -> (DVec3, DVec3) {
    (r.origin().as_dvec3(), r.dir().as_dvec3())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::LoadOptions;
    use crate::scene::builtin::default_scene;

    /// The Cornell box seen from its camera: almost every primary ray hits, the bounces
    /// leave on the side they arrived from, and the same seed makes the same rays.
    #[test]
    fn sets_are_deterministic_and_bounces_leave_the_lit_side() {
        let scene = default_scene(&LoadOptions::default()).unwrap();
        let tris = scene.triangle_list();
        let bvh = Bvh::build(&tris);
        let make = |seed| {
            let opts = RaySetOptions {
                width: 16,
                height: 16,
                count: 250,
                seed,
                order: RayOrder::Pixel,
            };
            generate(&scene, &tris, &bvh, &opts)
        };
        let a = make(7);
        assert_eq!(a.primary.len(), 250);
        assert!(a.diffuse.len() > 200, "{} bounces", a.diffuse.len());
        assert!(a.shadow.len() > 200, "{} shadow rays", a.shadow.len());
        assert_eq!(a, make(7));
        assert_ne!(a.diffuse, make(8).diffuse);
        for r in a.primary.iter().chain(&a.diffuse).chain(&a.shadow) {
            assert!((r.dir().length() - 1.0).abs() < 1e-5);
            assert_eq!(r.t_min, 0.0);
        }
        // A bounce never re-hits its own surface right at the origin.
        for r in &a.diffuse {
            let (o, d) = ray_f64(r);
            if let Some((_, t, _, _)) = bvh.intersect(&tris, o, d, 0.0, f64::MAX) {
                assert!(t > 1e-5, "a bounce hit at t = {t}");
            }
        }
        for r in &a.shadow {
            assert!(r.t_max > 0.0 && r.t_max < f32::MAX);
        }
    }
}
