//! A scene too big for the adapter is refused by `SceneBuffers::upload` from its counts, with
//! an error naming the buffer and the limit, before any buffer is created.

use crate::harness::ctx;
use bidir::gpu::scene_buffers::SceneBuffers;
use bidir::scene::LoadOptions;
use bidir::scene::builtin::default_scene;
use bidir::scene::bvh::Bvh;
use bidir::scene::bvh_wide::WideBvh;
use bidir::scene::lights::LightSet;

/// A second device on the shared adapter, with a 1 MiB storage binding limit.
fn small_device() -> wgpu::Device {
    let adapter = &ctx().adapter;
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: 1 << 20,
        ..adapter.limits()
    };
    let (device, _queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("small limits"),
        required_limits: limits,
        ..Default::default()
    }))
    .expect("a device with lower limits");
    device
}

#[test]
fn a_scene_over_the_binding_limit_is_a_clear_error() {
    let scene = default_scene(&LoadOptions::default()).unwrap();
    let tris: Vec<_> = (0..scene.triangles.len())
        .map(|i| scene.triangle_positions(i))
        .collect();
    let bvh = Bvh::build(&tris);
    let wide = WideBvh::from_binary(&bvh).unwrap();
    let set = LightSet::build(&scene);
    let sum: u64 = SceneBuffers::needs(&scene, &wide, &set)
        .iter()
        .map(|n| n.count * n.bytes_each)
        .sum();
    // The counted sizes are the real ones.
    let full = SceneBuffers::upload(&ctx().device, &scene, &bvh, &wide, &set).unwrap();
    assert_eq!(full.bytes, sum);

    let device = small_device();
    let msg = match SceneBuffers::upload(&device, &scene, &bvh, &wide, &set) {
        Ok(_) => panic!("150k triangles do not fit a 1 MiB binding"),
        Err(e) => format!("{e:#}"),
    };
    for w in [
        "cornell_spheres",
        "does not fit the GPU",
        "bvh_nodes",
        "max_storage_buffer_binding_size",
        "1.0 MiB",
    ] {
        assert!(msg.contains(w), "'{w}' missing: {msg}");
    }
}
