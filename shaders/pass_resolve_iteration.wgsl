// Pass "resolve_iteration": once per iteration, over the whole image. A pixel's sample is its
// eye estimate plus the light-tracing splats it received (already divided by the light
// subpaths per iteration); the sample is folded into the running mean and the splat entry is
// cleared. With strategy images on, each technique's splat regions fold into their own means.

@compute @workgroup_size(64)
fn resolve_iteration(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let pixel = flat_index(gid, groups);
    let pixels = params.width * params.height;
    if pixel >= pixels {
        return;
    }
    var splat = splat_take(pixel);
    if !is_finite3(splat) {
        atomicAdd(&counters[COUNTER_NON_FINITE_SPLATS], 1u);
        splat = vec3<f32>(0.0);
    }
    let sample = eye_image[pixel].rgb + splat;
    let n = f32(params.sample_index);
    let mean = accumulation[pixel].rgb;
    accumulation[pixel] = vec4<f32>(mean + (sample - mean) / n, 1.0);
    if params.strategies != 0u {
        for (var r = 0u; r < 2u * params.strategies; r += 1u) {
            let value = splat_take((1u + r) * pixels + pixel);
            let i = r * pixels + pixel;
            let old = strategy_means[i].rgb;
            strategy_means[i] = vec4<f32>(old + (value - old) / n, 1.0);
        }
    }
}
