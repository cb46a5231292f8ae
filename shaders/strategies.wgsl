// strategies.wgsl: the strategy images. With params.strategies set, every technique (s,t) of a
// path with k = s + t − 1 segments, 2 ≤ k ≤ 5, also adds its MIS-weighted and its unweighted
// contribution to splat regions of its own; the resolve pass folds them into running means in
// strategy_means. Technique index: (k − 2)(k + 3)/2 + s, so k = 2 holds 0..2 and k = 5 holds
// 12..17. Only techniques strategy_first .. strategy_first + strategies − 1 are recorded (all
// 18 for `bidir render --strategies`, one path length in the viewer), in regions of their own
// from 1 up. Needs a splat module.

const STRATEGY_MIN_K: u32 = 2u;
const STRATEGY_MAX_K: u32 = 5u;
const STRATEGY_TECHNIQUES: u32 = 18u;

fn strategy_technique(s: u32, t: u32) -> u32 {
    let k = s + t - 1u;
    return (k - 2u) * (k + 3u) / 2u + s;
}

// Splat region of a recorded technique's weighted (unweighted = false) or unweighted image.
fn strategy_region(technique: u32, unweighted: bool) -> u32 {
    return 1u + 2u * (technique - params.strategy_first) + select(0u, 1u, unweighted);
}

fn record_strategy(pixel: u32, s: u32, t: u32, weighted: vec3<f32>, unweighted: vec3<f32>) {
    if params.strategies == 0u {
        return;
    }
    let k = s + t - 1u;
    if k < STRATEGY_MIN_K || k > STRATEGY_MAX_K {
        return;
    }
    if !is_finite3(weighted) || !is_finite3(unweighted) {
        return;
    }
    let pixels = params.width * params.height;
    let technique = strategy_technique(s, t);
    if technique < params.strategy_first || technique >= params.strategy_first + params.strategies {
        return;
    }
    splat_add(strategy_region(technique, false) * pixels + pixel, weighted);
    splat_add(strategy_region(technique, true) * pixels + pixel, unweighted);
}
