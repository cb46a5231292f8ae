// splat_fixed.wgsl: the atomic splat buffer in 64-bit fixed point, for adapters without
// SHADER_FLOAT32_ATOMIC. Each channel is a (low, high) pair of u32 atomics holding
// round(value · SPLAT_SCALE); an add that wraps the low word carries one into the high word,
// so the pair sums exactly as a u64 no matter how the adds interleave.
//   resolution: 1 / SPLAT_SCALE ≈ 9.5e-7 per splat (rounded to nearest);
//   range: 2^64 / SPLAT_SCALE ≈ 1.8e13 per entry and iteration.
// A splat whose scaled value is not finite or exceeds 2^63 is dropped and counted in
// COUNTER_SPLAT_OVERFLOWS. Entry index as in splat_float.wgsl. Needs bindings.wgsl.

@group(1) @binding(8) var<storage, read_write> splats: array<atomic<u32>>;

const SPLAT_SCALE: f32 = 1048576.0;          // 2^20
const TWO_POW_32: f32 = 4294967296.0;
const SPLAT_LIMIT: f32 = 9.2233720e18;       // 2^63

fn splat_add_channel(word: u32, value: f32) {
    let q = max(value, 0.0) * SPLAT_SCALE;
    if q <= 0.0 {
        return;
    }
    let high = floor(q / TWO_POW_32);
    // f32 has no value between 2^32 − 256 and 2^32, so the low word is clamped below 2^32.
    let low = u32(min(round(q - high * TWO_POW_32), 4294967040.0));
    let old = atomicAdd(&splats[word], low);
    var carry = u32(high);
    if old > 0xffffffffu - low {
        carry += 1u;
    }
    if carry != 0u {
        atomicAdd(&splats[word + 1u], carry);
    }
}

fn splat_add(entry: u32, c: vec3<f32>) {
    if !(max3(c) * SPLAT_SCALE < SPLAT_LIMIT) {
        atomicAdd(&counters[COUNTER_SPLAT_OVERFLOWS], 1u);
        return;
    }
    splat_add_channel(6u * entry, c.x);
    splat_add_channel(6u * entry + 2u, c.y);
    splat_add_channel(6u * entry + 4u, c.z);
}

fn splat_take_channel(word: u32) -> f32 {
    let low = atomicExchange(&splats[word], 0u);
    let high = atomicExchange(&splats[word + 1u], 0u);
    return (f32(high) * TWO_POW_32 + f32(low)) / SPLAT_SCALE;
}

fn splat_take(entry: u32) -> vec3<f32> {
    return vec3<f32>(splat_take_channel(6u * entry), splat_take_channel(6u * entry + 2u), splat_take_channel(6u * entry + 4u));
}
