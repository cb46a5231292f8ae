// Pass "connect_eye_vertices" (BPT only): one invocation per (pixel, eye vertex). It adds the
// techniques with s ≥ 2 whose last eye vertex is this one to what the eye pass left in
// contributions (s = 0 and s = 1, direct_techniques.wgsl): for an eye vertex at depth k
// (t = k + 1 vertices with the camera), a connection to light vertex s − 1 of the light
// subpath paired with this pixel, with a shadow ray, for every s with k + s ≤ max_depth, or
// for params.connections of them drawn at random (below). t = 1 is the splat pass's job.
// Each connection with a shadow ray first becomes a ShadowQuery, held in a batch of up to
// SHADOW_BATCH. The workgroup then traces all its batches together, packed into its first
// lanes (shadow_ray_queue.wgsl), and each invocation adds its unoccluded techniques; a path
// longer than one batch takes further rounds. Batching took BPT's connection pass 15-20%
// below tracing inside each technique, and packing the batches 15% below that.

// Shadow queries held before they are traced: the connections of an eye vertex at depth 1
// of a depth-8 path fit in one batch.
const SHADOW_BATCH: u32 = 8u;

// Russian roulette on a connection before its shadow ray. A connection worth less than this
// share of the pixel's running mean (luminance, MIS weight included) survives with
// probability worth / (share · mean) and is then divided by it, so the estimate stays
// unbiased, and each survivor adds exactly share · mean: the shadow rays saved are those of
// the connections that matter least. No roulette before a pixel has a mean.
const RR_CONNECTION_SHARE: f32 = 0.1;

// The roulette's threshold for `pixel`, read once per eye vertex rather than per connection.
fn connection_threshold(pixel: u32) -> f32 {
    return RR_CONNECTION_SHARE * luminance(accumulation[pixel].rgb);
}

fn connection_survival(threshold: f32, c: vec3<f32>) -> f32 {
    let worth = luminance(c);
    if !(threshold > 0.0) || worth >= threshold {
        return 1.0;
    }
    return worth / threshold;
}

// s ≥ 2: eye vertex v connected to light vertex lv (not the emitter point), its contribution
// multiplied by `scale` (the connection's inverse selection probability); u: uniform, for
// the roulette.
fn connection_query(v: PathVertex, e: VertexBsdf, lv: PathVertex, scale: f32, threshold: f32, s: u32, u: f32) -> ShadowQuery {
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
    let unweighted = scale * v.throughput.rgb * f_e * lv.throughput.rgb * f_l / dist2;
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
    let q = connection_survival(threshold, unweighted * w);
    if u >= q {
        return NO_QUERY;
    }
    let org = offset_ray_origin(e.p, connection_offset_normal(e, cos_e), e.offset_scale);
    let target_p = offset_ray_origin(l.p, connection_offset_normal(l, cos_l), l.offset_scale);
    let seg = target_p - org;
    let seg_len = length(seg);
    return ShadowQuery(org, seg_len * SHADOW_RAY_END, seg / seg_len, s, unweighted * (w / q), unweighted / q);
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
        radiance = contributions[index].rgb;
        connectable = bitcast<u32>(v.position.w) != INVALID && (v.normals.w & VERTEX_CONNECTABLE) != 0u;
    }
    var queries: array<ShadowQuery, SHADOW_BATCH>;
    var n = 0u;
    var made = 0u;          // connections evaluated so far
    var count = 0u;         // connections to evaluate
    var candidates = 0u;    // light slots 1 ..= candidates
    var scale = 1.0;
    var u_pick = 0.0;
    var last = 0u;
    var lbase = 0u;
    var u0 = 0.0;
    var threshold = 0.0;
    if connectable {
        b = vertex_bsdf(v);
        if params.light_path_count > 0u {
            let light_path = local % params.light_path_count;
            lbase = light_path * params.max_depth;
            // Light slot j holds s = j + 1 vertices; the path has depth + j + 1 ≤ max_depth segments.
            last = min(light_path_length(light_path), params.max_depth - depth);
            // One uniform per eye vertex, rotated by the golden ratio for each connection: each
            // is uniform, which is all the roulette needs.
            // Independent with either sampler: the roulette's threshold follows the pixel's
            // running mean, which a stratified sequence's earlier samples tie to its next one.
            var rr = rng_at(pixel, params.iteration, params.seed, STREAM_CONNECT, 4u * slot + 3u, SAMPLER_INDEPENDENT);
            u0 = rng_1d(&rr);
            threshold = connection_threshold(pixel);
            // Connection subsampling: with params.connections = c below the light slots there
            // are, c of them are drawn stratified (one from each c-th of the slots) and each is
            // weighted by slots / c, so that every slot's expected weight is 1 and the estimate
            // stays unbiased, with the MIS weights of full BPT (they still sum to 1 over the
            // techniques). c = 0, every light vertex, is the default (RenderSettings).
            candidates = select(0u, last - 1u, last > 1u);
            count = candidates;
            if params.connections > 0u && params.connections < candidates {
                count = params.connections;
                scale = f32(candidates) / f32(count);
                u_pick = rng_1d(&rr);
            }
        }
    }
    shadow_queue_clear(lid);
    workgroupBarrier();
    var shadow_rays = 0u;
    loop {
        // Fill this invocation's batch with connections and publish its rays.
        while n < SHADOW_BATCH && made < count {
            var j = 1u + made;
            if count < candidates {
                j = 1u + min(u32((f32(made) + u_pick) * scale), candidates - 1u);
            }
            let lv = light_vertices[lbase + j];
            if (lv.normals.w & VERTEX_CONNECTABLE) != 0u {
                let q = connection_query(v, b, lv, scale, threshold, j + 1u, fract(u0 + f32(j) * 0.618034));
                if q.s != 0u {
                    queries[n] = q;
                    n += 1u;
                }
            }
            made += 1u;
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
        if made < count {
            atomicStore(&more_rounds, 1u);
        }
        // A barrier too: every owner has read its results before the next round's rays.
        if workgroupUniformLoad(&more_rounds) == 0u {
            break;
        }
    }
    if on_path {
        contributions[index] = vec4<f32>(radiance, 0.0);
    }
    if shadow_rays > 0u {
        atomicAdd(&counters[COUNTER_RAYS_CONNECT], shadow_rays);
    }
}
