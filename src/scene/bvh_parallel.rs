//! The BVH build on all cores: the top of the tree is split as the serial builder would split
//! it, and the two halves of every large node are built at once with `rayon::join`, each by
//! the serial builder of `bvh.rs` on its own share of the triangle order. The halves are then
//! stitched in the serial builder's numbering (a node, its two adjacent children, the left
//! subtree, then the right one), so the tree is the one the serial build makes, node for node
//! (`bvh_tests.rs` checks it). On this 2-core machine a 10.5 M-triangle build went from
//! 8.4 s to 5.7 s (docs/size_sweep.py level 9; SAH cost 26.62 both times).

use super::bvh::BvhNode;
use super::bvh_build::{Box3, Builder, Split};
use glam::Vec3A;

/// Below this many triangles a subtree is built serially (a rayon task costs microseconds;
/// a subtree of this size takes milliseconds).
pub(super) const PARALLEL_MIN_TRIANGLES: usize = 1 << 14;

/// A subtree: its nodes (root first, child indices local), its share of the triangle order
/// (leaf offsets local to it), its deepest leaf (absolute depth) and its leaf count.
pub(super) struct Subtree {
    pub nodes: Vec<BvhNode>,
    pub order: Vec<u32>,
    pub depth: u32,
    pub leaf_count: u32,
}

/// Builds the subtree over `order`, whose root is at `depth`.
pub(super) fn build_subtree(
    tri_bounds: &[Box3],
    centroids: &[Vec3A],
    order: Vec<u32>,
    depth: u32,
) -> Subtree {
    let n = order.len();
    let mut builder = Builder {
        tri_bounds,
        centroids,
        order,
        nodes: Vec::new(),
        depth: 0,
        leaf_count: 0,
    };
    if n < PARALLEL_MIN_TRIANGLES {
        builder.nodes.reserve(2 * n - 1);
        return serial(builder, depth);
    }
    let task = builder.root_task(depth);
    let mid = match builder.choose_split(&task) {
        Split::Inner { mid, .. } => mid,
        // Too deep or not worth splitting: the serial builder decides the same again.
        Split::Leaf => return serial(builder, depth),
    };
    let mut left_order = builder.order;
    let right_order = left_order.split_off(mid);
    let (left, right) = join(
        || build_subtree(tri_bounds, centroids, left_order, depth + 1),
        || build_subtree(tri_bounds, centroids, right_order, depth + 1),
    );
    stitch(task.bounds, left, right, mid as u32)
}

/// Both halves at once on rayon's pool; one after the other where there are no threads
/// (wasm32 in a page).
#[cfg(not(target_arch = "wasm32"))]
fn join<A: Send, B: Send>(a: impl FnOnce() -> A + Send, b: impl FnOnce() -> B + Send) -> (A, B) {
    rayon::join(a, b)
}

#[cfg(target_arch = "wasm32")]
fn join<A, B>(a: impl FnOnce() -> A, b: impl FnOnce() -> B) -> (A, B) {
    (a(), b())
}

/// The whole subtree by the serial builder, its root at `depth`.
fn serial(mut builder: Builder, depth: u32) -> Subtree {
    builder.run(depth);
    Subtree {
        nodes: builder.nodes,
        order: builder.order,
        depth: builder.depth,
        leaf_count: builder.leaf_count,
    }
}

/// The node over `left` and `right` (whose triangles start at `mid` in the joint order).
fn stitch(bounds: Box3, left: Subtree, right: Subtree, mid: u32) -> Subtree {
    let (kl, kr) = (left.nodes.len(), right.nodes.len());
    let mut nodes = Vec::with_capacity(1 + kl + kr);
    let mut root: BvhNode = bytemuck::Zeroable::zeroed();
    root.min = bounds.min.to_array();
    root.max = bounds.max.to_array();
    root.left_or_first = 1;
    nodes.push(root);
    // Local index i of a subtree goes to `root_at` for i = 0, else `rest_at + i - 1`.
    let place = |i: u32, root_at: u32, rest_at: u32| if i == 0 { root_at } else { rest_at + i - 1 };
    let (left_rest, right_rest) = (3, 3 + kl as u32 - 1);
    let moved = |n: &BvhNode, root_at: u32, rest_at: u32, first: u32| {
        let mut n = *n;
        if n.count == 0 {
            n.left_or_first = place(n.left_or_first, root_at, rest_at);
        } else {
            n.left_or_first += first;
        }
        n
    };
    nodes.push(moved(&left.nodes[0], 1, left_rest, 0));
    nodes.push(moved(&right.nodes[0], 2, right_rest, mid));
    nodes.extend(left.nodes[1..].iter().map(|n| moved(n, 1, left_rest, 0)));
    nodes.extend(
        right.nodes[1..]
            .iter()
            .map(|n| moved(n, 2, right_rest, mid)),
    );
    let mut order = left.order;
    order.extend(right.order);
    Subtree {
        nodes,
        order,
        depth: left.depth.max(right.depth),
        leaf_count: left.leaf_count + right.leaf_count,
    }
}
