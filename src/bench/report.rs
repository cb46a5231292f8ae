//! What `bidir bench-rays` reports: per ray set its size, the closest-hit and any-hit
//! timings and the CPU check, as a table for the terminal and as JSON (`--json FILE`).

use super::check::SetCheck;
use super::ray_kernel::QueryTiming;
use super::ray_order::RayOrder;
use super::ray_sets::SetKind;
use std::fmt::Write;

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub scene: String,
    pub triangles: usize,
    pub adapter: String,
    pub driver: String,
    /// The image the primary rays sample, and the seed of all three sets.
    pub width: u32,
    pub height: u32,
    pub seed: u64,
    /// The order the diffuse and shadow rays were traced in.
    pub order: RayOrder,
    /// Timed runs per set and query, after one untimed warm-up dispatch.
    pub runs: u32,
    pub timing: &'static str,
    /// Rays of each set checked against the CPU BVH.
    pub check_sample: usize,
    pub check_passed: bool,
    pub sets: Vec<SetReport>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct SetReport {
    pub name: SetKind,
    pub rays: usize,
    /// `None` (null) for an empty set.
    pub closest: Option<QueryTiming>,
    pub any_hit: Option<QueryTiming>,
    /// Rays of the whole set that the GPU found a closest hit for, and found occluded:
    /// a tally another tracer's answers for the same rays (`--save-rays`) can be held to.
    pub closest_hits: usize,
    pub occluded: usize,
    pub check: SetCheck,
}

pub const TIMING: &str = "wall clock from submit to device.poll(wait) returning, best of the runs";

impl BenchReport {
    /// The terminal table, one line per set.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{}: {} triangles, {} ({}), best of {} runs{}\n",
            self.scene,
            self.triangles,
            self.adapter,
            self.driver,
            self.runs,
            match self.order {
                RayOrder::Pixel => "",
                RayOrder::Sorted => ", diffuse and shadow rays sorted by origin and direction",
            }
        );
        let _ = writeln!(
            s,
            "{:<8} {:>10} {:>18} {:>18} {:>26} {:>16}",
            "set",
            "rays",
            "closest Mrays/s",
            "any-hit Mrays/s",
            "CPU check (closest/any)",
            "hits (closest/any)"
        );
        let rate = |q: &Option<QueryTiming>| {
            q.as_ref().map_or("-".to_string(), |q| {
                format!("{:.3}", q.rays_per_second * 1e-6)
            })
        };
        for set in &self.sets {
            let check = format!(
                "{}/{} of {} differ",
                set.check.closest_mismatches, set.check.any_hit_mismatches, set.check.rays
            );
            let share = |n: usize| n as f64 / set.rays.max(1) as f64;
            let _ = writeln!(
                s,
                "{:<8} {:>10} {:>18} {:>18} {:>26} {:>16}",
                set.name.name(),
                set.rays,
                rate(&set.closest),
                rate(&set.any_hit),
                check,
                format!("{:.4}/{:.4}", share(set.closest_hits), share(set.occluded))
            );
        }
        s
    }

    /// Why the check failed, one line per reason (empty when it passed).
    pub fn check_failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        for set in self.sets.iter().filter(|s| !s.check.passed()) {
            out.push(format!(
                "{} set: {} closest-hit and {} any-hit answers of {} differ from the CPU BVH (at most {:.1}% may)",
                set.name.name(),
                set.check.closest_mismatches,
                set.check.any_hit_mismatches,
                set.check.rays,
                100.0 * super::check::MAX_MISMATCH_RATE
            ));
            out.extend(set.check.examples.iter().map(|e| format!("  {e}")));
        }
        out
    }
}
