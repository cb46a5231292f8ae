// rng.wgsl: the samplers. Every random number is a pure function of (entity, sample index,
// seed, stream, dimension group), so the same seed gives the same image, any sample can be
// regenerated without state, and other seeds give independent images. Pure: no bindings.
// src/render/sampler.rs is the Rust twin, bit for bit (tests/gpu/sampler.rs checks it).
//
// Two samplers, picked per render by params.sampler (SAMPLER_*):
// - independent: each group is pcg4d(entity, index, seed, stream·2^16 + group), four
//   independent 32-bit values (Jarzynski & Olano, JCGT 2020).
// - sobol: each group is a 4D point of the Sobol sequence (Joe–Kuo direction numbers, the
//   first four dimensions), Owen-scrambled by Burley's hash ("Practical Hash-based Owen
//   Scrambling", JCGT 2020) with seeds from (entity, seed, stream, group), at the sample
//   index shuffled by a nested uniform scramble of its own seed. Each group is thus a
//   randomised (t,4)-sequence over the sample index whose first two components form a
//   (0,2)-sequence; the shuffle decorrelates the groups (padding), so that no dimension of
//   one group is correlated with another's. Any one sample is uniform on [0,1)^4.
//
// The layout of the dimension groups (what each component is for), which puts the two
// components that matter most in a group's (0,2) pair:
// The groups are those the independent sampler always used, so that its images are the same
// bit for bit as before the sobol sampler existed:
//   STREAM_EYE (entity pixel, index sample):
//     group 0:         camera ray (jitter x, jitter y, –, –)
//     then per vertex: its scattering (direction x, direction y, lobe, –), and from the
//                      Russian-roulette depth on one group more for the roulette
//   STREAM_CONNECT (entity pixel, index sample), per eye vertex slot k (depth k + 1):
//     group 4k:        next-event estimation (light point x, light point y, light pick, –)
//     groups 4k + 3, 4k + 4: connections (roulette offset; subsampling offset), always
//                      independent: the roulette's threshold follows the pixel's running mean,
//                      and with sobol numbers two seeds' BPT images converged to each other
//   STREAM_LIGHT (entity sample, index light subpath with sobol: the light subpaths of one
//   iteration are one stratified set; entity light subpath, index sample when independent):
//     group 0:         emission point (point x, point y, light pick, –)
//     group 1:         emission direction (direction x, direction y, face, –)
//     then per vertex: as the eye subpaths'
// (Light samples are (pick, point) in sample_light's order; rng_light_point puts the point in
// the (0,2) pair with sobol.)
// Groups from SOBOL_GROUPS on are independent (pcg4d) with either sampler: a path's deeper
// vertices gain little from stratification (their light is a sum over many paths already), and
// a Sobol group costs about twice an independent one.

struct Rng {
    key: vec3<u32>,     // (entity, sample index, seed)
    counter: u32,       // stream·2^16 + dimension group
    sampler: u32,       // SAMPLER_*
}

// Samplers (src/render/mod.rs Sampler).
const SAMPLER_INDEPENDENT: u32 = 0u;
const SAMPLER_SOBOL: u32 = 1u;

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

// The generator of `entity`'s sample `index` in `stream`, at dimension group 0.
fn rng_new(entity: u32, index: u32, seed: u32, stream: u32, sampler: u32) -> Rng {
    return Rng(vec3<u32>(entity, index, seed), stream << 16u, sampler);
}

// The same at dimension group `group`.
fn rng_at(entity: u32, index: u32, seed: u32, stream: u32, group: u32, sampler: u32) -> Rng {
    return Rng(vec3<u32>(entity, index, seed), (stream << 16u) + group, sampler);
}

// Light subpath `light_path` of sample (iteration) `iteration`. With sobol the iteration is
// the entity and the light subpath the index, so that one iteration's light subpaths (all of
// them reach every pixel through their splats and connections) are stratified among
// themselves; independent keeps the light subpath as the entity.
fn rng_light_subpath(light_path: u32, iteration: u32, seed: u32, sampler: u32) -> Rng {
    if sampler == SAMPLER_SOBOL {
        return rng_new(iteration, light_path, seed, STREAM_LIGHT, sampler);
    }
    return rng_new(light_path, iteration, seed, STREAM_LIGHT, sampler);
}

// Burley's nested uniform scramble of a 32-bit fraction: in bit-reversed order, each bit is
// flipped by a hash of the bits below it (the Laine–Karras permutation), so that every digit
// of the fraction is permuted by a function of the digits above it, as Owen scrambling asks.
fn laine_karras_permutation(x_in: u32, seed: u32) -> u32 {
    var x = x_in + seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    return reverseBits(laine_karras_permutation(reverseBits(x), seed));
}

// Sample `index` of the first four Sobol dimensions as 32-bit fractions. Dimension 0 is the
// van der Corput sequence (the index's bits reversed); dimensions 1–3 are Joe and Kuo's
// (new-joe-kuo-6.21201, d = 2, 3, 4: s = 1, 2, 3; a = 0, 1, 1; m = 1 / 1 3 / 1 3 1), whose
// direction numbers follow V_k = V_{k−s} ^ (V_{k−s} >> s) ^ (the a-terms), generated here as
// the index's bits are read instead of read from a table.
fn sobol4(index: u32) -> vec4<u32> {
    var x = vec4<u32>(reverseBits(index), 0u, 0u, 0u);
    var i = index;
    var v1 = 0x80000000u;
    var a2 = 0x80000000u;
    var b2 = 0xc0000000u;
    var a3 = 0x80000000u;
    var b3 = 0xc0000000u;
    var c3 = 0x20000000u;
    while i != 0u {
        if (i & 1u) != 0u {
            x.y ^= v1;
            x.z ^= a2;
            x.w ^= a3;
        }
        v1 ^= v1 >> 1u;
        let n2 = a2 ^ (a2 >> 2u) ^ b2;
        a2 = b2;
        b2 = n2;
        let n3 = a3 ^ (a3 >> 3u) ^ b3;
        a3 = b3;
        b3 = c3;
        c3 = n3;
        i >>= 1u;
    }
    return x;
}

// The dimension groups of each stream that the sobol sampler stratifies (rng_next4).
const SOBOL_GROUPS: u32 = 6u;

// Component salts of the Sobol seeds (any distinct constants).
const SOBOL_SCRAMBLE_SALT: u32 = 0x5a0b01e5u;
const SOBOL_SHUFFLE_SALT: u32 = 0x3c6ef372u;

// The sobol sampler's 4D point of group `counter` for key (entity, index, seed).
fn sobol_owen4(key: vec3<u32>, counter: u32) -> vec4<u32> {
    let scramble = pcg4d(vec4<u32>(key.x, key.z, counter, SOBOL_SCRAMBLE_SALT));
    let shuffle = pcg4d(vec4<u32>(key.x, key.z, counter, SOBOL_SHUFFLE_SALT)).x;
    let x = sobol4(nested_uniform_scramble(key.y, shuffle));
    return vec4<u32>(nested_uniform_scramble(x.x, scramble.x), nested_uniform_scramble(x.y, scramble.y),
        nested_uniform_scramble(x.z, scramble.z), nested_uniform_scramble(x.w, scramble.w));
}

// Four 32-bit values of the current dimension group; advances by one group.
fn rng_next4(r: ptr<function, Rng>) -> vec4<u32> {
    var h: vec4<u32>;
    if (*r).sampler == SAMPLER_SOBOL && ((*r).counter & 0xffffu) < SOBOL_GROUPS {
        h = sobol_owen4((*r).key, (*r).counter);
    } else {
        h = pcg4d(vec4<u32>((*r).key, (*r).counter));
    }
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

// A light sample's three numbers from a group: (pick, point x, point y) for sample_light and
// sample_emission; with sobol the point is the group's stratified pair.
fn rng_light_point(r: ptr<function, Rng>) -> vec3<f32> {
    let sobol = (*r).sampler == SAMPLER_SOBOL;
    let u = rng_3d(r);
    if sobol {
        return vec3<f32>(u.z, u.xy);
    }
    return u;
}
