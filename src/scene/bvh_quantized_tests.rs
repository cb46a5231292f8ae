//! The quantised nodes against the exact ones: every decoded box holds its child's box (at
//! any scale and offset, flat boxes included), no looser than a grid step or two, and the
//! entries pack what the traversal pushes.

use super::*;
use crate::scene::bvh_wide::WideNode;

use crate::scene::bvh::tests::Rng;

/// A node of `k` children placed around `centre` with boxes up to `size`, some of them flat.
fn node(rng: &mut Rng, k: usize, centre: f64, size: f64) -> WideNode {
    let mut n = WideNode {
        lo: [[0.0; 4]; 3],
        hi: [[0.0; 4]; 3],
        child: [0; 4],
        count: [EMPTY; 4],
    };
    for s in 0..k {
        for axis in 0..3 {
            let a = (centre + (rng.f64() - 0.5) * size) as f32;
            let b = if rng.f64() < 0.2 {
                a
            } else {
                (centre + (rng.f64() - 0.5) * size) as f32
            };
            n.lo[axis][s] = a.min(b);
            n.hi[axis][s] = a.max(b);
        }
        n.count[s] = s as u32 % 3;
    }
    lay_out_children(&mut n, 10, 100);
    n
}

/// Numbers `n`'s children as the collapse does: interior children consecutive from node
/// `node`, leaves consecutive from triangle `triangle`, in slot order.
fn lay_out_children(n: &mut WideNode, mut node: u32, mut triangle: u32) {
    for s in 0..WIDTH {
        match n.count[s] {
            EMPTY => {}
            0 => {
                n.child[s] = node;
                node += 1;
            }
            c => {
                n.child[s] = triangle;
                triangle += c;
            }
        }
    }
}

#[test]
fn decoded_boxes_hold_the_exact_ones_at_every_scale() {
    let mut rng = Rng(3);
    let mut checked = 0;
    for &size in &[1e-6f64, 1e-3, 1.0, 1e3, 1e6] {
        for &offset in &[0.0, 1.0, -1e3, 1e4, 3e7] {
            for k in 1..=WIDTH {
                for _ in 0..50 {
                    let exact = node(&mut rng, k, offset * size.max(1.0), size);
                    let q = QuantizedNode::from_wide(&exact);
                    for s in 0..WIDTH {
                        let Some((lo, hi)) = q.child_box(s) else {
                            assert!(s >= k, "slot {s} of {k} decoded as empty");
                            continue;
                        };
                        assert!(s < k, "empty slot {s} decoded as a box");
                        for axis in 0..3 {
                            let (elo, ehi) = (exact.lo[axis][s], exact.hi[axis][s]);
                            assert!(
                                lo[axis] <= elo && hi[axis] >= ehi,
                                "size {size}, offset {offset}: axis {axis} [{}, {}] does not hold [{elo}, {ehi}]",
                                lo[axis],
                                hi[axis]
                            );
                            // Loose by at most a step and the rounding of the sum on each side.
                            let (origin, step) = q.grid(axis);
                            let ulp =
                                (origin.abs().max(ehi.abs()) * f32::EPSILON).max(f32::MIN_POSITIVE);
                            let slack = 2.0 * (f64::from(step) + f64::from(ulp));
                            assert!(
                                f64::from(elo) - f64::from(lo[axis]) <= slack
                                    && f64::from(hi[axis]) - f64::from(ehi) <= slack,
                                "size {size}, offset {offset}: axis {axis} [{}, {}] too loose around [{elo}, {ehi}] (step {step})",
                                lo[axis],
                                hi[axis]
                            );
                        }
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 10_000);
}

#[test]
fn the_grid_step_fits_the_node() {
    // 255 steps reach the node's maximum, and half the step would not.
    let mut rng = Rng(11);
    for _ in 0..500 {
        let size = 10f64.powf(rng.f64() * 12.0 - 6.0);
        let exact = node(&mut rng, WIDTH, 0.0, size);
        let q = QuantizedNode::from_wide(&exact);
        for axis in 0..3 {
            let lo = exact.lo[axis].iter().copied().fold(f32::INFINITY, f32::min);
            let hi = exact.hi[axis]
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max);
            let (origin, step) = q.grid(axis);
            assert_eq!(origin, lo);
            assert!(decode(origin, step, 255) >= hi);
            if hi > lo && step > f32::MIN_POSITIVE {
                assert!(
                    decode(origin, step * 0.5, 255) < hi,
                    "the step {step} is larger than needed"
                );
            }
        }
    }
}

#[test]
fn entries_pack_what_the_traversal_pushes() {
    let mut rng = Rng(5);
    let mut n = node(&mut rng, 4, 0.0, 1.0);
    n.count = [8, 0, 1, 0];
    lay_out_children(&mut n, 12, 40);
    let q = QuantizedNode::from_wide(&n);
    assert_eq!(
        q.entries(),
        [LEAF_FLAG | (40 << 3) | 7, 12, LEAF_FLAG | (48 << 3), 13]
    );
    assert_eq!(q.kind(0), 8);
    assert_eq!(q.kind(1), KIND_INTERIOR);
    // The largest indices the 28 bits hold, and an empty slot.
    let mut n = node(&mut rng, 3, 0.0, 1.0);
    n.count = [0, 8, 1, EMPTY];
    lay_out_children(&mut n, (1 << 28) - 1, (1 << 28) - 9);
    let q = QuantizedNode::from_wide(&n);
    assert_eq!(
        q.entries(),
        [
            (1 << 28) - 1,
            LEAF_FLAG | (((1 << 28) - 9) << 3) | 7,
            LEAF_FLAG | (((1 << 28) - 1) << 3),
            EMPTY
        ]
    );
    assert!(q.child_box(3).is_none());
    assert!(q.child_box(2).is_some());
}

#[test]
#[should_panic(expected = "not laid out consecutively")]
fn children_that_are_not_consecutive_are_refused() {
    let mut rng = Rng(6);
    let mut n = node(&mut rng, 4, 0.0, 1.0);
    n.count = [0, 2, 0, 1];
    n.child = [3, 20, 5, 22];
    QuantizedNode::from_wide(&n);
}
