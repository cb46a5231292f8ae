//! The recursive BPT MIS weights of shaders/mis.wgsl (Georgiev 2012, SmallVCM without merging)
//! against a Rust f64 re-walk (pbrt style: every technique's full path pdf p_{s,t} from the
//! forward and reverse area pdfs of every vertex).
//!
//! Random paths of k = 1..6 segments, z_0 on the light … z_k at the pinhole, with Lambert and
//! perfect-mirror vertices, under an area light, a point light (delta position) and the
//! constant background (z_0 at infinity). On the GPU one kernel replays, for every technique
//! (s, t) with s + t = k + 1, exactly the calls the passes make (trace_light_subpaths,
//! trace_eye_subpaths, connect_eye_vertices, splat_light_vertices, with lights.wgsl's pdfs) and
//! writes its weight under the balance and the power heuristic. The tests prove that
//! - the same techniques are available on both sides (a connection at a mirror, s = 0 on a
//!   point light, t = 1 from a light at infinity or a delta light are not);
//! - each GPU weight equals the re-walk's f(n·p_{s,t}) / Σ_available f(n·p_i) (n = N_L for
//!   t = 1, else 1) within 1e-4, and the available weights of every path sum to 1 within 1e-4;
//! - the comparison is not vacuous: many weights lie well inside (0, 1), and perturbing a
//!   single vertex pdf of the re-walk by 25% moves the weights far beyond the tolerance.

use crate::harness::{TestRng, run_pure, wgsl_material};
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Area of the area light, the pick probability of every light, the background's disk
/// radius, the image-plane distance in pixels and the light subpaths per iteration.
const AREA_A: f64 = 0.5;
const PICK: f64 = 0.5;
const BG_R: f64 = 2.0;
const CAM_D: f64 = 32.0;
const N_LIGHT: f64 = 1024.0;
const PATHS: usize = 360;
/// vec4 records per path: header, camera axis, 7 vertices (w: mirror), 7 normals.
const BLOCK: usize = 16;
const TOL: f64 = 1e-4;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Light {
    Area,
    Point,
    Background,
}

impl Light {
    /// The WGSL LIGHT_* kind.
    fn kind(self) -> u32 {
        match self {
            Light::Area => 0,
            Light::Point => 1,
            Light::Background => 4,
        }
    }
}

#[derive(Debug)]
struct Path {
    light: Light,
    k: usize,
    /// z_0 … z_k; for the background z_0 is the unit direction from z_1 towards it.
    z: Vec<DVec3>,
    /// Geometric (= shading) normals; zero for the point light and the camera.
    n: Vec<DVec3>,
    mirror: Vec<bool>,
    /// The camera's forward axis.
    axis: DVec3,
}

fn unit_vector(rng: &mut TestRng) -> DVec3 {
    let z = 1.0 - 2.0 * rng.unit() as f64;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * rng.unit() as f64;
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A random unit vector at cosine ≥ min_cos to `n`: bounds every cosine of the path away from
/// 0, so that no pdf ratio is badly conditioned in f32.
fn unit_around(rng: &mut TestRng, n: DVec3, min_cos: f64) -> DVec3 {
    loop {
        let v = unit_vector(rng);
        if v.dot(n) >= min_cos {
            return v;
        }
    }
}

fn random_point(rng: &mut TestRng) -> DVec3 {
    DVec3::new(rng.unit() as f64, rng.unit() as f64, rng.unit() as f64) * 2.0 - 1.0
}

fn random_path(rng: &mut TestRng, k: usize, light: Light) -> Path {
    let mut z = Vec::new();
    let mut n = Vec::new();
    let mut mirror = vec![false; k + 1];
    let step = |rng: &mut TestRng| 0.5 + 1.5 * rng.unit() as f64;
    match light {
        Light::Area => {
            let n0 = unit_vector(rng);
            let p0 = random_point(rng);
            let d = unit_around(rng, n0, 0.2);
            z.extend([p0, p0 + d * step(rng)]);
            n.push(n0);
        }
        Light::Point => {
            let p0 = random_point(rng);
            z.extend([p0, p0 + unit_vector(rng) * step(rng)]);
            n.push(DVec3::ZERO);
        }
        Light::Background => {
            z.extend([unit_vector(rng), random_point(rng)]);
            n.push(DVec3::ZERO);
        }
    }
    for i in 1..k {
        let u_prev = if i == 1 && light == Light::Background {
            z[0]
        } else {
            (z[i - 1] - z[i]).normalize()
        };
        let ni = unit_around(rng, u_prev, 0.3);
        let d = unit_around(rng, ni, 0.2);
        z.push(z[i] + d * step(rng));
        n.push(ni);
        mirror[i] = rng.unit() < 0.3;
    }
    n.push(DVec3::ZERO);
    let to_prev = if k == 1 && light == Light::Background {
        z[0]
    } else {
        (z[k - 1] - z[k]).normalize()
    };
    let axis = unit_around(rng, to_prev, 0.35);
    Path {
        light,
        k,
        z,
        n,
        mirror,
        axis,
    }
}

impl Path {
    /// Unit direction from z_i towards z_j (towards the background for j = 0 at infinity).
    fn toward(&self, i: usize, j: usize) -> DVec3 {
        if j == 0 && self.light == Light::Background {
            return self.z[0];
        }
        (self.z[j] - self.z[i]).normalize()
    }

    fn cos_at(&self, i: usize, j: usize) -> f64 {
        self.n[i].dot(self.toward(i, j)).abs()
    }

    fn dist2(&self, i: usize, j: usize) -> f64 {
        (self.z[j] - self.z[i]).length_squared()
    }

    /// Solid-angle pdf with which surface vertex i scatters towards z_j: cos/π for Lambert
    /// (every direction of these paths lies on the normal's side), 1 for the mirror's delta,
    /// which cancels between the techniques that share it.
    fn bsdf_pdf(&self, i: usize, j: usize) -> f64 {
        if self.mirror[i] {
            return 1.0;
        }
        let c = self.n[i].dot(self.toward(i, j));
        assert!(c > 0.0);
        c / PI
    }

    fn camera_pdf_w(&self) -> f64 {
        let c = self.axis.dot(self.toward(self.k, self.k - 1));
        CAM_D * CAM_D / (c * c * c)
    }

    /// (fwd, rev): fwd[i] the pdf of z_i as sampled from the light side, rev[i] as sampled
    /// from the eye side, for i < k (area measure; z_0 at infinity in solid angle). The camera
    /// vertex z_k is common to every technique.
    fn pdfs(&self) -> (Vec<f64>, Vec<f64>) {
        let k = self.k;
        let mut fwd = vec![0.0; k];
        let mut rev = vec![0.0; k];
        fwd[0] = match self.light {
            Light::Area => PICK / AREA_A,
            Light::Point => PICK,
            Light::Background => PICK / (4.0 * PI),
        };
        if k >= 2 {
            let c1 = self.cos_at(1, 0);
            fwd[1] = match self.light {
                Light::Area => self.n[0].dot(self.toward(0, 1)) / PI * c1 / self.dist2(0, 1),
                Light::Point => c1 / (4.0 * PI * self.dist2(0, 1)),
                Light::Background => c1 / (PI * BG_R * BG_R),
            };
        }
        for (i, f) in fwd.iter_mut().enumerate().take(k).skip(2) {
            *f = self.bsdf_pdf(i - 1, i) * self.cos_at(i, i - 1) / self.dist2(i - 1, i);
        }
        // The eye side: camera to z_{k-1}, then BSDF sampling down to z_0.
        for i in (0..k).rev() {
            let pdf_w = if i == k - 1 {
                self.camera_pdf_w()
            } else {
                self.bsdf_pdf(i + 1, i)
            };
            rev[i] = match (i, self.light) {
                (0, Light::Point) => 0.0,
                (0, Light::Background) => pdf_w,
                _ => pdf_w * self.cos_at(i, i + 1) / self.dist2(i, i + 1),
            };
        }
        (fwd, rev)
    }

    /// Whether technique s (t = k + 1 − s) can sample this path.
    fn available(&self, s: usize) -> bool {
        let k = self.k;
        if s == 0 {
            self.light != Light::Point
        } else if s == k {
            if s == 1 {
                self.light == Light::Area
            } else {
                !self.mirror[k - 1]
            }
        } else {
            !self.mirror[s] && (s == 1 || !self.mirror[s - 1])
        }
    }
}

/// The re-walk's weights for s = 0..=k (None where unavailable) from the vertex pdfs.
fn rewalk_weights(p: &Path, fwd: &[f64], rev: &[f64], power: bool) -> Vec<Option<f64>> {
    let k = p.k;
    let f = |x: f64| if power { x * x } else { x };
    let techniques: Vec<Option<f64>> = (0..=k)
        .map(|s| {
            p.available(s).then(|| {
                let pdf: f64 = fwd[..s].iter().chain(&rev[s..]).product();
                f(pdf * if s == k { N_LIGHT } else { 1.0 })
            })
        })
        .collect();
    let sum: f64 = techniques.iter().flatten().sum();
    techniques.iter().map(|t| t.map(|x| x / sum)).collect()
}

fn kernel() -> String {
    let lambert = wgsl_material(0, [0.8, 0.8, 0.8], 1.0, 1.5, 0.0);
    let consts = format!(
        "const MT_AREA: f32 = {AREA_A:?};\nconst MT_PICK: f32 = {PICK:?};\n\
         const MT_BG_R: f32 = {BG_R:?};\nconst MT_CAM_D: f32 = {CAM_D:?};\n\
         const MT_N_LIGHT: f32 = {N_LIGHT:?};\nconst MT_BLOCK: u32 = {BLOCK}u;\n\
         fn mt_lambert() -> Material {{ return {lambert}; }}\n"
    );
    consts + KERNEL
}

/// Reads path b's records from t_in and replays the passes' MIS calls for technique s.
const KERNEL: &str = r#"
fn mt_z(b: u32, i: u32) -> vec3<f32> { return t_in[b + 2u + i].xyz; }
fn mt_n(b: u32, i: u32) -> vec3<f32> { return t_in[b + 9u + i].xyz; }
fn mt_mirror(b: u32, i: u32) -> bool { return t_in[b + 2u + i].w > 0.5; }
fn mt_light(b: u32) -> u32 { return u32(t_in[b].y); }
fn mt_toward(b: u32, i: u32, j: u32) -> vec3<f32> {
    if j == 0u && mt_light(b) == LIGHT_BACKGROUND { return mt_z(b, 0u); }
    return normalize(mt_z(b, j) - mt_z(b, i));
}
fn mt_dist(b: u32, i: u32, j: u32) -> f32 { return length(mt_z(b, j) - mt_z(b, i)); }
fn mt_disk() -> f32 { return 1.0 / (PI * MT_BG_R * MT_BG_R); }

// bsdf_pdf at vertex i in the shading frame on wo's side, as vertex_bsdf sets it up.
fn mt_pdf(b: u32, i: u32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let ng = mt_n(b, i);
    let front = dot(wo, ng) > 0.0;
    let frame = frame_from_normal(select(-1.0, 1.0, front) * ng);
    return bsdf_pdf(mt_lambert(), to_local(frame, wo), to_local(frame, wi), front);
}

// A scattering at vertex i from wo to wi, as both trace passes do (the mirror's sample pdf is 0).
fn mt_scatter(st: MisState, b: u32, i: u32, wo: vec3<f32>, wi: vec3<f32>, h: u32) -> MisState {
    let ng = mt_n(b, i);
    let side = select(-1.0, 1.0, dot(wo, ng) > 0.0);
    let cos_out = abs(dot(wi, ng) * side);
    if mt_mirror(b, i) { return mis_after_scatter(st, 0.0, 0.0, cos_out, h); }
    return mis_after_scatter(st, mt_pdf(b, i, wo, wi), mt_pdf(b, i, wi, wo), cos_out, h);
}

fn mt_camera_pdf_w(b: u32, d: vec3<f32>) -> f32 {
    let c = dot(d, normalize(t_in[b + 1u].xyz));
    return MT_CAM_D * MT_CAM_D / (c * c * c);
}

// trace_light_subpaths' state at light vertex z_last (last ≥ 1), via sample_emission.
fn mt_light_walk(b: u32, last: u32, h: u32) -> MisState {
    let kind = mt_light(b);
    var st: MisState;
    if kind == LIGHT_AREA {
        let c = dot(mt_toward(b, 0u, 1u), mt_n(b, 0u));
        let direct = MT_PICK / MT_AREA;
        st = mis_light_start(direct, direct * abs(c) * INV_PI, c, false, h);
    } else if kind == LIGHT_POINT {
        st = mis_light_start(MT_PICK, MT_PICK * INV_4PI, 1.0, true, h);
    } else {
        st = mis_light_start(MT_PICK * INV_4PI, MT_PICK * INV_4PI * mt_disk(), 1.0, false, h);
    }
    for (var i = 1u; i <= last; i += 1u) {
        let wo = mt_toward(b, i, i - 1u);
        st = mis_after_segment(st, mt_dist(b, i - 1u, i), abs(dot(wo, mt_n(b, i))),
            i == 1u && kind == LIGHT_BACKGROUND, h);
        if i < last { st = mt_scatter(st, b, i, wo, mt_toward(b, i, i + 1u), h); }
    }
    return st;
}

// trace_eye_subpaths' state at eye vertex z_last (last < k).
fn mt_eye_walk(b: u32, k: u32, last: u32, h: u32) -> MisState {
    var st = mis_camera_start(mt_camera_pdf_w(b, mt_toward(b, k, k - 1u)), MT_N_LIGHT, h);
    var j = k - 1u;
    loop {
        let wo = mt_toward(b, j, j + 1u);
        st = mis_after_segment(st, mt_dist(b, j + 1u, j), abs(dot(wo, mt_n(b, j))), false, h);
        if j == last { break; }
        st = mt_scatter(st, b, j, wo, mt_toward(b, j, j - 1u), h);
        j -= 1u;
    }
    return st;
}

// The weight of technique s (t = k + 1 − s), or −1 where it cannot sample the path.
fn mt_technique(b: u32, k: u32, s: u32, h: u32) -> f32 {
    let kind = mt_light(b);
    if s == k {
        // t = 1 (splat_light_vertices): light vertex z_{k−1} to the camera.
        let v = k - 1u;
        let to_cam = mt_toward(b, v, k);
        let d = mt_dist(b, v, k);
        let camera_pdf_a = mt_camera_pdf_w(b, -to_cam) * abs(dot(to_cam, mt_n(b, v))) / (d * d);
        if v == 0u {
            if kind != LIGHT_AREA { return -1.0; }
            let lv = MisState(mis(1.0 / (MT_PICK / MT_AREA), h), 0.0);
            return mis_weight_camera_connection(lv, camera_pdf_a, MT_N_LIGHT, 0.0, h);
        }
        if mt_mirror(b, v) { return -1.0; }
        return mis_weight_camera_connection(mt_light_walk(b, v, h), camera_pdf_a, MT_N_LIGHT,
            mt_pdf(b, v, to_cam, mt_toward(b, v, v - 1u)), h);
    }
    if s == 0u {
        // emitter_hit
        if kind == LIGHT_POINT { return -1.0; }
        if kind == LIGHT_BACKGROUND {
            if k == 1u { return 1.0; }
            let eye = mt_scatter(mt_eye_walk(b, k, 1u, h), b, 1u, mt_toward(b, 1u, 2u), mt_z(b, 0u), h);
            return mis_weight_emitter_hit(eye, MT_PICK * INV_4PI, MT_PICK * INV_4PI * mt_disk(), true, h);
        }
        let direct = MT_PICK / MT_AREA;
        let cos_l = dot(mt_toward(b, 0u, 1u), mt_n(b, 0u));
        return mis_weight_emitter_hit(mt_eye_walk(b, k, 0u, h), direct, direct * abs(cos_l) * INV_PI, true, h);
    }
    if mt_mirror(b, s) { return -1.0; }
    let eye = mt_eye_walk(b, k, s, h);
    let e_wo = mt_toward(b, s, s + 1u);
    let e_side = select(-1.0, 1.0, dot(e_wo, mt_n(b, s)) > 0.0);
    if s == 1u {
        // next_event_estimate with sample_light's pdfs.
        let wi = mt_toward(b, 1u, 0u);
        let cos_g = dot(wi, mt_n(b, 1u)) * e_side;
        var bsdf_pdf_w = mt_pdf(b, 1u, e_wo, wi);
        var light_pdf_w = MT_PICK * INV_4PI;
        var ratio = mt_disk();
        if kind == LIGHT_AREA {
            let d = mt_dist(b, 0u, 1u);
            let cos_l = -dot(wi, mt_n(b, 0u));
            light_pdf_w = MT_PICK * d * d / (MT_AREA * abs(cos_l));
            ratio = abs(cos_l) * INV_PI / (d * d);
        } else if kind == LIGHT_POINT {
            let d = mt_dist(b, 0u, 1u);
            bsdf_pdf_w = 0.0;
            light_pdf_w = MT_PICK;
            ratio = INV_4PI / (d * d);
        }
        return mis_weight_light_sample(eye, bsdf_pdf_w, light_pdf_w, ratio * cos_g,
            mt_pdf(b, 1u, wi, e_wo), true, h);
    }
    // connect_vertices: eye vertex z_s to light vertex z_{s−1}.
    let v = s - 1u;
    if mt_mirror(b, v) { return -1.0; }
    let light = mt_light_walk(b, v, h);
    let l_wo = mt_toward(b, v, v - 1u);
    let l_side = select(-1.0, 1.0, dot(l_wo, mt_n(b, v)) > 0.0);
    let d = mt_z(b, v) - mt_z(b, s);
    let dist2 = dot(d, d);
    let dir = d / sqrt(dist2);
    let cos_e = dot(dir, mt_n(b, s)) * e_side;
    let cos_l = -dot(dir, mt_n(b, v)) * l_side;
    let eye_pdf_a = mt_pdf(b, s, e_wo, dir) * cos_l / dist2;
    let light_pdf_a = mt_pdf(b, v, l_wo, -dir) * cos_e / dist2;
    return mis_weight_connection(eye, light, eye_pdf_a, mt_pdf(b, s, dir, e_wo), light_pdf_a,
        mt_pdf(b, v, -dir, l_wo), h);
}

fn test_kernel(i: u32, x: vec4<f32>) {
    let b = (i / MT_BLOCK) * MT_BLOCK;
    let s = i % MT_BLOCK;
    let k = u32(t_in[b].x);
    if s > k {
        t_write(i, 0u, vec4<f32>(-2.0));
        return;
    }
    t_write(i, 0u, vec4<f32>(mt_technique(b, k, s, MIS_BALANCE), mt_technique(b, k, s, MIS_POWER), 0.0, 0.0));
}
"#;

fn encode(p: &Path) -> Vec<[f32; 4]> {
    let v = |d: DVec3, w: f32| [d.x as f32, d.y as f32, d.z as f32, w];
    let mut r = vec![[0.0f32; 4]; BLOCK];
    r[0] = [p.k as f32, p.light.kind() as f32, 0.0, 0.0];
    r[1] = v(p.axis, 0.0);
    for i in 0..=p.k {
        r[2 + i] = v(p.z[i], if p.mirror[i] { 1.0 } else { 0.0 });
        r[9 + i] = v(p.n[i], 0.0);
    }
    r
}

/// Per path, the GPU's (balance, power) weight of each s = 0..=k (None where it reported
/// the technique unavailable).
type PathWeights = Vec<Option<(f64, f64)>>;

/// The random paths and their GPU weights. One dispatch for all tests.
fn gpu_weights() -> &'static (Vec<Path>, Vec<PathWeights>) {
    static CELL: OnceLock<(Vec<Path>, Vec<PathWeights>)> = OnceLock::new();
    CELL.get_or_init(|| {
        let mut rng = TestRng(0x6d15_2012);
        let lights = [Light::Area, Light::Point, Light::Background];
        let paths: Vec<Path> = (0..PATHS)
            .map(|i| random_path(&mut rng, 1 + i % 6, lights[(i / 6) % 3]))
            .collect();
        let inputs: Vec<[f32; 4]> = paths.iter().flat_map(encode).collect();
        let out = run_pure(&kernel(), &inputs, 1);
        let weights = paths
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (0..=p.k)
                    .map(|s| {
                        let o = out[i * BLOCK + s];
                        assert!(
                            o[0].is_finite() && o[1].is_finite(),
                            "path {i} s={s}: {o:?}"
                        );
                        (o[0] >= 0.0).then_some((o[0] as f64, o[1] as f64))
                    })
                    .collect()
            })
            .collect();
        (paths, weights)
    })
}

#[test]
fn recursive_weights_match_rewalk_and_sum_to_one() {
    let (paths, gpu) = gpu_weights();
    let mut compared = 0;
    // Weights compared per (light, class): s = 0, s = 1 with t ≥ 2, s ≥ 2 with t ≥ 2, t = 1;
    // and those on paths through a mirror.
    let mut classes = [[0usize; 4]; 3];
    let mut through_mirror = 0;
    for (i, (p, g)) in paths.iter().zip(gpu).enumerate() {
        let (fwd, rev) = p.pdfs();
        let reference = [false, true].map(|power| rewalk_weights(p, &fwd, &rev, power));
        for s in 0..=p.k {
            let t = p.k + 1 - s;
            let ctx = || {
                format!(
                    "path {i} ({:?}, k={}, mirrors {:?}) technique s={s} t={t}\nfwd {fwd:?}\nrev {rev:?}\n{p:?}",
                    p.light, p.k, p.mirror
                )
            };
            assert_eq!(g[s].is_some(), p.available(s), "availability of {}", ctx());
            let Some((gb, gp)) = g[s] else { continue };
            for (h, w) in [("balance", gb), ("power", gp)] {
                let r = reference[(h == "power") as usize][s].unwrap();
                assert!(
                    (w - r).abs() <= TOL,
                    "{h} weight {w} (GPU) vs {r} (re-walk): {}",
                    ctx()
                );
            }
            compared += 1;
            let class = if t == 1 { 3 } else { s.min(2) };
            classes[p.light as usize][class] += 1;
            through_mirror += p.mirror.iter().any(|&m| m) as usize;
        }
        if g.iter().any(|w| w.is_some()) {
            for (h, pick) in [("balance", 0), ("power", 1)] {
                let sum: f64 = g.iter().flatten().map(|&(b, pw)| [b, pw][pick]).sum();
                assert!(
                    (sum - 1.0).abs() <= TOL,
                    "path {i}: {h} weights sum to {sum}: {g:?}"
                );
            }
        }
    }
    // Every kind of technique took part under every light that has it.
    assert!(compared > 800, "only {compared} weights compared");
    assert!(
        through_mirror > 200,
        "only {through_mirror} weights on mirror paths"
    );
    for (light, counts) in classes.iter().enumerate() {
        for (class, &n) in counts.iter().enumerate() {
            let exists = !(light == Light::Point as usize && class == 0);
            assert!(
                !exists || n >= 10,
                "light {light} class {class}: {n} weights"
            );
        }
    }
}

#[test]
fn weights_are_nontrivial_and_comparison_is_sensitive() {
    let (paths, gpu) = gpu_weights();
    let all: Vec<f64> = gpu
        .iter()
        .flatten()
        .flatten()
        .flat_map(|&(b, p)| [b, p])
        .collect();
    let inner = all.iter().filter(|&&w| w > 0.01 && w < 0.99).count();
    assert!(
        inner * 3 > all.len(),
        "only {inner} of {} weights lie in (0.01, 0.99)",
        all.len()
    );

    // A 25% error in any single vertex pdf of the re-walk must show against the GPU weights:
    // count the paths with several techniques where it moves some weight by > 10 × TOL.
    let (mut multi, mut caught) = (0, 0);
    for (p, g) in paths.iter().zip(gpu) {
        if g.iter().flatten().count() < 2 {
            continue;
        }
        multi += 1;
        let (fwd, rev) = p.pdfs();
        // Some pdfs are shared by all available techniques and change nothing; it suffices
        // that the most telling one shows.
        let mut best: f64 = 0.0;
        for i in 0..2 * p.k {
            let (mut f2, mut r2) = (fwd.clone(), rev.clone());
            let x = if i < p.k {
                &mut f2[i]
            } else {
                &mut r2[i - p.k]
            };
            *x *= 1.25;
            for (power, pick) in [(false, 0), (true, 1)] {
                let w = rewalk_weights(p, &f2, &r2, power);
                for s in 0..=p.k {
                    if let (Some(a), Some((b, pw))) = (w[s], g[s]) {
                        best = best.max((a - [b, pw][pick]).abs());
                    }
                }
            }
        }
        if best > 10.0 * TOL {
            caught += 1;
        }
    }
    assert!(
        caught * 10 >= multi * 9,
        "a 25% pdf error shows in only {caught} of {multi} multi-technique paths"
    );
}
