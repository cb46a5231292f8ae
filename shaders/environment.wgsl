// environment.wgsl: the equirectangular environment map (DESIGN.md, "Real assets"): the
// radiance of a direction (the texel it falls in), importance sampling by luminance × sin θ
// with a 2D piecewise-constant distribution, and its solid-angle pdf p(u,v) / (2π² sin θ).
// Needs bindings.wgsl. src/scene/environment.rs evaluates the same f32 CDFs the same way.
//
// Layout of `environment` (array<f32>, packed by src/gpu/environment_buffer.rs):
//   [0] width W (u32 bits; 0: no map, the 1-element dummy)   [1] height H (u32 bits)
//   [2] cos ρ, [3] sin ρ: the rotation about +Y, counter-clockwise seen from above
//   [4], [5], [6]: offsets (u32 bits) of the texels, the marginal CDF, the conditional CDFs
//   texels: W·H × rgb radiance (texel × intensity), row 0 (the top, +Y) first
//   marginal CDF over rows: H + 1 values, 0 … 1; conditional CDFs: per row W + 1 values, 0 … 1
// Map direction of (u, v): φ = 2πu, θ = πv, d = (sin φ sin θ, cos θ, −cos φ sin θ).

const ENV_TWO_PI_SQ: f32 = 19.7392088021787;
const ENV_MIN_SIN_THETA: f32 = 1e-7;

fn env_u32(i: u32) -> u32 {
    return bitcast<u32>(env_f32(i));
}

fn env_present() -> bool {
    return env_u32(0u) != 0u;
}

// The texel a world direction falls in, and the direction's sin θ in the map.
struct EnvTexel {
    col: u32,
    row: u32,
    sin_theta: f32,
}

fn env_texel_of(w: vec3<f32>) -> EnvTexel {
    let c = env_f32(2);
    let s = env_f32(3);
    // Undo the rotation: R_y(−ρ).
    let d = vec3<f32>(c * w.x - s * w.z, w.y, s * w.x + c * w.z);
    let width = env_u32(0u);
    let height = env_u32(1u);
    var u = atan2(d.x, -d.z) * (0.5 * INV_PI);
    if u < 0.0 {
        u += 1.0;
    }
    let v = acos(clamp(d.y, -1.0, 1.0)) * INV_PI;
    let col = min(u32(u * f32(width)), width - 1u);
    let row = min(u32(v * f32(height)), height - 1u);
    return EnvTexel(col, row, sqrt(d.x * d.x + d.z * d.z));
}

fn env_texel_radiance(col: u32, row: u32) -> vec3<f32> {
    let i = env_u32(4u) + 3u * (row * env_u32(0u) + col);
    return vec3<f32>(env_f32(i), env_f32(i + 1u), env_f32(i + 2u));
}

// The density over [0,1]² of texel (col, row).
fn env_texel_pdf(col: u32, row: u32) -> f32 {
    let width = env_u32(0u);
    let m = env_u32(5u) + row;
    let c = env_u32(6u) + row * (width + 1u) + col;
    return (env_f32(m + 1u) - env_f32(m)) * f32(env_u32(1u))
        * ((env_f32(c + 1u) - env_f32(c)) * f32(width));
}

// Radiance arriving from world direction w.
fn env_radiance(w: vec3<f32>) -> vec3<f32> {
    let t = env_texel_of(w);
    return env_texel_radiance(t.col, t.row);
}

// Solid-angle pdf with which env_sample returns world direction w (0 at the poles).
fn env_pdf_w(w: vec3<f32>) -> f32 {
    let t = env_texel_of(w);
    if t.sin_theta < ENV_MIN_SIN_THETA {
        return 0.0;
    }
    return env_texel_pdf(t.col, t.row) / (ENV_TWO_PI_SQ * t.sin_theta);
}

// The last i < n with cdf[i] ≤ u, for the n + 1 values at `offset` (0 … 1, u < 1): the cell
// u falls in, never one of zero mass.
fn env_search(offset: u32, n: u32, u: f32) -> u32 {
    var lo = 0u;
    var hi = n;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if env_f32(offset + mid) <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

struct EnvSample {
    dir: vec3<f32>,        // world direction towards the environment
    radiance: vec3<f32>,
    pdf: f32,              // solid angle; 0: no sample
}

fn env_sample(u: vec2<f32>) -> EnvSample {
    let width = env_u32(0u);
    let height = env_u32(1u);
    let m = env_u32(5u);
    let row = env_search(m, height, u.x);
    let m0 = env_f32(m + row);
    let m1 = env_f32(m + row + 1u);
    let dv = clamp((u.x - m0) / (m1 - m0), 0.0, 1.0);
    let c = env_u32(6u) + row * (width + 1u);
    let col = env_search(c, width, u.y);
    let c0 = env_f32(c + col);
    let c1 = env_f32(c + col + 1u);
    let du = clamp((u.y - c0) / (c1 - c0), 0.0, 1.0);
    let phi = 2.0 * PI * (f32(col) + du) / f32(width);
    let theta = PI * (f32(row) + dv) / f32(height);
    let sin_theta = sin(theta);
    if !(sin_theta >= ENV_MIN_SIN_THETA) {
        return EnvSample(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0), 0.0);
    }
    let d = vec3<f32>(sin(phi) * sin_theta, cos(theta), -cos(phi) * sin_theta);
    let cr = env_f32(2);
    let sr = env_f32(3);
    // Apply the rotation: R_y(ρ).
    let w = vec3<f32>(cr * d.x + sr * d.z, d.y, -sr * d.x + cr * d.z);
    let p = (m1 - m0) * f32(height) * ((c1 - c0) * f32(width));
    return EnvSample(w, env_texel_radiance(col, row), p / (ENV_TWO_PI_SQ * sin_theta));
}
