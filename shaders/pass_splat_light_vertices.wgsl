// Pass "splat_light_vertices": one invocation per (light subpath, light vertex), the t = 1
// technique. A connectable light vertex is connected to the pinhole with a shadow ray; its
// contribution lands, with atomics, in the splat entry of the pixel it projects into (no filter,
// DESIGN.md). Slot 0, the emitter point of an area light, gives s = 1, t = 1 (emitters seen
// directly in light tracing). Contributions are divided by the light subpaths per iteration,
// so the splat buffer holds this iteration's light-tracing estimate of each pixel.

// One camera ray at most per invocation (shadow_ray_queue.wgsl).
const SHADOW_QUEUE_RAYS: u32 = SHADOW_QUEUE_WORKGROUP;

// The t = 1 technique at light vertex lv: the unweighted contribution to pixel `pixel`, its
// MIS weight and the shadow ray to the camera, or valid = false where there is no ray to trace.
struct CameraConnection {
    valid: bool,
    pixel: u32,
    org: vec3<f32>,
    dist: f32,
    dir: vec3<f32>,
    weight: f32,
    unweighted: vec3<f32>,
}

const NO_CAMERA_CONNECTION = CameraConnection(false, 0u, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec3<f32>(0.0));

fn camera_connection(lv: PathVertex) -> CameraConnection {
    if (lv.normals.w & VERTEX_CONNECTABLE) == 0u {
        return NO_CAMERA_CONNECTION;
    }
    let p = lv.position.xyz;
    let cam = project_to_camera(p);
    if !cam.valid {
        return NO_CAMERA_CONNECTION;
    }
    let ng = oct_decode(lv.normals.y);
    let tri = bitcast<u32>(lv.position.w);
    let material = triangle_material(tri);
    let to_cam = cam.dir_to_camera;
    var unweighted: vec3<f32>;
    var w = 1.0;
    let cos_cam = dot(to_cam, ng);
    let camera_pdf_a = cam.pdf_w * abs(cos_cam) / (cam.dist * cam.dist);
    let n_light = f32(params.light_paths);
    let h = params.mis_heuristic;
    var side = 1.0;
    if (lv.normals.w & VERTEX_EMITTER) != 0u {
        // s = 1: Le towards the camera, over the area pdf of the emitter point.
        if cos_cam <= 0.0 && !material_double_sided(material) {
            return NO_CAMERA_CONNECTION;
        }
        side = select(-1.0, 1.0, cos_cam > 0.0);
        let le = emission_sampled_at(material, tri, vertex_barycentrics(lv));
        unweighted = le * lv.throughput.rgb * (camera_pdf_a / n_light);
        if params.algorithm == ALGORITHM_BPT {
            w = mis_weight_camera_connection(MisState(lv.throughput.w, 0.0), camera_pdf_a, n_light, 0.0, h);
        }
    } else {
        let b = vertex_bsdf(lv);
        let wi_l = to_local(b.frame, to_cam);
        if !connectable_direction(b, cos_cam * b.side, wi_l.z) {
            return NO_CAMERA_CONNECTION;
        }
        side = select(-1.0, 1.0, cos_cam > 0.0);
        let wo_l = to_local(b.frame, b.wo);
        let f = bsdf_eval_cos(b.m, wo_l, wi_l, b.front, MODE_IMPORTANCE) * shading_normal_correction(b.wo, to_cam, b.ns, b.ng);
        // W_e·G / cos at the vertex = camera_pdf_w / d² (the cosine is inside f).
        unweighted = lv.throughput.rgb * f * (cam.pdf_w / (cam.dist * cam.dist * n_light));
        if params.algorithm == ALGORITHM_BPT {
            w = mis_weight_camera_connection(MisState(lv.throughput.w, lv.wo.w), camera_pdf_a, n_light,
                bsdf_pdf(b.m, wi_l, wo_l, b.front), h);
        }
    }
    if max3(unweighted) <= 0.0 {
        return NO_CAMERA_CONNECTION;
    }
    let org = offset_ray_origin(p, side * ng, triangle_offset_scale(tri));
    let seg = params.cam_origin.xyz - org;
    let seg_len = length(seg);
    return CameraConnection(true, cam.pixel, org, seg_len, seg / seg_len, w, unweighted);
}

@compute @workgroup_size(SHADOW_QUEUE_WORKGROUP)
fn splat_light_vertices(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    // No invocation returns before the barriers below.
    let index = flat_index(gid, groups);
    let local = index / params.max_depth;
    let slot = index % params.max_depth;
    var c = NO_CAMERA_CONNECTION;
    if local < params.light_path_count && slot < light_path_length(local) {
        c = camera_connection(light_vertices[index]);
    }
    shadow_queue_clear(lid);
    workgroupBarrier();
    var ray = 0u;
    if c.valid {
        ray = shadow_queue_reserve(1u);
        shadow_queue_put(ray, c.org, c.dir, c.dist);
    }
    workgroupBarrier();
    shadow_queue_trace(lid);
    workgroupBarrier();
    if !c.valid {
        return;
    }
    atomicAdd(&counters[COUNTER_RAYS_SPLAT], 1u);
    if !shadow_queue_unoccluded(ray) {
        return;
    }
    let contribution = c.unweighted * c.weight;
    if !is_finite3(contribution) {
        atomicAdd(&counters[COUNTER_NON_FINITE_SPLATS], 1u);
        return;
    }
    if max3(contribution) > 0.0 {
        splat_add(c.pixel, contribution);
    }
    record_strategy(c.pixel, slot + 1u, 1u, contribution, c.unweighted);
}
