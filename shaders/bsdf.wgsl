// bsdf.wgsl: the materials of DESIGN.md as BSDFs in the local shading frame (z = shading
// normal, on the side of wo). `front` says whether wo lies on the geometric front side; it
// picks the relative IOR of dielectrics and hides the back of one-sided reflectors.
// Each kind has sample / eval / pdf that agree (tests/gpu/bsdf.rs). Pure: no bindings.

struct BsdfSample {
    wi: vec3<f32>,
    // f·|cosθi| / pdf: the factor the path throughput is multiplied by.
    weight: vec3<f32>,
    // Solid-angle pdf; 0 when a delta lobe was sampled.
    pdf: f32,
    // η_transmitted / η_incident of a sampled refraction, 1 otherwise. Russian roulette uses
    // Π η² to undo the 1/η² radiance scaling, which says nothing about a path's worth.
    eta: f32,
    valid: bool,
}

fn bsdf_sample_none() -> BsdfSample {
    return BsdfSample(vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0), 0.0, 1.0, false);
}

fn schlick_fresnel(f0: vec3<f32>, cos_theta: f32) -> vec3<f32> {
    let m = clamp(1.0 - cos_theta, 0.0, 1.0);
    let m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}

// The dielectric coat's Schlick Fresnel: F0 = m.coat.rgb, F90 = m.coat.a (glTF
// KHR_materials_specular; F90 = 1 without it).
fn coat_fresnel(m: Material, cos_theta: f32) -> vec3<f32> {
    let k = clamp(1.0 - cos_theta, 0.0, 1.0);
    let k2 = k * k;
    return m.coat.rgb + (vec3<f32>(m.coat.a) - m.coat.rgb) * (k2 * k2 * k);
}

// Unpolarised Fresnel reflectance of a smooth dielectric interface; cos_i > 0 on the
// incident side, eta = η_transmitted / η_incident.
fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = sqrt(max(0.0, 1.0 - sin2_t));
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

fn reflect_local(wo: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(-wo.x, -wo.y, wo.z);
}

// Whether a material has a non-delta lobe that light sampling (NEE) can connect to.
fn bsdf_has_smooth_part(m: Material) -> bool {
    return (HAS_LAMBERT && m.kind == BSDF_LAMBERT) || (HAS_ROUGH_CONDUCTOR && m.kind == BSDF_ROUGH_CONDUCTOR)
        || (HAS_PLASTIC && m.kind == BSDF_PLASTIC) || (HAS_METALLIC_ROUGHNESS && m.kind == BSDF_METALLIC_ROUGHNESS)
        || (HAS_ROUGH_DIELECTRIC && m.kind == BSDF_ROUGH_DIELECTRIC);
}

// The share of a metallic-roughness material that is rough dielectric (transmitting), 0 when
// the scene has no transmission.
fn transmitting_share(m: Material) -> f32 {
    return select(0.0, (1.0 - m.metallic) * m.transmission, HAS_ROUGH_DIELECTRIC);
}

// Whether the BSDF has a non-delta transmission lobe, so connections may cross the surface.
fn bsdf_transmits(m: Material) -> bool {
    return HAS_ROUGH_DIELECTRIC && (m.kind == BSDF_ROUGH_DIELECTRIC
        || (m.kind == BSDF_METALLIC_ROUGHNESS && m.transmission > 0.0));
}

// A one-sided reflector is black from behind; a transmitting surface works from both sides.
fn bsdf_reflects_here(m: Material, front: bool) -> bool {
    return front || m.double_sided != 0u || bsdf_transmits(m);
}

// Plastic: the probability of sampling the coat rather than the base.
fn plastic_coat_probability(m: Material, cos_o: f32) -> f32 {
    let f = coat_fresnel(m, cos_o);
    let fo = (f.x + f.y + f.z) / 3.0;
    let base = dot(1.0 - f, m.base_color.rgb) / 3.0;
    if fo + base <= 0.0 {
        return 0.5;
    }
    return clamp(fo / (fo + base), 0.05, 0.95);
}

const SMOOTH_ALPHA: f32 = 1e-4;

fn plastic_is_smooth(m: Material) -> bool {
    return m.alpha < SMOOTH_ALPHA;
}

fn plastic_diffuse(m: Material, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let fo = coat_fresnel(m, wo.z);
    let fi = coat_fresnel(m, wi.z);
    return m.base_color.rgb * INV_PI * (1.0 - fo) * (1.0 - fi);
}

// D·G / (4 cos cos) of GGX reflection, without the Fresnel factor.
fn ggx_reflection_dg(alpha: f32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let h = normalize(wo + wi);
    return ggx_d(h, alpha) * ggx_g2(wo, wi, alpha) / (4.0 * wo.z * wi.z);
}

fn ggx_reflection(f0: vec3<f32>, alpha: f32, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let h = normalize(wo + wi);
    return schlick_fresnel(f0, dot(wo, h)) * ggx_reflection_dg(alpha, wo, wi);
}

fn ggx_reflection_pdf(alpha: f32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let h = normalize(wo + wi);
    let woh = dot(wo, h);
    if woh <= 0.0 {
        return 0.0;
    }
    return ggx_visible_normal_pdf(wo, h, alpha) / (4.0 * woh);
}

// Metallic-roughness (glTF 2.0 Appendix B): mix(dielectric, metal, metallic), where the
// dielectric is plastic's Fresnel-weighted GGX coat over Lambert and the metal is GGX with
// F0 = base colour. Both share one GGX lobe shape, so f = (1 − m)·diffuse + D·G/(4 cos cos)
// · ((1 − m)·F(coat) + m·F(base)). The glossy lobe is sampled with probability
// metallic_roughness_glossy_probability, the diffuse one otherwise.
// With KHR_materials_transmission, a share tr of the dielectric is the rough dielectric
// (bsdf_transmission.wgsl) instead: f = (1 − m)·tr·f_rough_dielectric + the above with the
// coat and diffuse scaled by (1 − tr). That is glTF's mix(diffuse, btdf, tr) under the
// Fresnel layer, with the transmitting share's own exact Fresnel (which handles total
// internal reflection) in place of the coat's Schlick one. It is sampled with probability
// (1 − m)·tr, the opaque lobes otherwise.
fn metallic_roughness_glossy_probability(m: Material, cos_o: f32) -> f32 {
    return m.metallic + (1.0 - m.metallic) * plastic_coat_probability(m, cos_o);
}

fn metallic_roughness_eval(m: Material, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let h = normalize(wo + wi);
    let cos_h = dot(wo, h);
    let dielectric = (1.0 - m.metallic) - transmitting_share(m);
    let fresnel = dielectric * coat_fresnel(m, cos_h) + m.metallic * schlick_fresnel(m.base_color.rgb, cos_h);
    let dg = ggx_d(h, m.alpha) * ggx_g2(wo, wi, m.alpha) / (4.0 * wo.z * wi.z);
    return dielectric * plastic_diffuse(m, wo, wi) + fresnel * dg;
}

// f(wo, wi)·|cosθi| of the non-delta lobes, wo.z > 0; wi.z < 0 is transmission. `mode`
// (MODE_RADIANCE or MODE_IMPORTANCE) matters only where refraction scales radiance.
fn bsdf_eval_cos(m: Material, wo: vec3<f32>, wi: vec3<f32>, front: bool, mode: u32) -> vec3<f32> {
    if wo.z <= 0.0 || wi.z == 0.0 {
        return vec3<f32>(0.0);
    }
    var f = vec3<f32>(0.0);
    if bsdf_transmits(m) {
        if m.kind == BSDF_ROUGH_DIELECTRIC {
            return rough_dielectric_eval_cos(m, wo, wi, front, mode);
        }
        f = transmitting_share(m) * rough_dielectric_eval_cos(m, wo, wi, front, mode);
    }
    if !bsdf_reflects_here(m, front) || wi.z < 0.0 {
        return f;
    }
    switch m.kind {
        case BSDF_LAMBERT: {
            if HAS_LAMBERT {
                return m.base_color.rgb * (INV_PI * wi.z);
            }
        }
        case BSDF_ROUGH_CONDUCTOR: {
            if HAS_ROUGH_CONDUCTOR {
                return ggx_reflection(m.base_color.rgb, m.alpha, wo, wi) * wi.z;
            }
        }
        case BSDF_PLASTIC: {
            if HAS_PLASTIC {
                var f = plastic_diffuse(m, wo, wi);
                if !plastic_is_smooth(m) {
                    f += coat_fresnel(m, dot(wo, normalize(wo + wi))) * ggx_reflection_dg(m.alpha, wo, wi);
                }
                return f * wi.z;
            }
        }
        case BSDF_METALLIC_ROUGHNESS: {
            if HAS_METALLIC_ROUGHNESS {
                return f + metallic_roughness_eval(m, wo, wi) * wi.z;
            }
        }
        default: {}
    }
    return vec3<f32>(0.0);
}

// Solid-angle pdf of sampling wi from wo with bsdf_sample, non-delta lobes only. wo may lie
// below the frame (wo.z < 0) when a reverse pdf is asked across a transmitting surface: the
// pdf is then the one sampled from the other side.
fn bsdf_pdf(m: Material, wo_in: vec3<f32>, wi_in: vec3<f32>, front_in: bool) -> f32 {
    var wo = wo_in;
    var wi = wi_in;
    var front = front_in;
    if wo.z < 0.0 {
        wo = flip_z(wo);
        wi = flip_z(wi);
        front = !front;
    }
    if wo.z <= 0.0 || wi.z == 0.0 {
        return 0.0;
    }
    var q = 0.0;
    var pdf_t = 0.0;
    if bsdf_transmits(m) {
        if m.kind == BSDF_ROUGH_DIELECTRIC {
            return rough_dielectric_pdf(m, wo, wi, front);
        }
        q = transmitting_share(m);
        pdf_t = q * rough_dielectric_pdf(m, wo, wi, front);
    }
    if !bsdf_reflects_here(m, front) || wi.z < 0.0 {
        return pdf_t;
    }
    switch m.kind {
        case BSDF_LAMBERT: {
            if HAS_LAMBERT {
                return cosine_hemisphere_pdf(wi);
            }
        }
        case BSDF_ROUGH_CONDUCTOR: {
            if HAS_ROUGH_CONDUCTOR {
                return ggx_reflection_pdf(m.alpha, wo, wi);
            }
        }
        case BSDF_PLASTIC: {
            if HAS_PLASTIC {
                let p_coat = plastic_coat_probability(m, wo.z);
                var pdf = (1.0 - p_coat) * cosine_hemisphere_pdf(wi);
                if !plastic_is_smooth(m) {
                    pdf += p_coat * ggx_reflection_pdf(m.alpha, wo, wi);
                }
                return pdf;
            }
        }
        case BSDF_METALLIC_ROUGHNESS: {
            if HAS_METALLIC_ROUGHNESS {
                let p_glossy = metallic_roughness_glossy_probability(m, wo.z);
                let opaque = (1.0 - p_glossy) * cosine_hemisphere_pdf(wi) + p_glossy * ggx_reflection_pdf(m.alpha, wo, wi);
                return pdf_t + (1.0 - q) * opaque;
            }
        }
        default: {}
    }
    return 0.0;
}

// A sampled non-delta direction with its weight eval / pdf over all lobes; eta as BsdfSample's.
fn finish_sample(m: Material, wo: vec3<f32>, wi: vec3<f32>, front: bool, mode: u32, eta: f32) -> BsdfSample {
    let pdf = bsdf_pdf(m, wo, wi, front);
    if pdf <= 0.0 {
        return bsdf_sample_none();
    }
    return BsdfSample(wi, bsdf_eval_cos(m, wo, wi, front, mode) / pdf, pdf, eta, true);
}

fn finish_smooth_sample(m: Material, wo: vec3<f32>, wi: vec3<f32>, front: bool, mode: u32) -> BsdfSample {
    if wi.z <= 0.0 {
        return bsdf_sample_none();
    }
    return finish_sample(m, wo, wi, front, mode, 1.0);
}

fn finish_direction_sample(m: Material, wo: vec3<f32>, d: vec4<f32>, front: bool, mode: u32) -> BsdfSample {
    if d.w == 0.0 {
        return bsdf_sample_none();
    }
    return finish_sample(m, wo, d.xyz, front, mode, d.w);
}

fn sample_smooth_dielectric(m: Material, wo: vec3<f32>, front: bool, u: f32, mode: u32) -> BsdfSample {
    let eta = select(1.0 / m.ior, m.ior, front);
    let f = fresnel_dielectric(wo.z, eta);
    if u < f {
        return BsdfSample(reflect_local(wo), vec3<f32>(1.0), 0.0, 1.0, true);
    }
    let sin2_t = (1.0 - wo.z * wo.z) / (eta * eta);
    let cos_t = sqrt(max(0.0, 1.0 - sin2_t));
    let wi = normalize(vec3<f32>(-wo.x / eta, -wo.y / eta, -cos_t));
    // Radiance is scaled by 1/η² across the interface; importance is not (the adjoint BSDF).
    let scale = select(1.0, 1.0 / (eta * eta), mode == MODE_RADIANCE);
    return BsdfSample(wi, vec3<f32>(scale), 0.0, eta, true);
}

fn sample_thin_dielectric(m: Material, wo: vec3<f32>, u: f32) -> BsdfSample {
    // Sum over internal bounces of a thin slab: R' = R + T²R / (1 − R²).
    let r = fresnel_dielectric(wo.z, m.ior);
    let t = 1.0 - r;
    let r_total = select(r + t * t * r / (1.0 - r * r), 1.0, r >= 1.0);
    if u < r_total {
        return BsdfSample(reflect_local(wo), vec3<f32>(1.0), 0.0, 1.0, true);
    }
    return BsdfSample(-wo, vec3<f32>(1.0), 0.0, 1.0, true);
}

// Samples wi given wo (local frame, wo.z > 0 expected); u: three uniform numbers.
fn bsdf_sample(m: Material, wo: vec3<f32>, front: bool, u: vec3<f32>, mode: u32) -> BsdfSample {
    if wo.z <= 0.0 {
        return bsdf_sample_none();
    }
    switch m.kind {
        case BSDF_SMOOTH_DIELECTRIC: {
            if HAS_SMOOTH_DIELECTRIC {
                return sample_smooth_dielectric(m, wo, front, u.z, mode);
            }
        }
        case BSDF_THIN_DIELECTRIC: {
            if HAS_THIN_DIELECTRIC {
                return sample_thin_dielectric(m, wo, u.z);
            }
        }
        case BSDF_ROUGH_DIELECTRIC: {
            if HAS_ROUGH_DIELECTRIC {
                return finish_direction_sample(m, wo, rough_dielectric_sample_direction(m, wo, front, u), front, mode);
            }
        }
        default: {}
    }
    if !bsdf_reflects_here(m, front) {
        return bsdf_sample_none();
    }
    switch m.kind {
        case BSDF_LAMBERT: {
            if HAS_LAMBERT {
                return finish_smooth_sample(m, wo, square_to_cosine_hemisphere(u.xy), front, mode);
            }
        }
        case BSDF_SMOOTH_CONDUCTOR: {
            if HAS_SMOOTH_CONDUCTOR {
                return BsdfSample(reflect_local(wo), schlick_fresnel(m.base_color.rgb, wo.z), 0.0, 1.0, true);
            }
        }
        case BSDF_ROUGH_CONDUCTOR: {
            if HAS_ROUGH_CONDUCTOR {
                let h = ggx_sample_visible_normal(wo, m.alpha, u.xy);
                let wi = 2.0 * dot(wo, h) * h - wo;
                return finish_smooth_sample(m, wo, wi, front, mode);
            }
        }
        case BSDF_PLASTIC: {
            if HAS_PLASTIC {
                let p_coat = plastic_coat_probability(m, wo.z);
                if u.z < p_coat {
                    if plastic_is_smooth(m) {
                        let fo = coat_fresnel(m, wo.z);
                        return BsdfSample(reflect_local(wo), fo / p_coat, 0.0, 1.0, true);
                    }
                    let h = ggx_sample_visible_normal(wo, m.alpha, u.xy);
                    return finish_smooth_sample(m, wo, 2.0 * dot(wo, h) * h - wo, front, mode);
                }
                return finish_smooth_sample(m, wo, square_to_cosine_hemisphere(u.xy), front, mode);
            }
        }
        case BSDF_METALLIC_ROUGHNESS: {
            if HAS_METALLIC_ROUGHNESS {
                // The transmitting share first (probability q), then the opaque lobes.
                let q = transmitting_share(m);
                if q > 0.0 && u.z < q {
                    let d = rough_dielectric_sample_direction(m, wo, front, vec3<f32>(u.xy, u.z / q));
                    return finish_direction_sample(m, wo, d, front, mode);
                }
                let uz = select((u.z - q) / (1.0 - q), 0.0, q >= 1.0);
                if uz < metallic_roughness_glossy_probability(m, wo.z) {
                    let h = ggx_sample_visible_normal(wo, m.alpha, u.xy);
                    return finish_smooth_sample(m, wo, 2.0 * dot(wo, h) * h - wo, front, mode);
                }
                return finish_smooth_sample(m, wo, square_to_cosine_hemisphere(u.xy), front, mode);
            }
        }
        default: {}
    }
    return bsdf_sample_none();
}

// The VERTEX_* flags a path vertex on this material carries.
fn vertex_flags(m: Material) -> u32 {
    return select(0u, VERTEX_CONNECTABLE, bsdf_has_smooth_part(m));
}

// Veach's adjoint correction for shading normals (thesis §5.3): in importance transport
// (light subpaths), f*(wo, wi) = f(wi, wo)·|wo·ns||wi·ng| / (|wo·ng||wi·ns|), with wo towards
// the light and wi the direction the light subpath continues in. Without it, light
// subpaths over smoothed normals carry the wrong energy and BPT disagrees with PT.
fn shading_normal_correction(wo: vec3<f32>, wi: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>) -> f32 {
    let den = abs(dot(wo, ng)) * abs(dot(wi, ns));
    if den <= 0.0 {
        return 0.0;
    }
    return abs(dot(wo, ns)) * abs(dot(wi, ng)) / den;
}
