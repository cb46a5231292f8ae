// direct_techniques.wgsl: the two techniques that end at an eye vertex without a light
// subpath, evaluated where the eye subpath is traced (pass_trace_eye_subpaths.wgsl), so that
// PT needs no connection pass at all:
//   s = 0: the eye subpath itself reached an emitter (or escaped to the background);
//   s = 1: next-event estimation, a fresh light sample connected to the vertex.
// The techniques with s ≥ 2 are BPT's connection pass. ShadowQuery is shared with that pass.
// Needs scene.wgsl, lights.wgsl, environment.wgsl, path_vertex.wgsl and a strategies module.

// s = 0 at eye vertex v at depth `depth`: the unweighted estimate and its MIS weight.
struct EmitterHit {
    radiance: vec3<f32>,
    weight: f32,
}

fn emitter_hit(v: PathVertex, depth: u32) -> EmitterHit {
    let tri = bitcast<u32>(v.position.w);
    let beta = v.throughput.rgb;
    let h = params.mis_heuristic;
    let connections = params.algorithm == ALGORITHM_BPT;
    if tri == INVALID {
        // No technique splats the background itself, so a directly seen background has weight 1.
        // v.position.xyz is the escape direction.
        let dir = v.position.xyz;
        var w = 1.0;
        if depth > 1u {
            w = mis_weight_emitter_hit(vertex_mis_state(v), background_light_pdf(dir), background_emission_pdf_w(dir), connections, h);
        }
        return EmitterHit(beta * background_radiance(dir), w);
    }
    let material = triangle_material(tri);
    if max3(packed_material(material).emission.rgb) <= 0.0 {
        return EmitterHit(vec3<f32>(0.0), 0.0);
    }
    let ng = oct_decode(v.normals.y);
    let cos_l = dot(v.wo.xyz, ng);
    if cos_l <= 0.0 && !material_double_sided(material) {
        return EmitterHit(vec3<f32>(0.0), 0.0);
    }
    let light = bitcast<u32>(tri_geometry_at(3u * tri + 1u).w);
    var w = 1.0;
    if HAS_AREA_LIGHTS && light != INVALID {
        let direct_pdf_a = area_light_pdf_a(light);
        let emission_pdf_w = direct_pdf_a * area_emission_pdf_dir(load_light(light).double_sided, cos_l);
        w = mis_weight_emitter_hit(vertex_mis_state(v), direct_pdf_a, emission_pdf_w, connections, h);
    }
    return EmitterHit(beta * emission_at(material, tri, vertex_barycentrics(v)), w);
}

// A technique's shadow ray (org towards dir, hits in (0, t_max)) and what it adds to the
// pixel when the ray is unoccluded: MIS-weighted and not (for the strategy images). s = 0
// where there is no ray to trace.
struct ShadowQuery {
    org: vec3<f32>,
    t_max: f32,
    dir: vec3<f32>,
    s: u32,
    weighted: vec3<f32>,
    unweighted: vec3<f32>,
}

const NO_QUERY = ShadowQuery(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0u, vec3<f32>(0.0), vec3<f32>(0.0));

// s = 1: next-event estimation at eye vertex v. `b` is v's BSDF (vertex_bsdf).
fn next_event_query(v: PathVertex, b: VertexBsdf, rng: ptr<function, Rng>) -> ShadowQuery {
    let ls = sample_light(b.p, rng_light_point(rng));
    if ls.pdf <= 0.0 || max3(ls.li) <= 0.0 {
        return NO_QUERY;
    }
    // On wo's geometric side, or across the surface for a transmitting BSDF.
    let cos_g = dot(ls.wi, b.ng) * b.side;
    let wi_l = to_local(b.frame, ls.wi);
    if !connectable_direction(b, cos_g, wi_l.z) {
        return NO_QUERY;
    }
    let wo_l = to_local(b.frame, b.wo);
    let f = bsdf_eval_cos(b.m, wo_l, wi_l, b.front, MODE_RADIANCE);
    if max3(f) <= 0.0 {
        return NO_QUERY;
    }
    var bsdf_pdf_w = 0.0;
    if !ls.is_delta {
        bsdf_pdf_w = bsdf_pdf(b.m, wo_l, wi_l, b.front);
    }
    let w = mis_weight_light_sample(vertex_mis_state(v), bsdf_pdf_w, ls.pdf, ls.emission_pdf_ratio * abs(cos_g),
        bsdf_pdf(b.m, wi_l, wo_l, b.front), params.algorithm == ALGORITHM_BPT, params.mis_heuristic);
    let unweighted = v.throughput.rgb * f * ls.li / ls.pdf;
    let org = offset_ray_origin(b.p, connection_offset_normal(b, cos_g), b.offset_scale);
    if ls.dist >= F32_MAX {
        return ShadowQuery(org, F32_MAX, ls.wi, 1u, unweighted * w, unweighted);
    }
    let d = ls.target_p - org;
    let dist = length(d);
    return ShadowQuery(org, dist * SHADOW_RAY_END, d / dist, 1u, unweighted * w, unweighted);
}

// What technique s = 0 adds to `pixel` at eye vertex v in slot `slot` (depth slot + 1),
// MIS-weighted, with the strategy images recorded.
fn emitter_technique(v: PathVertex, pixel: u32, slot: u32) -> vec3<f32> {
    let hit = emitter_hit(v, slot + 1u);
    let radiance = hit.radiance * hit.weight;
    if max3(hit.radiance) > 0.0 {
        record_strategy(pixel, 0u, slot + 2u, radiance, hit.radiance);
    }
    return radiance;
}

// What technique s = 1 adds at eye vertex v (BSDF b) in slot `slot`, the same way, its
// shadow ray traced here; `rays` counts it. v must be connectable (VERTEX_CONNECTABLE).
fn next_event_technique(v: PathVertex, b: VertexBsdf, pixel: u32, slot: u32, rays: ptr<function, u32>) -> vec3<f32> {
    if slot + 1u >= params.max_depth {
        return vec3<f32>(0.0);
    }
    var rng = rng_at(pixel, params.iteration, params.seed, STREAM_CONNECT, 4u * slot, params.sampler);
    let q = next_event_query(v, b, &rng);
    if q.s == 0u {
        return vec3<f32>(0.0);
    }
    *rays += 1u;
    if trace_occluded(q.org, q.dir, q.t_max) {
        return vec3<f32>(0.0);
    }
    record_strategy(pixel, 1u, slot + 2u, q.weighted, q.unweighted);
    return q.weighted;
}
