//! Ray queries on the GPU against the CPU: the watertight WGSL triangle test against the f64
//! reference, and BVH traversal (closest and any hit) against brute force on random rays.

use crate::harness::{TestRng, run_pure, run_with_scene, scene_renderer};
use crate::scenes;
use bidir::scene::BsdfKind;
use bidir::scene::bvh::{Bvh, intersect_brute_force};
use bidir::scene::bvh_wide::WideBvh;
use glam::Vec3;

/// Rays aimed at the shared edges and vertices of a fan of triangles never slip through.
#[test]
fn watertight_triangle_test_has_no_cracks() {
    // A fan of 8 triangles around the origin in the z = 0 plane.
    let ring: Vec<Vec3> = (0..8)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / 8.0;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let mut tris = String::new();
    for k in 0..8 {
        let (a, b) = (ring[k], ring[(k + 1) % 8]);
        tris += &format!(
            "r = max(r, intersect_triangle(o, sh, vec3<f32>(0.0), vec3<f32>({:?}, {:?}, 0.0), vec3<f32>({:?}, {:?}, 0.0), 100.0).x);\n",
            a.x, a.y, b.x, b.y
        );
    }
    let kernel = format!(
        "fn test_kernel(i: u32, x: vec4<f32>) {{
            let o = vec3<f32>(x.x, x.y, 3.0);
            let d = normalize(vec3<f32>(x.z, x.w, 0.0) - o);
            let sh = ray_shear(d);
            var r = -1.0;
            {tris}
            t_write(i, 0u, vec4<f32>(r, 0.0, 0.0, 0.0));
        }}"
    );
    let mut rng = TestRng(3);
    let mut inputs = Vec::new();
    for _ in 0..20_000 {
        // Targets exactly on an edge (radial spokes) or at the centre vertex.
        let k = (rng.unit() * 8.0) as usize % 8;
        let s = 0.9 * rng.unit();
        let target = if rng.unit() < 0.1 {
            Vec3::ZERO
        } else {
            ring[k] * s
        };
        inputs.push([
            rng.unit() * 2.0 - 1.0,
            rng.unit() * 2.0 - 1.0,
            target.x,
            target.y,
        ]);
    }
    let out = run_pure(&kernel, &inputs, 1);
    let misses = out.iter().filter(|o| o[0] <= 0.0).count();
    assert_eq!(
        misses, 0,
        "{misses} rays through shared edges/vertices missed the mesh"
    );
}

/// Edge cases of the triangle test: parallel rays, hits behind the origin, degenerate triangles.
#[test]
fn triangle_test_edge_cases() {
    let kernel = "fn test_kernel(i: u32, x: vec4<f32>) {
        let v0 = vec3<f32>(0.0, 0.0, 0.0);
        let v1 = vec3<f32>(1.0, 0.0, 0.0);
        let v2 = vec3<f32>(0.0, 1.0, 0.0);
        let down = vec3<f32>(0.0, 0.0, -1.0);
        let parallel = intersect_triangle(vec3<f32>(0.2, 0.2, 0.0), ray_shear(vec3<f32>(1.0, 0.0, 0.0)), v0, v1, v2, 10.0).x;
        let behind = intersect_triangle(vec3<f32>(0.2, 0.2, -1.0), ray_shear(down), v0, v1, v2, 10.0).x;
        let degenerate = intersect_triangle(vec3<f32>(0.2, 0.2, 1.0), ray_shear(down), v0, v1, v1, 10.0).x;
        let hit = intersect_triangle(vec3<f32>(0.25, 0.5, 2.0), ray_shear(down), v0, v1, v2, 10.0);
        let too_far = intersect_triangle(vec3<f32>(0.25, 0.5, 2.0), ray_shear(down), v0, v1, v2, 1.5).x;
        let back_side = intersect_triangle(vec3<f32>(0.25, 0.5, -2.0), ray_shear(-down), v0, v1, v2, 10.0).x;
        t_write(i, 0u, vec4<f32>(parallel, behind, degenerate, too_far));
        t_write(i, 1u, vec4<f32>(hit, back_side));
    }";
    let out = run_pure(kernel, &[[0.0; 4]], 2);
    assert!(out[0][0] < 0.0, "a ray in the triangle's plane must miss");
    assert!(out[0][1] < 0.0, "a hit behind the origin must be rejected");
    assert!(out[0][2] < 0.0, "a degenerate triangle must be missed");
    assert!(out[0][3] < 0.0, "a hit beyond t_max must be rejected");
    let hit = out[1];
    assert!(
        (hit[0] - 2.0).abs() < 1e-6 && (hit[1] - 0.25).abs() < 1e-6 && (hit[2] - 0.5).abs() < 1e-6,
        "{hit:?}"
    );
    assert!((hit[3] - 2.0).abs() < 1e-6, "the test is double-sided");
}

/// GPU BVH traversal finds the same closest hit as CPU brute force (f64), and any-hit agrees.
#[test]
fn gpu_bvh_traversal_matches_brute_force() {
    let mut rng = TestRng(42);
    let mut tris = Vec::new();
    for _ in 0..3000 {
        let c = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 4.0 - 2.0;
        let mut r = || Vec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * 0.6;
        tris.push([c + r(), c + r(), c + r()]);
    }
    // Add the sphere the furnace tests use, for a mesh with shared edges.
    tris.extend(scenes::icosphere(Vec3::new(0.5, 0.2, -0.3), 0.7, 3, false));
    let m = scenes::material(BsdfKind::Lambert, Vec3::splat(0.5), Vec3::ZERO);
    let scene = scenes::build(
        vec![(tris.clone(), m)],
        vec![],
        scenes::camera(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 0.8),
        None,
    );
    let renderer = scene_renderer(&scene);
    // The renderer's triangle order: the same deterministic build, reordered for the wide BVH.
    let mut bvh = Bvh::build(&tris);
    WideBvh::from_binary(&mut bvh).unwrap();
    let mut inputs = Vec::new();
    for _ in 0..4000 {
        let o = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 6.0 - 3.0;
        let t = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 3.0 - 1.5;
        let d = (t - o).normalize();
        inputs.push([o.x, o.y, o.z, 0.0]);
        inputs.push([d.x, d.y, d.z, 1.0]);
    }
    // Pairs of inputs: even = origin, odd = direction. Each invocation of an even index
    // traces; odd ones write nothing useful.
    let kernel = "fn test_kernel(i: u32, x: vec4<f32>) {
        if x.w != 0.0 { t_write(i, 0u, vec4<f32>(0.0)); t_write(i, 1u, vec4<f32>(0.0)); return; }
        let d = t_in[i + 1u].xyz;
        let h = trace_closest(x.xyz, d, F32_MAX);
        let any = trace_occluded(x.xyz, d, F32_MAX);
        t_write(i, 0u, vec4<f32>(h.t, bitcast<f32>(h.tri), h.b1, h.b2));
        t_write(i, 1u, vec4<f32>(select(0.0, 1.0, any), 0.0, 0.0, 0.0));
    }";
    let out = run_with_scene(&renderer, kernel, &inputs, 2);
    let mut checked = 0;
    let mut near_edge_disagreements = 0;
    for k in 0..inputs.len() / 2 {
        let o = Vec3::from_slice(&inputs[2 * k][..3]).as_dvec3();
        let d = Vec3::from_slice(&inputs[2 * k + 1][..3]).as_dvec3();
        let gpu = out[4 * k];
        let gpu_any = out[4 * k + 1][0] > 0.5;
        let gpu_tri = gpu[1].to_bits();
        let cpu = intersect_brute_force(&tris, o, d, 0.0, f64::INFINITY);
        let cpu_bvh = bvh.intersect(&tris, o, d, 0.0, f64::INFINITY);
        assert_eq!(
            cpu.map(|c| c.0),
            cpu_bvh.map(|c| c.0),
            "CPU BVH against brute force"
        );
        match cpu {
            None => {
                assert_eq!(
                    gpu_tri,
                    u32::MAX,
                    "GPU hit where the CPU found none: ray {k}"
                );
                assert!(!gpu_any);
            }
            Some((tri, t, u, v)) => {
                assert!(gpu_any, "any-hit missed ray {k}");
                let gpu_orig = if gpu_tri == u32::MAX {
                    u32::MAX
                } else {
                    bvh.triangle_order[gpu_tri as usize]
                };
                if gpu_orig != tri {
                    // Allowed only where f32 and f64 legitimately differ: a hit within a hair
                    // of an edge, or two surfaces at the same distance.
                    let near_edge = u.min(v).min(1.0 - u - v) < 1e-4;
                    let same_t = gpu_tri != u32::MAX && ((gpu[0] as f64 - t).abs() < 1e-4 * t);
                    assert!(
                        near_edge || same_t,
                        "ray {k}: GPU tri {gpu_orig} t {} vs CPU tri {tri} t {t}",
                        gpu[0]
                    );
                    near_edge_disagreements += 1;
                } else {
                    assert!(
                        ((gpu[0] as f64 - t) / t).abs() < 1e-4,
                        "ray {k}: t {} vs {t}",
                        gpu[0]
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "too few hits to be a test: {checked}");
    assert!(
        near_edge_disagreements <= 4,
        "{near_edge_disagreements} disagreements"
    );
}
