// shadow_ray_queue.wgsl: a workgroup's shadow rays, packed before they are traced. In the
// connection and splat passes an invocation is one slot of a path, and most slots lie past the
// end of their path or make no ray, so rays traced in place filled about a quarter of the SIMD
// lanes. Instead each invocation publishes its rays here, the whole workgroup traces them
// packed into its first lanes, and each owner reads back which of its rays were occluded.
// The pass declares SHADOW_QUEUE_RAYS (the most rays one round publishes) and calls, all
// invocations alike: shadow_queue_clear, a barrier, shadow_queue_reserve and _put, a barrier,
// shadow_queue_trace, a barrier, shadow_queue_unoccluded. 28 bytes a ray keep the connection
// pass's 512 rays within WebGPU's 16 KiB of workgroup memory. Needs scene.wgsl.

const SHADOW_QUEUE_WORKGROUP: u32 = 64u;   // the @workgroup_size of the passes that use the queue
// Origin and t_max of each ray; t_max becomes -1 once the ray is found occluded.
var<workgroup> shadow_queue_origin: array<vec4<f32>, SHADOW_QUEUE_RAYS>;
var<workgroup> shadow_queue_dir: array<f32, 3u * SHADOW_QUEUE_RAYS>;
var<workgroup> shadow_queue_count: atomic<u32>;

fn shadow_queue_clear(lid: u32) {
    if lid == 0u {
        atomicStore(&shadow_queue_count, 0u);
    }
}

// The first of n entries for this invocation's rays.
fn shadow_queue_reserve(n: u32) -> u32 {
    return atomicAdd(&shadow_queue_count, n);
}

fn shadow_queue_put(i: u32, org: vec3<f32>, dir: vec3<f32>, t_max: f32) {
    shadow_queue_origin[i] = vec4<f32>(org, t_max);
    shadow_queue_dir[3u * i] = dir.x;
    shadow_queue_dir[3u * i + 1u] = dir.y;
    shadow_queue_dir[3u * i + 2u] = dir.z;
}

// Traces every published ray (any hit), lane lid taking rays lid, lid + 64, ...
fn shadow_queue_trace(lid: u32) {
    let count = atomicLoad(&shadow_queue_count);
    for (var r = lid; r < count; r += SHADOW_QUEUE_WORKGROUP) {
        let o = shadow_queue_origin[r];
        let d = vec3<f32>(shadow_queue_dir[3u * r], shadow_queue_dir[3u * r + 1u], shadow_queue_dir[3u * r + 2u]);
        if trace_occluded(o.xyz, d, o.w) {
            shadow_queue_origin[r].w = -1.0;
        }
    }
}

fn shadow_queue_unoccluded(i: u32) -> bool {
    return shadow_queue_origin[i].w >= 0.0;
}
