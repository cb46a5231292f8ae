// sampling.wgsl: warps from the unit square to directions and points, each with its pdf.
// Every warp here has a chi-square test against its pdf (tests/gpu/chi2.rs). Pure.

fn square_to_disk_concentric(u: vec2<f32>) -> vec2<f32> {
    let o = 2.0 * u - 1.0;
    if o.x == 0.0 && o.y == 0.0 {
        return vec2<f32>(0.0);
    }
    var r: f32;
    var phi: f32;
    if abs(o.x) > abs(o.y) {
        r = o.x;
        phi = (PI / 4.0) * (o.y / o.x);
    } else {
        r = o.y;
        phi = (PI / 2.0) - (PI / 4.0) * (o.x / o.y);
    }
    return r * vec2<f32>(cos(phi), sin(phi));
}

// Cosine-weighted hemisphere around +z; pdf = cosθ / π.
fn square_to_cosine_hemisphere(u: vec2<f32>) -> vec3<f32> {
    let d = square_to_disk_concentric(u);
    let z = sqrt(max(0.0, 1.0 - dot(d, d)));
    return vec3<f32>(d, z);
}

fn cosine_hemisphere_pdf(w: vec3<f32>) -> f32 {
    return max(w.z, 0.0) * INV_PI;
}

// Uniform sphere; pdf = 1 / 4π.
fn square_to_uniform_sphere(u: vec2<f32>) -> vec3<f32> {
    let z = 1.0 - 2.0 * u.x;
    let r = sqrt(max(0.0, 1.0 - z * z));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

// Uniform barycentrics on a triangle (the square-root warp): returns (b1, b2).
fn square_to_triangle(u: vec2<f32>) -> vec2<f32> {
    let s = sqrt(u.x);
    return vec2<f32>(1.0 - s, u.y * s);
}

// The glTF spot falloff: ((cosθ − cos_outer) / (cos_inner − cos_outer))² clamped to [0, 1].
fn spot_falloff(cos_theta: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let t = clamp((cos_theta - cos_outer) / max(cos_inner - cos_outer, 1e-6), 0.0, 1.0);
    return t * t;
}

// ∫ falloff dω over the sphere = 2π [(1 − cos_inner) + (cos_inner − cos_outer) / 3].
fn spot_falloff_integral(cos_inner: f32, cos_outer: f32) -> f32 {
    return 2.0 * PI * ((1.0 - cos_inner) + (cos_inner - cos_outer) / 3.0);
}

// Directions around +z with density ∝ spot_falloff (exact importance sampling): the flat
// core is picked by its share of the integral, then cosθ is uniform in the core or follows
// the quadratic ramp (inverse CDF u^(1/3)) in the falloff ring.
fn square_to_spot_cone(u: vec3<f32>, cos_inner: f32, cos_outer: f32) -> vec3<f32> {
    let core = 1.0 - cos_inner;
    let ring = (cos_inner - cos_outer) / 3.0;
    var cos_theta: f32;
    if u.z * (core + ring) < core {
        cos_theta = 1.0 - u.x * core;
    } else {
        cos_theta = cos_outer + (cos_inner - cos_outer) * pow(max(u.x, 1e-30), 1.0 / 3.0);
    }
    let sin_theta = sqrt(max(0.0, 1.0 - cos_theta * cos_theta));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

fn spot_cone_pdf(w: vec3<f32>, cos_inner: f32, cos_outer: f32) -> f32 {
    return spot_falloff(w.z, cos_inner, cos_outer) / spot_falloff_integral(cos_inner, cos_outer);
}

// GGX (Trowbridge–Reitz), isotropic, in the local frame (z = normal), for a unit m. The
// denominator cos²θ·α² + sin²θ takes sin²θ from m.x² + m.y², not 1 − cos²θ: near the
// peak of a glossy lobe (α ≤ 0.01) 1 − cos²θ cancels to a few bits in f32, and the pdf of
// a sampled direction came out 0.1% different from the same pdf evaluated again.
fn ggx_d(m: vec3<f32>, alpha: f32) -> f32 {
    if m.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = m.z * m.z * a2 + (m.x * m.x + m.y * m.y);
    return a2 / (PI * t * t);
}

fn ggx_lambda(w: vec3<f32>, alpha: f32) -> f32 {
    let c2 = w.z * w.z;
    let s2 = w.x * w.x + w.y * w.y;
    if c2 <= 0.0 {
        return F32_MAX;
    }
    let t2 = s2 / c2;
    return 0.5 * (sqrt(1.0 + alpha * alpha * t2) - 1.0);
}

fn ggx_g1(w: vec3<f32>, alpha: f32) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(w, alpha));
}

// Height-correlated Smith masking-shadowing.
fn ggx_g2(wo: vec3<f32>, wi: vec3<f32>, alpha: f32) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

// Visible-normal sampling (Heitz, JCGT 2018) for wo in the upper hemisphere.
fn ggx_sample_visible_normal(wo: vec3<f32>, alpha: f32, u: vec2<f32>) -> vec3<f32> {
    let vh = normalize(vec3<f32>(alpha * wo.x, alpha * wo.y, wo.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if len2 > 0.0 {
        t1 = vec3<f32>(-vh.y, vh.x, 0.0) / sqrt(len2);
    }
    let t2 = cross(vh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(1e-6, nh.z)));
}

// Density of visible normals: G1(wo) max(0, wo·m) D(m) / wo.z.
fn ggx_visible_normal_pdf(wo: vec3<f32>, m: vec3<f32>, alpha: f32) -> f32 {
    if wo.z <= 0.0 {
        return 0.0;
    }
    return ggx_g1(wo, alpha) * max(0.0, dot(wo, m)) * ggx_d(m, alpha) / wo.z;
}
