//! Scenes against the adapter's binding limits. A scene whose arrays exceed one storage
//! binding is cut over several (`gpu::binding_parts`) and renders the same image, bit for bit
//! with fixed-point splats, as on a device that holds each array in one binding. A scene that
//! needs more bindings than the adapter has is refused by `SceneBuffers::upload` from its
//! counts, with an error naming the arrays and the limits, before any buffer is created.

use crate::gltf_builder::{Gltf, camera_node};
use crate::harness::ctx;
use bidir::gpu::GpuContext;
use bidir::gpu::binding_parts::SplitArray;
use bidir::gpu::pass_bindings::busiest_pass_storage_buffers;
use bidir::gpu::scene_buffers::SceneBuffers;
use bidir::gpu::shaders::SplatMode;
use bidir::render::{Algorithm, RenderSettings, Renderer};
use bidir::scene::builtin::default_scene;
use bidir::scene::bvh::Bvh;
use bidir::scene::bvh_wide::WideBvh;
use bidir::scene::lights::LightSet;
use bidir::scene::{LoadOptions, Scene};
use serde_json::json;

const MIB: u32 = 1 << 20;

/// A second context on the shared adapter with a storage binding limit of `mib` MiB and, if
/// given, a cap on the storage buffers per shader stage (lavapipe has 32: the busiest pass
/// reads 17, which leaves 15 for parts).
fn small_context(mib: u32, buffers_per_stage: Option<u32>) -> GpuContext {
    let adapter = &ctx().adapter;
    let full = adapter.limits();
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: (mib * MIB) as u64,
        max_storage_buffers_per_shader_stage: buffers_per_stage
            .unwrap_or(full.max_storage_buffers_per_shader_stage),
        ..full
    };
    ctx()
        .with_limits(limits)
        .expect("a device with lower limits")
}

/// The binary and wide BVH and the lights that `SceneBuffers::upload` takes.
fn scene_trees(scene: &Scene) -> (Bvh, WideBvh, LightSet) {
    let mut bvh = Bvh::build(&scene.triangle_list());
    let wide = WideBvh::from_binary(&mut bvh).unwrap();
    (bvh, wide, LightSet::build(scene))
}

fn upload_parts(scene: &Scene, device: &wgpu::Device) -> anyhow::Result<SceneBuffers> {
    let (bvh, wide, set) = scene_trees(scene);
    SceneBuffers::upload(device, scene, &bvh, &wide, &set)
}

#[test]
fn a_scene_over_the_binding_limits_is_a_clear_error() {
    let scene = default_scene(&LoadOptions::default()).unwrap();
    let (bvh, wide, set) = scene_trees(&scene);
    let sum: u64 = SceneBuffers::needs(&scene, &wide, &set)
        .iter()
        .map(|n| n.count * n.bytes_each)
        .sum();
    // The counted sizes are the real ones.
    let full = SceneBuffers::upload(&ctx().device, &scene, &bvh, &wide, &set).unwrap();
    assert_eq!(full.bytes, sum);
    assert_eq!(full.parts.extra_bindings(), 0);

    // 1 MiB bindings and room for four more than the busiest pass reads: the 164k triangles
    // need more parts than that.
    let small = small_context(1, Some(busiest_pass_storage_buffers() + 4));
    let msg = match SceneBuffers::upload(&small.device, &scene, &bvh, &wide, &set) {
        Ok(_) => panic!("150k triangles do not fit 1 MiB bindings with four to spare"),
        Err(e) => format!("{e:#}"),
    };
    for w in [
        "cornell_spheres",
        "does not fit the GPU",
        "bvh_nodes would need 2.0 MiB in 3 parts",
        "tri_geometry",
        "max_storage_buffer_binding_size of 1.0 MiB",
        "max_storage_buffers_per_shader_stage leaves 4",
    ] {
        assert!(msg.contains(w), "'{w}' missing: {msg}");
    }
}

/// A bumpy 128 × 128 floor (32 768 triangles) under a 1024² base-colour texture, lit by a
/// point light: its triangles, vertex attributes and texels each need several 1 MiB
/// bindings, as the Cornell box splits its BVH (2.0 MiB of 48-byte nodes), triangles and
/// normals.
fn textured_terrain() -> Scene {
    const N: usize = 128;
    const T: u32 = 1024;
    let mut g = Gltf::default();
    let height = |x: f32, y: f32| 0.08 * (7.0 * x).sin() * (5.0 * y).cos();
    let (mut p, mut n, mut uv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=N {
        for i in 0..=N {
            let (x, y) = (
                2.0 * i as f32 / N as f32 - 1.0,
                2.0 * j as f32 / N as f32 - 1.0,
            );
            let (dx, dy) = (
                0.56 * (7.0 * x).cos() * (5.0 * y).cos(),
                -0.4 * (7.0 * x).sin() * (5.0 * y).sin(),
            );
            p.push([x, y, height(x, y)]);
            let len = (dx * dx + dy * dy + 1.0f32).sqrt();
            n.push([-dx / len, -dy / len, 1.0 / len]);
            uv.push([i as f32 / N as f32, 1.0 - j as f32 / N as f32]);
        }
    }
    let mut idx = Vec::new();
    for j in 0..N {
        for i in 0..N {
            let v = (j * (N + 1) + i) as u16;
            let w = (N + 1) as u16;
            idx.extend([v, v + 1, v + w + 1, v, v + w + 1, v + w]);
        }
    }
    let texels: Vec<[u8; 4]> = (0..T * T)
        .map(|k| {
            let h = k.wrapping_mul(2_654_435_761) ^ (k >> 7);
            [
                (h >> 3) as u8 | 64,
                (h >> 11) as u8 | 32,
                (h >> 19) as u8,
                255,
            ]
        })
        .collect();
    g.png("albedo.png", T, T, &texels);
    let (pos, nor, tex, ind) = (g.floats(&p), g.floats(&n), g.floats(&uv), g.indices(&idx));
    let (camera, camera_node) = camera_node(1.6);
    let rest = json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex},
            "indices": ind, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorTexture": {"index": 0}}}],
        "images": [{"uri": "albedo.png"}],
        "textures": [{"source": 0}],
        "cameras": [camera],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 3.0}]}},
        "nodes": [{"mesh": 0}, camera_node,
            {"translation": [0.4, 0.3, 0.7], "extensions": {"KHR_lights_punctual": {"light": 0}}}],
    });
    g.load("textured_terrain", rest, &LoadOptions::default())
        .unwrap()
}

/// BPT with fixed-point splats, 32², 4 spp, in one wave: the split changes nothing.
fn render(ctx: &GpuContext, scene: &Scene) -> (Vec<[f32; 4]>, Renderer) {
    let settings = RenderSettings {
        width: 32,
        height: 32,
        max_depth: 5,
        seed: 11,
        algorithm: Algorithm::Bpt,
        splat: Some(SplatMode::Fixed),
        ..Default::default()
    };
    let mut r = Renderer::new(ctx, scene, settings).unwrap();
    assert_eq!(r.setup.waves, 1, "the comparison is of the split alone");
    r.render_samples(4).unwrap();
    (r.read_image().unwrap(), r)
}

#[test]
fn a_scene_split_over_small_bindings_renders_the_same_image_bit_for_bit() {
    let cornell = default_scene(&LoadOptions::default()).unwrap();
    let terrain = textured_terrain();
    let mut split = [false; SplitArray::ALL.len()];
    for (scene, mib) in [(&cornell, 1), (&terrain, 1)] {
        let small = small_context(mib, None);
        let (whole, a) = render(ctx(), scene);
        let (parts, b) = render(&small, scene);
        let p = b.binding_parts();
        assert_eq!(a.binding_parts().extra_bindings(), 0);
        assert!(p.extra_bindings() > 0, "{}: nothing was split", scene.name);
        for (k, a) in SplitArray::ALL.into_iter().enumerate() {
            split[k] |= p.parts(a) > 1;
        }
        let mean = whole.iter().map(|v| v[0] + v[1] + v[2]).sum::<f32>() / whole.len() as f32;
        assert!(
            mean > 0.02,
            "{}: the image is nearly black ({mean})",
            scene.name
        );
        let differ = whole
            .iter()
            .zip(&parts)
            .filter(|(x, y)| x.map(f32::to_bits) != y.map(f32::to_bits))
            .count();
        assert_eq!(
            differ,
            0,
            "{}: {differ} of {} pixels differ once the arrays are split ({p:?})",
            scene.name,
            whole.len()
        );
    }
    assert_eq!(
        split,
        [true; SplitArray::ALL.len()],
        "every splittable array was split in one of the scenes"
    );
}

#[test]
fn upload_splits_each_array_into_parts_of_at_most_the_binding_limit() {
    let small = small_context(1, None);
    let scene = textured_terrain();
    let buffers = upload_parts(&scene, &small.device).unwrap();
    for (k, a) in SplitArray::ALL.into_iter().enumerate() {
        let parts = &buffers.split[k];
        assert_eq!(parts.len() as u32, buffers.parts.parts(a), "{}", a.name());
        for (i, b) in parts.iter().enumerate() {
            assert!(
                b.size() <= MIB as u64,
                "{} part {i}: {} bytes",
                a.name(),
                b.size()
            );
            if i + 1 < parts.len() {
                assert_eq!(
                    b.size(),
                    buffers.parts.elements_per_part(a) * a.element_bytes(),
                    "{} part {i}",
                    a.name()
                );
            }
        }
    }
}

/// A device that allows 10 storage buffers per shader stage (as Chromium's SwiftShader, two
/// more than WebGPU's default), fewer than the 17 the two groups declare but as many as the
/// busiest pass reads: each pass's layout holds only its own bindings, so the image is the
/// same bit for bit. With 9 the connection pass does not fit, and the error names it.
#[test]
fn each_pass_binds_only_what_it_reads() {
    let scene = default_scene(&LoadOptions::default()).unwrap();
    let limited = |buffers: u32| {
        ctx()
            .with_limits(wgpu::Limits {
                max_storage_buffers_per_shader_stage: buffers,
                ..ctx().adapter.limits()
            })
            .unwrap()
    };
    let (whole, _) = render(ctx(), &scene);
    let (ten, r) = render(&limited(10), &scene);
    assert!(
        r.scene_bindings().is_err(),
        "the 17-binding layouts need more than 10"
    );
    let differ = whole
        .iter()
        .zip(&ten)
        .filter(|(x, y)| x.map(f32::to_bits) != y.map(f32::to_bits))
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ with per-pass layouts");
    let settings = RenderSettings {
        width: 8,
        height: 8,
        ..Default::default()
    };
    let e = match Renderer::new(&limited(9), &scene, settings) {
        Ok(_) => panic!("the connection pass reads 10 storage buffers, over 9"),
        Err(e) => format!("{e:#}"),
    };
    for w in ["connect_eye_vertices 10", "of 9"] {
        assert!(e.contains(w), "'{w}' missing: {e}");
    }
}
