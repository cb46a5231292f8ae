//! BSDF unit tests on the GPU: WGSL functions against Rust f64 references, sample/eval/pdf
//! consistency, and energy conservation (albedo ≤ 1) for every kind.

use crate::harness::{TestRng, run_pure, wgsl_material, wgsl_metallic_material};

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
        t_write(i, 0u, vec4<f32>(fresnel_dielectric(x.x, x.y), ggx_d(m, x.z), schlick_fresnel1(0.04, x.x), 0.0));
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
                        e = bsdf_eval_cos(m, wo, s.wi, {front});
                        p = bsdf_pdf(m, wo, s.wi, {front});
                    }}
                    t_write(i, 0u, vec4<f32>(select(vec3<f32>(0.0), s.weight, s.valid), s.pdf));
                    t_write(i, 1u, vec4<f32>(e, p));
                }}",
                case.material, case.mode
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
            for c in 0..3 {
                let mean = sum[c] / N as f64;
                let sigma = ((sum2[c] / N as f64 - mean * mean).max(0.0) / N as f64).sqrt();
                assert!(
                    mean <= 1.0 + 4.0 * sigma + 1e-4,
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
