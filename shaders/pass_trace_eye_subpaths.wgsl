// Pass "trace_eye_subpaths": one eye subpath per pixel of the wave, from the pinhole camera
// through BSDF sampling with Russian roulette, up to params.max_depth vertices. Every vertex
// goes into eye_vertices (slot k = depth k+1) with what the connection pass needs; the path
// length goes into eye_path_lengths. No radiance is computed here.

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

    var org = params.cam_origin.xyz;
    var dir = camera_ray_direction(px, py, rng_2d(&rng));
    var beta = vec3<f32>(1.0);
    // 0 marks a predecessor that no other technique can reach (the camera, a delta lobe).
    var pdf_fwd = 0.0;
    var eta_scale = 1.0;
    var count = 0u;
    let base = local * params.max_depth;
    var rays = 0u;

    for (var depth = 1u; depth <= params.max_depth; depth += 1u) {
        let hit = trace_closest(org, dir, F32_MAX);
        rays += 1u;
        if hit.tri == INVALID {
            if params.background_light != INVALID {
                eye_vertices[base + count] = EyeVertex(
                    vec4<f32>(dir, bitcast<f32>(INVALID)),
                    vec4<f32>(beta, pdf_fwd),
                    vec4<f32>(-dir, F32_MAX),
                    vec4<u32>(0u),
                );
                count += 1u;
            }
            break;
        }
        let sp = surface_at(hit);
        let wo = -dir;
        eye_vertices[base + count] = EyeVertex(
            vec4<f32>(sp.p, bitcast<f32>(hit.tri)),
            vec4<f32>(beta, pdf_fwd),
            vec4<f32>(wo, hit.t),
            vec4<u32>(oct_encode(sp.ns), oct_encode(sp.ng), sp.material, 0u),
        );
        count += 1u;
        if depth == params.max_depth {
            break;
        }

        // Continue by sampling the BSDF in the shading frame on wo's side.
        let front = dot(wo, sp.ng) > 0.0;
        let side = select(-1.0, 1.0, front);
        let frame = frame_from_normal(side * sp.ns);
        let m = materials[sp.material];
        let s = bsdf_sample(m, to_local(frame, wo), front, rng_3d(&rng), MODE_RADIANCE);
        if !s.valid {
            break;
        }
        let wi = to_world(frame, s.wi);
        // Reflection must stay on wo's geometric side, transmission must cross it: a shading
        // normal that disagrees with the geometry would otherwise leak light.
        let wi_side = dot(wi, sp.ng) * side;
        if wi_side == 0.0 || ((wi_side > 0.0) != (s.wi.z > 0.0)) {
            break;
        }
        beta *= s.weight;
        pdf_fwd = s.pdf;
        eta_scale *= s.eta * s.eta;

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
        org = offset_ray_origin(sp.p, select(-sp.ng, sp.ng, wi_side * side > 0.0));
        dir = wi;
    }
    eye_path_lengths[local] = count;
    atomicAdd(&counters[1], rays);
}
