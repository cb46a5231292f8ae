// bsdf_transmission.wgsl: rough transmission, the microfacet dielectric of Walter, Marschner,
// Li & Torrance, "Microfacet Models for Refraction through Rough Surfaces" (EGSR 2007), with
// GGX, height-correlated Smith shadowing and visible-normal sampling. Local shading frame
// (z = shading normal on wo's side, wo.z > 0); wi.z < 0 is transmission.
//
// - A refracting solid (KHR_materials_volume): eta = η on wi's side / η on wo's side, the
//   generalised half vector h = normalize(wo + eta·wi), exact dielectric Fresnel at wo·h.
//   Radiance is scaled by 1/eta² across the interface, importance is not (the adjoint BSDF,
//   DESIGN.md); the pdf is the same in both modes.
// - Thin-walled (no volume): no bending. The transmitted lobe is the reflected one mirrored
//   through the surface (glTF's thin-walled model), and each microfacet reflects the slab's
//   R' = R + T²R / (1 − R²) as the smooth thin dielectric does, so it tends to it as α → 0.
// Transmission is tinted by the base colour (glTF: baseColor is the transmitted colour),
// reflection is not. Each microfacet reflects with probability R and transmits with 1 − R,
// so sampling, eval and pdf share one reflectance function. Pure: no bindings.

fn flip_z(w: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(w.x, w.y, -w.z);
}

// eta for a refracting solid: η_wi / η_wo when wi is transmitted (front: wo is outside).
fn dielectric_eta(m: Material, front: bool) -> f32 {
    return select(1.0 / m.ior, m.ior, front);
}

// The share of light that a microfacet at cos(wo, h) = cos_oh reflects.
fn rough_dielectric_reflectance(m: Material, cos_oh: f32, front: bool) -> f32 {
    if m.thin_walled == 0u {
        return fresnel_dielectric(cos_oh, dielectric_eta(m, front));
    }
    let r = fresnel_dielectric(cos_oh, m.ior);
    let t = 1.0 - r;
    return select(r + t * t * r / (1.0 - r * r), 1.0, r >= 1.0);
}

// The microfacet normal of a transmitted pair (wo, wi), oriented to wo's side, or (0,0,0) when
// no microfacet refracts wo into wi.
fn transmission_half_vector(m: Material, wo: vec3<f32>, wi: vec3<f32>, front: bool) -> vec3<f32> {
    if m.thin_walled != 0u {
        return normalize(wo + flip_z(wi));
    }
    let eta = dielectric_eta(m, front);
    var h = wo + eta * wi;
    let len2 = dot(h, h);
    if len2 <= 0.0 {
        return vec3<f32>(0.0);
    }
    h = h * (select(-1.0, 1.0, h.z > 0.0) * inverseSqrt(len2));
    if dot(wo, h) <= 0.0 || dot(wi, h) >= 0.0 {
        return vec3<f32>(0.0);
    }
    return h;
}

// f·|cos θi| of the rough dielectric, either side.
fn rough_dielectric_eval_cos(m: Material, wo: vec3<f32>, wi: vec3<f32>, front: bool, mode: u32) -> vec3<f32> {
    if wi.z > 0.0 {
        let h = normalize(wo + wi);
        let r = rough_dielectric_reflectance(m, dot(wo, h), front);
        return vec3<f32>(r * ggx_d(h, m.alpha) * ggx_g2(wo, wi, m.alpha) / (4.0 * wo.z));
    }
    let h = transmission_half_vector(m, wo, wi, front);
    if h.z <= 0.0 {
        return vec3<f32>(0.0);
    }
    let woh = dot(wo, h);
    let t = 1.0 - rough_dielectric_reflectance(m, woh, front);
    let dg = ggx_d(h, m.alpha) * ggx_g2(wo, wi, m.alpha);
    if m.thin_walled != 0u {
        return m.base_color.rgb * (t * dg / (4.0 * wo.z));
    }
    let eta = dielectric_eta(m, front);
    let wih = dot(wi, h);
    let denom = woh + eta * wih;
    // Walter eq. 21 times |cos θi|; eta² cancels with the 1/eta² of radiance.
    let scale = select(eta * eta, 1.0, mode == MODE_RADIANCE);
    return m.base_color.rgb * (t * dg * abs(wih) * woh * scale / (wo.z * denom * denom));
}

fn rough_dielectric_pdf(m: Material, wo: vec3<f32>, wi: vec3<f32>, front: bool) -> f32 {
    if wi.z > 0.0 {
        let h = normalize(wo + wi);
        let woh = dot(wo, h);
        if woh <= 0.0 {
            return 0.0;
        }
        let r = rough_dielectric_reflectance(m, woh, front);
        return r * ggx_visible_normal_pdf(wo, h, m.alpha) / (4.0 * woh);
    }
    let h = transmission_half_vector(m, wo, wi, front);
    if h.z <= 0.0 {
        return 0.0;
    }
    let woh = dot(wo, h);
    let t = 1.0 - rough_dielectric_reflectance(m, woh, front);
    let visible = ggx_visible_normal_pdf(wo, h, m.alpha);
    if m.thin_walled != 0u {
        return t * visible / (4.0 * woh);
    }
    // The Jacobian of h against wi (Walter eq. 17).
    let eta = dielectric_eta(m, front);
    let wih = dot(wi, h);
    let denom = woh + eta * wih;
    return t * visible * eta * eta * abs(wih) / (denom * denom);
}

// A direction sampled from the rough dielectric: xyz = wi, w = the eta of a refraction (1 for
// a reflection or a thin-walled transmission), or w = 0 when no direction was sampled.
fn rough_dielectric_sample_direction(m: Material, wo: vec3<f32>, front: bool, u: vec3<f32>) -> vec4<f32> {
    let h = ggx_sample_visible_normal(wo, m.alpha, u.xy);
    let woh = dot(wo, h);
    if woh <= 0.0 {
        return vec4<f32>(0.0);
    }
    let reflected = 2.0 * woh * h - wo;
    if u.z < rough_dielectric_reflectance(m, woh, front) {
        return select(vec4<f32>(0.0), vec4<f32>(reflected, 1.0), reflected.z > 0.0);
    }
    if m.thin_walled != 0u {
        return select(vec4<f32>(0.0), vec4<f32>(flip_z(reflected), 1.0), reflected.z > 0.0);
    }
    let eta = dielectric_eta(m, front);
    let sin2_t = (1.0 - woh * woh) / (eta * eta);
    if sin2_t >= 1.0 {
        return vec4<f32>(0.0);
    }
    let wi = normalize((woh / eta - sqrt(1.0 - sin2_t)) * h - wo / eta);
    return select(vec4<f32>(0.0), vec4<f32>(wi, eta), wi.z < 0.0);
}
