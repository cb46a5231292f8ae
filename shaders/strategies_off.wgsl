// strategies_off.wgsl: stands in for strategies.wgsl when the renderer was created without
// strategy images, so that their bookkeeping does not exist in the kernels at all.

const STRATEGY_TECHNIQUES: u32 = 0u;

fn record_strategy(pixel: u32, s: u32, t: u32, weighted: vec3<f32>, unweighted: vec3<f32>) {}
