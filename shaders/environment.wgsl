// environment.wgsl: the equirectangular environment map (DESIGN.md, "Real assets"): the
// radiance of a direction (the texel it falls in) and importance sampling with two 2D
// piecewise-constant distributions, each with its solid-angle pdf p(u,v) / (2π² sin θ):
//   plain (ENV_PLAIN), by luminance × sin θ: env_sample, env_pdf_w. Light subpaths emit with
//     it, and every emission pdf of the background is evaluated with it;
//   compensated (ENV_COMPENSATED, Karlík et al. 2019), by max(0, luminance − mean) × sin θ:
//     env_sample_compensated, env_compensated_pdf_w. Next-event estimation samples it, and
//     every pdf that means "next-event estimation picks this direction" is this one (0 on
//     the texels at or below the mean, which BSDF sampling covers). A constant map has no
//     compensated CDFs of its own: its header points both at the plain ones.
// lights.wgsl says where each is used. Needs bindings.wgsl. src/scene/environment.rs
// evaluates the same f32 CDFs the same way.
//
// Layout of `environment` (array<f32>, packed by src/gpu/environment_buffer.rs):
//   [0] width W (u32 bits; 0: no map, the 1-element dummy)   [1] height H (u32 bits)
//   [2] cos ρ, [3] sin ρ: the rotation about +Y, counter-clockwise seen from above
//   [4], [5], [6]: offsets (u32 bits) of the texels, the plain marginal CDF, the plain
//   conditional CDFs; [7], [8]: offsets of the compensated marginal and conditional CDFs
//   (equal to [5], [6] when the map falls back to the plain distribution)
//   texels: W·H × rgb radiance (texel × intensity), row 0 (the top, +Y) first
//   marginal CDF over rows: H + 1 values, 0 … 1; conditional CDFs: per row W + 1 values, 0 … 1
// Map direction of (u, v): φ = 2πu, θ = πv, d = (sin φ sin θ, cos θ, −cos φ sin θ).

// A distribution: the header index of its marginal CDF's offset (its conditional CDFs' is
// the next one).
const ENV_PLAIN: u32 = 5u;
const ENV_COMPENSATED: u32 = 7u;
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

// The density over [0,1]² of texel (col, row) in distribution `dist` (ENV_PLAIN or
// ENV_COMPENSATED).
fn env_texel_pdf(dist: u32, col: u32, row: u32) -> f32 {
    let width = env_u32(0u);
    let m = env_u32(dist) + row;
    let c = env_u32(dist + 1u) + row * (width + 1u) + col;
    return (env_f32(m + 1u) - env_f32(m)) * f32(env_u32(1u))
        * ((env_f32(c + 1u) - env_f32(c)) * f32(width));
}

// Radiance arriving from world direction w.
fn env_radiance(w: vec3<f32>) -> vec3<f32> {
    let t = env_texel_of(w);
    return env_texel_radiance(t.col, t.row);
}

// Solid-angle pdf with which env_sample_in(dist, ·) returns world direction w (0 at the poles).
fn env_pdf_w_in(dist: u32, w: vec3<f32>) -> f32 {
    let t = env_texel_of(w);
    if t.sin_theta < ENV_MIN_SIN_THETA {
        return 0.0;
    }
    return env_texel_pdf(dist, t.col, t.row) / (ENV_TWO_PI_SQ * t.sin_theta);
}

// The plain distribution's pdf of w: that of emitting from w.
fn env_pdf_w(w: vec3<f32>) -> f32 {
    return env_pdf_w_in(ENV_PLAIN, w);
}

// The compensated distribution's pdf of w: that of next-event estimation choosing w.
fn env_compensated_pdf_w(w: vec3<f32>) -> f32 {
    return env_pdf_w_in(ENV_COMPENSATED, w);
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
    pdf: f32,              // solid angle, in the distribution sampled; 0: no sample
    col: u32,              // the texel sampled
    row: u32,
    sin_theta: f32,        // of the sampled direction in the map
}

fn env_sample_in(dist: u32, u: vec2<f32>) -> EnvSample {
    let width = env_u32(0u);
    let height = env_u32(1u);
    let m = env_u32(dist);
    let row = env_search(m, height, u.x);
    let m0 = env_f32(m + row);
    let m1 = env_f32(m + row + 1u);
    let dv = clamp((u.x - m0) / (m1 - m0), 0.0, 1.0);
    let c = env_u32(dist + 1u) + row * (width + 1u);
    let col = env_search(c, width, u.y);
    let c0 = env_f32(c + col);
    let c1 = env_f32(c + col + 1u);
    let du = clamp((u.y - c0) / (c1 - c0), 0.0, 1.0);
    let phi = 2.0 * PI * (f32(col) + du) / f32(width);
    let theta = PI * (f32(row) + dv) / f32(height);
    let sin_theta = sin(theta);
    if !(sin_theta >= ENV_MIN_SIN_THETA) {
        return EnvSample(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0), 0.0, col, row, 0.0);
    }
    let d = vec3<f32>(sin(phi) * sin_theta, cos(theta), -cos(phi) * sin_theta);
    let cr = env_f32(2);
    let sr = env_f32(3);
    // Apply the rotation: R_y(ρ).
    let w = vec3<f32>(cr * d.x + sr * d.z, d.y, -sr * d.x + cr * d.z);
    let p = (m1 - m0) * f32(height) * ((c1 - c0) * f32(width));
    return EnvSample(w, env_texel_radiance(col, row), p / (ENV_TWO_PI_SQ * sin_theta), col, row, sin_theta);
}

// A direction from the plain distribution (light subpaths).
fn env_sample(u: vec2<f32>) -> EnvSample {
    return env_sample_in(ENV_PLAIN, u);
}

// A direction from the compensated distribution (next-event estimation).
fn env_sample_compensated(u: vec2<f32>) -> EnvSample {
    return env_sample_in(ENV_COMPENSATED, u);
}

// The solid-angle pdf of sample s's direction (s.pdf > 0) in distribution `dist`, from s's
// own texel rather than its direction, which f32 rounding can put in the neighbour on a
// texel's edge.
fn env_sample_pdf_in(dist: u32, s: EnvSample) -> f32 {
    return env_texel_pdf(dist, s.col, s.row) / (ENV_TWO_PI_SQ * s.sin_theta);
}
