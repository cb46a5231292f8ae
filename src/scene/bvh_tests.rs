use std::collections::HashMap;

use glam::{DQuat, DVec3, Vec3};

use super::*;
use crate::scene::bvh_build::Builder;

/// splitmix64: a small deterministic generator for the tests (the wide and quantised BVH
/// tests use it too).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    pub(crate) fn in_cube(&mut self, half: f64) -> DVec3 {
        DVec3::new(
            self.range(-half, half),
            self.range(-half, half),
            self.range(-half, half),
        )
    }

    fn unit_vector(&mut self) -> DVec3 {
        loop {
            let v = self.in_cube(1.0);
            let l = v.length_squared();
            if l > 1e-6 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }

    fn rotation(&mut self) -> DQuat {
        DQuat::from_axis_angle(self.unit_vector(), self.range(0.0, std::f64::consts::TAU))
    }
}

fn to_f32(p: DVec3) -> Vec3 {
    p.as_vec3()
}

/// Triangles of random size (0.005 to 0.5) and orientation inside [-1, 1]³.
fn random_soup(rng: &mut Rng, n: usize) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|_| {
            let c = rng.in_cube(1.0);
            let size = 0.005 * 100f64.powf(rng.f64());
            [
                to_f32(c + size * rng.in_cube(1.0)),
                to_f32(c + size * rng.in_cube(1.0)),
                to_f32(c + size * rng.in_cube(1.0)),
            ]
        })
        .collect()
}

fn barycentric_point(rng: &mut Rng, tri: &[Vec3; 3], margin: f64) -> DVec3 {
    let (mut u, mut v) = (rng.f64(), rng.f64());
    if u + v > 1.0 {
        u = 1.0 - u;
        v = 1.0 - v;
    }
    let s = 1.0 - 3.0 * margin;
    let (u, v) = (margin + s * u, margin + s * v);
    (1.0 - u - v) * tri[0].as_dvec3() + u * tri[1].as_dvec3() + v * tri[2].as_dvec3()
}

/// A random ray: origin in [-2, 2]³; direction random, or towards a random point of the
/// box, or towards a point of a random triangle; random length; mixed t ranges.
fn random_ray(rng: &mut Rng, tris: &[[Vec3; 3]]) -> (DVec3, DVec3, f64, f64) {
    let origin = rng.in_cube(2.0);
    let dir = match rng.below(3) {
        0 => rng.unit_vector(),
        1 => rng.in_cube(1.0) - origin,
        _ => {
            let k = rng.below(tris.len());
            barycentric_point(rng, &tris[k], 0.0) - origin
        }
    };
    let dir = dir * rng.range(0.2, 3.0);
    let (tmin, tmax) = match rng.below(4) {
        0 => (0.0, f64::INFINITY),
        1 => (1e-4, rng.range(0.1, 2.0)),
        2 => (rng.range(0.0, 0.5), f64::INFINITY),
        _ => (-f64::INFINITY, f64::INFINITY),
    };
    (origin, dir, tmin, tmax)
}

fn same_hit(a: Option<(u32, f64, f64, f64)>, b: Option<(u32, f64, f64, f64)>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => {
            if a.0 == b.0 {
                a == b
            } else {
                (a.1 - b.1).abs() <= 1e-9 * a.1.abs().max(1.0)
            }
        }
        _ => false,
    }
}

/// Compares the BVH with brute force over `rays` random rays; returns the number of hits.
fn check_against_brute_force(rng: &mut Rng, tris: &[[Vec3; 3]], bvh: &Bvh, rays: usize) -> usize {
    let mut hits = 0;
    for k in 0..rays {
        let (o, d, tmin, tmax) = random_ray(rng, tris);
        let reference = intersect_brute_force(tris, o, d, tmin, tmax);
        let got = bvh.intersect(tris, o, d, tmin, tmax);
        assert!(
            same_hit(got, reference),
            "ray {k}: o={o} d={d} ({tmin}, {tmax}): bvh {got:?} vs brute force {reference:?}"
        );
        assert_eq!(
            bvh.occluded(tris, o, d, tmin, tmax),
            reference.is_some(),
            "ray {k}: o={o} d={d} ({tmin}, {tmax}): occluded disagrees ({reference:?})"
        );
        if let Some((i, t, u, v)) = got {
            assert!(t > tmin && t < tmax);
            let tri = &tris[i as usize];
            let p =
                (1.0 - u - v) * tri[0].as_dvec3() + u * tri[1].as_dvec3() + v * tri[2].as_dvec3();
            let q = o + t * d;
            assert!((p - q).length() < 1e-9 * (1.0 + q.length()), "{p} vs {q}");
            hits += 1;
        }
    }
    hits
}

/// Checks every structural invariant of `bvh` over `tris`.
fn validate(bvh: &Bvh, tris: &[[Vec3; 3]]) {
    let n = tris.len();
    assert_eq!(bvh.triangle_order.len(), n);
    let mut seen = vec![0u32; n];
    let mut nodes_seen = vec![false; bvh.nodes.len()];
    let mut leaves = 0u32;
    let mut max_depth = 0u32;
    let mut stack = vec![(0usize, 1u32)];
    while let Some((k, depth)) = stack.pop() {
        assert!(!nodes_seen[k], "node {k} reached twice");
        nodes_seen[k] = true;
        let node = bvh.nodes[k];
        let b = node.aabb();
        assert!(b.min.cmple(b.max).all(), "node {k} has an inverted box");
        if node.is_leaf() {
            leaves += 1;
            max_depth = max_depth.max(depth);
            let first = node.left_or_first as usize;
            let end = first + node.count as usize;
            assert!(end <= n);
            for &t in &bvh.triangle_order[first..end] {
                seen[t as usize] += 1;
                for v in tris[t as usize] {
                    assert!(
                        v.cmpge(b.min).all() && v.cmple(b.max).all(),
                        "triangle {t} sticks out of leaf {k}"
                    );
                }
            }
        } else {
            let l = node.left_or_first as usize;
            assert!(
                l > k && l + 1 < bvh.nodes.len(),
                "bad child index {l} at {k}"
            );
            for c in [l, l + 1] {
                let cb = bvh.nodes[c].aabb();
                assert!(
                    cb.min.cmpge(b.min).all() && cb.max.cmple(b.max).all(),
                    "child {c} is not inside its parent {k}"
                );
                stack.push((c, depth + 1));
            }
        }
    }
    assert!(nodes_seen.iter().all(|&s| s), "unreachable nodes");
    assert!(
        seen.iter().all(|&c| c == 1),
        "a triangle is missing or repeated"
    );
    assert_eq!(leaves, bvh.leaf_count);
    assert_eq!(bvh.nodes.len(), 2 * leaves as usize - 1);
    assert_eq!(max_depth, bvh.depth);
    assert!(bvh.depth <= MAX_DEPTH, "depth {} > {MAX_DEPTH}", bvh.depth);
    assert!(bvh.sah_cost.is_finite() && bvh.sah_cost > 0.0);
    assert!((sah_cost_of(&bvh.nodes) - bvh.sah_cost).abs() <= 1e-9 * bvh.sah_cost);
    assert!(bvh.build_seconds >= 0.0);
}

#[test]
fn node_layout_is_32_bytes_and_pod() {
    assert_eq!(std::mem::size_of::<BvhNode>(), 32);
    let node = BvhNode {
        min: [1.0, 2.0, 3.0],
        left_or_first: 7,
        max: [4.0, 5.0, 6.0],
        count: 2,
    };
    let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&node));
    assert_eq!(words[3], 7);
    assert_eq!(words[7], 2);
    assert_eq!(f32::from_bits(words[4]), 4.0);
}

#[test]
fn random_soups_match_brute_force() {
    let mut rng = Rng(0x5EED_0001);
    for &(n, rays) in &[
        (1, 3000),
        (2, 3000),
        (3, 3000),
        (7, 3000),
        (100, 3000),
        (1000, 3000),
        (5000, 2000),
    ] {
        let tris = random_soup(&mut rng, n);
        let bvh = Bvh::build(&tris);
        validate(&bvh, &tris);
        let hits = check_against_brute_force(&mut rng, &tris, &bvh, rays);
        assert!(hits > rays / 10, "n = {n}: only {hits} hits of {rays} rays");
    }
}

#[test]
fn single_triangle_is_one_leaf() {
    let tris = [[Vec3::ZERO, Vec3::X, Vec3::Y]];
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    assert_eq!(bvh.nodes.len(), 1);
    assert_eq!(bvh.depth, 1);
    assert_eq!(bvh.leaf_count, 1);
    assert_eq!(bvh.nodes[0].count, 1);
    assert!((bvh.sah_cost - 1.0).abs() < 1e-12);
    let hit = bvh.intersect(
        &tris,
        DVec3::new(0.25, 0.25, 1.0),
        -DVec3::Z,
        0.0,
        f64::INFINITY,
    );
    let (i, t, u, v) = hit.unwrap();
    assert_eq!(i, 0);
    assert!((t - 1.0).abs() < 1e-12 && (u - 0.25).abs() < 1e-12 && (v - 0.25).abs() < 1e-12);
}

#[test]
fn identical_triangles_structure() {
    let tri = [
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(1.0, 0.2, 0.3),
        Vec3::new(0.1, 0.9, 0.5),
    ];
    let tris = vec![tri; 10000];
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF_SIZE));
    let mut rng = Rng(7);
    check_against_brute_force(&mut rng, &tris, &bvh, 300);
}

#[test]
fn coplanar_triangles_structure() {
    let mut rng = Rng(0xC0_9A1A);
    let mut tris: Vec<[Vec3; 3]> = random_soup(&mut rng, 5000)
        .into_iter()
        .map(|t| t.map(|v| Vec3::new(v.x, v.y, 0.25)))
        .collect();
    // Some of them degenerate: collinear and single points.
    for k in 0..200 {
        let p = Vec3::new(k as f32 * 0.01 - 1.0, 0.3, 0.25);
        tris.push([p, p + Vec3::X * 0.01, p + Vec3::X * 0.02]);
        tris.push([p, p, p]);
    }
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    check_against_brute_force(&mut rng, &tris, &bvh, 3000);
}

#[test]
fn degenerate_inputs_structure() {
    // All triangles one point: zero root area.
    let p = Vec3::new(0.5, -0.5, 2.0);
    let tris = vec![[p, p, p]; 100];
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    assert!(
        bvh.intersect(&tris, DVec3::ZERO, p.as_dvec3(), 0.0, f64::INFINITY)
            .is_none()
    );
    // All collinear.
    let tris: Vec<[Vec3; 3]> = (0..500)
        .map(|k| {
            let a = Vec3::X * k as f32;
            [a, a + Vec3::X, a + Vec3::X * 0.5]
        })
        .collect();
    validate(&Bvh::build(&tris), &tris);
}

#[test]
fn geometric_spacing_stays_within_max_depth() {
    // Nested scales (each triangle half the size and distance of the previous one, down to
    // f32 underflow) make binned SAH splits very unbalanced.
    let mut rng = Rng(99);
    let mut tris = Vec::new();
    for i in 0..400 {
        let s = 0.5f64.powi(i / 2);
        let c = DVec3::new(s, s * 0.5, -s);
        for _ in 0..2 {
            tris.push([
                to_f32(c + 0.3 * s * rng.in_cube(1.0)),
                to_f32(c + 0.3 * s * rng.in_cube(1.0)),
                to_f32(c + 0.3 * s * rng.in_cube(1.0)),
            ]);
        }
    }
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    eprintln!("geometric spacing: depth {}", bvh.depth);
    // Binned SAH alone would go past MAX_DEPTH here; the median-split guard takes over.
    assert!(
        bvh.depth > 48,
        "the input no longer exercises the depth guard"
    );
    check_against_brute_force(&mut rng, &tris, &bvh, 2000);
}

#[test]
fn sah_cost_beats_single_leaf() {
    let mut rng = Rng(1000);
    let tris = random_soup(&mut rng, 1000);
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    let one_leaf = [BvhNode {
        min: bvh.nodes[0].min,
        left_or_first: 0,
        max: bvh.nodes[0].max,
        count: tris.len() as u32,
    }];
    let trivial = sah_cost_of(&one_leaf);
    assert!((trivial - 1000.0).abs() < 1e-9);
    eprintln!("SAH cost: {} (one leaf: {trivial})", bvh.sah_cost);
    assert!(
        bvh.sah_cost < 0.5 * trivial,
        "{} vs {trivial}",
        bvh.sah_cost
    );
}

#[test]
fn build_time_164k_triangles() {
    let mut rng = Rng(164);
    let n = 164_000;
    let tris: Vec<[Vec3; 3]> = (0..n)
        .map(|_| {
            let c = rng.in_cube(10.0);
            let s = 0.05 * 4f64.powf(rng.f64());
            [
                to_f32(c + s * rng.in_cube(1.0)),
                to_f32(c + s * rng.in_cube(1.0)),
                to_f32(c + s * rng.in_cube(1.0)),
            ]
        })
        .collect();
    let bvh = Bvh::build(&tris);
    eprintln!(
        "164k triangles: {:.3} s, {} nodes, depth {}, {} leaves, SAH {:.1}",
        bvh.build_seconds,
        bvh.nodes.len(),
        bvh.depth,
        bvh.leaf_count,
        bvh.sah_cost
    );
    validate(&bvh, &tris);
    if !cfg!(debug_assertions) {
        assert!(
            bvh.build_seconds < 2.0,
            "build took {} s",
            bvh.build_seconds
        );
    }
}

/// A jittered N×N grid of quads, each cut along a random diagonal, in a random plane far
/// from the origin. Returns the triangles and the index triples into the vertex grid.
fn planar_grid(rng: &mut Rng, n: usize) -> (Vec<Vec3>, Vec<[usize; 3]>, DVec3) {
    let rot = rng.rotation();
    let offset = DVec3::new(37.0, -12.5, 4.0);
    let mut verts = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let interior = i > 0 && i < n && j > 0 && j < n;
            let (jx, jy) = if interior {
                (rng.range(-0.3, 0.3), rng.range(-0.3, 0.3))
            } else {
                (0.0, 0.0)
            };
            let local = DVec3::new((i as f64 + jx) / n as f64, (j as f64 + jy) / n as f64, 0.0);
            verts.push(to_f32(
                offset + rot * (2.0 * local - DVec3::new(1.0, 1.0, 0.0)),
            ));
        }
    }
    let id = |i: usize, j: usize| j * (n + 1) + i;
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if rng.below(2) == 0 {
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            } else {
                faces.push([a, b, d]);
                faces.push([b, c, d]);
            }
        }
    }
    (verts, faces, rot * DVec3::Z)
}

/// Edges shared by two faces, and vertices all of whose edges are shared.
fn interior_features(
    faces: &[[usize; 3]],
    vertex_count: usize,
) -> (Vec<(usize, usize)>, Vec<usize>) {
    let mut edges: HashMap<(usize, usize), u32> = HashMap::new();
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut boundary = vec![false; vertex_count];
    let mut used = vec![false; vertex_count];
    for (&(a, b), &c) in &edges {
        used[a] = true;
        used[b] = true;
        if c != 2 {
            boundary[a] = true;
            boundary[b] = true;
        }
    }
    let mut interior_edges: Vec<(usize, usize)> = edges
        .iter()
        .filter(|&(_, &c)| c == 2)
        .map(|(&e, _)| e)
        .collect();
    interior_edges.sort_unstable();
    let interior_vertices = (0..vertex_count)
        .filter(|&v| used[v] && !boundary[v])
        .collect();
    (interior_edges, interior_vertices)
}

/// Aims rays at interior points, shared edges and shared vertices; returns the misses of
/// the BVH (closest hit and occlusion) and of brute force (every 8th ray).
fn count_misses(
    rng: &mut Rng,
    verts: &[Vec3],
    faces: &[[usize; 3]],
    rays: usize,
    origin_of: &mut dyn FnMut(&mut Rng, DVec3) -> DVec3,
) -> (usize, usize) {
    let tris: Vec<[Vec3; 3]> = faces.iter().map(|f| f.map(|i| verts[i])).collect();
    let bvh = Bvh::build(&tris);
    validate(&bvh, &tris);
    let (edges, inner) = interior_features(faces, verts.len());
    assert!(!edges.is_empty() && !inner.is_empty());
    let (mut misses, mut tested) = (0, 0);
    for k in 0..rays {
        let target = match k % 3 {
            0 => {
                let i = rng.below(tris.len());
                barycentric_point(rng, &tris[i], 1e-6)
            }
            1 => {
                let (a, b) = edges[rng.below(edges.len())];
                let s = rng.f64();
                (1.0 - s) * verts[a].as_dvec3() + s * verts[b].as_dvec3()
            }
            _ => verts[inner[rng.below(inner.len())]].as_dvec3(),
        };
        let o = origin_of(rng, target);
        let d = (target - o) * rng.range(0.5, 2.0);
        let hit = bvh.intersect(&tris, o, d, 0.0, f64::INFINITY);
        let occluded = bvh.occluded(&tris, o, d, 0.0, f64::INFINITY);
        if hit.is_none() || !occluded {
            misses += 1;
        }
        if k % 8 == 0 {
            tested += 1;
            if intersect_brute_force(&tris, o, d, 0.0, f64::INFINITY).is_none() {
                misses += 1;
            }
        }
    }
    assert!(tested > 0);
    (misses, rays)
}

#[test]
fn watertight_planar_grid() {
    let mut rng = Rng(0xED6E);
    let (verts, faces, normal) = planar_grid(&mut rng, 24);
    let mut origin_of = |rng: &mut Rng, target: DVec3| {
        let side = if rng.below(2) == 0 { 1.0 } else { -1.0 };
        target + side * rng.range(0.05, 3.0) * (normal + 0.8 * rng.in_cube(1.0))
    };
    let (misses, rays) = count_misses(&mut rng, &verts, &faces, 100_000, &mut origin_of);
    assert_eq!(misses, 0, "{misses} misses of {rays} rays");
}

#[test]
fn watertight_closed_mesh() {
    // A subdivided cube, pushed in and out radially per lattice point (so still closed and
    // star-shaped around its centre), rotated and moved off the origin.
    let mut rng = Rng(0xC10_5ED);
    let n = 10usize;
    let rot = rng.rotation();
    let centre = DVec3::new(-3.0, 250.0, 17.5);
    let mut index: HashMap<(usize, usize, usize), usize> = HashMap::new();
    let mut verts: Vec<Vec3> = Vec::new();
    let mut vertex = |p: (usize, usize, usize), rng: &mut Rng| -> usize {
        *index.entry(p).or_insert_with(|| {
            let local =
                DVec3::new(p.0 as f64, p.1 as f64, p.2 as f64) * (2.0 / n as f64) - DVec3::ONE;
            let r = rng.range(0.85, 1.15);
            verts.push(to_f32(centre + rot * (local * r)));
            verts.len() - 1
        })
    };
    let mut faces = Vec::new();
    for axis in 0..3 {
        for side in [0, n] {
            for a in 0..n {
                for b in 0..n {
                    let lattice = |da: usize, db: usize| {
                        let mut p = [0usize; 3];
                        p[axis] = side;
                        p[(axis + 1) % 3] = a + da;
                        p[(axis + 2) % 3] = b + db;
                        (p[0], p[1], p[2])
                    };
                    let q = [
                        vertex(lattice(0, 0), &mut rng),
                        vertex(lattice(1, 0), &mut rng),
                        vertex(lattice(1, 1), &mut rng),
                        vertex(lattice(0, 1), &mut rng),
                    ];
                    if rng.below(2) == 0 {
                        faces.push([q[0], q[1], q[2]]);
                        faces.push([q[0], q[2], q[3]]);
                    } else {
                        faces.push([q[0], q[1], q[3]]);
                        faces.push([q[1], q[2], q[3]]);
                    }
                }
            }
        }
    }
    let (edges, inner) = interior_features(&faces, verts.len());
    assert_eq!(inner.len(), verts.len(), "the mesh is not closed");
    assert_eq!(edges.len() * 2, faces.len() * 3);
    // Origins near the centre: every ray must leave through the surface.
    let mut origin_of = |rng: &mut Rng, _target: DVec3| centre + rot * rng.in_cube(0.4);
    let (misses, rays) = count_misses(&mut rng, &verts, &faces, 100_000, &mut origin_of);
    assert_eq!(misses, 0, "{misses} misses of {rays} rays");
    // And rays in random directions from inside.
    let tris: Vec<[Vec3; 3]> = faces.iter().map(|f| f.map(|i| verts[i])).collect();
    let bvh = Bvh::build(&tris);
    let escaped = (0..50_000)
        .filter(|_| {
            let o = centre + rot * rng.in_cube(0.4);
            bvh.intersect(&tris, o, rng.unit_vector(), 0.0, f64::INFINITY)
                .is_none()
        })
        .count();
    assert_eq!(escaped, 0);
}

#[test]
fn watertight_fan_vertex_and_spokes() {
    let mut rng = Rng(0xFA4);
    for _ in 0..200 {
        let rot = rng.rotation();
        let centre = rng.in_cube(20.0);
        let k = 3 + rng.below(12);
        let mut angles: Vec<f64> = (0..k)
            .map(|_| rng.range(0.0, std::f64::consts::TAU))
            .collect();
        angles.sort_by(f64::total_cmp);
        // Keep the fan a disc around the centre: no gap of half a turn or more.
        let gaps_ok = (0..k).all(|i| {
            let next = if i + 1 < k {
                angles[i + 1]
            } else {
                angles[0] + std::f64::consts::TAU
            };
            next - angles[i] < 3.0
        });
        if !gaps_ok {
            continue;
        }
        let c = to_f32(centre);
        let rim: Vec<Vec3> = angles
            .iter()
            .map(|&a| {
                to_f32(centre + rot * (rng.range(0.5, 2.0) * DVec3::new(a.cos(), a.sin(), 0.0)))
            })
            .collect();
        let tris: Vec<[Vec3; 3]> = (0..k).map(|i| [c, rim[i], rim[(i + 1) % k]]).collect();
        let bvh = Bvh::build(&tris);
        for r in 0..200 {
            let target = if r % 2 == 0 {
                c.as_dvec3()
            } else {
                let s = rng.f64();
                (1.0 - s) * c.as_dvec3() + s * rim[rng.below(k)].as_dvec3()
            };
            let o = target + rng.range(0.01, 5.0) * rng.unit_vector();
            let d = target - o;
            assert!(
                intersect_brute_force(&tris, o, d, 0.0, f64::INFINITY).is_some(),
                "brute force missed the fan: o={o} d={d}"
            );
            assert!(bvh.intersect(&tris, o, d, 0.0, f64::INFINITY).is_some());
            assert!(bvh.occluded(&tris, o, d, 0.0, f64::INFINITY));
        }
    }
}

#[test]
fn shared_edge_pair_never_both_miss() {
    let mut rng = Rng(0x5A4ED);
    let mut misses = 0;
    for _ in 0..100_000 {
        let a = rng.in_cube(3.0);
        let b = rng.in_cube(3.0);
        let c = rng.in_cube(3.0);
        let d = rng.in_cube(3.0);
        let [a, b, c, d] = [a, b, c, d].map(|p| to_f32(p).as_dvec3());
        let s = rng.f64();
        let target = (1.0 - s) * a + s * b;
        let o = rng.in_cube(6.0);
        let dir = target - o;
        // Triangles (a, b, c) and (b, a, d) share the edge a–b; with c and d on opposite
        // sides of the plane through the ray and the edge, the ray must hit one of them.
        let n = dir.cross(b - a);
        if n.dot(c - a).signum() == n.dot(d - a).signum() {
            continue;
        }
        let h1 = intersect_triangle_watertight(o, dir, a, b, c);
        let h2 = intersect_triangle_watertight(o, dir, b, a, d);
        if h1.is_none() && h2.is_none() {
            misses += 1;
        }
    }
    assert_eq!(misses, 0);
}

#[test]
fn triangle_edge_cases() {
    let v0 = DVec3::new(0.0, 0.0, 0.0);
    let v1 = DVec3::new(1.0, 0.0, 0.0);
    let v2 = DVec3::new(0.0, 1.0, 0.0);
    let down = DVec3::new(0.0, 0.0, -1.0);
    let hit = |o: DVec3, d: DVec3| intersect_triangle_watertight(o, d, v0, v1, v2);

    // Interior, from both sides (double-sided), with a non-unit direction.
    let (t, u, v) = hit(DVec3::new(0.25, 0.5, 2.0), 4.0 * down).unwrap();
    assert!((t - 0.5).abs() < 1e-15 && (u - 0.25).abs() < 1e-15 && (v - 0.5).abs() < 1e-15);
    let (t, u, v) = hit(DVec3::new(0.25, 0.5, -2.0), -down).unwrap();
    assert!((t - 2.0).abs() < 1e-15 && (u - 0.25).abs() < 1e-15 && (v - 0.5).abs() < 1e-15);

    // Parallel to the plane: above it, and in it.
    assert!(hit(DVec3::new(-1.0, 0.25, 1.0), DVec3::X).is_none());
    assert!(hit(DVec3::new(-1.0, 0.25, 0.0), DVec3::X).is_none());
    assert!(hit(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0)).is_none());

    // Exactly on an edge, and exactly on each vertex.
    let (t, u, v) = hit(DVec3::new(0.5, 0.0, 1.0), down).unwrap();
    assert_eq!((t, u, v), (1.0, 0.5, 0.0));
    let (t, u, v) = hit(DVec3::new(0.5, 0.5, 1.0), down).unwrap();
    assert_eq!((t, u, v), (1.0, 0.5, 0.5));
    assert_eq!(hit(DVec3::new(0.0, 0.0, 1.0), down), Some((1.0, 0.0, 0.0)));
    assert_eq!(hit(DVec3::new(1.0, 0.0, 1.0), down), Some((1.0, 1.0, 0.0)));
    assert_eq!(hit(DVec3::new(0.0, 1.0, 1.0), down), Some((1.0, 0.0, 1.0)));
    // Just outside the edge and the vertex.
    assert!(hit(DVec3::new(0.5, -1e-12, 1.0), down).is_none());
    assert!(hit(DVec3::new(1.0 + 1e-12, 0.0, 1.0), down).is_none());
    assert!(hit(DVec3::new(0.5 + 1e-12, 0.5, 1.0), down).is_none());

    // Behind the origin: the triangle test reports t < 0; the range (tmin, tmax) rejects it.
    let o = DVec3::new(0.2, 0.2, -1.0);
    let (t, _, _) = hit(o, down).unwrap();
    assert_eq!(t, -1.0);
    let tris = [[v0.as_vec3(), v1.as_vec3(), v2.as_vec3()]];
    let bvh = Bvh::build(&tris);
    assert!(intersect_brute_force(&tris, o, down, 0.0, f64::INFINITY).is_none());
    assert!(bvh.intersect(&tris, o, down, 0.0, f64::INFINITY).is_none());
    assert!(!bvh.occluded(&tris, o, down, 0.0, f64::INFINITY));
    assert!(bvh.intersect(&tris, o, down, -2.0, f64::INFINITY).is_some());
    // tmax and tmin are exclusive.
    let o = DVec3::new(0.2, 0.2, 1.0);
    assert!(bvh.intersect(&tris, o, down, 0.0, 1.0).is_none());
    assert!(bvh.intersect(&tris, o, down, 1.0, 2.0).is_none());
    assert!(!bvh.occluded(&tris, o, down, 0.0, 1.0));
    assert!(bvh.occluded(&tris, o, down, 0.0, 1.0 + 1e-12));
    assert_eq!(
        bvh.intersect(&tris, o, down, 0.5, 1.5).map(|h| h.0),
        Some(0)
    );

    // Degenerate triangles: two equal vertices, collinear, a point.
    let o = DVec3::new(0.5, 0.0, 1.0);
    assert!(intersect_triangle_watertight(o, down, v0, v0, v1).is_none());
    assert!(intersect_triangle_watertight(o, down, v0, v1, 2.0 * v1).is_none());
    assert!(intersect_triangle_watertight(DVec3::new(0.0, 0.0, 1.0), down, v0, v0, v0).is_none());

    // A zero direction never hits.
    assert!(hit(DVec3::new(0.25, 0.25, 0.0), DVec3::ZERO).is_none());
}

#[test]
fn barycentrics_reproduce_the_hit_point() {
    let mut rng = Rng(0xBA4C);
    for _ in 0..10_000 {
        let [v0, v1, v2] = [rng.in_cube(2.0), rng.in_cube(2.0), rng.in_cube(2.0)];
        let (u, v) = (rng.range(0.01, 0.49), rng.range(0.01, 0.49));
        let p = (1.0 - u - v) * v0 + u * v1 + v * v2;
        let o = rng.in_cube(5.0);
        let d = (p - o) * rng.range(0.1, 10.0);
        let n = (v1 - v0).cross(v2 - v0).normalize();
        if n.dot(d.normalize()).abs() < 1e-3 {
            continue;
        }
        let (t, hu, hv) = intersect_triangle_watertight(o, d, v0, v1, v2).expect("missed");
        assert!((o + t * d - p).length() < 1e-9, "t");
        assert!(
            (hu - u).abs() < 1e-7 && (hv - v).abs() < 1e-7,
            "({hu}, {hv}) vs ({u}, {v})"
        );
        // Same result with the vertices cycled (u, v move with them).
        let (t2, hu2, hv2) = intersect_triangle_watertight(o, d, v1, v2, v0).unwrap();
        assert!((t2 - t).abs() < 1e-9 * t.abs().max(1.0));
        assert!((hu2 - hv).abs() < 1e-7 && (hv2 - (1.0 - u - v)).abs() < 1e-7);
    }
}

/// The parallel build (bvh_parallel.rs) makes the serial builder's tree, node for node, with
/// the same triangle order, also where the depth guard's median splits take over.
#[test]
fn the_parallel_build_equals_the_serial_one() {
    let mut rng = Rng(99);
    let mut tris: Vec<[Vec3; 3]> = Vec::new();
    for i in 0..60_000 {
        // Clusters of very different sizes, so that some subtrees run deep.
        let s = 10f64.powi(-(i % 7));
        let c = DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ) * s;
        tris.push(std::array::from_fn(|_| {
            (c + DVec3::new(rng.f64(), rng.f64(), rng.f64()) * 0.01 * s).as_vec3()
        }));
    }
    assert!(tris.len() > 2 * super::super::bvh_parallel::PARALLEL_MIN_TRIANGLES);
    let parallel = Bvh::build(&tris);
    let (tri_bounds, centroids): (Vec<Box3>, Vec<Vec3A>) = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(Vec3A::from);
            let b = Box3 {
                min: a.min(b).min(c),
                max: a.max(b).max(c),
            };
            (b, b.center())
        })
        .unzip();
    let mut serial = Builder {
        tri_bounds: &tri_bounds,
        centroids: &centroids,
        order: (0..tris.len() as u32).collect(),
        nodes: Vec::new(),
        depth: 0,
        leaf_count: 0,
    };
    serial.run(1);
    assert_eq!(parallel.triangle_order, serial.order);
    assert_eq!(parallel.nodes.len(), serial.nodes.len());
    assert!(parallel.nodes == serial.nodes, "the trees differ");
    assert_eq!(
        (parallel.depth, parallel.leaf_count),
        (serial.depth, serial.leaf_count)
    );
}

#[test]
fn a_tree_from_elsewhere_is_checked_and_measured_like_a_built_one() {
    let mut rng = Rng(0x5EED_0042);
    let tris = random_soup(&mut rng, 500);
    let bvh = Bvh::build(&tris);
    let again = Bvh::from_nodes(bvh.nodes.clone(), bvh.triangle_order.clone(), 500, 0.0).unwrap();
    assert_eq!(again.sah_cost, bvh.sah_cost);
    assert_eq!((again.depth, again.leaf_count), (bvh.depth, bvh.leaf_count));

    let leaf = bvh.nodes.iter().position(|n| n.count >= 2).unwrap();
    let first = bvh.nodes[leaf].left_or_first as usize;
    let mut order = bvh.triangle_order.clone();
    order[first + 1] = order[first];
    let e = Bvh::from_nodes(bvh.nodes.clone(), order, 500, 0.0).unwrap_err();
    assert!(e.contains("in two leaves"), "{e}");
    let e = Bvh::from_nodes(bvh.nodes.clone(), bvh.triangle_order.clone(), 501, 0.0).unwrap_err();
    assert!(e.contains("triangle 500 is in no leaf"), "{e}");
    let mut nodes = bvh.nodes.clone();
    nodes[0].left_or_first = nodes.len() as u32;
    let e = Bvh::from_nodes(nodes, bvh.triangle_order.clone(), 500, 0.0).unwrap_err();
    assert!(e.contains("has children"), "{e}");
}
