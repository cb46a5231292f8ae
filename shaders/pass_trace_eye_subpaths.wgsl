// Pass "trace_eye_subpaths": one eye subpath per pixel of the wave, from the pinhole camera
// through BSDF sampling with Russian roulette, up to params.max_depth vertices. Every vertex
// goes into eye_vertices (slot k = depth k+1) with its throughput and the recursive MIS
// quantities (mis.wgsl) that the connection pass needs; the path length goes into slot 0's
// flags word. No radiance is computed here.

fn camera_ray_direction(px: u32, py: u32, jitter: vec2<f32>) -> vec3<f32> {
    // Image rows are stored top first, so +y in NDC is row 0.
    let ndc_x = 2.0 * (f32(px) + jitter.x) / f32(params.width) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f32(py) + jitter.y) / f32(params.height);
    return normalize(params.cam_forward.xyz + ndc_x * params.cam_right.xyz + ndc_y * params.cam_up.xyz);
}

@compute @workgroup_size(64)
fn trace_eye_subpaths(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let local = flat_index(gid, groups);
    if local >= params.pixel_count {
        return;
    }
    let pixel = params.pixel_offset + local;
    let px = pixel % params.width;
    let py = pixel / params.width;
    var rng = rng_new(pixel, params.iteration, params.seed, STREAM_EYE);
    let h = params.mis_heuristic;

    var org = params.cam_origin.xyz;
    var dir = camera_ray_direction(px, py, rng_2d(&rng));
    var beta = vec3<f32>(1.0);
    var eta_scale = 1.0;
    // Light tracing competes only in BPT; its sample count enters the camera's MIS start.
    let light_paths = select(0.0, f32(params.light_paths), params.algorithm == ALGORITHM_BPT);
    var mis_state = mis_camera_start(camera_pdf_w(dir), light_paths, h);
    var count = 0u;
    let base = local * params.max_depth;
    var rays = 0u;
    // A ray that escapes to the background ends the path with a background vertex, written
    // after the loop.
    var escaped = false;

    for (var depth = 1u; depth <= params.max_depth; depth += 1u) {
        let hit = trace_closest(org, dir, F32_MAX);
        rays += 1u;
        if hit.tri == INVALID {
            escaped = HAS_BACKGROUND && params.background_light != INVALID;
            break;
        }
        let sp = surface_at(hit);
        let wo = -dir;
        mis_state = mis_after_segment(mis_state, hit.t, abs(dot(wo, sp.ng)), false, h);
        let m = shading_material(sp.material, hit.tri, sp.b);
        eye_vertices[base + count] = PathVertex(
            vec4<f32>(sp.p, bitcast<f32>(hit.tri)),
            vec4<f32>(beta, mis_state.dvcm),
            vec4<f32>(wo, mis_state.dvc),
            vec4<u32>(oct_encode(sp.ns), oct_encode(sp.ng), pack2x16unorm(sp.b), vertex_flags(m)),
        );
        count += 1u;
        if depth == params.max_depth {
            break;
        }

        let sc = scatter(m, sp.p, sp.offset_scale, sp.ns, sp.ng, wo, rng_3d(&rng), MODE_RADIANCE, mis_state, h);
        if !sc.valid {
            break;
        }
        beta *= sc.weight;
        eta_scale *= sc.eta * sc.eta;
        mis_state = sc.mis;

        if depth >= params.rr_depth {
            let survive = min(max3(beta) * eta_scale, 0.95);
            if rng_1d(&rng) >= survive {
                break;
            }
            beta /= survive;
        }
        if max3(beta) <= 0.0 {
            break;
        }
        org = sc.next_origin;
        dir = sc.wi;
    }
    if escaped {
        eye_vertices[base + count] = PathVertex(
            vec4<f32>(dir, f32_from_bits(INVALID)),
            vec4<f32>(beta, mis_state.dvcm),
            vec4<f32>(-dir, mis_state.dvc),
            vec4<u32>(0u),
        );
        count += 1u;
    }
    // The length into slot 0's flags word (bindings.wgsl), which holds no flags when the
    // subpath is empty.
    let flags0 = select(0u, eye_vertices[base].normals.w, count > 0u);
    eye_vertices[base].normals.w = flags0 | (count << PATH_LENGTH_SHIFT);
    atomicAdd(&counters[COUNTER_RAYS_EYE], rays);
}
