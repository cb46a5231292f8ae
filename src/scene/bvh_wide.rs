//! The 4-wide BVH the GPU traverses, collapsed from the binary [`Bvh`]: each node holds the
//! boxes of its up to four children, so one node fetch tests four boxes at once (Wald et al.,
//! "Getting rid of packets", 2008; the uncompressed form of Ylitie, Karras & Laine, "Efficient
//! incoherent ray traversal on GPUs through compressed wide BVHs", HPG 2017).
//!
//! # Layout
//!
//! [`WideBvh::nodes`] is a flat array of 128-byte [`WideNode`]s, the root at index 0, with
//! exact boxes; the GPU reads them quantised to 48 bytes (`bvh_quantized.rs`), index for
//! index. The boxes are stored per axis across the four children (`lo[axis][child]`), so the
//! slab test is a handful of `vec4` operations in `shaders/scene.wgsl`. A child is
//! - an interior node: `count == 0`, `child` = its index in `nodes`;
//! - a leaf: `count` ≥ 1 triangles from `child`, in the binary BVH's triangle order (the
//!   order the triangle buffers are uploaded in);
//! - an empty slot: `count == EMPTY`; empty slots follow the others.
//!
//! A node's interior children are consecutive in `nodes` and its leaves' triangles are
//! consecutive in the triangle order, both in slot order, so that the GPU's node stores two
//! base indices instead of four child entries (`bvh_quantized.rs`). The collapse allocates
//! each node's interior children together, and then reorders the binary BVH's triangles
//! (its `triangle_order` and its leaves) so that each wide node's leaves are adjacent.
//!
//! The traversal keeps a stack of [`TRAVERSAL_STACK`] entries (a node index, or a leaf packed
//! as `LEAF_FLAG | first << 3 | (count − 1)`).
//!
//! # Collapse
//!
//! Top down from the binary root: a wide node starts from the two children of a binary node and
//! repeatedly replaces its interior child of largest surface area by that child's two children,
//! up to four (the greedy collapse of Wald et al.). A node with k children pushes at most k − 1
//! entries, so a path of wide nodes can need more stack than the binary traversal's one entry
//! per level. The collapse keeps the bound: it expands a child only while, for every child x,
//! `pushed above + (k − 1) + depth(x) − 1 ≤ TRAVERSAL_STACK − 1`, where depth(x) is the binary
//! depth below x and the pushes a binary traversal of it would need. The binary children always
//! pass (the binary depth is at most [`MAX_DEPTH`]), so every tree collapses, and a traversal
//! never holds more than `TRAVERSAL_STACK − 1` entries.

use super::bvh::{Bvh, BvhNode, MAX_DEPTH};

/// Children per node.
pub const WIDTH: usize = 4;
/// `count` of an empty child slot.
pub const EMPTY: u32 = u32::MAX;
/// The most stack entries a GPU traversal of any tree can need: the collapse keeps every tree
/// within it. The kernels of one scene get that scene's own bound (`traversal_stack`).
pub const TRAVERSAL_STACK: u32 = MAX_DEPTH;
/// Stack entry flag of a leaf; the leaf's first triangle and count − 1 fill the other bits.
pub const LEAF_FLAG: u32 = 1 << 31;
/// Leaves hold at most this many triangles (3 bits of a stack entry).
pub const MAX_LEAF_TRIANGLES: u32 = 8;
/// Leaf triangle indices must stay below this (28 bits of a stack entry).
pub const MAX_TRIANGLES: u32 = 1 << 28;

/// One node of the wide BVH, exact (128 bytes; the GPU's encoding is `QuantizedNode`).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable, PartialEq)]
pub struct WideNode {
    /// Box minima, `lo[axis][child]`.
    pub lo: [[f32; 4]; 3],
    /// Box maxima, `hi[axis][child]`.
    pub hi: [[f32; 4]; 3],
    /// Interior child: node index. Leaf child: first triangle.
    pub child: [u32; 4],
    /// 0: interior child; n ≥ 1: a leaf of n triangles; [`EMPTY`]: no child.
    pub count: [u32; 4],
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 128);

/// The wide BVH (see the module docs).
#[derive(Clone, Debug)]
pub struct WideBvh {
    pub nodes: Vec<WideNode>,
    /// The most stack entries a traversal can hold, at most `TRAVERSAL_STACK − 1`.
    pub max_stack: u32,
    /// Children per node, averaged over the nodes (4 when every node is full).
    pub mean_children: f64,
}

impl WideBvh {
    /// The stack entries this tree's traversal gets (`TRAVERSAL_STACK` in scene.wgsl): its
    /// `max_stack`, rounded up to a multiple of 8 so that similar scenes share kernels, rather
    /// than the 64 any tree fits in. While the stack was a local array, zeroed by WGSL at every
    /// query, 40 entries for cornell_spheres' 33 made PT 20% faster on lavapipe; now that it is
    /// zeroed once per invocation the size no longer shows there, but it is still the memory
    /// each invocation holds for its stack (registers or local memory on a GPU).
    pub fn traversal_stack(&self) -> u32 {
        self.max_stack.next_multiple_of(8).clamp(8, TRAVERSAL_STACK)
    }

    /// Collapses `bvh`, and reorders its triangles (`triangle_order` and the leaves that
    /// index it, the same tree otherwise) so that each wide node's leaves are adjacent. Fails
    /// only for trees the GPU encoding cannot hold: a leaf of more than
    /// [`MAX_LEAF_TRIANGLES`] or a triangle index from [`MAX_TRIANGLES`] on.
    pub fn from_binary(bvh: &mut Bvh) -> Result<WideBvh, String> {
        if bvh.triangle_order.len() as u64 >= u64::from(MAX_TRIANGLES) {
            return Err(format!(
                "{} triangles: the wide BVH holds fewer than {MAX_TRIANGLES}",
                bvh.triangle_order.len()
            ));
        }
        if let Some(n) = bvh
            .nodes
            .iter()
            .find(|n| n.is_leaf() && n.count > MAX_LEAF_TRIANGLES)
        {
            return Err(format!(
                "a BVH leaf of {} triangles (at most {MAX_LEAF_TRIANGLES})",
                n.count
            ));
        }
        let depth = subtree_depths(&bvh.nodes);
        let mut c = Collapser {
            bin: &bvh.nodes,
            depth,
            nodes: Vec::new(),
            max_stack: 0,
            children: 0,
        };
        c.nodes.push(empty_node());
        if bvh.nodes[0].is_leaf() {
            set_child(
                &mut c.nodes[0],
                0,
                &bvh.nodes[0],
                bvh.nodes[0].left_or_first,
            );
            c.children = 1;
        } else {
            c.collapse(0, 0, 0);
        }
        let mean_children = c.children as f64 / c.nodes.len() as f64;
        let (mut nodes, max_stack) = (c.nodes, c.max_stack);
        group_leaf_triangles(&mut nodes, bvh);
        Ok(WideBvh {
            nodes,
            max_stack,
            mean_children,
        })
    }
}

/// Renumbers the triangles so that each wide node's leaves are adjacent, in slot order: a
/// walk from the root lays out a node's leaf triangles, then its interior children's. The
/// binary leaves get the same new first triangles, so `bvh` stays the same tree.
fn group_leaf_triangles(nodes: &mut [WideNode], bvh: &mut Bvh) {
    let old = std::mem::take(&mut bvh.triangle_order);
    let mut order = Vec::with_capacity(old.len());
    // Binary leaves partition the old order, so a leaf is known by its old first triangle.
    let mut new_first = vec![u32::MAX; old.len()];
    let mut stack = vec![0usize];
    while let Some(i) = stack.pop() {
        let node = &mut nodes[i];
        for s in 0..WIDTH {
            let count = node.count[s];
            if count == 0 {
                stack.push(node.child[s] as usize);
            } else if count != EMPTY {
                let first = node.child[s] as usize;
                new_first[first] = order.len() as u32;
                node.child[s] = order.len() as u32;
                order.extend_from_slice(&old[first..first + count as usize]);
            }
        }
    }
    for n in bvh.nodes.iter_mut().filter(|n| n.is_leaf()) {
        n.left_or_first = new_first[n.left_or_first as usize];
    }
    debug_assert_eq!(order.len(), old.len());
    bvh.triangle_order = order;
}

fn empty_node() -> WideNode {
    WideNode {
        lo: [[0.0; 4]; 3],
        hi: [[0.0; 4]; 3],
        child: [0; 4],
        count: [EMPTY; 4],
    }
}

fn set_child(node: &mut WideNode, slot: usize, b: &BvhNode, child: u32) {
    for axis in 0..3 {
        node.lo[axis][slot] = b.min[axis];
        node.hi[axis][slot] = b.max[axis];
    }
    node.child[slot] = child;
    node.count[slot] = b.count;
}

/// Binary depth of every subtree (a leaf is 1), without recursion.
fn subtree_depths(nodes: &[BvhNode]) -> Vec<u32> {
    let mut depth = vec![0u32; nodes.len()];
    // Post-order with an explicit stack: (node, children done).
    let mut stack = vec![(0usize, false)];
    while let Some((i, done)) = stack.pop() {
        let n = &nodes[i];
        if n.is_leaf() {
            depth[i] = 1;
        } else if done {
            let l = n.left_or_first as usize;
            depth[i] = 1 + depth[l].max(depth[l + 1]);
        } else {
            let l = n.left_or_first as usize;
            stack.push((i, true));
            stack.push((l, false));
            stack.push((l + 1, false));
        }
    }
    depth
}

struct Collapser<'a> {
    bin: &'a [BvhNode],
    depth: Vec<u32>,
    nodes: Vec<WideNode>,
    max_stack: u32,
    children: usize,
}

impl Collapser<'_> {
    /// Whether children `set` of a node with `pushed` entries above keep the stack bound.
    fn fits(&self, set: &[usize], pushed: u32) -> bool {
        let k = set.len() as u32;
        set.iter()
            .all(|&x| pushed + (k - 1) + self.depth[x] - 1 < TRAVERSAL_STACK)
    }

    fn area(&self, i: usize) -> f32 {
        let n = &self.bin[i];
        let e = [0, 1, 2].map(|a| (n.max[a] - n.min[a]).max(0.0));
        e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
    }

    /// Fills wide node `index` from binary interior node `b`, reached with `pushed` stack
    /// entries above: its interior children get consecutive indices, and are then filled the
    /// same way. Recursion depth is the wide depth, at most [`MAX_DEPTH`].
    fn collapse(&mut self, b: usize, index: usize, pushed: u32) {
        let l = self.bin[b].left_or_first as usize;
        let mut set = vec![l, l + 1];
        while set.len() < WIDTH {
            // The largest interior child whose expansion keeps the bound.
            let mut best: Option<(usize, f32)> = None;
            for (slot, &x) in set.iter().enumerate() {
                if self.bin[x].is_leaf() {
                    continue;
                }
                let xl = self.bin[x].left_or_first as usize;
                let mut trial = set.clone();
                trial.swap_remove(slot);
                trial.extend([xl, xl + 1]);
                if self.fits(&trial, pushed) && best.is_none_or(|(_, a)| self.area(x) > a) {
                    best = Some((slot, self.area(x)));
                }
            }
            let Some((slot, _)) = best else { break };
            let x = set.swap_remove(slot);
            let xl = self.bin[x].left_or_first as usize;
            set.extend([xl, xl + 1]);
        }
        let k = set.len() as u32;
        self.children += set.len();
        self.max_stack = self.max_stack.max(pushed + k - 1);
        let first_child = self.nodes.len();
        for (slot, &x) in set.iter().enumerate() {
            let b = self.bin[x];
            let child = if b.is_leaf() {
                b.left_or_first
            } else {
                self.nodes.push(empty_node());
                (self.nodes.len() - 1) as u32
            };
            set_child(&mut self.nodes[index], slot, &b, child);
        }
        let bin = self.bin;
        let interior = set.iter().copied().filter(|&x| !bin[x].is_leaf());
        for (i, x) in interior.enumerate() {
            self.collapse(x, first_child + i, pushed + k - 1);
        }
    }
}

#[cfg(test)]
#[path = "bvh_wide_tests.rs"]
mod tests;
