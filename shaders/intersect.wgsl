// intersect.wgsl: watertight ray–triangle intersection (Woop, Benthin & Wald, JCGT 2013)
// and robust ray-origin offsets (Wächter & Binder, Ray Tracing Gems ch. 6); the wide-BVH
// slab test is scene.wgsl's intersect_children. Tested against the f64 reference in src/scene/bvh.rs. Pure: no bindings.

// Per-ray constants of the watertight test: the axis permutation and the shear.
// The permutation is applied with selects rather than dynamic vector indexing: on SIMD
// backends such as lavapipe a per-lane dynamic index spills the vector to memory.
struct RayShear {
    kz: u32,            // the dominant axis of the direction
    swap: bool,         // kx and ky swapped, to keep the winding when dir[kz] < 0
    s: vec3<f32>,       // Sx, Sy, Sz
}

// (v[kx], v[ky], v[kz]) with kx = kz + 1, ky = kx + 1 (mod 3), then kx and ky swapped.
fn permute_axes(v: vec3<f32>, kz: u32, swap: bool) -> vec3<f32> {
    let p = select(select(v.xyz, v.zxy, kz == 1u), v.yzx, kz == 0u);
    return select(p, vec3<f32>(p.y, p.x, p.z), swap);
}

fn ray_shear(dir: vec3<f32>) -> RayShear {
    let a = abs(dir);
    var kz = 0u;
    if a.y > a.x && a.y >= a.z {
        kz = 1u;
    } else if a.z > a.x && a.z > a.y {
        kz = 2u;
    }
    let d = permute_axes(dir, kz, false);
    let swap = d.z < 0.0;
    let ds = permute_axes(dir, kz, swap);
    return RayShear(kz, swap, vec3<f32>(ds.x / ds.z, ds.y / ds.z, 1.0 / ds.z));
}

// Returns (t, b1, b2) of a hit with t in (0, t_max), else t = -1. Double-sided.
fn intersect_triangle(org: vec3<f32>, sh: RayShear, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, t_max: f32) -> vec3<f32> {
    let a = permute_axes(v0 - org, sh.kz, sh.swap);
    let b = permute_axes(v1 - org, sh.kz, sh.swap);
    let c = permute_axes(v2 - org, sh.kz, sh.swap);
    let ax = a.x - sh.s.x * a.z;
    let ay = a.y - sh.s.y * a.z;
    let bx = b.x - sh.s.x * b.z;
    let by = b.y - sh.s.y * b.z;
    let cx = c.x - sh.s.x * c.z;
    let cy = c.y - sh.s.y * c.z;
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let det = u + v + w;
    if det == 0.0 {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let az = sh.s.z * a.z;
    let bz = sh.s.z * b.z;
    let cz = sh.s.z * c.z;
    let t_scaled = u * az + v * bz + w * cz;
    // Sign-corrected range test without a division: 0 < t_scaled/det < t_max.
    let sgn = select(1.0, -1.0, det < 0.0);
    let ts = t_scaled * sgn;
    let dets = det * sgn;
    if ts <= 0.0 || ts >= t_max * dets {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let inv_det = 1.0 / det;
    return vec3<f32>(t_scaled * inv_det, v * inv_det, w * inv_det);
}

// A triangle's ray-offset scales s (powers of two, per coordinate) from the word packed by
// src/scene/ray_offset.rs: the size of its vertices' coordinates, which bounds the rounding
// error of a point interpolated on it.
fn offset_scale_decode(bits: u32) -> vec3<f32> {
    return bitcast<vec3<f32>>(((vec3<u32>(bits) >> vec3<u32>(0u, 8u, 16u)) & vec3<u32>(0xffu)) << vec3<u32>(23u));
}

// Moves p off the surface along the geometric normal n (pointing to the side the new ray
// leaves from), so the ray cannot re-hit the surface it starts on: 16 ulps per coordinate
// (Wächter and Binder, Ray Tracing Gems ch. 6), or s/65536 where |p| < s/32, with s the
// scales of p's triangle, so that the offset follows the scene's scale (src/scene/ray_offset.rs
// is the CPU twin and says why).
fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>, scale: vec3<f32>) -> vec3<f32> {
    let of_i = vec3<i32>(16.0 * n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    let near_origin = abs(p) < scale * (1.0 / 32.0);
    return select(p_i, p + (scale * (1.0 / 65536.0)) * n, near_origin);
}

// A shadow ray between two surface points ends this share of its length short of the target
// (offset_ray_origin's point off the target surface), as pbrt's and Mitsuba's shadow
// epsilons do. The target's offset alone (16 ulps of its coordinates) is smaller than the
// error of the hit distance on the target's own surface for a long ray arriving steeply, and
// such rays found that surface in front of their end: in a convex box under a 1° spot, 4% of
// the connections to the lit patch came out occluded (tests/gpu/delta_cases.rs). 2⁻¹⁶ of the
// length is far above that error and scales with the scene.
const SHADOW_RAY_END: f32 = 1.0 - 1.0 / 65536.0;
