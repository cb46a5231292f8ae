// Pass "trace_eye_subpaths": one eye subpath per pixel of the wave, from the pinhole camera
// through BSDF sampling with Russian roulette, up to params.max_depth vertices. The techniques
// s = 0 and s = 1 of each vertex are evaluated here, the next-event shadow ray included
// (direct_techniques.wgsl). For PT that is the whole estimate, written to eye_image. For BPT
// every vertex goes into eye_vertices (slot k = depth k+1) with its throughput and the
// recursive MIS quantities (mis.wgsl) that the connection pass needs, its s = 0 and s = 1 into
// its slot of contributions, and the path length into slot 0's flags word. Evaluating them
// here spares PT the connection and sum passes (one invocation per slot, most past the path's
// end, each reading its vertex back): PT samples/s +38% on lavapipe, the image the same bit
// for bit.

fn camera_ray_direction(px: u32, py: u32, jitter: vec2<f32>) -> vec3<f32> {
    // Image rows are stored top first, so +y in NDC is row 0.
    let ndc_x = 2.0 * (f32(px) + jitter.x) / f32(params.width) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f32(py) + jitter.y) / f32(params.height);
    return normalize(params.cam_forward.xyz + ndc_x * params.cam_right.xyz + ndc_y * params.cam_up.xyz);
}

// An eye subpath in flight. Each lane traces several, one after another (lane i of n takes the
// wave's pixels i, i + n, …; EYE_PATHS_PER_LANE in src/render/iterations.rs), and starts the
// next as soon as one ends, so that the lanes of a SIMD batch keep tracing instead of waiting,
// masked, for the longest path of their batch (path regeneration, Novák, Havran & Dachsbacher
// 2010). Every random number of a path comes from its pixel, so which lane traces it does not
// change the image. A counter claimed with atomicAdd instead would balance better, but on
// lavapipe (Mesa 22.3) claims made in divergent control flow were lost: 8168 of 8192.
struct EyePath {
    local: u32,         // the pixel's index in the wave
    pixel: u32,
    org: vec3<f32>,
    dir: vec3<f32>,
    beta: vec3<f32>,
    eta_scale: f32,
    mis: MisState,
    depth: u32,         // of the vertex the next ray finds
    count: u32,         // vertices so far
    sample: vec3<f32>,  // PT: the techniques s = 0 and s = 1 of the vertices so far
}

// The path of the wave's pixel `local`, its camera ray drawn from rng (its pixel's generator).
fn start_eye_path(local: u32, light_paths: f32, rng: ptr<function, Rng>) -> EyePath {
    let pixel = params.pixel_offset + local;
    let dir = camera_ray_direction(pixel % params.width, pixel / params.width, rng_2d(rng));
    return EyePath(local, pixel, params.cam_origin.xyz, dir, vec3<f32>(1.0), 1.0,
        mis_camera_start(camera_pdf_w(dir), light_paths, params.mis_heuristic), 1u, 0u, vec3<f32>(0.0));
}

@compute @workgroup_size(64)
fn trace_eye_subpaths(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let lane = flat_index(gid, groups);
    let lanes = groups.x * groups.y * 64u;
    var next = lane;
    let h = params.mis_heuristic;
    // Light tracing competes only in BPT; its sample count enters the camera's MIS start.
    let light_paths = select(0.0, f32(params.light_paths), params.algorithm == ALGORITHM_BPT);
    // BPT's connection pass reads the vertices back, and adds to each vertex's contribution;
    // PT needs neither, and sums its sample here.
    let keeps_vertices = params.algorithm == ALGORITHM_BPT;
    var path: EyePath;
    var rng: Rng;   // the path's generator (a pointer to a struct member may not be passed)
    var tracing = false;
    var rays = 0u;
    loop {
        if !tracing {
            let local = next;
            next += lanes;
            if local >= params.pixel_count {
                break;
            }
            rng = rng_new(params.pixel_offset + local, params.iteration, params.seed, STREAM_EYE, params.sampler);
            path = start_eye_path(local, light_paths, &rng);
            tracing = true;
        }
        let base = path.local * params.max_depth;
        let hit = trace_closest(path.org, path.dir, F32_MAX);
        rays += 1u;
        var ended = true;
        // A ray that escapes to the background ends the path with a background vertex.
        var escaped = false;
        if hit.tri == INVALID {
            escaped = HAS_BACKGROUND && params.background_light != INVALID;
        } else {
            let sp = surface_at(hit);
            let wo = -path.dir;
            path.mis = mis_after_segment(path.mis, hit.t, abs(dot(wo, sp.ng)), false, h);
            let m = shading_material(sp.material, hit.tri, sp.b);
            let v = PathVertex(
                vec4<f32>(sp.p, bitcast<f32>(hit.tri)),
                vec4<f32>(path.beta, path.mis.dvcm),
                vec4<f32>(wo, path.mis.dvc),
                vec4<u32>(oct_encode(sp.ns), oct_encode(sp.ng), pack2x16unorm(sp.b), vertex_flags(m)),
            );
            var direct = emitter_technique(v, path.pixel, path.count);
            if (v.normals.w & VERTEX_CONNECTABLE) != 0u {
                // The exact surface, not the stored vertex's quantised normals and barycentrics.
                let b = surface_bsdf(m, sp.p, sp.ns, sp.ng, wo, sp.offset_scale);
                direct += next_event_technique(v, b, path.pixel, path.count, &rays);
            }
            if keeps_vertices {
                eye_vertices[base + path.count] = v;
                contributions[base + path.count] = vec4<f32>(direct, 0.0);
            }
            path.sample += direct;
            path.count += 1u;
            if path.depth < params.max_depth {
                let sc = scatter(m, sp.p, sp.offset_scale, sp.ns, sp.ng, wo, rng_3d(&rng), MODE_RADIANCE, path.mis, h);
                if sc.valid {
                    path.beta *= sc.weight;
                    path.eta_scale *= sc.eta * sc.eta;
                    path.mis = sc.mis;
                    var survives = true;
                    if path.depth >= params.rr_depth {
                        let survive = min(max3(path.beta) * path.eta_scale, 0.95);
                        survives = rng_1d(&rng) < survive;
                        path.beta /= survive;
                    }
                    if survives && max3(path.beta) > 0.0 {
                        ended = false;
                        path.org = sc.next_origin;
                        path.dir = sc.wi;
                        path.depth += 1u;
                    }
                }
            }
        }
        if ended {
            if escaped {
                let v = PathVertex(
                    vec4<f32>(path.dir, f32_from_bits(INVALID)),
                    vec4<f32>(path.beta, path.mis.dvcm),
                    vec4<f32>(-path.dir, path.mis.dvc),
                    vec4<u32>(0u),
                );
                let direct = emitter_technique(v, path.pixel, path.count);
                if keeps_vertices {
                    eye_vertices[base + path.count] = v;
                    contributions[base + path.count] = vec4<f32>(direct, 0.0);
                }
                path.sample += direct;
                path.count += 1u;
            }
            finish_eye_path(path, keeps_vertices);
            tracing = false;
        }
    }
    atomicAdd(&counters[COUNTER_RAYS_EYE], rays);
}

// A path's end: for BPT its length into slot 0's flags word (bindings.wgsl), which holds no
// flags when the subpath is empty; for PT its sample (the sum pass's job for BPT).
fn finish_eye_path(path: EyePath, keeps_vertices: bool) {
    let base = path.local * params.max_depth;
    if keeps_vertices {
        let flags0 = select(0u, eye_vertices[base].normals.w, path.count > 0u);
        eye_vertices[base].normals.w = flags0 | (path.count << PATH_LENGTH_SHIFT);
    } else {
        var sample = path.sample;
        if !is_finite3(sample) {
            atomicAdd(&counters[COUNTER_NON_FINITE_SAMPLES], 1u);
            sample = vec3<f32>(0.0);
        }
        eye_image[path.pixel] = vec4<f32>(sample, 0.0);
    }
}
