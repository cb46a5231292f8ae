//! Bounding volume hierarchy over triangles, built on the CPU (the GPU traverses its 4-wide
//! collapse, `bvh_wide.rs`), and an f64 reference traversal used by the tests.
//!
//! # Layout
//!
//! [`Bvh::nodes`] is a flat array of 32-byte [`BvhNode`]s with the root at index 0. The two
//! children of an interior node are adjacent (left at `k`, right at `k + 1`), so a node needs
//! a single child index. A leaf holds a contiguous range of [`Bvh::triangle_order`], whose
//! values are the original triangle indices.
//!
//! # Builder
//!
//! Top-down binned SAH over all cores: `bvh_build.rs` (one subtree) and `bvh_parallel.rs`.
//!
//! # Intersection
//!
//! [`intersect_triangle_watertight`] is the watertight test of Woop, Benthin and Wald (JCGT
//! 2013) in f64, the reference for the f32 version in `shaders/intersect.wgsl` (same axis
//! permutation, same shear, same edge functions; here their signs are exact, through an fma
//! fallback near 0). The slab test widens the box interval by a few ulps so that it never
//! culls a box the ray truly touches.

use web_time::Instant;

use glam::{DVec3, Vec3, Vec3A};

use super::Aabb;
use super::bvh_build::Box3;
use super::ray_triangle::Ray;
pub use super::ray_triangle::{intersect_brute_force, intersect_triangle_watertight};

/// One node of the flattened BVH (32 bytes, the layout of the WGSL `BvhNode` struct).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable, PartialEq)]
pub struct BvhNode {
    pub min: [f32; 3],
    /// Interior: index of the left child; the right child is left + 1. Leaf: first index into `Bvh::triangle_order`.
    pub left_or_first: u32,
    pub max: [f32; 3],
    /// 0 for an interior node, else the number of triangles in the leaf (>= 1).
    pub count: u32,
}

const _: () = assert!(std::mem::size_of::<BvhNode>() == 32);

impl BvhNode {
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    pub fn aabb(&self) -> Aabb {
        Aabb {
            min: Vec3::from_array(self.min),
            max: Vec3::from_array(self.max),
        }
    }

    /// Surface area in f64.
    fn area_f64(&self) -> f64 {
        let e = [
            f64::from(self.max[0]) - f64::from(self.min[0]),
            f64::from(self.max[1]) - f64::from(self.min[1]),
            f64::from(self.max[2]) - f64::from(self.min[2]),
        ];
        if e[0] < 0.0 || e[1] < 0.0 || e[2] < 0.0 {
            return 0.0;
        }
        2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
    }
}

/// A BVH over a triangle list (see the module docs).
#[derive(Clone, Debug)]
pub struct Bvh {
    /// The nodes; the root is `nodes[0]`.
    pub nodes: Vec<BvhNode>,
    /// Leaf ranges index this; the values are original triangle indices.
    pub triangle_order: Vec<u32>,
    /// Wall-clock time of [`Bvh::build`].
    pub build_seconds: f64,
    /// SAH cost of the tree: the sum over interior nodes of
    /// `area(n) / area(root) * C_TRAVERSAL` plus the sum over leaves of
    /// `area(n) / area(root) * count * C_INTERSECT`, with [`C_TRAVERSAL`] = 1 and
    /// [`C_INTERSECT`] = 1. A one-leaf tree over `n` triangles costs `n`. When the root has
    /// zero area (all triangles collinear or at one point) every area ratio is taken as 1.
    pub sah_cost: f64,
    /// Maximum root-to-leaf depth, counting the root as 1.
    pub depth: u32,
    /// Number of leaves (`nodes.len() == 2 * leaf_count - 1`).
    pub leaf_count: u32,
}

/// The deepest tree the builder makes: it guarantees `depth <= MAX_DEPTH`, which is what lets
/// the wide collapse keep every GPU traversal within `bvh_wide::TRAVERSAL_STACK` entries.
pub const MAX_DEPTH: u32 = 64;

/// SAH cost of traversing an interior node (relative to one triangle test).
pub const C_TRAVERSAL: f64 = 1.0;
/// SAH cost of one ray-triangle test.
pub const C_INTERSECT: f64 = 1.0;
/// Number of SAH bins per axis.
pub const BINS: usize = 32;
/// Leaves hold at most this many triangles unless forced by the depth limit.
pub const MAX_LEAF_SIZE: usize = 8;
/// Nodes with at most this many triangles always become leaves.
pub(super) const MIN_SPLIT_SIZE: usize = 2;

/// Relative widening of the slab interval: larger than the few ulps of rounding error of
/// `(b - o) * (1 / d)` in f64, so the test is conservative.
pub(super) const SLAB_PAD: f64 = 64.0 * f64::EPSILON;

impl Bvh {
    /// Builds the BVH. `triangles` must hold at least one triangle and no NaN; degenerate
    /// (zero-area) triangles are allowed.
    pub fn build(triangles: &[[Vec3; 3]]) -> Bvh {
        let started = Instant::now();
        assert!(
            !triangles.is_empty(),
            "Bvh::build needs at least one triangle"
        );
        assert!(
            triangles.len() <= (u32::MAX / 2) as usize,
            "too many triangles for a BVH with u32 indices"
        );
        let n = triangles.len();
        let mut tri_bounds = Vec::with_capacity(n);
        let mut centroids = Vec::with_capacity(n);
        for t in triangles {
            let [a, b, c] = t.map(Vec3A::from);
            let b = Box3 {
                min: a.min(b).min(c),
                max: a.max(b).max(c),
            };
            centroids.push(b.center());
            tri_bounds.push(b);
        }
        let built =
            super::bvh_parallel::build_subtree(&tri_bounds, &centroids, (0..n as u32).collect(), 1);
        let sah_cost = sah_cost_of(&built.nodes);
        Bvh {
            nodes: built.nodes,
            triangle_order: built.order,
            build_seconds: started.elapsed().as_secs_f64(),
            sah_cost,
            depth: built.depth,
            leaf_count: built.leaf_count,
        }
    }

    /// A tree built elsewhere (another builder, for comparison), in this layout: the root at
    /// 0, siblings adjacent, leaves indexing `triangle_order`. It is checked: every node
    /// reachable once, every triangle of `0..triangles` in exactly one leaf, the depth at
    /// most [`MAX_DEPTH`] (what the GPU traversal's stack assumes).
    pub fn from_nodes(
        nodes: Vec<BvhNode>,
        triangle_order: Vec<u32>,
        triangles: usize,
        build_seconds: f64,
    ) -> Result<Bvh, String> {
        if nodes.is_empty() {
            return Err("the tree has no nodes".into());
        }
        let (mut seen_node, mut seen_tri) = (vec![false; nodes.len()], vec![false; triangles]);
        let (mut depth, mut leaf_count) = (0u32, 0u32);
        let mut stack = vec![(0usize, 1u32)];
        while let Some((i, d)) = stack.pop() {
            if std::mem::replace(&mut seen_node[i], true) {
                return Err(format!("node {i} is reached twice"));
            }
            depth = depth.max(d);
            let n = &nodes[i];
            let first = n.left_or_first as usize;
            if n.is_leaf() {
                leaf_count += 1;
                let leaf = triangle_order
                    .get(first..first + n.count as usize)
                    .ok_or_else(|| format!("leaf {i} runs past the triangle order"))?;
                for &t in leaf {
                    let slot = seen_tri
                        .get_mut(t as usize)
                        .ok_or_else(|| format!("leaf {i} names triangle {t} of {triangles}"))?;
                    if std::mem::replace(slot, true) {
                        return Err(format!("triangle {t} is in two leaves"));
                    }
                }
            } else if first == 0 || first + 1 >= nodes.len() {
                return Err(format!(
                    "node {i} has children {first}, {} of {}",
                    first + 1,
                    nodes.len()
                ));
            } else {
                stack.extend([(first, d + 1), (first + 1, d + 1)]);
            }
        }
        if depth > MAX_DEPTH {
            return Err(format!("the tree is {depth} deep, more than {MAX_DEPTH}"));
        }
        if let Some(t) = seen_tri.iter().position(|&s| !s) {
            return Err(format!("triangle {t} is in no leaf"));
        }
        if seen_node.iter().any(|&s| !s) || triangle_order.len() != triangles {
            return Err("the tree has unreachable nodes or extra triangle slots".into());
        }
        Ok(Bvh {
            sah_cost: sah_cost_of(&nodes),
            nodes,
            triangle_order,
            build_seconds,
            depth,
            leaf_count,
        })
    }

    /// Closest hit with the f64 watertight test below; returns (original triangle index, t, u, v) with t in (tmin, tmax).
    pub fn intersect(
        &self,
        triangles: &[[Vec3; 3]],
        origin: DVec3,
        dir: DVec3,
        tmin: f64,
        tmax: f64,
    ) -> Option<(u32, f64, f64, f64)> {
        let ray = Ray::new(origin, dir)?;
        let mut best = None;
        let mut t_best = tmax;
        let mut node_index = 0usize;
        ray.hit_box(&self.nodes[0], tmin, t_best)?;
        // Pending far children with their entry distances: at most one per level.
        let mut stack = [(0u32, 0f64); MAX_DEPTH as usize];
        let mut sp = 0usize;
        loop {
            let node = &self.nodes[node_index];
            if node.is_leaf() {
                let first = node.left_or_first as usize;
                for &tri in &self.triangle_order[first..first + node.count as usize] {
                    if let Some((t, u, v)) = ray.hit_triangle(&triangles[tri as usize])
                        && t > tmin
                        && t < t_best
                    {
                        t_best = t;
                        best = Some((tri, t, u, v));
                    }
                }
            } else {
                let left = node.left_or_first as usize;
                let hl = ray.hit_box(&self.nodes[left], tmin, t_best);
                let hr = ray.hit_box(&self.nodes[left + 1], tmin, t_best);
                match (hl, hr) {
                    (Some(tl), Some(tr)) => {
                        let (near, far, t_far) = if tl <= tr {
                            (left, left + 1, tr)
                        } else {
                            (left + 1, left, tl)
                        };
                        stack[sp] = (far as u32, t_far);
                        sp += 1;
                        node_index = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node_index = left;
                        continue;
                    }
                    (None, Some(_)) => {
                        node_index = left + 1;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next pending node that can still hold a closer hit.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let (next, t_enter) = stack[sp];
                if t_enter <= t_best {
                    node_index = next as usize;
                    break;
                }
            }
        }
    }

    /// Any hit in (tmin, tmax).
    pub fn occluded(
        &self,
        triangles: &[[Vec3; 3]],
        origin: DVec3,
        dir: DVec3,
        tmin: f64,
        tmax: f64,
    ) -> bool {
        let Some(ray) = Ray::new(origin, dir) else {
            return false;
        };
        if ray.hit_box(&self.nodes[0], tmin, tmax).is_none() {
            return false;
        }
        let mut stack = [0u32; MAX_DEPTH as usize];
        let mut sp = 0usize;
        let mut node_index = 0usize;
        loop {
            let node = &self.nodes[node_index];
            if node.is_leaf() {
                let first = node.left_or_first as usize;
                for &tri in &self.triangle_order[first..first + node.count as usize] {
                    if let Some((t, _, _)) = ray.hit_triangle(&triangles[tri as usize])
                        && t > tmin
                        && t < tmax
                    {
                        return true;
                    }
                }
            } else {
                let left = node.left_or_first as usize;
                let hl = ray.hit_box(&self.nodes[left], tmin, tmax).is_some();
                let hr = ray.hit_box(&self.nodes[left + 1], tmin, tmax).is_some();
                match (hl, hr) {
                    (true, true) => {
                        stack[sp] = (left + 1) as u32;
                        sp += 1;
                        node_index = left;
                        continue;
                    }
                    (true, false) => {
                        node_index = left;
                        continue;
                    }
                    (false, true) => {
                        node_index = left + 1;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            if sp == 0 {
                return false;
            }
            sp -= 1;
            node_index = stack[sp] as usize;
        }
    }
}

/// SAH cost of a tree whose every node is reachable (see [`Bvh::sah_cost`]).
fn sah_cost_of(nodes: &[BvhNode]) -> f64 {
    let root_area = nodes[0].area_f64();
    nodes
        .iter()
        .map(|n| {
            let ratio = if root_area > 0.0 {
                n.area_f64() / root_area
            } else {
                1.0
            };
            if n.is_leaf() {
                ratio * f64::from(n.count) * C_INTERSECT
            } else {
                ratio * C_TRAVERSAL
            }
        })
        .sum()
}

#[cfg(test)]
#[path = "bvh_tests.rs"]
pub(crate) mod tests;
