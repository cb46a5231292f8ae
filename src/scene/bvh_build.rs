//! The serial BVH builder over one range of triangles (`bvh_parallel.rs` runs it per subtree
//! on all cores) and its working types.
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

use glam::{UVec3, Vec3A};

use super::bvh::{
    BINS, BvhNode, C_INTERSECT, C_TRAVERSAL, MAX_DEPTH, MAX_LEAF_SIZE, MIN_SPLIT_SIZE,
};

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
    pub(super) fn center(&self) -> Vec3A {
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
    /// The task of the root, node 0 over the whole of `order`, at `depth`.
    pub fn root_task(&self, depth: u32) -> Task {
        let n = self.order.len();
        let (bounds, centroid_bounds) = self.range_bounds(0, n);
        Task {
            node: 0,
            start: 0,
            end: n,
            depth,
            bounds,
            centroid_bounds,
        }
    }

    /// Builds the whole tree over `order`, its root at `depth`, depth first: a node's two
    /// children are adjacent and the left subtree is numbered before the right one.
    pub fn run(&mut self, depth: u32) {
        self.nodes.push(bytemuck::Zeroable::zeroed());
        // Depth-first; the stack holds at most one pending sibling per level.
        let mut stack = vec![self.root_task(depth)];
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
