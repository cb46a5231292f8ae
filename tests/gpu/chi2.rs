//! Chi-square tests: directions drawn by each sampling routine on the GPU are histogrammed
//! over (cosθ, φ) bins and compared with its pdf integrated over the same bins (as Mitsuba's
//! chi2 tests do). A cell for "no sample" checks that the pdf integrates to the valid mass.

use crate::harness::{
    TestRng, run_pure, run_with_scene, scene_renderer, wgsl_coloured_plastic, wgsl_material,
    wgsl_metallic_material, wgsl_rough_dielectric, wgsl_transmissive_metallic,
};
use crate::scenes;
use bidir::scene::BsdfKind;
use bidir::scene::bvh::intersect_triangle_watertight;
use glam::{DVec3, Vec3};
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::PI;

const SAMPLES: usize = 200_000;
const SUB: usize = 16;

struct Grid {
    n_theta: usize,
    n_phi: usize,
}

impl Grid {
    fn bin(&self, d: DVec3) -> usize {
        let c = d.z.clamp(-1.0, 1.0);
        let t = (((c + 1.0) * 0.5 * self.n_theta as f64) as usize).min(self.n_theta - 1);
        let mut phi = d.y.atan2(d.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let p = ((phi / (2.0 * PI) * self.n_phi as f64) as usize).min(self.n_phi - 1);
        t * self.n_phi + p
    }

    /// Sub-cell midpoint directions of every bin, bin by bin, and the solid angle of one.
    fn sub_directions(&self) -> (Vec<DVec3>, f64) {
        let (nt, np) = ((self.n_theta * SUB) as f64, (self.n_phi * SUB) as f64);
        let mut dirs = Vec::new();
        for t in 0..self.n_theta {
            for p in 0..self.n_phi {
                for i in 0..SUB {
                    for j in 0..SUB {
                        let c = -1.0 + 2.0 * ((t * SUB + i) as f64 + 0.5) / nt;
                        let phi = 2.0 * PI * ((p * SUB + j) as f64 + 0.5) / np;
                        let s = (1.0 - c * c).max(0.0).sqrt();
                        dirs.push(DVec3::new(s * phi.cos(), s * phi.sin(), c));
                    }
                }
            }
        }
        (dirs, (2.0 / nt) * (2.0 * PI / np))
    }
}

/// Pearson's test with cells of expected count < 5 pooled; returns the p-value.
pub fn chi2_p_value(name: &str, observed: &[f64], expected: &[f64]) -> f64 {
    let n: f64 = observed.iter().sum();
    let mut cells: Vec<(f64, f64)> = observed
        .iter()
        .copied()
        .zip(expected.iter().copied())
        .collect();
    cells.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap());
    let (mut pooled_o, mut pooled_e) = (0.0, 0.0);
    let mut stat = 0.0;
    let mut dof = 0usize;
    for (o, e) in cells {
        if e < 5.0 {
            pooled_o += o;
            pooled_e += e;
            continue;
        }
        stat += (o - e) * (o - e) / e;
        dof += 1;
    }
    if pooled_e >= 5.0 {
        stat += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
        dof += 1;
    } else {
        // Midpoint integration misses slivers of a bin that the support only grazes (the
        // edges of an area light); allow those a 1e-4 share of the samples.
        assert!(
            pooled_o <= 5.0 + 10.0 * pooled_e + 1e-4 * n,
            "{name}: {pooled_o} samples fell where the pdf expects {pooled_e:.2}"
        );
    }
    assert!(dof >= 2, "{name}: too few cells for a chi-square test");
    let p = 1.0 - ChiSquared::new((dof - 1) as f64).unwrap().cdf(stat);
    eprintln!("{name}: chi2 = {stat:.1}, dof = {}, p = {p:.4}", dof - 1);
    p
}

/// Runs the test for a sampler whose pdf is known per direction. `samples` are the valid
/// sampled directions; `n` is the number of draws.
fn check(name: &str, grid: &Grid, n: usize, samples: &[DVec3], pdf_at_sub: &[f64], d_omega: f64) {
    let bins = grid.n_theta * grid.n_phi;
    let mut observed = vec![0.0; bins + 1];
    for d in samples {
        observed[grid.bin(*d)] += 1.0;
    }
    observed[bins] = (n - samples.len()) as f64;
    let mut expected = vec![0.0; bins + 1];
    for (b, chunk) in pdf_at_sub.chunks(SUB * SUB).enumerate() {
        expected[b] = n as f64 * d_omega * chunk.iter().sum::<f64>();
    }
    let total: f64 = expected[..bins].iter().sum();
    expected[bins] = (n as f64 - total).max(0.0);
    let p = chi2_p_value(name, &observed, &expected);
    assert!(
        p > 1e-3,
        "{name}: the samples do not follow the pdf (p = {p:.2e})"
    );
}

/// `body` defines `chi_sample(u) -> vec4` (direction, w = pdf or 0 when no sample) and
/// `chi_pdf(d) -> f32`, both with pure modules only.
fn chi2_pure(name: &str, body: &str, grid: Grid) {
    let kernel = format!(
        "{body}\nfn test_kernel(i: u32, x: vec4<f32>) {{
            if x.w < 0.5 {{ t_write(i, 0u, chi_sample(x.xyz)); }}
            else {{ t_write(i, 0u, vec4<f32>(chi_pdf(x.xyz), 0.0, 0.0, 0.0)); }}
        }}"
    );
    let mut rng = TestRng(0x5eed ^ name.len() as u64);
    let (dirs, d_omega) = grid.sub_directions();
    let mut inputs: Vec<[f32; 4]> = (0..SAMPLES)
        .map(|_| {
            let u = rng.unit4();
            [u[0], u[1], u[2], 0.0]
        })
        .collect();
    inputs.extend(
        dirs.iter()
            .map(|d| [d.x as f32, d.y as f32, d.z as f32, 1.0]),
    );
    let out = run_pure(&kernel, &inputs, 1);
    let samples: Vec<DVec3> = out[..SAMPLES]
        .iter()
        .filter(|o| o[3] > 0.0)
        .map(|o| DVec3::new(o[0] as f64, o[1] as f64, o[2] as f64))
        .collect();
    let pdf: Vec<f64> = out[SAMPLES..].iter().map(|o| o[0] as f64).collect();
    check(name, &grid, SAMPLES, &samples, &pdf, d_omega);
}

fn bsdf_body(material: &str, wo: Vec3) -> String {
    bsdf_body_on(material, wo, true)
}

/// As [`bsdf_body`], on the geometric front (`front`) or back of the surface.
fn bsdf_body_on(material: &str, wo: Vec3, front: bool) -> String {
    let wo = wo.normalize();
    format!(
        "const CHI_WO = vec3<f32>({:?}, {:?}, {:?});
        fn chi_sample(u: vec3<f32>) -> vec4<f32> {{
            let s = bsdf_sample({material}, CHI_WO, {front}, u, MODE_RADIANCE);
            if !s.valid || s.pdf == 0.0 {{ return vec4<f32>(0.0); }}
            return vec4<f32>(s.wi, s.pdf);
        }}
        fn chi_pdf(d: vec3<f32>) -> f32 {{ return bsdf_pdf({material}, CHI_WO, d, {front}); }}",
        wo.x, wo.y, wo.z
    )
}

fn default_grid() -> Grid {
    Grid {
        n_theta: 10,
        n_phi: 20,
    }
}

#[test]
fn chi2_lambert() {
    let m = wgsl_material(0, [0.8, 0.5, 0.3], 1.0, 1.5, 0.0);
    chi2_pure(
        "lambert",
        &bsdf_body(&m, Vec3::new(0.3, 0.4, 0.8)),
        default_grid(),
    );
}

#[test]
fn chi2_ggx_conductor_at_several_roughnesses() {
    for (alpha, theta_deg) in [(0.2f32, 30.0f32), (0.5, 75.0), (1.0, 45.0), (0.3, 85.0)] {
        let t = theta_deg.to_radians();
        let m = wgsl_material(2, [0.9, 0.8, 0.7], alpha, 1.5, 0.0);
        let name = format!("ggx alpha {alpha} at {theta_deg} deg");
        chi2_pure(
            &name,
            &bsdf_body(&m, Vec3::new(t.sin(), 0.1, t.cos())),
            default_grid(),
        );
    }
}

#[test]
fn chi2_rough_plastic_mixture() {
    let m = wgsl_material(5, [0.5, 0.6, 0.7], 0.25, 1.5, 0.04);
    chi2_pure(
        "rough plastic",
        &bsdf_body(&m, Vec3::new(0.6, 0.0, 0.5)),
        default_grid(),
    );
}

#[test]
fn chi2_rough_plastic_with_a_coloured_coat() {
    let m = wgsl_coloured_plastic([0.3, 0.6, 0.9], 0.3, [0.4, 0.1, 0.03], 0.6);
    chi2_pure(
        "coloured-coat plastic",
        &bsdf_body(&m, Vec3::new(0.5, -0.2, 0.6)),
        default_grid(),
    );
}

/// Rough transmission over the whole sphere: reflection and refraction entering and leaving
/// (inside, with total internal reflection), the thin-walled mirrored lobe, and the
/// transmitting share of a metallic-roughness material.
#[test]
fn chi2_rough_transmission() {
    for (name, m, theta_deg, front) in [
        (
            "rough glass alpha 0.3 entering at 40 deg",
            wgsl_rough_dielectric([1.0; 3], 0.3, 1.5, false),
            40.0f32,
            true,
        ),
        (
            "rough glass alpha 0.5 leaving at 30 deg",
            wgsl_rough_dielectric([1.0; 3], 0.5, 1.5, false),
            30.0,
            false,
        ),
        (
            "rough glass alpha 0.2 leaving at 60 deg (total internal reflection)",
            wgsl_rough_dielectric([1.0; 3], 0.2, 1.5, false),
            60.0,
            false,
        ),
        (
            "rough thin glass alpha 0.4 at 50 deg",
            wgsl_rough_dielectric([1.0; 3], 0.4, 1.5, true),
            50.0,
            true,
        ),
        (
            "metallic-roughness transmission 0.5 metallic 0.2 at 35 deg",
            wgsl_transmissive_metallic([0.8, 0.5, 0.3], 0.3, 0.2, 0.5, false),
            35.0,
            true,
        ),
    ] {
        let t = theta_deg.to_radians();
        chi2_pure(
            name,
            &bsdf_body_on(&m, Vec3::new(t.sin(), 0.1, t.cos()), front),
            default_grid(),
        );
    }
}

#[test]
fn chi2_metallic_roughness_mixture_at_several_metallic_values() {
    for (metallic, alpha, theta_deg) in [
        (0.3f32, 0.25f32, 40.0f32),
        (0.7, 0.5, 70.0),
        (0.05, 0.1, 20.0),
    ] {
        let t = theta_deg.to_radians();
        let m = wgsl_metallic_material(6, [0.8, 0.5, 0.3], alpha, 0.04, metallic);
        let name = format!("metallic-roughness {metallic} alpha {alpha} at {theta_deg} deg");
        chi2_pure(
            &name,
            &bsdf_body(&m, Vec3::new(t.sin(), 0.1, t.cos())),
            default_grid(),
        );
    }
}

#[test]
fn chi2_spot_cone() {
    for (inner, outer) in [(20.0f32, 30.0f32), (0.0, 45.0), (10.0, 10.5)] {
        let (ci, co) = (inner.to_radians().cos(), outer.to_radians().cos());
        let body = format!(
            "fn chi_sample(u: vec3<f32>) -> vec4<f32> {{
                let d = square_to_spot_cone(u, {ci:?}, {co:?});
                return vec4<f32>(d, spot_cone_pdf(d, {ci:?}, {co:?}));
            }}
            fn chi_pdf(d: vec3<f32>) -> f32 {{ return spot_cone_pdf(d, {ci:?}, {co:?}); }}"
        );
        let grid = Grid {
            n_theta: 200,
            n_phi: 8,
        };
        chi2_pure(&format!("spot cone {inner}-{outer} deg"), &body, grid);
    }
}

#[test]
fn chi2_uniform_sphere_and_cosine_hemisphere() {
    let body = "fn chi_sample(u: vec3<f32>) -> vec4<f32> { return vec4<f32>(square_to_uniform_sphere(u.xy), INV_4PI); }
        fn chi_pdf(d: vec3<f32>) -> f32 { return INV_4PI; }";
    chi2_pure("uniform sphere", body, default_grid());
    let body = "fn chi_sample(u: vec3<f32>) -> vec4<f32> { let d = square_to_cosine_hemisphere(u.xy); return vec4<f32>(d, cosine_hemisphere_pdf(d)); }
        fn chi_pdf(d: vec3<f32>) -> f32 { return cosine_hemisphere_pdf(d); }";
    chi2_pure("cosine hemisphere", body, default_grid());
}

/// Area-light sampling from a point, in solid angle: the GPU's sample_light against the
/// pdf computed on the CPU in f64 (distance² / (area · cosθ_light)).
#[test]
fn chi2_area_light_solid_angle() {
    let tri = [
        Vec3::new(-0.5, 1.0, -0.3),
        Vec3::new(0.4, 0.9, -0.5),
        Vec3::new(0.1, 1.2, 0.6),
    ];
    let normal = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    assert!(normal.y < 0.0, "the light must face the shading point");
    let light = scenes::material(BsdfKind::Lambert, Vec3::ZERO, Vec3::new(2.0, 2.0, 2.0));
    let scene = scenes::build(
        vec![(vec![tri], light)],
        vec![],
        scenes::camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 0.7),
        None,
    );
    let renderer = scene_renderer(&scene);
    let p = DVec3::new(0.1, 0.0, 0.05);
    let kernel = format!(
        "fn test_kernel(i: u32, x: vec4<f32>) {{
            let ls = sample_light(vec3<f32>({:?}, {:?}, {:?}), vec3<f32>(0.5, x.x, x.y));
            t_write(i, 0u, vec4<f32>(ls.wi, ls.pdf));
        }}",
        p.x as f32, p.y as f32, p.z as f32
    );
    let mut rng = TestRng(77);
    let inputs: Vec<[f32; 4]> = (0..SAMPLES).map(|_| rng.unit4()).collect();
    let out = run_with_scene(&renderer, &kernel, &inputs, 1);
    let v = tri.map(|v| v.as_dvec3());
    let area = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length();
    let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
    let pdf = |d: DVec3| match intersect_triangle_watertight(p, d, v[0], v[1], v[2]) {
        Some((t, _, _)) if t > 0.0 => t * t / (area * d.dot(n).abs()),
        _ => 0.0,
    };
    let mut samples = Vec::new();
    for o in &out {
        if o[3] > 0.0 {
            let d = DVec3::new(o[0] as f64, o[1] as f64, o[2] as f64);
            let expected = pdf(d);
            if samples.len() < 2000 && expected > 0.0 {
                let rel = (o[3] as f64 - expected).abs() / expected;
                assert!(rel < 1e-3, "GPU pdf {} against CPU {expected} at {d}", o[3]);
            }
            samples.push(d);
        }
    }
    let grid = Grid {
        n_theta: 40,
        n_phi: 40,
    };
    let (dirs, d_omega) = grid.sub_directions();
    let pdf_sub: Vec<f64> = dirs.iter().map(|&d| pdf(d)).collect();
    check("area light", &grid, SAMPLES, &samples, &pdf_sub, d_omega);
}
