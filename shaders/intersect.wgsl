// intersect.wgsl: watertight ray–triangle intersection (Woop, Benthin & Wald, JCGT 2013),
// the ray–box slab test, and robust ray-origin offsets (Wächter & Binder, Ray Tracing Gems
// ch. 6). Tested against the f64 reference in src/scene/bvh.rs. Pure: no bindings.

// Per-ray constants of the watertight test: the axis permutation and the shear.
struct RayShear {
    k: vec3<u32>,       // kx, ky, kz (kz = the dominant axis of the direction)
    s: vec3<f32>,       // Sx, Sy, Sz
}

fn ray_shear(dir: vec3<f32>) -> RayShear {
    let a = abs(dir);
    var kz = 0u;
    if a.y > a.x && a.y >= a.z {
        kz = 1u;
    } else if a.z > a.x && a.z > a.y {
        kz = 2u;
    }
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    if dir[kz] < 0.0 {
        let t = kx;
        kx = ky;
        ky = t;
    }
    let dz = dir[kz];
    return RayShear(vec3<u32>(kx, ky, kz), vec3<f32>(dir[kx] / dz, dir[ky] / dz, 1.0 / dz));
}

// Returns (t, b1, b2) of a hit with t in (0, t_max), else t = -1. Double-sided.
fn intersect_triangle(org: vec3<f32>, sh: RayShear, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, t_max: f32) -> vec3<f32> {
    let a = v0 - org;
    let b = v1 - org;
    let c = v2 - org;
    let ax = a[sh.k.x] - sh.s.x * a[sh.k.z];
    let ay = a[sh.k.y] - sh.s.y * a[sh.k.z];
    let bx = b[sh.k.x] - sh.s.x * b[sh.k.z];
    let by = b[sh.k.y] - sh.s.y * b[sh.k.z];
    let cx = c[sh.k.x] - sh.s.x * c[sh.k.z];
    let cy = c[sh.k.y] - sh.s.y * c[sh.k.z];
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
    let az = sh.s.z * a[sh.k.z];
    let bz = sh.s.z * b[sh.k.z];
    let cz = sh.s.z * c[sh.k.z];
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

// Slab test; returns the entry distance, or F32_MAX when the box is missed within t_max.
fn intersect_aabb(org: vec3<f32>, inv_dir: vec3<f32>, bmin: vec3<f32>, bmax: vec3<f32>, t_max: f32) -> f32 {
    let t0 = (bmin - org) * inv_dir;
    let t1 = (bmax - org) * inv_dir;
    let tmin = min(t0, t1);
    let tmax = max(t0, t1);
    let enter = max(max(tmin.x, tmin.y), max(tmin.z, 0.0));
    // 1 + 2γ(3) widening keeps the test conservative in floating point (pbrt-v4 §6.8).
    let exit = min(min(tmax.x, tmax.y), min(tmax.z, t_max)) * 1.0000004;
    return select(F32_MAX, enter, enter <= exit);
}

// Moves p off the surface along the geometric normal n (pointing to the side the new ray
// leaves from) by a few ulps of p, so the ray cannot re-hit the surface it starts on.
fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let of_i = vec3<i32>(256.0 * n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    let near_origin = abs(p) < vec3<f32>(1.0 / 32.0);
    return select(p_i, p + (1.0 / 65536.0) * n, near_origin);
}
