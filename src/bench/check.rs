//! The check of `bidir bench-rays`: a sample of the GPU's answers against the f64 reference
//! traversal of the CPU BVH ([`Bvh::intersect`], [`Bvh::occluded`]).
//!
//! * Closest hit: both miss, or both hit at the same distance within [`REL_T_TOLERANCE`] of
//!   it (plus [`ABS_T_TOLERANCE`] of the scene's diagonal, for hits right at the origin).
//!   The distance decides rather than the triangle index: the GPU numbers triangles in its
//!   own packing order, and a ray through a shared edge may legitimately pick either
//!   neighbour, at the same distance.
//! * Any hit: the same boolean.
//!
//! f32 and f64 can disagree on rays that graze an edge or a silhouette, so a few
//! mismatches are expected; more than [`MAX_MISMATCH_RATE`] of the sample, for either
//! query of any set, fails the run.

use super::ray_kernel::GpuHit;
use super::ray_sets::{Ray, SetKind, ray_f64};
use crate::scene::bvh::Bvh;
use glam::Vec3;

pub const REL_T_TOLERANCE: f64 = 1e-3;
pub const ABS_T_TOLERANCE: f64 = 1e-6;
pub const MAX_MISMATCH_RATE: f64 = 1e-3;
/// Mismatches described in the error message, per set and query.
const EXAMPLES: usize = 3;

/// The outcome for one set.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SetCheck {
    /// Rays checked (both queries).
    pub rays: usize,
    pub closest_mismatches: usize,
    pub any_hit_mismatches: usize,
    /// The largest |t_gpu − t_cpu| / t_cpu among the closest hits that agree.
    pub max_relative_t_error: f64,
    /// A few of the mismatches, for the error message.
    #[serde(skip)]
    pub examples: Vec<String>,
}

impl SetCheck {
    pub fn passed(&self) -> bool {
        let limit = MAX_MISMATCH_RATE * self.rays as f64;
        self.closest_mismatches as f64 <= limit && self.any_hit_mismatches as f64 <= limit
    }
}

/// `n` ray indices spread evenly over a set of `len` (all of them when `len <= n`).
pub fn sample_indices(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    (0..n)
        .map(|i| (i as u128 * len as u128 / n as u128) as usize)
        .collect()
}

/// The CPU side: the scene's triangles under the f64 reference BVH.
pub struct Reference<'a> {
    pub triangles: &'a [[Vec3; 3]],
    pub bvh: &'a Bvh,
    /// The length of the scene's bounding-box diagonal (for [`ABS_T_TOLERANCE`]).
    pub scene_diagonal: f64,
}

/// The GPU's answers for every ray of a set.
pub struct Answers<'a> {
    pub closest: &'a [GpuHit],
    pub occluded: &'a [bool],
}

/// Checks the answers of the rays at `indices` of `rays`.
pub fn check_set(
    kind: SetKind,
    reference: &Reference,
    rays: &[Ray],
    answers: &Answers,
    indices: &[usize],
) -> SetCheck {
    let Reference {
        triangles,
        bvh,
        scene_diagonal,
    } = *reference;
    let (closest, occluded) = (answers.closest, answers.occluded);
    let mut c = SetCheck {
        rays: indices.len(),
        ..Default::default()
    };
    for &i in indices {
        let r = &rays[i];
        let (o, d) = ray_f64(r);
        let (t_min, t_max) = (f64::from(r.t_min), f64::from(r.t_max));
        let cpu = bvh.intersect(triangles, o, d, t_min, t_max);
        let gpu = closest[i];
        let agree = match (cpu, gpu.tri) {
            (None, None) => true,
            (Some((_, t, _, _)), Some(_)) => {
                let error = (f64::from(gpu.t) - t).abs();
                let ok = error <= REL_T_TOLERANCE * t + ABS_T_TOLERANCE * scene_diagonal;
                if ok {
                    c.max_relative_t_error = c.max_relative_t_error.max(error / t);
                }
                ok
            }
            _ => false,
        };
        if !agree {
            c.closest_mismatches += 1;
            if c.examples.len() < EXAMPLES {
                c.examples.push(format!(
                    "{} ray {i}: closest hit at t = {} on the CPU, {} on the GPU",
                    kind.name(),
                    cpu.map_or("none (a miss)".into(), |h| h.1.to_string()),
                    gpu.tri
                        .map_or("none (a miss)".into(), |_| gpu.t.to_string()),
                ));
            }
        }
        let cpu_any = bvh.occluded(triangles, o, d, t_min, t_max);
        if cpu_any != occluded[i] {
            c.any_hit_mismatches += 1;
            if c.examples.len() < 2 * EXAMPLES {
                c.examples.push(format!(
                    "{} ray {i}: any hit {cpu_any} on the CPU, {} on the GPU",
                    kind.name(),
                    occluded[i]
                ));
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_spread_over_the_set() {
        assert_eq!(sample_indices(3, 10), vec![0, 1, 2]);
        let s = sample_indices(1000, 4);
        assert_eq!(s, vec![0, 250, 500, 750]);
    }

    /// One triangle in z = 0; the GPU's answers are made up, right and wrong.
    #[test]
    fn wrong_answers_count_as_mismatches() {
        let tris = vec![[
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]];
        let bvh = Bvh::build(&tris);
        let reference = Reference {
            triangles: &tris,
            bvh: &bvh,
            scene_diagonal: 3.0,
        };
        let down = |x: f32, t_max: f32| Ray {
            origin: [x, 0.0, 2.0],
            t_min: 0.0,
            dir: [0.0, 0.0, -1.0],
            t_max,
        };
        // Hits at 2, a miss, a hit cut off by t_max.
        let rays = [down(0.0, f32::MAX), down(5.0, f32::MAX), down(0.0, 1.0)];
        let check = |kind, closest: &[GpuHit], occluded: &[bool]| {
            let answers = Answers { closest, occluded };
            check_set(kind, &reference, &rays, &answers, &[0, 1, 2])
        };
        let hit = |t| GpuHit { t, tri: Some(0) };
        let miss = GpuHit { t: 0.0, tri: None };
        let c = check(
            SetKind::Primary,
            &[hit(2.0), miss, miss],
            &[true, false, false],
        );
        assert_eq!((c.closest_mismatches, c.any_hit_mismatches), (0, 0));
        assert!(c.passed());
        let c = check(
            SetKind::Shadow,
            &[hit(2.1), hit(3.0), miss],
            &[true, false, true],
        );
        assert_eq!((c.closest_mismatches, c.any_hit_mismatches), (2, 1));
        assert!(!c.passed());
        assert!(c.examples[0].contains("shadow ray 0"), "{:?}", c.examples);
    }
}
