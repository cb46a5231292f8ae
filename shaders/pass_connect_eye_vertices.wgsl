// Pass "connect_eye_vertices": one invocation per (pixel, eye vertex). It evaluates the
// strategies that end at that vertex and writes their MIS-weighted sum to contributions:
//   s = 0: the eye subpath itself reached an emitter (or escaped to the background);
//   s = 1: next-event estimation, a fresh light sample connected to the vertex.
// Both are weighted against each other with the power heuristic. A vertex at depth k forms a
// path of k segments (s = 0) or k + 1 segments (s = 1), so s = 1 stops at depth max_depth − 1.

// Weight of the s = 0 technique for an emitter reached with pdf_fwd, where NEE would have
// had pdf_light (both solid angle at the previous vertex).
fn weight_emitter_hit(pdf_fwd: f32, pdf_light: f32) -> f32 {
    if pdf_fwd == 0.0 {
        return 1.0;   // after the camera or a delta lobe, NEE cannot form this path
    }
    return mis_power(pdf_fwd, pdf_light);
}

fn emitted_along_path(v: EyeVertex) -> vec3<f32> {
    let tri = bitcast<u32>(v.position.w);
    let beta = v.throughput.rgb;
    let pdf_fwd = v.throughput.w;
    if tri == INVALID {
        return beta * background_radiance() * weight_emitter_hit(pdf_fwd, background_light_pdf());
    }
    let m = materials[v.normals.z];
    if max3(m.emission.rgb) <= 0.0 {
        return vec3<f32>(0.0);
    }
    let ng = oct_decode(v.normals.y);
    let cos_l = dot(v.wo.xyz, ng);
    if cos_l <= 0.0 && m.double_sided == 0u {
        return vec3<f32>(0.0);
    }
    let light = bitcast<u32>(tri_geometry[3u * tri + 1u].w);
    var w = 1.0;
    if light != INVALID && pdf_fwd != 0.0 {
        w = mis_power(pdf_fwd, area_light_pdf(light, v.wo.w, cos_l));
    }
    return beta * m.emission.rgb * w;
}

fn next_event_estimate(v: EyeVertex, rng: ptr<function, Rng>) -> vec3<f32> {
    let m = materials[v.normals.z];
    if !bsdf_has_smooth_part(m) {
        return vec3<f32>(0.0);
    }
    let p = v.position.xyz;
    let wo = v.wo.xyz;
    let ng = oct_decode(v.normals.y);
    let front = dot(wo, ng) > 0.0;
    let side = select(-1.0, 1.0, front);
    let frame = frame_from_normal(side * oct_decode(v.normals.x));
    let ls = sample_light(p, rng_3d(rng));
    if ls.pdf <= 0.0 || max3(ls.li) <= 0.0 {
        return vec3<f32>(0.0);
    }
    // Reflection only: the light must be on wo's geometric side.
    if dot(ls.wi, ng) * side <= 0.0 {
        return vec3<f32>(0.0);
    }
    let wo_l = to_local(frame, wo);
    let wi_l = to_local(frame, ls.wi);
    let f = bsdf_eval_cos(m, wo_l, wi_l, front);
    if max3(f) <= 0.0 {
        return vec3<f32>(0.0);
    }
    let org = offset_ray_origin(p, side * ng);
    var occluded: bool;
    if ls.dist >= F32_MAX {
        occluded = trace_occluded(org, ls.wi, F32_MAX);
    } else {
        let d = ls.target_p - org;
        let dist = length(d);
        occluded = trace_occluded(org, d / dist, dist);
    }
    atomicAdd(&counters[1], 1u);
    if occluded {
        return vec3<f32>(0.0);
    }
    var w = 1.0;
    if !ls.is_delta {
        w = mis_power(ls.pdf, bsdf_pdf(m, wo_l, wi_l, front));
    }
    return v.throughput.rgb * f * ls.li * (w / ls.pdf);
}

@compute @workgroup_size(64)
fn connect_eye_vertices(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let index = flat_index(gid, groups);
    let local = index / params.max_depth;
    let slot = index % params.max_depth;
    if local >= params.pixel_count {
        return;
    }
    if slot >= eye_path_lengths[local] {
        contributions[index] = vec4<f32>(0.0);
        return;
    }
    let v = eye_vertices[index];
    var radiance = emitted_along_path(v);
    let depth = slot + 1u;
    if depth < params.max_depth && bitcast<u32>(v.position.w) != INVALID {
        var rng = rng_at(params.pixel_offset + local, params.iteration, params.seed, STREAM_CONNECT, 4u * slot);
        radiance += next_event_estimate(v, &rng);
    }
    contributions[index] = vec4<f32>(radiance, 0.0);
}
