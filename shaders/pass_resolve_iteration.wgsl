// Pass "resolve_iteration": once per iteration, over the whole image. A pixel's sample is its
// eye estimate plus the light-tracing splats it received (already divided by the light
// subpaths per iteration); the sample is folded into the running mean and the splat entry is
// cleared. With strategy images on, each technique's splat regions fold into their own means.
//
// The running mean is compensated. A plain f32 update, mean + (sample − mean)/n, loses every
// increment under half an ulp of the mean: after 1e5 iterations of samples that are mostly
// a little below the mean and rarely above it, the small increments are all lost and the
// mean drifts by 1e-3. Instead, accumulation_blocks holds per pixel a block base B (the mean
// at the last power-of-two sample count n₀) and the residual sum R = Σ_{k>n₀} (sample_k − B),
// so that mean = B + R/n exactly; R stays about σ√n in size, and its increments are never
// small next to it. The mean is rounded once per iteration (not accumulated), and B takes
// it at each power of two, whose rounding error is damped by n₀/n afterwards. Only sums and
// one division: nothing that relies on exact rounding (as Kahan's trick does), so a
// compiler's reassociation cannot undo it. `accumulation` keeps the mean, RGBA per pixel.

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
    let index = params.sample_index;
    let n = f32(index);
    var base = vec3<f32>(0.0);
    var residual = vec3<f32>(0.0);
    if index > 1u {
        let block = accumulation_blocks[pixel];
        base = block.rgb;
        residual = vec3<f32>(block.w, accumulation_residuals[pixel]);
    }
    residual += sample - base;
    let mean = base + residual / n;
    accumulation[pixel] = vec4<f32>(mean, 1.0);
    if (index & (index - 1u)) == 0u {
        base = mean;
        residual = vec3<f32>(0.0);
    }
    accumulation_blocks[pixel] = vec4<f32>(base, residual.x);
    accumulation_residuals[pixel] = residual.yz;
    if params.strategies != 0u {
        for (var r = 0u; r < 2u * params.strategies; r += 1u) {
            let value = splat_take((1u + r) * pixels + pixel);
            let i = r * pixels + pixel;
            let old = strategy_means[i].rgb;
            strategy_means[i] = vec4<f32>(old + (value - old) / n, 1.0);
        }
    }
}
