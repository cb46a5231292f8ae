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
//! Top-down binned SAH ([`BINS`] bins over the centroid bounds on each axis, best axis and
//! split plane), with the costs [`C_TRAVERSAL`] and [`C_INTERSECT`]:
//!
//! * a node with `count <= 2` triangles is a leaf;
//! * otherwise the best binned split is taken when its SAH cost is lower than the leaf cost,
//!   or when the node holds more than [`MAX_LEAF_SIZE`] triangles;
//! * when no binned split exists (all centroids equal) a node with more than
//!   [`MAX_LEAF_SIZE`] triangles is split in the middle of its index range;
//! * near [`MAX_DEPTH`] the builder switches to median (object) splits, which halve the
//!   triangle count at every level, so the depth never exceeds [`MAX_DEPTH`].
//!
//! # Intersection
//!
//! [`intersect_triangle_watertight`] is the watertight test of Woop, Benthin and Wald (JCGT
//! 2013) in f64, the reference for the f32 version in `shaders/intersect.wgsl` (same axis
//! permutation, same shear, same edge functions; here their signs are exact, through an fma
//! fallback near 0). The slab test widens the box interval by a few ulps so that it never
//! culls a box the ray truly touches.

use web_time::Instant;

use glam::{DVec3, UVec3, Vec3, Vec3A};

use super::Aabb;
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
const MIN_SPLIT_SIZE: usize = 2;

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

/// `ceil(log2(n))` for `n >= 1`.
fn ceil_log2(n: usize) -> u32 {
    usize::BITS - (n - 1).leading_zeros()
}

/// An axis-aligned box on SIMD vectors (the builder's working type).
#[derive(Clone, Copy, Debug)]
pub(super) struct Box3 {
    pub min: Vec3A,
    pub max: Vec3A,
}

impl Box3 {
    const EMPTY: Box3 = Box3 {
        min: Vec3A::splat(f32::INFINITY),
        max: Vec3A::splat(f32::NEG_INFINITY),
    };

    #[inline]
    fn union(&self, o: &Box3) -> Box3 {
        Box3 {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    #[inline]
    fn grow(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    #[inline]
    fn center(&self) -> Vec3A {
        0.5 * (self.min + self.max)
    }

    /// Extent, 0 for an empty box.
    #[inline]
    fn extent(&self) -> Vec3A {
        (self.max - self.min).max(Vec3A::ZERO)
    }

    /// Surface area, 0 for an empty box.
    #[inline]
    fn area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
}

#[derive(Clone, Copy)]
pub(super) struct Task {
    pub node: usize,
    pub start: usize,
    pub end: usize,
    pub depth: u32,
    /// Bounds of the triangles of `order[start..end]`, and of their centroids.
    pub bounds: Box3,
    pub centroid_bounds: Box3,
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Box3,
    count: usize,
}

impl Bin {
    const EMPTY: Bin = Bin {
        bounds: Box3::EMPTY,
        count: 0,
    };
}

#[derive(Clone, Copy)]
struct BinnedSplit {
    axis: usize,
    /// Triangles whose centroid falls in a bin `< bin` go left.
    bin: usize,
    /// Unnormalized SAH cost: `C_T * area + C_I * (area_l * n_l + area_r * n_r)`.
    cost: f32,
    left_count: usize,
    left_bounds: Box3,
    right_bounds: Box3,
}

/// What a node becomes: a leaf, or two children over `order[start..mid]` and
/// `order[mid..end]` with their triangle and centroid bounds.
pub(super) enum Split {
    Leaf,
    Inner {
        mid: usize,
        left: (Box3, Box3),
        right: (Box3, Box3),
    },
}

/// Bin of a centroid coordinate. `scale` is `BINS / extent` (0 for a flat axis); the cast
/// saturates, so rounding at either end stays in range.
#[inline]
fn bin_index(c: f32, cmin: f32, scale: f32) -> usize {
    (((c - cmin) * scale) as usize).min(BINS - 1)
}

/// The serial builder over `order` (one subtree of the parallel build, bvh_parallel.rs).
pub(super) struct Builder<'a> {
    pub tri_bounds: &'a [Box3],
    pub centroids: &'a [Vec3A],
    pub order: Vec<u32>,
    pub nodes: Vec<BvhNode>,
    pub depth: u32,
    pub leaf_count: u32,
}

impl Builder<'_> {
    /// Builds the whole tree over `order`, its root at `depth`, depth first: a node's two
    /// children are adjacent and the left subtree is numbered before the right one.
    pub fn run(&mut self, depth: u32) {
        let n = self.order.len();
        self.nodes.push(bytemuck::Zeroable::zeroed());
        let (bounds, centroid_bounds) = self.range_bounds(0, n);
        // Depth-first; the stack holds at most one pending sibling per level.
        let mut stack = vec![Task {
            node: 0,
            start: 0,
            end: n,
            depth,
            bounds,
            centroid_bounds,
        }];
        while let Some(task) = stack.pop() {
            let split = self.choose_split(&task);
            let left_index = self.nodes.len();
            let node = &mut self.nodes[task.node];
            node.min = task.bounds.min.to_array();
            node.max = task.bounds.max.to_array();
            match split {
                Split::Inner { mid, left, right } => {
                    debug_assert!(task.start < mid && mid < task.end);
                    node.left_or_first = left_index as u32;
                    node.count = 0;
                    self.nodes.push(bytemuck::Zeroable::zeroed());
                    self.nodes.push(bytemuck::Zeroable::zeroed());
                    stack.push(Task {
                        node: left_index + 1,
                        start: mid,
                        end: task.end,
                        depth: task.depth + 1,
                        bounds: right.0,
                        centroid_bounds: right.1,
                    });
                    stack.push(Task {
                        node: left_index,
                        start: task.start,
                        end: mid,
                        depth: task.depth + 1,
                        bounds: left.0,
                        centroid_bounds: left.1,
                    });
                }
                Split::Leaf => {
                    node.left_or_first = task.start as u32;
                    node.count = (task.end - task.start) as u32;
                    self.leaf_count += 1;
                    self.depth = self.depth.max(task.depth);
                }
            }
        }
    }

    /// Bounds of the triangles and of their centroids in `order[start..end]`.
    pub fn range_bounds(&self, start: usize, end: usize) -> (Box3, Box3) {
        let mut bounds = Box3::EMPTY;
        let mut centroid_bounds = Box3::EMPTY;
        for &i in &self.order[start..end] {
            let i = i as usize;
            bounds = bounds.union(&self.tri_bounds[i]);
            centroid_bounds.grow(self.centroids[i]);
        }
        (bounds, centroid_bounds)
    }

    /// A split of `order[start..end]` at `mid` (already ordered) without known bounds.
    fn split_at(&self, start: usize, mid: usize, end: usize) -> Split {
        Split::Inner {
            mid,
            left: self.range_bounds(start, mid),
            right: self.range_bounds(mid, end),
        }
    }

    /// Decides what `task` becomes, reordering `order[start..end]` for a split.
    pub fn choose_split(&mut self, task: &Task) -> Split {
        let (start, end) = (task.start, task.end);
        let count = end - start;
        if count <= MIN_SPLIT_SIZE || task.depth >= MAX_DEPTH {
            return Split::Leaf;
        }
        // Depth guard: median splits halve the count, so from here they reach single
        // triangles within `ceil_log2(count)` levels, still within MAX_DEPTH.
        if task.depth + ceil_log2(count) >= MAX_DEPTH {
            if count <= MAX_LEAF_SIZE {
                return Split::Leaf;
            }
            let mid = self.median_split(start, end, &task.centroid_bounds);
            return self.split_at(start, mid, end);
        }
        let leaf_cost = task.bounds.area() * count as f32 * C_INTERSECT as f32;
        match self.best_binned_split(task) {
            Some(s) if count > MAX_LEAF_SIZE || s.cost < leaf_cost => {
                let (mid, left_centroids, right_centroids) =
                    self.partition(start, end, &task.centroid_bounds, &s);
                Split::Inner {
                    mid,
                    left: (s.left_bounds, left_centroids),
                    right: (s.right_bounds, right_centroids),
                }
            }
            Some(_) => Split::Leaf,
            // All centroids equal: no spatial criterion left, split the index range.
            None if count > MAX_LEAF_SIZE => self.split_at(start, start + count / 2, end),
            None => Split::Leaf,
        }
    }

    fn best_binned_split(&self, task: &Task) -> Option<BinnedSplit> {
        let cb = &task.centroid_bounds;
        let ext = cb.extent();
        if ext.max_element() <= 0.0 {
            return None;
        }
        let cmin = cb.min;
        let scale = Vec3A::select(
            ext.cmpgt(Vec3A::ZERO),
            Vec3A::splat(BINS as f32) / ext,
            Vec3A::ZERO,
        );
        let last = UVec3::splat(BINS as u32 - 1);
        let mut bins = [[Bin::EMPTY; BINS]; 3];
        for &i in &self.order[task.start..task.end] {
            let i = i as usize;
            // Lane-wise the same arithmetic as `bin_index`.
            let k = ((self.centroids[i] - cmin) * scale).as_uvec3().min(last);
            let b = &self.tri_bounds[i];
            for (axis, bins) in bins.iter_mut().enumerate() {
                let bin = &mut bins[k[axis] as usize];
                bin.bounds = bin.bounds.union(b);
                bin.count += 1;
            }
        }
        let traversal = C_TRAVERSAL as f32 * task.bounds.area();
        let c_i = C_INTERSECT as f32;
        let mut best: Option<(usize, usize, f32, usize)> = None;
        for (axis, bins) in bins.iter().enumerate() {
            if ext[axis] <= 0.0 {
                continue;
            }
            // right_area[k], right_count[k]: bins k.. on the right.
            let mut right_area = [0f32; BINS];
            let mut right_count = [0usize; BINS];
            let mut acc = Box3::EMPTY;
            let mut cnt = 0usize;
            for k in (1..BINS).rev() {
                acc = acc.union(&bins[k].bounds);
                cnt += bins[k].count;
                right_area[k] = acc.area();
                right_count[k] = cnt;
            }
            let mut acc = Box3::EMPTY;
            let mut cnt = 0usize;
            for k in 1..BINS {
                acc = acc.union(&bins[k - 1].bounds);
                cnt += bins[k - 1].count;
                let n_right = right_count[k];
                if cnt == 0 || n_right == 0 {
                    continue;
                }
                let cost =
                    traversal + c_i * (acc.area() * cnt as f32 + right_area[k] * n_right as f32);
                if best.is_none_or(|b| cost < b.2) {
                    best = Some((axis, k, cost, cnt));
                }
            }
        }
        let (axis, bin, cost, left_count) = best?;
        let side = |range: std::ops::Range<usize>| {
            bins[axis][range]
                .iter()
                .fold(Box3::EMPTY, |acc, b| acc.union(&b.bounds))
        };
        Some(BinnedSplit {
            axis,
            bin,
            cost,
            left_count,
            left_bounds: side(0..bin),
            right_bounds: side(bin..BINS),
        })
    }

    /// Partitions `order[start..end]` by the split's bin; returns the split position and
    /// the centroid bounds of both sides.
    fn partition(
        &mut self,
        start: usize,
        end: usize,
        cb: &Box3,
        s: &BinnedSplit,
    ) -> (usize, Box3, Box3) {
        let ext = cb.extent()[s.axis];
        let cmin = cb.min[s.axis];
        let scale = BINS as f32 / ext;
        let mut left = Box3::EMPTY;
        let mut right = Box3::EMPTY;
        let (mut i, mut j) = (start, end);
        while i < j {
            let c = self.centroids[self.order[i] as usize];
            if bin_index(c[s.axis], cmin, scale) < s.bin {
                left.grow(c);
                i += 1;
            } else {
                right.grow(c);
                j -= 1;
                self.order.swap(i, j);
            }
        }
        debug_assert_eq!(i - start, s.left_count);
        (i, left, right)
    }

    /// Object median along the axis of largest centroid extent.
    fn median_split(&mut self, start: usize, end: usize, cb: &Box3) -> usize {
        let mid = start + (end - start) / 2;
        let ext = cb.extent();
        if ext.max_element() <= 0.0 {
            return mid;
        }
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let centroids = &self.centroids;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        mid
    }
}

#[cfg(test)]
#[path = "bvh_tests.rs"]
pub(crate) mod tests;
