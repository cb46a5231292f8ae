// Pass "accumulate_iteration": sums each pixel's per-vertex contributions into this
// iteration's sample and folds it into the running mean. A non-finite sample is counted in
// counters[0] and replaced by zero, so one bad path cannot poison the image.

@compute @workgroup_size(64)
fn accumulate_iteration(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let local = flat_index(gid, groups);
    if local >= params.pixel_count {
        return;
    }
    var sample = vec3<f32>(0.0);
    let base = local * params.max_depth;
    for (var k = 0u; k < params.max_depth; k += 1u) {
        sample += contributions[base + k].rgb;
    }
    if !is_finite3(sample) {
        atomicAdd(&counters[0], 1u);
        sample = vec3<f32>(0.0);
    }
    let pixel = params.pixel_offset + local;
    let mean = accumulation[pixel].rgb;
    accumulation[pixel] = vec4<f32>(mean + (sample - mean) / f32(params.sample_index), 1.0);
}
