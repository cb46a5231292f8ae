// Pass "sum_eye_contributions": sums each pixel's per-vertex contributions into this
// iteration's eye estimate (every technique with t ≥ 2). A non-finite sum is counted in
// COUNTER_NON_FINITE_SAMPLES and replaced by zero, so one bad path cannot poison the image.

@compute @workgroup_size(64)
fn sum_eye_contributions(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let local = flat_index(gid, groups);
    if local >= params.pixel_count {
        return;
    }
    var sample = vec3<f32>(0.0);
    let base = local * params.max_depth;
    // Slots past the subpath's end hold an earlier iteration's values.
    let length = eye_path_length(local);
    for (var k = 0u; k < length; k += 1u) {
        sample += contributions[base + k].rgb;
    }
    if !is_finite3(sample) {
        atomicAdd(&counters[COUNTER_NON_FINITE_SAMPLES], 1u);
        sample = vec3<f32>(0.0);
    }
    eye_image[params.pixel_offset + local] = vec4<f32>(sample, 0.0);
}
