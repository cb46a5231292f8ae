//! BSDF unit tests on the GPU: WGSL functions against Rust f64 references, sample/eval/pdf
//! consistency, and energy conservation (albedo ≤ 1) for every kind.

use crate::harness::{
    TestRng, run_pure, wgsl_coloured_plastic, wgsl_material, wgsl_metallic_material,
    wgsl_rough_dielectric, wgsl_transmissive_metallic,
};

fn fresnel_dielectric_f64(cos_i: f64, eta: f64) -> f64 {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

fn ggx_d_f64(cos_m: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let t = cos_m * cos_m * (a2 - 1.0) + 1.0;
    a2 / (std::f64::consts::PI * t * t)
}

/// The harness on plain functions: Fresnel, GGX D and Schlick against f64.
#[test]
fn wgsl_scalar_functions_match_f64_references() {
    let mut inputs = Vec::new();
    for i in 0..64 {
        for eta in [1.0 / 1.5, 1.0 / 1.33, 1.33, 1.5, 2.4] {
            let c = (i as f32 + 0.5) / 64.0;
            inputs.push([c, eta, 0.05 + 0.95 * c * c, 0.0]);
        }
    }
    let kernel = "fn test_kernel(i: u32, x: vec4<f32>) {
        let m = normalize(vec3<f32>(sqrt(1.0 - x.x * x.x), 0.0, x.x));
        t_write(i, 0u, vec4<f32>(fresnel_dielectric(x.x, x.y), ggx_d(m, x.z), schlick_fresnel(vec3<f32>(0.04), x.x).x, 0.0));
    }";
    let out = run_pure(kernel, &inputs, 1);
    for (x, o) in inputs.iter().zip(&out) {
        let (c, eta, alpha) = (x[0] as f64, x[1] as f64, x[2] as f64);
        let f = fresnel_dielectric_f64(c, eta);
        assert!(
            (o[0] as f64 - f).abs() < 2e-5,
            "fresnel({c}, {eta}) = {} not {f}",
            o[0]
        );
        let d = ggx_d_f64(c, alpha);
        assert!(
            ((o[1] as f64 - d) / d).abs() < 1e-4,
            "ggx_d({c}, {alpha}) = {} not {d}",
            o[1]
        );
        let s = 0.04 + 0.96 * (1.0 - c).powi(5);
        assert!((o[2] as f64 - s).abs() < 1e-6);
    }
}

struct Case {
    name: &'static str,
    material: String,
    /// Whether the material has a non-delta lobe (so sample weight = eval/pdf must hold).
    smooth: bool,
    /// The sampled weight's mean must be 1 (lossless: mirror of F0 = 1, dielectrics in
    /// importance mode) rather than just ≤ 1.
    lossless: bool,
    mode: u32,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "lambert",
            material: wgsl_material(0, [1.0, 1.0, 1.0], 1.0, 1.5, 0.0),
            smooth: true,
            lossless: true,
            mode: 0,
        },
        Case {
            name: "mirror",
            material: wgsl_material(1, [1.0, 1.0, 1.0], 0.0, 1.5, 0.0),
            smooth: false,
            lossless: true,
            mode: 0,
        },
        Case {
            name: "ggx 0.1",
            material: wgsl_material(2, [1.0, 1.0, 1.0], 0.1, 1.5, 0.0),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "ggx 0.6",
            material: wgsl_material(2, [1.0, 1.0, 1.0], 0.6, 1.5, 0.0),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "glass (importance)",
            material: wgsl_material(3, [1.0, 1.0, 1.0], 0.0, 1.5, 0.0),
            smooth: false,
            lossless: true,
            mode: 1,
        },
        Case {
            name: "glass (radiance)",
            material: wgsl_material(3, [1.0, 1.0, 1.0], 0.0, 1.5, 0.0),
            smooth: false,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "thin glass",
            material: wgsl_material(4, [1.0, 1.0, 1.0], 0.0, 1.5, 0.0),
            smooth: false,
            lossless: true,
            mode: 0,
        },
        Case {
            name: "smooth plastic",
            material: wgsl_material(5, [1.0, 1.0, 1.0], 0.0, 1.5, 0.04),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "rough plastic",
            material: wgsl_material(5, [1.0, 1.0, 1.0], 0.3, 1.5, 0.04),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "rough plastic, coloured coat (F0 0.3/0.08/0.02, F90 0.7)",
            material: wgsl_coloured_plastic([0.9, 0.7, 0.5], 0.2, [0.3, 0.08, 0.02], 0.7),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "smooth plastic, coloured coat",
            material: wgsl_coloured_plastic([1.0, 1.0, 1.0], 0.0, [0.5, 0.1, 0.02], 1.0),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "rough glass alpha 0.3 (importance)",
            material: wgsl_rough_dielectric([1.0, 1.0, 1.0], 0.3, 1.5, false),
            smooth: true,
            lossless: false,
            mode: 1,
        },
        Case {
            name: "rough glass alpha 0.05 (radiance)",
            material: wgsl_rough_dielectric([1.0, 1.0, 1.0], 0.05, 1.5, false),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            // Lossless within noise: the weight is G2/G1, which tends to 1 as alpha → 0.
            name: "rough glass at the alpha floor (1e-3, importance)",
            material: wgsl_rough_dielectric([1.0, 1.0, 1.0], 1e-3, 1.33, false),
            smooth: true,
            lossless: true,
            mode: 1,
        },
        Case {
            name: "rough thin glass alpha 0.4",
            material: wgsl_rough_dielectric([1.0, 1.0, 1.0], 0.4, 1.5, true),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "metallic-roughness, transmission 0.6, metallic 0.2, refracting (glass)",
            material: wgsl_transmissive_metallic([0.9, 0.8, 0.7], 0.2, 0.2, 0.6, false),
            smooth: true,
            lossless: false,
            mode: 1,
        },
        Case {
            name: "metallic-roughness, transmission 1, thin-walled (glass)",
            material: wgsl_transmissive_metallic([1.0, 1.0, 1.0], 0.1, 0.0, 1.0, true),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "metallic-roughness, metallic 0.5",
            material: wgsl_metallic_material(6, [1.0, 1.0, 1.0], 0.2, 0.04, 0.5),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "metallic-roughness, metallic 0.1, glossy (alpha 0.01)",
            material: wgsl_metallic_material(6, [0.9, 0.6, 0.3], 0.01, 0.04, 0.1),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "metallic-roughness, metallic 0.6, at the alpha floor (1e-3)",
            material: wgsl_metallic_material(6, [0.9, 0.6, 0.3], 1e-3, 0.04, 0.6),
            smooth: true,
            lossless: false,
            mode: 0,
        },
        Case {
            name: "metallic-roughness, metallic 0.9, rough",
            material: wgsl_metallic_material(6, [1.0, 1.0, 1.0], 0.8, 0.04, 0.9),
            smooth: true,
            lossless: false,
            mode: 0,
        },
    ]
}

/// For each kind and several wo (both sides for dielectrics): every non-delta sample's weight
/// equals eval·cos / pdf and its pdf equals bsdf_pdf; the mean weight (the albedo) is ≤ 1,
/// and exactly 1 within noise for lossless kinds.
#[test]
fn sample_eval_pdf_agree_and_energy_is_conserved() {
    const N: usize = 40_000;
    for case in cases() {
        for (cos_o, front) in [(0.95f32, true), (0.5, true), (0.1, true), (0.7, false)] {
            let kernel = format!(
                "fn test_kernel(i: u32, x: vec4<f32>) {{
                    let m = {};
                    let wo = vec3<f32>(sqrt(1.0 - {cos_o:?} * {cos_o:?}), 0.0, {cos_o:?});
                    let s = bsdf_sample(m, wo, {front}, x.xyz, {}u);
                    var e = vec3<f32>(0.0);
                    var p = 0.0;
                    if s.valid && s.pdf > 0.0 {{
                        e = bsdf_eval_cos(m, wo, s.wi, {front}, {}u);
                        p = bsdf_pdf(m, wo, s.wi, {front});
                    }}
                    t_write(i, 0u, vec4<f32>(select(vec3<f32>(0.0), s.weight, s.valid), s.pdf));
                    t_write(i, 1u, vec4<f32>(e, p));
                }}",
                case.material, case.mode, case.mode
            );
            let mut rng = TestRng(11);
            let inputs: Vec<[f32; 4]> = (0..N).map(|_| rng.unit4()).collect();
            let out = run_pure(&kernel, &inputs, 2);
            let mut sum = [0.0f64; 3];
            let mut sum2 = [0.0f64; 3];
            let mut smooth_samples = 0;
            for k in 0..N {
                let (w, ep) = (out[2 * k], out[2 * k + 1]);
                for c in 0..3 {
                    assert!(
                        w[c].is_finite() && w[c] >= 0.0,
                        "{}: weight {:?}",
                        case.name,
                        w
                    );
                    sum[c] += w[c] as f64;
                    sum2[c] += (w[c] as f64).powi(2);
                }
                if w[3] > 0.0 {
                    smooth_samples += 1;
                    let rel = ((w[3] - ep[3]) / w[3]).abs();
                    assert!(
                        rel < 1e-3,
                        "{}: sampled pdf {} but bsdf_pdf {}",
                        case.name,
                        w[3],
                        ep[3]
                    );
                    for c in 0..3 {
                        let expected = ep[c] / ep[3];
                        assert!(
                            (w[c] - expected).abs() <= 1e-3 * expected.max(1e-3),
                            "{}: weight {} but eval/pdf {}",
                            case.name,
                            w[c],
                            expected
                        );
                    }
                }
            }
            if case.smooth && (front || case.name.contains("glass")) {
                assert!(
                    smooth_samples > 0,
                    "{}: no non-delta samples at cos {cos_o}",
                    case.name
                );
            }
            // Radiance leaving a denser medium gains up to η² (1.5² here); nothing else may
            // reflect or transmit more than arrives.
            let bound = if case.mode == 0 && !front && case.name.contains("glass") {
                2.25
            } else {
                1.0
            };
            for c in 0..3 {
                let mean = sum[c] / N as f64;
                let sigma = ((sum2[c] / N as f64 - mean * mean).max(0.0) / N as f64).sqrt();
                assert!(
                    mean <= bound + 4.0 * sigma + 1e-4,
                    "{} at cos {cos_o} (front {front}): albedo {mean} > 1",
                    case.name
                );
                let reflective_back = !front && !case.name.contains("glass");
                if case.lossless && !reflective_back {
                    assert!(
                        (mean - 1.0).abs() <= 4.0 * sigma + 2e-3,
                        "{} at cos {cos_o}: albedo {mean}, expected 1",
                        case.name
                    );
                }
            }
        }
    }
}

/// A one-sided reflector is black from behind; refraction of radiance scales by 1/η².
#[test]
fn back_faces_and_radiance_scaling() {
    let lambert = wgsl_material(0, [1.0, 1.0, 1.0], 1.0, 1.5, 0.0);
    let glass = wgsl_material(3, [1.0, 1.0, 1.0], 0.0, 1.5, 0.0);
    let kernel = format!(
        "fn test_kernel(i: u32, x: vec4<f32>) {{
            let wo = vec3<f32>(0.0, 0.0, 1.0);
            let back = bsdf_sample({lambert}, wo, false, vec3<f32>(0.3, 0.3, 0.3), 0u);
            let refr = bsdf_sample({glass}, wo, true, vec3<f32>(0.5, 0.5, 0.99), 0u);
            let exit = bsdf_sample({glass}, wo, false, vec3<f32>(0.5, 0.5, 0.99), 0u);
            t_write(i, 0u, vec4<f32>(select(0.0, 1.0, back.valid), refr.weight.x, refr.wi.z, exit.weight.x));
        }}"
    );
    let out = run_pure(&kernel, &[[0.0; 4]], 1)[0];
    assert_eq!(
        out[0], 0.0,
        "a one-sided Lambert back face must not scatter"
    );
    assert!(
        (out[1] - 1.0 / 2.25).abs() < 1e-5,
        "entering glass scales radiance by 1/η², got {}",
        out[1]
    );
    assert!(
        (out[2] + 1.0).abs() < 1e-6,
        "normal incidence refracts straight through"
    );
    assert!(
        (out[3] - 2.25).abs() < 1e-4,
        "leaving glass scales radiance by η², got {}",
        out[3]
    );
}

/// The adjoint rule of DESIGN.md for rough transmission: f in importance transport from wo
/// to wi equals f in radiance transport from wi to wo, f*(wo, wi) = f(wi, wo), on both sides
/// of a refracting and a thin-walled surface; and the radiance scale is 1/η² for a nearly
/// smooth microfacet surface, as for smooth glass.
#[test]
fn rough_transmission_is_adjoint_and_scales_radiance_by_eta_squared() {
    for (name, m) in [
        (
            "rough glass",
            wgsl_rough_dielectric([0.9, 0.8, 0.7], 0.3, 1.5, false),
        ),
        (
            "rough thin glass",
            wgsl_rough_dielectric([0.9, 0.8, 0.7], 0.3, 1.5, true),
        ),
        (
            "metallic-roughness, transmission 0.5",
            wgsl_transmissive_metallic([0.9, 0.8, 0.7], 0.3, 0.1, 0.5, false),
        ),
    ] {
        let kernel = format!(
            "fn test_kernel(i: u32, x: vec4<f32>) {{
                let m = {m};
                let front = x.w < 0.5;
                let wo = square_to_uniform_sphere(x.xy);
                let wi = square_to_uniform_sphere(vec2<f32>(x.z, fract(x.x * 7.31 + x.y)));
                let o = vec3<f32>(wo.xy, abs(wo.z));
                let t = vec3<f32>(wi.xy, -abs(wi.z));
                let a = bsdf_eval_cos(m, o, t, front, MODE_IMPORTANCE) / abs(t.z);
                let b = bsdf_eval_cos(m, flip_z(t), flip_z(o), !front, MODE_RADIANCE) / abs(o.z);
                t_write(i, 0u, vec4<f32>(a.x, b.x, a.z, b.z));
            }}"
        );
        let mut rng = TestRng(5);
        let inputs: Vec<[f32; 4]> = (0..4096)
            .map(|k| {
                let u = rng.unit4();
                [u[0], u[1], u[2], (k % 2) as f32]
            })
            .collect();
        let out = run_pure(&kernel, &inputs, 1);
        // Far in the lobe's tail (f below about 1e-3, where the typical f is 0.1 to 10) the
        // generalised half vector wo + η·wi nearly cancels and f32 keeps few bits of it, so
        // the two sides agree there to an absolute 2e-5, elsewhere to 0.2%.
        let (mut nonzero, mut largest) = (0, 0.0f32);
        for o in &out {
            for (a, b) in [(o[0], o[1]), (o[2], o[3])] {
                assert!(a.is_finite() && b.is_finite(), "{name}: {o:?}");
                assert!(
                    (a - b).abs() <= 2e-3 * a.abs().max(b.abs()) + 2e-5,
                    "{name}: f*(wo, wi) = {a} but f(wi, wo) = {b}"
                );
                largest = largest.max(a);
            }
            nonzero += usize::from(o[0] > 0.0);
        }
        assert!(nonzero > 500, "{name}: only {nonzero} transmitted pairs");
        assert!(largest > 0.1, "{name}: the largest f is {largest}");
    }
    let m = wgsl_rough_dielectric([1.0, 1.0, 1.0], 1e-3, 1.5, false);
    let kernel = format!(
        "fn test_kernel(i: u32, x: vec4<f32>) {{
            let wo = vec3<f32>(0.0, 0.0, 1.0);
            let u = vec3<f32>(0.3, 0.6, 0.99);
            let r_in = bsdf_sample({m}, wo, true, u, MODE_RADIANCE);
            let i_in = bsdf_sample({m}, wo, true, u, MODE_IMPORTANCE);
            let r_out = bsdf_sample({m}, wo, false, u, MODE_RADIANCE);
            t_write(i, 0u, vec4<f32>(r_in.weight.x, i_in.weight.x, r_out.weight.x, r_in.eta));
        }}"
    );
    let o = run_pure(&kernel, &[[0.0; 4]], 1)[0];
    assert!(
        (o[0] - 1.0 / 2.25).abs() < 1e-3,
        "entering: radiance × {}",
        o[0]
    );
    assert!((o[1] - 1.0).abs() < 1e-3, "entering: importance × {}", o[1]);
    assert!((o[2] - 2.25).abs() < 3e-3, "leaving: radiance × {}", o[2]);
    assert!((o[3] - 1.5).abs() < 1e-6, "eta {}", o[3]);
}

/// Smith's masking of the height-correlated GGX, in f64: Λ(w) for a direction of cosine `c`.
fn ggx_lambda_f64(c: f64, alpha: f64) -> f64 {
    let t2 = (1.0 - c * c).max(0.0) / (c * c);
    0.5 * ((1.0 + alpha * alpha * t2).sqrt() - 1.0)
}

/// With visible-normal sampling, every rough-dielectric sample's weight is known in closed
/// form: G2(wo, wi) / G1(wo), times the tint for a transmission, times 1/η² for a refraction
/// of radiance. Checked in f64 against the GPU's weights. Since the chi-square tests pin the
/// pdf, this pins the BTDF's normalisation, which the weight = eval / pdf tests cannot.
#[test]
fn rough_dielectric_sample_weights_are_g2_over_g1() {
    let tint = [0.9f32, 0.6, 0.3];
    for (thin, mode, front, alpha, cos_o) in [
        (false, 0u32, true, 0.3f32, 0.8f32),
        (false, 0, false, 0.3, 0.9),
        (false, 1, true, 0.6, 0.4),
        (false, 1, false, 0.1, 0.95),
        (true, 0, true, 0.5, 0.6),
    ] {
        let m = wgsl_rough_dielectric(tint, alpha, 1.5, thin);
        let kernel = format!(
            "fn test_kernel(i: u32, x: vec4<f32>) {{
                let wo = vec3<f32>(sqrt(1.0 - {cos_o:?} * {cos_o:?}), 0.0, {cos_o:?});
                let s = bsdf_sample({m}, wo, {front}, x.xyz, {mode}u);
                t_write(i, 0u, vec4<f32>(s.wi, select(0.0, 1.0, s.valid)));
                t_write(i, 1u, vec4<f32>(s.weight, s.eta));
            }}"
        );
        let mut rng = TestRng(21);
        let inputs: Vec<[f32; 4]> = (0..20_000).map(|_| rng.unit4()).collect();
        let out = run_pure(&kernel, &inputs, 2);
        let (a, c_o) = (alpha as f64, cos_o as f64);
        let eta = if front { 1.5 } else { 1.0 / 1.5 };
        let (mut reflected, mut transmitted) = (0, 0);
        for k in 0..inputs.len() {
            let (wi, w) = (out[2 * k], out[2 * k + 1]);
            if wi[3] == 0.0 {
                continue;
            }
            let c_i = wi[2] as f64;
            let g2 = 1.0 / (1.0 + ggx_lambda_f64(c_o, a) + ggx_lambda_f64(c_i.abs(), a));
            let g1 = 1.0 / (1.0 + ggx_lambda_f64(c_o, a));
            let mut expected = [g2 / g1; 3];
            if c_i < 0.0 {
                transmitted += 1;
                let scale = if mode == 0 && !thin {
                    1.0 / (eta * eta)
                } else {
                    1.0
                };
                for c in 0..3 {
                    expected[c] *= tint[c] as f64 * scale;
                }
                let e = if thin { 1.0 } else { eta as f32 };
                assert!((w[3] - e).abs() < 1e-6, "eta {} not {e}", w[3]);
            } else {
                reflected += 1;
            }
            for c in 0..3 {
                assert!(
                    (w[c] as f64 - expected[c]).abs() <= 2e-3 * expected[c] + 1e-5,
                    "thin {thin} mode {mode} front {front}: weight {:?} at wi {:?}, expected {expected:?}",
                    w,
                    wi
                );
            }
        }
        assert!(
            reflected > 100 && transmitted > 1000,
            "thin {thin} front {front}: {reflected} reflected, {transmitted} transmitted"
        );
    }
}
