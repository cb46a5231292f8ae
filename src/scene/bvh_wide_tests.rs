//! The wide BVH against the binary one it is collapsed from: the same leaves, boxes that hold
//! their subtrees, the stack bound on trees that push it, and a CPU traversal that follows
//! scene.wgsl's (the quantised boxes as the GPU decodes them, stack entries, leaf packing,
//! nearest-first order) against brute force.

use glam::{DVec3, Vec3};

use super::*;
use crate::scene::bvh::intersect_brute_force;
use crate::scene::bvh::intersect_triangle_watertight;
use crate::scene::bvh_quantized::{QuantizedNode, SLAB_WIDENING, quantise};

use crate::scene::bvh::tests::Rng;

fn soup(rng: &mut Rng, n: usize) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|_| {
            let c = rng.in_cube(1.0);
            [0, 1, 2].map(|_| (c + 0.1 * rng.in_cube(1.0)).as_vec3())
        })
        .collect()
}

/// Nested scales that drive the binary builder to its depth guard (as in bvh_tests.rs).
fn geometric_spacing(rng: &mut Rng) -> Vec<[Vec3; 3]> {
    let mut tris = Vec::new();
    for i in 0..400 {
        let s = 0.5f64.powi(i / 2);
        let c = DVec3::new(s, s * 0.5, -s);
        for _ in 0..2 {
            tris.push([0, 1, 2].map(|_| (c + 0.3 * s * rng.in_cube(1.0)).as_vec3()));
        }
    }
    tris
}

/// A leaf's (first triangle, count).
type Leaf = (u32, u32);

/// Leaves of the binary tree and of the wide tree, each sorted.
fn leaves(bvh: &Bvh, wide: &WideBvh) -> (Vec<Leaf>, Vec<Leaf>) {
    let mut b: Vec<Leaf> = bvh
        .nodes
        .iter()
        .filter(|n| n.is_leaf())
        .map(|n| (n.left_or_first, n.count))
        .collect();
    let mut w = Vec::new();
    for n in &wide.nodes {
        for s in 0..WIDTH {
            if n.count[s] != 0 && n.count[s] != EMPTY {
                w.push((n.child[s], n.count[s]));
            }
        }
    }
    b.sort();
    w.sort();
    (b, w)
}

/// Checks the structure and returns the largest Σ(k − 1) over root-to-node paths.
fn validate(bvh: &Bvh, wide: &WideBvh, tris: &[[Vec3; 3]]) -> u32 {
    let mut order = bvh.triangle_order.clone();
    order.sort();
    assert!(
        order.iter().copied().eq(0..tris.len() as u32),
        "the reordered triangles are not a permutation"
    );
    let (b, w) = leaves(bvh, wide);
    assert_eq!(b, w, "the wide tree must keep the binary leaves");
    // Every child box holds the triangles below it; every node but the root is reached once.
    let mut reached = vec![0u32; wide.nodes.len()];
    let mut worst = 0;
    let mut stack = vec![(0usize, 0u32)];
    while let Some((i, pushed)) = stack.pop() {
        let n = &wide.nodes[i];
        let k = n.count.iter().filter(|&&c| c != EMPTY).count() as u32;
        assert!(k >= 1 && (i == 0 || k >= 2), "node {i} has {k} children");
        worst = worst.max(pushed + k - 1);
        for s in 0..WIDTH {
            if n.count[s] == EMPTY {
                continue;
            }
            let lo = Vec3::new(n.lo[0][s], n.lo[1][s], n.lo[2][s]);
            let hi = Vec3::new(n.hi[0][s], n.hi[1][s], n.hi[2][s]);
            let mut below = Vec::new();
            collect_triangles(wide, n.child[s], n.count[s], &mut below);
            for t in below {
                for p in tris[bvh.triangle_order[t as usize] as usize] {
                    assert!(
                        p.cmpge(lo).all() && p.cmple(hi).all(),
                        "{p} outside [{lo}, {hi}]"
                    );
                }
            }
            if n.count[s] == 0 {
                reached[n.child[s] as usize] += 1;
                stack.push((n.child[s] as usize, pushed + k - 1));
            }
        }
    }
    assert!(
        reached[1..].iter().all(|&r| r == 1),
        "a node is shared or lost"
    );
    assert_eq!(worst, wide.max_stack);
    assert!(wide.max_stack < TRAVERSAL_STACK);
    // The kernels' stack holds the worst case, in steps of 8.
    let entries = wide.traversal_stack();
    assert!(entries >= wide.max_stack && entries <= TRAVERSAL_STACK && entries.is_multiple_of(8));
    worst
}

fn collect_triangles(wide: &WideBvh, child: u32, count: u32, out: &mut Vec<u32>) {
    if count > 0 {
        out.extend(child..child + count);
        return;
    }
    let n = &wide.nodes[child as usize];
    for s in 0..WIDTH {
        if n.count[s] != EMPTY {
            collect_triangles(wide, n.child[s], n.count[s], out);
        }
    }
}

/// scene.wgsl's traversal in f64 over the GPU's nodes: returns (original triangle, t) and the
/// most stack entries held.
fn traverse(
    bvh: &Bvh,
    nodes: &[QuantizedNode],
    tris: &[[Vec3; 3]],
    o: DVec3,
    d: DVec3,
) -> (Option<(u32, f64)>, usize) {
    let mut best: Option<(u32, f64)> = None;
    // (entry, the distance at which the ray enters its box)
    let mut stack: Vec<(u32, f64)> = Vec::new();
    let mut most = 0;
    let mut entry = 0u32;
    loop {
        if entry & LEAF_FLAG != 0 {
            let first = (entry & !LEAF_FLAG) >> 3;
            for pos in first..first + (entry & 7) + 1 {
                let orig = bvh.triangle_order[pos as usize];
                let [a, b, c] = tris[orig as usize].map(|v| v.as_dvec3());
                if let Some((t, _, _)) = intersect_triangle_watertight(o, d, a, b, c)
                    && t > 0.0
                    && best.is_none_or(|(_, bt)| t < bt)
                {
                    best = Some((orig, t));
                }
            }
        } else {
            let n = &nodes[entry as usize];
            let t_max = best.map_or(f64::INFINITY, |b| b.1);
            let mut hits: Vec<(f64, u32)> = Vec::new();
            for s in 0..WIDTH {
                if let Some(enter) = n.child_entry(s, o, d, t_max) {
                    hits.push((enter, n.entries()[s]));
                }
            }
            hits.sort_by(|a, b| a.0.total_cmp(&b.0));
            if let Some(&(_, nearest)) = hits.first() {
                stack.extend(hits[1..].iter().rev().map(|h| (h.1, h.0)));
                most = most.max(stack.len());
                entry = nearest;
                continue;
            }
        }
        // Entries the ray would enter beyond its hit are skipped, as scene.wgsl does.
        let t_max = best.map_or(f64::INFINITY, |b| b.1);
        match std::iter::from_fn(|| stack.pop()).find(|&(_, t)| t <= t_max * SLAB_WIDENING) {
            Some((e, _)) => entry = e,
            None => break,
        }
    }
    (best, most)
}

fn check_traversal(bvh: &Bvh, wide: &WideBvh, tris: &[[Vec3; 3]], rng: &mut Rng, rays: usize) {
    let nodes = quantise(&wide.nodes);
    let mut hits = 0;
    for _ in 0..rays {
        // Aimed near a random triangle, so most rays hit something.
        let o = rng.in_cube(2.0);
        let t = tris[(rng.f64() * tris.len() as f64) as usize % tris.len()];
        let (u, v) = (rng.f64(), rng.f64());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        let [a, b, c] = t.map(|p| p.as_dvec3());
        let d = (a + u * (b - a) + v * (c - a) - o).normalize();
        let (got, most) = traverse(bvh, &nodes, tris, o, d);
        assert!(most < TRAVERSAL_STACK as usize && most <= wide.max_stack as usize);
        let reference = intersect_brute_force(tris, o, d, 0.0, f64::INFINITY).map(|h| (h.0, h.1));
        match (got, reference) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                hits += 1;
                assert!(
                    a.0 == b.0 || (a.1 - b.1).abs() <= 1e-9 * b.1.max(1.0),
                    "o={o} d={d}: wide {a:?}, brute force {b:?}"
                );
            }
            (a, b) => panic!("o={o} d={d}: wide {a:?}, brute force {b:?}"),
        }
    }
    assert!(hits > rays / 4, "only {hits} of {rays} rays hit");
}

#[test]
fn collapsed_soups_keep_the_leaves_and_traverse_like_brute_force() {
    let mut rng = Rng(7);
    for n in [1, 2, 3, 5, 17, 300, 3000] {
        let tris = soup(&mut rng, n);
        let mut bvh = Bvh::build(&tris);
        let wide = WideBvh::from_binary(&mut bvh).unwrap();
        validate(&bvh, &wide, &tris);
        if n >= 300 {
            // Mostly full nodes (leaves cannot be expanded, so not all are).
            eprintln!(
                "{n} triangles: {} binary nodes, {} wide nodes, {:.2} children per node",
                bvh.nodes.len(),
                wide.nodes.len(),
                wide.mean_children
            );
            assert!(
                wide.mean_children > 2.7,
                "{} children per node",
                wide.mean_children
            );
            assert!(
                wide.nodes.len() * 3 < bvh.nodes.len(),
                "{} wide nodes",
                wide.nodes.len()
            );
        }
        check_traversal(&bvh, &wide, &tris, &mut rng, 1000);
    }
}

#[test]
fn a_tree_at_the_depth_guard_collapses_within_the_stack() {
    let mut rng = Rng(99);
    let tris = geometric_spacing(&mut rng);
    let mut bvh = Bvh::build(&tris);
    assert!(
        bvh.depth > 48,
        "the input no longer reaches the depth guard"
    );
    let wide = WideBvh::from_binary(&mut bvh).unwrap();
    let worst = validate(&bvh, &wide, &tris);
    eprintln!(
        "binary depth {}, wide stack bound {worst}, {:.2} children per node",
        bvh.depth, wide.mean_children
    );
    check_traversal(&bvh, &wide, &tris, &mut rng, 1000);
}

#[test]
fn trees_the_encoding_cannot_hold_are_refused() {
    let tris = vec![[Vec3::ZERO, Vec3::X, Vec3::Y]; 3];
    let mut bvh = Bvh::build(&tris);
    bvh.nodes[0].count = MAX_LEAF_TRIANGLES + 1;
    bvh.nodes.truncate(1);
    let err = WideBvh::from_binary(&mut bvh).unwrap_err();
    assert!(err.contains("leaf of 9 triangles"), "{err}");
}
