// Pass "trace_light_subpaths": params.light_path_count light subpaths for this wave. Each picks
// an emitter by power and samples an emitted ray (lights.wgsl sample_emission), then follows
// the adjoint BSDF (importance transport, with Veach's shading-normal correction) with Russian
// roulette. Slot 0 holds the emitter point of an area light (for s = 1, t = 1); slot k holds
// the k-th hit, for k < max_depth, with its throughput and the recursive MIS quantities.
// Each lane traces several subpaths one after another (lane i of n takes the wave's subpaths
// i, i + n, …; LIGHT_PATHS_PER_LANE in src/render/iterations.rs) and starts the next as soon
// as one ends, so that the lanes of a SIMD batch keep tracing rather than wait, masked, for
// the longest subpath of their batch (path regeneration). Which lane traces a subpath does
// not change it: its random numbers come from its index. A counter claimed with atomicAdd
// would balance better, but on lavapipe (Mesa 22.3) claims made in divergent control flow
// were lost (8168 of 8192 in a test). The eye pass does the same (EYE_PATHS_PER_LANE).

// A light subpath in flight: its state between bounces.
struct LightPath {
    local: u32,         // the subpath's index in the wave
    flags0: u32,        // slot 0's flags
    org: vec3<f32>,
    dir: vec3<f32>,
    beta: vec3<f32>,
    mis: MisState,
    from_infinity: bool,
    // Russian roulette looks at the product of the BSDF weights, not at the flux itself.
    scale: f32,
    depth: u32,         // of the vertex the next ray finds
}

// Starts light subpath `local` of the wave with its emitter point in slot 0; valid = false
// (and length 0) where the emitter sample has no power.
struct LightStart {
    path: LightPath,
    valid: bool,
}

fn start_light_path(local: u32, rng: ptr<function, Rng>) -> LightStart {
    let base = local * params.max_depth;
    let h = params.mis_heuristic;
    let e = sample_emission(rng_light_point(rng), rng_3d(rng), h);
    var path = LightPath(local, 0u, e.origin, e.dir, e.beta, e.mis, e.from_infinity, 1.0, 1u);
    if !e.valid || max3(e.beta) <= 0.0 {
        light_vertices[base].normals.w = 0u;   // length 0 (bindings.wgsl)
        return LightStart(path, false);
    }
    // Slot 0: the emitter point, connectable to the camera only on an area light. Its
    // throughput is 1 / (its area pdf); the emitted radiance is looked up when it is used.
    if e.direct_pdf_a > 0.0 {
        path.flags0 = VERTEX_CONNECTABLE | VERTEX_EMITTER;
    }
    let n0 = oct_encode(e.normal);
    light_vertices[base] = PathVertex(
        vec4<f32>(e.point, bitcast<f32>(e.triangle)),
        vec4<f32>(vec3<f32>(1.0 / max(e.direct_pdf_a, 1e-30)), mis(1.0 / e.direct_pdf_a, h)),
        vec4<f32>(e.normal, 0.0),
        vec4<u32>(n0, n0, pack2x16unorm(e.barycentrics), path.flags0),
    );
    return LightStart(path, true);
}

// The subpath's length (path.depth vertices) into slot 0's flags word (bindings.wgsl).
fn end_light_path(path: LightPath) {
    light_vertices[path.local * params.max_depth].normals.w = path.flags0 | (path.depth << PATH_LENGTH_SHIFT);
}

@compute @workgroup_size(64)
fn trace_light_subpaths(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let lanes = groups.x * groups.y * 64u;
    var next = flat_index(gid, groups);
    let h = params.mis_heuristic;
    var path: LightPath;
    var rng: Rng;   // the path's generator (a pointer to a struct member may not be passed)
    var tracing = false;
    var rays = 0u;
    loop {
        if !tracing {
            let local = next;
            next += lanes;
            if local >= params.light_path_count {
                break;
            }
            rng = rng_light_subpath(params.light_path_offset + local, params.iteration, params.seed, params.sampler);
            let start = start_light_path(local, &rng);
            path = start.path;
            tracing = start.valid && params.max_depth > 1u;
            if !tracing {
                if start.valid {
                    end_light_path(path);   // the emitter point alone (max_depth 1)
                }
                continue;
            }
        }
        let base = path.local * params.max_depth;
        let hit = trace_closest(path.org, path.dir, F32_MAX);
        rays += 1u;
        var ended = true;
        if hit.tri != INVALID {
            let sp = surface_at(hit);
            let wo = -path.dir;
            path.mis = mis_after_segment(path.mis, hit.t, abs(dot(wo, sp.ng)), path.from_infinity, h);
            path.from_infinity = false;
            let m = shading_material(sp.material, hit.tri, sp.b);
            light_vertices[base + path.depth] = PathVertex(
                vec4<f32>(sp.p, bitcast<f32>(hit.tri)),
                vec4<f32>(path.beta, path.mis.dvcm),
                vec4<f32>(wo, path.mis.dvc),
                vec4<u32>(oct_encode(sp.ns), oct_encode(sp.ng), pack2x16unorm(sp.b), vertex_flags(m)),
            );
            if path.depth + 1u < params.max_depth {
                let sc = scatter(m, sp.p, sp.offset_scale, sp.ns, sp.ng, wo, rng_3d(&rng), MODE_IMPORTANCE, path.mis, h);
                if sc.valid {
                    path.beta *= sc.weight;
                    path.scale *= max3(sc.weight);
                    path.mis = sc.mis;
                    var survives = true;
                    if path.depth >= params.rr_depth {
                        let survive = min(path.scale, 0.95);
                        survives = rng_1d(&rng) < survive;
                        path.beta /= survive;
                        path.scale /= survive;
                    }
                    if survives && max3(path.beta) > 0.0 {
                        ended = false;
                        path.org = sc.next_origin;
                        path.dir = sc.wi;
                    }
                }
            }
            path.depth += 1u;
        }
        if ended {
            end_light_path(path);
            tracing = false;
        }
    }
    atomicAdd(&counters[COUNTER_RAYS_LIGHT], rays);
}
