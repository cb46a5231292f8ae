// bench_rays.wgsl: `bidir bench-rays`, the throughput of ray queries alone. Each invocation
// reads one ray, makes one query (trace_closest or trace_occluded of scene.wgsl) and writes
// its answer; nothing else. Linked after the scene modules (group 0 and 1); group 2 is ours.

struct BenchRay {
    org: vec3<f32>,
    t_min: f32,     // always 0: the queries take hits in (0, t_max)
    dir: vec3<f32>,
    t_max: f32,
}

@group(2) @binding(0) var<storage, read> bench_rays: array<BenchRay>;
// Closest hit per ray: (bitcast t, triangle), triangle = INVALID on a miss.
@group(2) @binding(1) var<storage, read_write> bench_closest: array<vec2<u32>>;
// Any hit per ray: 1 when occluded, else 0.
@group(2) @binding(2) var<storage, read_write> bench_occluded: array<u32>;

// The ray of this invocation in the 2-D grid of 64-wide workgroups (pipelines.rs
// dispatch_size).
fn bench_ray_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * 64u;
}

@compute @workgroup_size(64)
fn bench_closest_hit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = bench_ray_index(gid, groups);
    if i >= arrayLength(&bench_rays) {
        return;
    }
    let r = bench_rays[i];
    let h = trace_closest(r.org, r.dir, r.t_max);
    bench_closest[i] = vec2<u32>(bitcast<u32>(h.t), h.tri);
}

@compute @workgroup_size(64)
fn bench_any_hit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = bench_ray_index(gid, groups);
    if i >= arrayLength(&bench_rays) {
        return;
    }
    let r = bench_rays[i];
    bench_occluded[i] = select(0u, 1u, trace_occluded(r.org, r.dir, r.t_max));
}
