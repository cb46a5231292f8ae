// splat_float.wgsl: the atomic splat buffer as atomic<f32>, for adapters with
// SHADER_FLOAT32_ATOMIC. Three floats per entry. The entry index is region·pixels + pixel:
// region 0 is the image, regions 1.. the strategy images (strategies.wgsl). Needs bindings.wgsl.
// splat_fixed.wgsl offers the same two functions on plain u32 atomics.

@group(1) @binding(6) var<storage, read_write> splats: array<atomic<f32>>;

fn splat_add(entry: u32, c: vec3<f32>) {
    atomicAdd(&splats[3u * entry], c.x);
    atomicAdd(&splats[3u * entry + 1u], c.y);
    atomicAdd(&splats[3u * entry + 2u], c.z);
}

// The entry's sum, leaving it at zero for the next iteration.
fn splat_take(entry: u32) -> vec3<f32> {
    return vec3<f32>(
        atomicExchange(&splats[3u * entry], 0.0),
        atomicExchange(&splats[3u * entry + 1u], 0.0),
        atomicExchange(&splats[3u * entry + 2u], 0.0),
    );
}
