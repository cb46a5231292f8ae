// Pass "connect_eye_vertices": one invocation per (pixel, eye vertex). It evaluates every
// technique whose last eye vertex is this one, and writes their MIS-weighted sum to
// contributions. For an eye vertex at depth k (t = k + 1 vertices with the camera):
//   s = 0: the eye subpath itself reached an emitter (or escaped to the background);
//   s = 1: next-event estimation, a fresh light sample connected to the vertex;
//   s ≥ 2: BPT only, a connection to light vertex s − 1 of the light subpath paired with
//          this pixel, with a shadow ray, for every s with k + s ≤ max_depth.
// t = 1 is the splat pass's job. PT evaluates s ∈ {0, 1} with the same weights minus the
// techniques it lacks (mis.wgsl `connections`).
// Each technique with a shadow ray first becomes a ShadowQuery, held in a batch of up to
// SHADOW_BATCH. The workgroup then traces all its batches together, packed into its first
// lanes (shadow_ray_queue.wgsl), and each invocation adds its unoccluded techniques; a path
// longer than one batch takes further rounds. Batching took BPT's connection pass 15-20%
// below tracing inside each technique, and packing the batches 15% below that.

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

// SHADOW_BATCH, the shadow queries held before they are traced, is declared before this
// module by src/gpu/shaders.rs: 8 for BPT, 1 for PT (shadow_batch says why).

// s = 1: next-event estimation at eye vertex v. `b` is v's BSDF (vertex_bsdf), evaluated
// once per eye vertex for all its techniques: with textures it is the costly part.
fn next_event_query(v: PathVertex, b: VertexBsdf, rng: ptr<function, Rng>) -> ShadowQuery {
    let ls = sample_light(b.p, rng_3d(rng));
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
    return ShadowQuery(org, dist, d / dist, 1u, unweighted * w, unweighted);
}

// Russian roulette on a connection before its shadow ray. A connection worth less than this
// share of the pixel's running mean (luminance, MIS weight included) survives with
// probability worth / (share · mean) and is then divided by it, so the estimate stays
// unbiased, and each survivor adds exactly share · mean: the shadow rays saved are those of
// the connections that matter least. No roulette before a pixel has a mean.
const RR_CONNECTION_SHARE: f32 = 0.1;

fn connection_survival(pixel: u32, c: vec3<f32>) -> f32 {
    let threshold = RR_CONNECTION_SHARE * luminance(accumulation[pixel].rgb);
    let worth = luminance(c);
    if !(threshold > 0.0) || worth >= threshold {
        return 1.0;
    }
    return worth / threshold;
}

// s ≥ 2: eye vertex v connected to light vertex lv (not the emitter point); u: uniform, for
// the roulette.
fn connection_query(v: PathVertex, e: VertexBsdf, lv: PathVertex, pixel: u32, s: u32, u: f32) -> ShadowQuery {
    let l = vertex_bsdf(lv);
    let d = l.p - e.p;
    let dist2 = dot(d, d);
    // Coincident vertices: the geometry term has no finite value to offer.
    if !(dist2 > 1e-12 * max(dot(e.p, e.p), 1e-20)) {
        return NO_QUERY;
    }
    let dist = sqrt(dist2);
    let dir = d / dist;            // eye vertex → light vertex
    let cos_e = dot(dir, e.ng) * e.side;
    let cos_l = -dot(dir, l.ng) * l.side;
    let e_wi = to_local(e.frame, dir);
    let l_wi = to_local(l.frame, -dir);
    if !connectable_direction(e, cos_e, e_wi.z) || !connectable_direction(l, cos_l, l_wi.z) {
        return NO_QUERY;
    }
    let e_wo = to_local(e.frame, e.wo);
    let f_e = bsdf_eval_cos(e.m, e_wo, e_wi, e.front, MODE_RADIANCE);
    let l_wo = to_local(l.frame, l.wo);
    let f_l = bsdf_eval_cos(l.m, l_wo, l_wi, l.front, MODE_IMPORTANCE) * shading_normal_correction(l.wo, -dir, l.ns, l.ng);
    let unweighted = v.throughput.rgb * f_e * lv.throughput.rgb * f_l / dist2;
    if max3(unweighted) <= 0.0 {
        return NO_QUERY;
    }
    // The MIS weight first: a connection of weight 0, or one the roulette drops, needs no
    // shadow ray.
    let h = params.mis_heuristic;
    let eye_pdf_a = bsdf_pdf(e.m, e_wo, e_wi, e.front) * abs(cos_l) / dist2;
    let light_pdf_a = bsdf_pdf(l.m, l_wo, l_wi, l.front) * abs(cos_e) / dist2;
    let w = mis_weight_connection(vertex_mis_state(v), vertex_mis_state(lv), eye_pdf_a,
        bsdf_pdf(e.m, e_wi, e_wo, e.front), light_pdf_a, bsdf_pdf(l.m, l_wi, l_wo, l.front), h);
    if !(w > 0.0) {
        return NO_QUERY;
    }
    let q = connection_survival(pixel, unweighted * w);
    if u >= q {
        return NO_QUERY;
    }
    let org = offset_ray_origin(e.p, connection_offset_normal(e, cos_e), e.offset_scale);
    let target_p = offset_ray_origin(l.p, connection_offset_normal(l, cos_l), l.offset_scale);
    let seg = target_p - org;
    let seg_len = length(seg);
    return ShadowQuery(org, seg_len, seg / seg_len, s, unweighted * (w / q), unweighted / q);
}

// A round publishes up to SHADOW_BATCH rays per invocation (shadow_ray_queue.wgsl).
const SHADOW_QUEUE_RAYS: u32 = SHADOW_QUEUE_WORKGROUP * SHADOW_BATCH;
// Nonzero when some invocation has connections left for a further round.
var<workgroup> more_rounds: atomic<u32>;

@compute @workgroup_size(SHADOW_QUEUE_WORKGROUP)
fn connect_eye_vertices(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    // Pixel-major on purpose: a SIMD batch holds one pixel's eye vertices, which all connect
    // to the same light subpath, so their loads are coherent. Slot-major (neighbouring pixels
    // at one slot) measured 2× slower on lavapipe. The shadow rays are then packed across the
    // workgroup (shadow_ray_queue.wgsl), which is why no invocation returns early: all of them
    // meet at its barriers.
    let index = flat_index(gid, groups);
    let local = index / params.max_depth;
    let slot = index % params.max_depth;
    let pixel = params.pixel_offset + local;
    let depth = slot + 1u;
    let t = depth + 1u;
    let on_path = local < params.pixel_count && slot < eye_path_length(local);
    var radiance = vec3<f32>(0.0);
    var v: PathVertex;
    var b: VertexBsdf;
    var connectable = false;
    if on_path {
        v = eye_vertices[index];
        let hit = emitter_hit(v, depth);
        radiance = hit.radiance * hit.weight;
        if max3(hit.radiance) > 0.0 {
            record_strategy(pixel, 0u, t, radiance, hit.radiance);
        }
        connectable = bitcast<u32>(v.position.w) != INVALID && (v.normals.w & VERTEX_CONNECTABLE) != 0u;
    }
    var queries: array<ShadowQuery, SHADOW_BATCH>;
    var n = 0u;
    var j = 1u;
    var last = 0u;
    var lbase = 0u;
    var u0 = 0.0;
    if connectable {
        b = vertex_bsdf(v);
        if depth < params.max_depth {
            var rng = rng_at(pixel, params.iteration, params.seed, STREAM_CONNECT, 4u * slot);
            queries[0] = next_event_query(v, b, &rng);
            n = select(0u, 1u, queries[0].s != 0u);
        }
        if params.algorithm == ALGORITHM_BPT && params.light_path_count > 0u {
            let light_path = local % params.light_path_count;
            lbase = light_path * params.max_depth;
            // Light slot j holds s = j + 1 vertices; the path has depth + j + 1 ≤ max_depth segments.
            last = min(light_path_length(light_path), params.max_depth - depth);
            // One uniform per eye vertex, rotated by the golden ratio for each connection: each
            // is uniform, which is all the roulette needs.
            var rr = rng_at(pixel, params.iteration, params.seed, STREAM_CONNECT, 4u * slot + 3u);
            u0 = rng_1d(&rr);
        }
    }
    shadow_queue_clear(lid);
    workgroupBarrier();
    var shadow_rays = 0u;
    loop {
        // Fill this invocation's batch with connections and publish its rays.
        while n < SHADOW_BATCH && j < last {
            let lv = light_vertices[lbase + j];
            if (lv.normals.w & VERTEX_CONNECTABLE) != 0u {
                let q = connection_query(v, b, lv, pixel, j + 1u, fract(u0 + f32(j) * 0.618034));
                if q.s != 0u {
                    queries[n] = q;
                    n += 1u;
                }
            }
            j += 1u;
        }
        var first = 0u;
        if n > 0u {
            first = shadow_queue_reserve(n);
            for (var k = 0u; k < n; k += 1u) {
                let q = queries[k];
                shadow_queue_put(first + k, q.org, q.dir, q.t_max);
            }
        }
        workgroupBarrier();
        shadow_queue_trace(lid);
        if lid == 0u {
            atomicStore(&more_rounds, 0u);
        }
        workgroupBarrier();
        // Each owner adds its unoccluded techniques.
        for (var k = 0u; k < n; k += 1u) {
            if shadow_queue_unoccluded(first + k) {
                let q = queries[k];
                radiance += q.weighted;
                record_strategy(pixel, q.s, t, q.weighted, q.unweighted);
            }
        }
        shadow_rays += n;
        n = 0u;
        shadow_queue_clear(lid);
        if j < last {
            atomicStore(&more_rounds, 1u);
        }
        // A barrier too: every owner has read its results before the next round's rays.
        if workgroupUniformLoad(&more_rounds) == 0u {
            break;
        }
    }
    if on_path {
        contributions[index] = vec4<f32>(radiance, 0.0);
    } else if local < params.pixel_count {
        contributions[index] = vec4<f32>(0.0);
    }
    if shadow_rays > 0u {
        atomicAdd(&counters[COUNTER_RAYS_CONNECT], shadow_rays);
    }
}
