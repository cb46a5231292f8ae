// rng.wgsl: counter-based random numbers. Each value is a hash of (pixel, iteration, seed,
// stream·2^16 + dimension), so the same seed gives the same image and any sample can be
// regenerated without state. Hash: pcg4d (Jarzynski & Olano, JCGT 2020). Pure: no bindings.

struct Rng {
    key: vec3<u32>,
    counter: u32,
}

// Streams keep the passes' dimensions apart.
const STREAM_EYE: u32 = 1u;
const STREAM_CONNECT: u32 = 2u;
const STREAM_LIGHT: u32 = 3u;
const STREAM_SPLAT: u32 = 4u;
const STREAM_TEST: u32 = 15u;

fn pcg4d(v_in: vec4<u32>) -> vec4<u32> {
    var v = v_in * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v = v ^ (v >> vec4<u32>(16u));
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

fn rng_new(pixel: u32, iteration: u32, seed: u32, stream: u32) -> Rng {
    return Rng(vec3<u32>(pixel, iteration, seed), stream << 16u);
}

fn rng_at(pixel: u32, iteration: u32, seed: u32, stream: u32, dimension: u32) -> Rng {
    return Rng(vec3<u32>(pixel, iteration, seed), (stream << 16u) + dimension);
}

// Four independent 32-bit values at the current dimension; advances by one dimension.
fn rng_next4(r: ptr<function, Rng>) -> vec4<u32> {
    let h = pcg4d(vec4<u32>((*r).key, (*r).counter));
    (*r).counter += 1u;
    return h;
}

fn u32_to_unit(x: u32) -> f32 {
    // 24 high bits: uniform in [0, 1) with every value exactly representable.
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

fn rng_1d(r: ptr<function, Rng>) -> f32 {
    return u32_to_unit(rng_next4(r).x);
}

fn rng_2d(r: ptr<function, Rng>) -> vec2<f32> {
    let h = rng_next4(r);
    return vec2<f32>(u32_to_unit(h.x), u32_to_unit(h.y));
}

fn rng_3d(r: ptr<function, Rng>) -> vec3<f32> {
    let h = rng_next4(r);
    return vec3<f32>(u32_to_unit(h.x), u32_to_unit(h.y), u32_to_unit(h.z));
}

fn rng_4d(r: ptr<function, Rng>) -> vec4<f32> {
    let h = rng_next4(r);
    return vec4<f32>(u32_to_unit(h.x), u32_to_unit(h.y), u32_to_unit(h.z), u32_to_unit(h.w));
}
