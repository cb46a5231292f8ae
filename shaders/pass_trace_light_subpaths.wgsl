// Pass "trace_light_subpaths": params.light_path_count light subpaths for this wave. Each picks
// an emitter by power and samples an emitted ray (lights.wgsl sample_emission), then follows
// the adjoint BSDF (importance transport, with Veach's shading-normal correction) with Russian
// roulette. Slot 0 holds the emitter point of an area light (for s = 1, t = 1); slot k holds
// the k-th hit, for k < max_depth, with its throughput and the recursive MIS quantities.

@compute @workgroup_size(64)
fn trace_light_subpaths(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let local = flat_index(gid, groups);
    if local >= params.light_path_count {
        return;
    }
    let path = params.light_path_offset + local;
    var rng = rng_new(path, params.iteration, params.seed, STREAM_LIGHT);
    let h = params.mis_heuristic;
    let base = local * params.max_depth;

    let e = sample_emission(rng_3d(&rng), rng_3d(&rng), h);
    if !e.valid || max3(e.beta) <= 0.0 {
        light_vertices[base].normals.w = 0u;   // length 0 (bindings.wgsl)
        return;
    }
    // Slot 0: the emitter point, connectable to the camera only on an area light. Its
    // throughput is 1 / (its area pdf); the emitted radiance is looked up when it is used.
    var flags0 = 0u;
    if e.direct_pdf_a > 0.0 {
        flags0 = VERTEX_CONNECTABLE | VERTEX_EMITTER;
    }
    let n0 = oct_encode(e.normal);
    light_vertices[base] = PathVertex(
        vec4<f32>(e.point, bitcast<f32>(e.triangle)),
        vec4<f32>(vec3<f32>(1.0 / max(e.direct_pdf_a, 1e-30)), mis(1.0 / e.direct_pdf_a, h)),
        vec4<f32>(e.normal, 0.0),
        vec4<u32>(n0, n0, pack2x16unorm(e.barycentrics), flags0),
    );

    var count = 1u;
    var beta = e.beta;
    var mis_state = e.mis;
    var org = e.origin;
    var dir = e.dir;
    var from_infinity = e.from_infinity;
    // Russian roulette looks at the product of the BSDF weights, not at the flux itself.
    var scale = 1.0;
    var rays = 0u;

    for (var depth = 1u; depth < params.max_depth; depth += 1u) {
        let hit = trace_closest(org, dir, F32_MAX);
        rays += 1u;
        if hit.tri == INVALID {
            break;
        }
        let sp = surface_at(hit);
        let wo = -dir;
        mis_state = mis_after_segment(mis_state, hit.t, abs(dot(wo, sp.ng)), from_infinity, h);
        from_infinity = false;
        let m = shading_material(sp.material, hit.tri, sp.b);
        light_vertices[base + depth] = PathVertex(
            vec4<f32>(sp.p, bitcast<f32>(hit.tri)),
            vec4<f32>(beta, mis_state.dvcm),
            vec4<f32>(wo, mis_state.dvc),
            vec4<u32>(oct_encode(sp.ns), oct_encode(sp.ng), pack2x16unorm(sp.b), vertex_flags(m)),
        );
        count = depth + 1u;
        if depth + 1u == params.max_depth {
            break;
        }

        let sc = scatter(m, sp.p, sp.offset_scale, sp.ns, sp.ng, wo, rng_3d(&rng), MODE_IMPORTANCE, mis_state, h);
        if !sc.valid {
            break;
        }
        beta *= sc.weight;
        scale *= max3(sc.weight);
        mis_state = sc.mis;

        if depth >= params.rr_depth {
            let survive = min(scale, 0.95);
            if rng_1d(&rng) >= survive {
                break;
            }
            beta /= survive;
            scale /= survive;
        }
        if max3(beta) <= 0.0 {
            break;
        }
        org = sc.next_origin;
        dir = sc.wi;
    }
    // The length into slot 0's flags word (bindings.wgsl).
    light_vertices[base].normals.w = flags0 | (count << PATH_LENGTH_SHIFT);
    atomicAdd(&counters[COUNTER_RAYS_LIGHT], rays);
}
