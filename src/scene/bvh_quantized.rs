//! The GPU's encoding of the wide BVH: each [`WideNode`] in 48 bytes rather than 128, its
//! children's boxes quantised to 8 bits per coordinate on a grid spanned by the node's own
//! box (Ylitie, Karras & Laine, "Efficient incoherent ray traversal on GPUs through
//! compressed wide BVHs", HPG 2017, §3.1, here with four children and one byte per bound),
//! and its children addressed from two base indices, as there (the collapse makes a node's
//! interior children and its leaves' triangles consecutive, bvh_wide.rs).
//!
//! Fewer bytes per node is fewer loads per node visit, and on SIMD backends such as lavapipe
//! each load with a per-lane address is a gather (a loop over the lanes on lavapipe): the
//! traversal's most expensive operation. 48 bytes are three `vec4` loads where the 64-byte
//! node with four explicit child entries took four. Decoding a box is a few `vec4` shifts
//! and multiply-adds, the children's entries a prefix sum over four.
//!
//! # Layout (`QuantizedNode` in bindings.wgsl: `grid`, `q_lo`, `q_hi_base`)
//!
//! - `grid`: the grid's origin (the node's box minimum) as f32 bits in x, y, z; in w, bytes
//!   0–2 are the biased f32 exponents of the grid's step per axis (a power of two, so that a
//!   step times a byte is exact), and byte 3 holds the kinds of children 0 (low nibble) and
//!   1 (high nibble).
//! - `q`: the children's bounds in bytes, child i in byte i of each word: x, y, z of the
//!   minima, then of the maxima.
//! - `base`: the node index of the first interior child, then the first triangle of the
//!   first leaf child, 28 bits each; the kinds of children 2 and 3 in their top 4 bits.
//!
//! A child's kind is 0 for an empty slot, n in 1..=8 for a leaf of n triangles, and
//! [`KIND_INTERIOR`] for an interior node. Interior child i is node `base[0]` + the interior
//! children before it; leaf i starts at triangle `base[1]` + the triangles of the leaves
//! before it. [`QuantizedNode::entries`] decodes them as the traversal pushes them.
//!
//! A bound decodes as `origin + q · step` in f32: the product is exact and the sum rounds once,
//! the same on the CPU and in WGSL (fused or not). The encoder picks each byte so that the
//! decoded box holds the child's box exactly as decoded, so the traversal stays conservative:
//! quantisation can only add node visits, never lose a hit.

use super::bvh_wide::{EMPTY, LEAF_FLAG, MAX_TRIANGLES, WIDTH, WideNode};
use glam::DVec3;

/// One node of the GPU's wide BVH (48 bytes, `QuantizedNode` in bindings.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable, PartialEq)]
pub struct QuantizedNode {
    /// Origin x, y, z (f32 bits); the step exponents in bytes 0–2 of the last word, the
    /// kinds of children 0 and 1 in its byte 3.
    pub grid: [u32; 4],
    /// Bytes of the bounds (child i in byte i): minima x, y, z, then maxima x, y, z.
    pub q: [u32; 6],
    /// First interior child node and first leaf triangle (28 bits each); the kinds of
    /// children 2 and 3 in the top 4 bits.
    pub base: [u32; 2],
}

const _: () = assert!(std::mem::size_of::<QuantizedNode>() == 48);

/// The kind of an interior child (0 is an empty slot, 1..=8 a leaf of that many triangles).
pub const KIND_INTERIOR: u32 = 15;
/// The bits of a base index (28: node and triangle indices stay below [`MAX_TRIANGLES`]).
const BASE_MASK: u32 = MAX_TRIANGLES - 1;

/// The smallest biased exponent of a step (2^−126, the smallest normal f32).
const MIN_EXPONENT: u32 = 1;
/// The largest biased exponent of a finite f32.
const MAX_EXPONENT: u32 = 254;

/// The step of biased exponent `e`: 2^(e − 127).
fn step(e: u32) -> f32 {
    f32::from_bits(e << 23)
}

/// A bound as the GPU decodes it: one rounding, since `q · step` is exact.
pub fn decode(origin: f32, step: f32, q: u32) -> f32 {
    origin + q as f32 * step
}

/// The smallest exponent whose grid of 255 steps from `lo` reaches `hi`.
fn grid_exponent(lo: f32, hi: f32) -> u32 {
    let extent = f64::from(hi) - f64::from(lo);
    let mut e = if extent > 0.0 {
        ((extent / 255.0).log2().ceil() as i64 + 127)
            .clamp(i64::from(MIN_EXPONENT), i64::from(MAX_EXPONENT)) as u32
    } else {
        MIN_EXPONENT
    };
    // The estimate can be one off either way (the sum rounds); past the largest exponent
    // the grid reaches infinity.
    while e < MAX_EXPONENT && decode(lo, step(e), 255) < hi {
        e += 1;
    }
    while e > MIN_EXPONENT && decode(lo, step(e - 1), 255) >= hi {
        e -= 1;
    }
    e
}

/// The largest byte whose bound is at most `lo`.
fn quantise_down(origin: f32, step: f32, lo: f32) -> u32 {
    let estimate = ((f64::from(lo) - f64::from(origin)) / f64::from(step)).floor();
    let mut q = estimate.clamp(0.0, 255.0) as u32;
    while q > 0 && decode(origin, step, q) > lo {
        q -= 1;
    }
    q
}

/// The smallest byte whose bound is at least `hi`.
fn quantise_up(origin: f32, step: f32, hi: f32) -> u32 {
    let estimate = ((f64::from(hi) - f64::from(origin)) / f64::from(step)).ceil();
    let mut q = estimate.clamp(0.0, 255.0) as u32;
    while q < 255 && decode(origin, step, q) < hi {
        q += 1;
    }
    q
}

impl QuantizedNode {
    /// Encodes `node`: the grid spans the union of its children's boxes. The node's interior
    /// children must be consecutive nodes and its leaves consecutive triangles, in slot order,
    /// as [`super::bvh_wide::WideBvh::from_binary`] lays them out (checked: a node that is not
    /// is a bug, and panics here).
    pub fn from_wide(node: &WideNode) -> QuantizedNode {
        let slots: Vec<usize> = (0..WIDTH).filter(|&s| node.count[s] != EMPTY).collect();
        let mut grid = [0u32; 4];
        let mut q = [0u32; 6];
        for axis in 0..3 {
            let lo = slots
                .iter()
                .map(|&s| node.lo[axis][s])
                .fold(f32::INFINITY, f32::min);
            let hi = slots
                .iter()
                .map(|&s| node.hi[axis][s])
                .fold(f32::NEG_INFINITY, f32::max);
            let (lo, hi) = if slots.is_empty() {
                (0.0, 0.0)
            } else {
                (lo, hi)
            };
            let e = grid_exponent(lo, hi);
            grid[axis] = lo.to_bits();
            grid[3] |= e << (8 * axis);
            for &s in &slots {
                let qlo = quantise_down(lo, step(e), node.lo[axis][s]);
                let qhi = quantise_up(lo, step(e), node.hi[axis][s]);
                q[axis] |= qlo << (8 * s);
                q[3 + axis] |= qhi << (8 * s);
            }
        }
        let kind = |s: usize| match node.count[s] {
            0 => KIND_INTERIOR,
            EMPTY => 0,
            n => n,
        };
        let first_of = |interior: bool| {
            (0..WIDTH)
                .find(|&s| (node.count[s] == 0) == interior && node.count[s] != EMPTY)
                .map_or(0, |s| node.child[s])
        };
        let mut base = [first_of(true), first_of(false)];
        assert!(
            base.iter().all(|&b| b <= BASE_MASK),
            "a child index over 28 bits: {base:?}"
        );
        grid[3] |= (kind(0) | kind(1) << 4) << 24;
        base[0] |= kind(2) << 28;
        base[1] |= kind(3) << 28;
        let encoded = QuantizedNode { grid, q, base };
        let expected: [u32; WIDTH] = std::array::from_fn(|s| match node.count[s] {
            0 => node.child[s],
            EMPTY => EMPTY,
            n => LEAF_FLAG | (node.child[s] << 3) | (n - 1),
        });
        assert_eq!(
            encoded.entries(),
            expected,
            "the node's children are not laid out consecutively: {node:?}"
        );
        encoded
    }

    /// Child `slot`'s kind: 0 empty, 1..=8 a leaf of that many triangles, [`KIND_INTERIOR`].
    pub fn kind(&self, slot: usize) -> u32 {
        match slot {
            0 => (self.grid[3] >> 24) & 15,
            1 => self.grid[3] >> 28,
            s => self.base[s - 2] >> 28,
        }
    }

    /// Per child, what the traversal pushes, decoded as scene.wgsl does: an interior node's
    /// index, a leaf as `LEAF_FLAG | first << 3 | (count − 1)`, or [`EMPTY`].
    pub fn entries(&self) -> [u32; WIDTH] {
        let mut node = self.base[0] & BASE_MASK;
        let mut triangle = self.base[1] & BASE_MASK;
        std::array::from_fn(|s| match self.kind(s) {
            0 => EMPTY,
            KIND_INTERIOR => {
                node += 1;
                node - 1
            }
            n => {
                triangle += n;
                LEAF_FLAG | ((triangle - n) << 3) | (n - 1)
            }
        })
    }

    /// The grid's origin and step on `axis`.
    pub fn grid(&self, axis: usize) -> (f32, f32) {
        let e = (self.grid[3] >> (8 * axis)) & 0xff;
        (f32::from_bits(self.grid[axis]), step(e))
    }

    /// Child `slot`'s box (lo, hi) as the GPU decodes it; None for an empty slot.
    pub fn child_box(&self, slot: usize) -> Option<([f32; 3], [f32; 3])> {
        if self.kind(slot) == 0 {
            return None;
        }
        let byte = |word: u32| (word >> (8 * slot)) & 0xff;
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for axis in 0..3 {
            let (origin, step) = self.grid(axis);
            lo[axis] = decode(origin, step, byte(self.q[axis]));
            hi[axis] = decode(origin, step, byte(self.q[3 + axis]));
        }
        Some((lo, hi))
    }

    /// The distance at which a ray enters child `slot`'s box within t_max, decided as
    /// scene.wgsl's slab test decides it (exit widened by [`SLAB_WIDENING`]), but in f64;
    /// None where it misses the box or the slot is empty.
    pub fn child_entry(&self, slot: usize, o: DVec3, d: DVec3, t_max: f64) -> Option<f64> {
        let (lo, hi) = self.child_box(slot)?;
        let (mut enter, mut exit) = (0.0f64, t_max);
        for axis in 0..3 {
            let inv = 1.0 / d[axis];
            let t0 = (f64::from(lo[axis]) - o[axis]) * inv;
            let t1 = (f64::from(hi[axis]) - o[axis]) * inv;
            enter = enter.max(t0.min(t1));
            exit = exit.min(t0.max(t1));
        }
        (enter <= exit * SLAB_WIDENING).then_some(enter)
    }
}

/// scene.wgsl's widening of a box's exit distance (`* 1.0000004`), which also holds a popped
/// entry against the ray's hit distance.
pub const SLAB_WIDENING: f64 = 1.000_000_4;

/// The GPU's nodes for `nodes`, index for index.
pub fn quantise(nodes: &[WideNode]) -> Vec<QuantizedNode> {
    nodes.iter().map(QuantizedNode::from_wide).collect()
}

#[cfg(test)]
#[path = "bvh_quantized_tests.rs"]
mod tests;
