// splat_fixed.wgsl: the atomic splat buffer in 64-bit fixed point, for adapters without
// SHADER_FLOAT32_ATOMIC. Each channel is a (low, high) pair of u32 atomics holding
// round(value · SPLAT_SCALE); an add that wraps the low word carries one into the high word,
// so the pair sums exactly as a u64 no matter how the adds interleave.
//   resolution: 1 / SPLAT_SCALE ≈ 9.5e-7 per splat (rounded to nearest);
//   range: 2^64 / SPLAT_SCALE ≈ 1.8e13 per entry and iteration.
// A splat whose scaled value is not finite or exceeds 2^63 is dropped and counted in
// COUNTER_SPLAT_OVERFLOWS. Entry index as in splat_float.wgsl. Needs bindings.wgsl.
// The pairs are split over two bindings so that neither needs more than 16 bytes per entry (a
// 3840×2160 image then fits lavapipe's and WebGPU's default 128 MiB bindings): binding 6
// holds R and G, binding 10 holds B.

@group(1) @binding(6) var<storage, read_write> splats: array<atomic<u32>>;
@group(1) @binding(10) var<storage, read_write> splats_blue: array<atomic<u32>>;

const SPLAT_SCALE: f32 = 1048576.0;          // 2^20
const TWO_POW_32: f32 = 4294967296.0;
const SPLAT_LIMIT: f32 = 9.2233720e18;       // 2^63

// round(value · SPLAT_SCALE) as (low, high) words; (0, 0) for nothing to add.
fn splat_fixed_words(value: f32) -> vec2<u32> {
    let q = max(value, 0.0) * SPLAT_SCALE;
    if q <= 0.0 {
        return vec2<u32>(0u);
    }
    let high = floor(q / TWO_POW_32);
    // f32 has no value between 2^32 − 256 and 2^32, so the low word is clamped below 2^32.
    return vec2<u32>(u32(min(round(q - high * TWO_POW_32), 4294967040.0)), u32(high));
}

// The carry into the high word of a pair whose low word was `old` before adding `low`.
fn splat_carry(old: u32, w: vec2<u32>) -> u32 {
    return w.y + select(0u, 1u, old > 0xffffffffu - w.x);
}

// Adds to the pair at `word` of `splats` (R, G).
fn splat_add_channel(word: u32, value: f32) {
    let w = splat_fixed_words(value);
    if all(w == vec2<u32>(0u)) {
        return;
    }
    let carry = splat_carry(atomicAdd(&splats[word], w.x), w);
    if carry != 0u {
        atomicAdd(&splats[word + 1u], carry);
    }
}

// Adds to the pair at `word` of `splats_blue` (B).
fn splat_add_blue(word: u32, value: f32) {
    let w = splat_fixed_words(value);
    if all(w == vec2<u32>(0u)) {
        return;
    }
    let carry = splat_carry(atomicAdd(&splats_blue[word], w.x), w);
    if carry != 0u {
        atomicAdd(&splats_blue[word + 1u], carry);
    }
}

fn splat_add(entry: u32, c: vec3<f32>) {
    if !(max3(c) * SPLAT_SCALE < SPLAT_LIMIT) {
        atomicAdd(&counters[COUNTER_SPLAT_OVERFLOWS], 1u);
        return;
    }
    splat_add_channel(4u * entry, c.x);
    splat_add_channel(4u * entry + 2u, c.y);
    splat_add_blue(2u * entry, c.z);
}

fn splat_fixed_value(low: u32, high: u32) -> f32 {
    return (f32(high) * TWO_POW_32 + f32(low)) / SPLAT_SCALE;
}

fn splat_take_channel(word: u32) -> f32 {
    let low = atomicExchange(&splats[word], 0u);
    return splat_fixed_value(low, atomicExchange(&splats[word + 1u], 0u));
}

fn splat_take(entry: u32) -> vec3<f32> {
    let low = atomicExchange(&splats_blue[2u * entry], 0u);
    let blue = splat_fixed_value(low, atomicExchange(&splats_blue[2u * entry + 1u], 0u));
    return vec3<f32>(splat_take_channel(4u * entry), splat_take_channel(4u * entry + 2u), blue);
}
