// scatter.wgsl: continuing a subpath at a surface, the step the eye and light passes share:
// sample the BSDF in the shading frame on wo's side, keep reflection on wo's geometric side
// and transmission across it (a shading normal that disagrees with the geometry would leak
// light otherwise), apply Veach's shading-normal correction in importance transport, and
// update the MIS state with the forward and reverse pdfs. Pure: no bindings.

struct Scatter {
    wi: vec3<f32>,
    // The throughput factor f·|cos| / pdf (corrected for shading normals on light subpaths).
    weight: vec3<f32>,
    // η of a sampled refraction, 1 otherwise (Russian roulette undoes the 1/η² of radiance).
    eta: f32,
    mis: MisState,
    // Where the next ray starts: p offset to the side wi leaves from (offset_scale: p's
    // triangle's, offset_ray_origin in intersect.wgsl).
    next_origin: vec3<f32>,
    valid: bool,
}

fn scatter(m: Material, p: vec3<f32>, offset_scale: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, wo: vec3<f32>, u: vec3<f32>, mode: u32, state: MisState, h: u32) -> Scatter {
    var r = Scatter(vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0), 1.0, state, p, false);
    let front = dot(wo, ng) > 0.0;
    let side = select(-1.0, 1.0, front);
    let frame = frame_from_normal(side * ns);
    let wo_l = to_local(frame, wo);
    let s = bsdf_sample(m, wo_l, front, u, mode);
    if !s.valid {
        return r;
    }
    let wi = to_world(frame, s.wi);
    let wi_side = dot(wi, ng) * side;
    if wi_side == 0.0 || ((wi_side > 0.0) != (s.wi.z > 0.0)) {
        return r;
    }
    r.weight = s.weight;
    if mode == MODE_IMPORTANCE {
        r.weight *= shading_normal_correction(wo, wi, ns, ng);
    }
    var pdf_rev = 0.0;
    if s.pdf > 0.0 {
        pdf_rev = bsdf_pdf(m, s.wi, wo_l, front);
    }
    r.wi = wi;
    r.eta = s.eta;
    r.mis = mis_after_scatter(state, s.pdf, pdf_rev, abs(wi_side), h);
    r.next_origin = offset_ray_origin(p, select(-ng, ng, wi_side * side > 0.0), offset_scale);
    r.valid = true;
    return r;
}
