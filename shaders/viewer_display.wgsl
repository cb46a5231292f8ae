// viewer_display.wgsl: the viewer's display pass. It reads the renderer's running mean (or
// strategy images), applies exposure and a tonemapper, encodes sRGB and writes an rgba8
// texture that egui draws; no CPU readback. Strategy views lay several technique images side
// by side with a black gap (one row of Veach's pyramid). src/viewer/display.rs mirrors the
// tonemappers in f64 for the tests.

struct DisplayParams {
    width: u32,          // render size
    height: u32,
    tiles: u32,          // images side by side
    gap: u32,            // black columns between them
    source: u32,         // 0: the image; 1: strategy_means regions
    first_region: u32,   // strategy region of tile 0
    region_stride: u32,  // region step from one tile to the next
    tonemapper: u32,     // TONEMAP_*
    exposure: f32,       // linear scale, 2^EV
    pad0: f32,
    pad1: f32,
    pad2: f32,
}

const TONEMAP_CLAMP: u32 = 0u;
const TONEMAP_ACES: u32 = 1u;
const TONEMAP_REINHARD: u32 = 2u;

@group(0) @binding(0) var<uniform> dp: DisplayParams;
@group(0) @binding(1) var<storage, read> image: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> strategy_means: array<vec4<f32>>;
@group(0) @binding(3) var out_texture: texture_storage_2d<rgba8unorm, write>;

fn srgb_encode(x: f32) -> f32 {
    if x <= 0.0031308 {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

// Narkowicz's fit of the ACES filmic curve (2015), per channel.
fn aces(x: vec3<f32>) -> vec3<f32> {
    return (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
}

// Branchless: every curve is evaluated and the chosen one selected (see display() on why the
// pass avoids branches).
fn tonemap(c: vec3<f32>, op: u32) -> vec3<f32> {
    let clamped = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let filmic = clamp(aces(c), vec3<f32>(0.0), vec3<f32>(1.0));
    // Reinhard on luminance, so hues keep their ratios.
    let l = dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
    let reinhard = clamp(c / (1.0 + l), vec3<f32>(0.0), vec3<f32>(1.0));
    return select(select(clamped, reinhard, op == TONEMAP_REINHARD), filmic, op == TONEMAP_ACES);
}

@compute @workgroup_size(8, 8)
fn display(@builtin(global_invocation_id) gid: vec3<u32>) {
    let size = textureDimensions(out_texture);
    if gid.x >= size.x || gid.y >= size.y {
        return;
    }
    let cell = dp.width + dp.gap;
    let tile = gid.x / cell;
    let x = gid.x % cell;
    let inside = x < dp.width && tile < dp.tiles && gid.y < dp.height;
    // No branches: both sources are read for every pixel, at clamped indices, and the result
    // is selected, as is the tonemapper's curve. With the reads and a switch over the
    // tonemappers in branches, each dispatch grew the process by about 250 KiB on Mesa 22.3's
    // lavapipe (2 MiB/s in the viewer at 64², issue 15, docs/soak.md); this form does not.
    let pixel = gid.y * dp.width + x;
    let region = dp.first_region + tile * dp.region_stride;
    let from_image = image[min(pixel, arrayLength(&image) - 1u)].rgb;
    let from_regions = strategy_means[min(region * dp.width * dp.height + pixel, arrayLength(&strategy_means) - 1u)].rgb;
    var c = select(select(from_regions, from_image, dp.source == 0u), vec3<f32>(0.0), !inside);
    c = c * dp.exposure;
    // NaN fails every comparison: it shows black, like a negative value.
    c = select(vec3<f32>(0.0), c, c > vec3<f32>(0.0));
    c = tonemap(c, dp.tonemapper);
    let encoded = vec3<f32>(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z));
    textureStore(out_texture, vec2<i32>(gid.xy), vec4<f32>(encoded, 1.0));
}
