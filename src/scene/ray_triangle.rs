//! Ray–triangle intersection in f64: the watertight test of Woop, Benthin and Wald (JCGT
//! 2013), the reference for the f32 version in `shaders/intersect.wgsl`, with the per-ray
//! constants it shares with the BVH's slab test, and brute force over a triangle list.

use super::bvh::{BvhNode, SLAB_PAD};
use glam::{DVec3, Vec3};

/// Brute-force closest hit over all triangles (test reference). Among hits at exactly the
/// same distance the lowest triangle index wins.
pub fn intersect_brute_force(
    triangles: &[[Vec3; 3]],
    origin: DVec3,
    dir: DVec3,
    tmin: f64,
    tmax: f64,
) -> Option<(u32, f64, f64, f64)> {
    let ray = Ray::new(origin, dir)?;
    let mut best = None;
    let mut t_best = tmax;
    for (i, tri) in triangles.iter().enumerate() {
        if let Some((t, u, v)) = ray.hit_triangle(tri)
            && t > tmin
            && t < t_best
        {
            t_best = t;
            best = Some((i as u32, t, u, v));
        }
    }
    best
}

/// Watertight ray-triangle intersection (Woop, Benthin, Wald, JCGT 2013), in f64, double-sided.
/// Returns (t, u, v) with barycentrics such that p = (1-u-v)*v0 + u*v1 + v*v2. This is the reference the WGSL f32 version is tested against.
///
/// `t` is in units of `dir` (which need not be normalized) and is not range-checked: it may
/// be negative or zero, and callers keep hits with `t` in their `(tmin, tmax)`. A point on an
/// edge or a vertex counts as a hit. Returns `None` when the ray misses, when it is parallel
/// to the triangle's plane (the projected triangle has zero area), for a degenerate triangle
/// (exactly collinear vertices), and for a zero or non-finite `dir`.
///
/// The edge functions U, V, W are computed with exact signs (an fma-based fallback near 0,
/// the paper's "recompute in higher precision"); the f32 WGSL version uses plain products.
///
/// The dominant axis `kz` of `dir` breaks ties towards x, then y, as in
/// `shaders/intersect.wgsl`.
pub fn intersect_triangle_watertight(
    origin: DVec3,
    dir: DVec3,
    v0: DVec3,
    v1: DVec3,
    v2: DVec3,
) -> Option<(f64, f64, f64)> {
    Ray::new(origin, dir)?.hit_triangle_f64(v0, v1, v2)
}

/// Per-ray constants: the watertight test's axis permutation and shear, and the slab test's
/// inverse direction.
pub(super) struct Ray {
    pub(super) org: DVec3,
    pub(super) inv_dir: [f64; 3],
    pub(super) kx: usize,
    pub(super) ky: usize,
    pub(super) kz: usize,
    pub(super) sx: f64,
    pub(super) sy: f64,
    pub(super) sz: f64,
}

impl Ray {
    pub(super) fn new(origin: DVec3, dir: DVec3) -> Option<Ray> {
        if !origin.is_finite() || !dir.is_finite() || dir == DVec3::ZERO {
            return None;
        }
        let a = dir.abs();
        let kz = if a.y > a.x && a.y >= a.z {
            1
        } else if a.z > a.x && a.z > a.y {
            2
        } else {
            0
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let dz = dir[kz];
        Some(Ray {
            org: origin,
            inv_dir: dir.recip().to_array(),
            kx,
            ky,
            kz,
            sx: dir[kx] / dz,
            sy: dir[ky] / dz,
            sz: 1.0 / dz,
        })
    }

    pub(super) fn hit_triangle(&self, tri: &[Vec3; 3]) -> Option<(f64, f64, f64)> {
        self.hit_triangle_f64(tri[0].as_dvec3(), tri[1].as_dvec3(), tri[2].as_dvec3())
    }

    pub(super) fn hit_triangle_f64(
        &self,
        v0: DVec3,
        v1: DVec3,
        v2: DVec3,
    ) -> Option<(f64, f64, f64)> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = v0 - self.org;
        let b = v1 - self.org;
        let c = v2 - self.org;
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        // Edge functions: 2D orientations of the origin against the sheared edges, with
        // exact signs. An edge shared by two triangles gets opposite (or equal) signs in
        // both, which makes the test watertight.
        let u = difference_of_products(cx, by, cy, bx);
        let v = difference_of_products(ax, cy, ay, cx);
        let w = difference_of_products(bx, ay, by, ax);
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        // Exactly collinear vertices: a degenerate triangle never hits.
        if (v1 - v0).cross(v2 - v0) == DVec3::ZERO {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let inv_det = 1.0 / det;
        let t = (u * az + v * bz + w * cz) * inv_det;
        if !t.is_finite() {
            return None;
        }
        Some((t, v * inv_det, w * inv_det))
    }

    /// Conservative slab test: the entry distance when the ray's `(tmin, tmax)` interval
    /// overlaps the box (touching counts), else `None`.
    pub(super) fn hit_box(&self, node: &BvhNode, tmin: f64, tmax: f64) -> Option<f64> {
        let mut t0 = tmin;
        let mut t1 = tmax;
        for (axis, &o) in self.org.to_array().iter().enumerate() {
            let lo = f64::from(node.min[axis]);
            let hi = f64::from(node.max[axis]);
            let inv = self.inv_dir[axis];
            if !inv.is_finite() {
                // Parallel to the slab (or so nearly that 1/d overflows): inside or never.
                if o < lo || o > hi {
                    return None;
                }
                continue;
            }
            let ta = (lo - o) * inv;
            let tb = (hi - o) * inv;
            let (near, far) = if ta <= tb { (ta, tb) } else { (tb, ta) };
            t0 = t0.max(near - near.abs() * SLAB_PAD);
            t1 = t1.min(far + far.abs() * SLAB_PAD);
        }
        (t0 <= t1).then_some(t0)
    }
}

/// `a * b - c * d` with the exact sign (and exactly 0 only when the exact value is 0).
///
/// The plain expression is used when it is far enough from 0 for its rounding not to flip
/// the sign; otherwise Kahan's fma-based algorithm, accurate to 1.5 ulp, recomputes it. This
/// is the paper's fallback to higher precision for edge functions near 0: without it, a
/// triangle a few ulps wide as seen from a distant origin can report U = V = 0 from rounding
/// alone and a hit far from the triangle.
#[inline]
fn difference_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let ab = a * b;
    let cd = c * d;
    let r = ab - cd;
    if r.abs() > 4.0 * f64::EPSILON * (ab.abs() + cd.abs()) {
        return r;
    }
    let err = (-c).mul_add(d, cd);
    a.mul_add(b, -cd) + err
}
