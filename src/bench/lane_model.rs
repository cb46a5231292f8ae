//! A model of how a SIMD backend's lanes spend scene.wgsl's while-while traversal, for
//! `bidir bench-rays --lane-model N`. Each ray is traversed on the CPU over the GPU's
//! quantised 4-wide nodes in scene.wgsl's order (nearest child first, popped entries skipped
//! beyond the hit, an any-hit ray ended at its first hit) and recorded segment by segment: the
//! node loop's fetches up to a leaf, that leaf's triangle tests, and the stack pops after it.
//! A batch of N consecutive rays then runs as SIMD code runs on a CPU backend such as
//! lavapipe: in lockstep, every loop as long as its longest lane, so segment k of the batch
//! costs the most fetches, tests and pops of any lane's segment k. The lanes' mean work over
//! the batch's is the lane efficiency: 1 when every lane is busy, 1/N when one works for all.
//! Hand-written: it models this tree's own traversal, which no crate knows.

use super::Prepared;
use super::ray_sets::{Ray, SetKind, ray_f64};
use crate::scene::bvh::{Bvh, intersect_triangle_watertight};
use crate::scene::bvh_quantized::{QuantizedNode, SLAB_WIDENING, quantise};
use crate::scene::bvh_wide::{LEAF_FLAG, WIDTH, WideBvh};
use glam::{DVec3, Vec3};

/// One segment of a ray's traversal: node fetches up to a leaf (or to the end), the leaf's
/// triangle tests, and the stack pops after them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Segment {
    pub nodes: u32,
    pub triangles: u32,
    pub pops: u32,
}

/// The model's figures for one set and query.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LaneUse {
    pub set: SetKind,
    /// "closest" or "any_hit".
    pub query: &'static str,
    pub rays: usize,
    /// Means per ray: node fetches, triangle tests, stack pops.
    pub nodes: f64,
    pub triangles: f64,
    pub pops: f64,
    /// The same as batches of `lanes` rays run them: the batches' counts times `lanes`, over
    /// the rays.
    pub batch_nodes: f64,
    pub batch_triangles: f64,
    pub batch_pops: f64,
    /// (nodes + triangles) / (batch_nodes + batch_triangles).
    pub efficiency: f64,
    /// A ray's fetches and tests together: median, 95th percentile, most.
    pub steps_p50: u32,
    pub steps_p95: u32,
    pub steps_max: u32,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct LaneModel {
    pub lanes: u32,
    pub rows: Vec<LaneUse>,
}

/// The GPU's tree and the triangles its leaves index, as the renderer uploads them.
pub struct GpuTree {
    order: Vec<u32>,
    nodes: Vec<QuantizedNode>,
    triangles: Vec<[DVec3; 3]>,
}

impl GpuTree {
    /// The wide collapse of `bvh` (built over `triangles`), quantised as the GPU reads it.
    pub fn new(bvh: &Bvh, triangles: &[[Vec3; 3]]) -> Result<GpuTree, String> {
        let mut bvh = bvh.clone();
        let wide = WideBvh::from_binary(&mut bvh)?;
        Ok(GpuTree {
            order: bvh.triangle_order.clone(),
            nodes: quantise(&wide.nodes),
            triangles: triangles.iter().map(|t| t.map(|v| v.as_dvec3())).collect(),
        })
    }

    /// The segments of `ray`'s traversal, and its hit (original triangle, t).
    pub fn segments(&self, ray: &Ray, any_hit: bool) -> (Vec<Segment>, Option<(u32, f64)>) {
        let (o, d) = ray_f64(ray);
        let mut out = Vec::new();
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        let mut best: Option<(u32, f64)> = None;
        let mut t_max = f64::from(ray.t_max);
        let mut seg = Segment::default();
        let mut entry = 0u32;
        loop {
            let at_leaf = entry & LEAF_FLAG != 0;
            if at_leaf {
                let first = (entry & !LEAF_FLAG) >> 3;
                for pos in first..first + (entry & 7) + 1 {
                    seg.triangles += 1;
                    let tri = self.order[pos as usize];
                    let [a, b, c] = self.triangles[tri as usize];
                    if let Some((t, _, _)) = intersect_triangle_watertight(o, d, a, b, c)
                        && t > 0.0
                        && t < t_max
                    {
                        best = Some((tri, t));
                        t_max = t;
                        if any_hit {
                            stack.clear();
                            break;
                        }
                    }
                }
            } else {
                seg.nodes += 1;
                let mut hits = [(f64::INFINITY, 0u32); WIDTH];
                let mut n = 0;
                let node = &self.nodes[entry as usize];
                for (slot, e) in node.entries().into_iter().enumerate() {
                    if let Some(enter) = node.child_entry(slot, o, d, t_max) {
                        hits[n] = (enter, e);
                        n += 1;
                    }
                }
                hits[..n].sort_by(|a, b| a.0.total_cmp(&b.0));
                if n > 0 {
                    stack.extend(hits[1..n].iter().rev().map(|h| (h.1, h.0)));
                    entry = hits[0].1;
                    continue;
                }
            }
            // Pops, skipping entries the ray would enter beyond its hit.
            let mut next = None;
            while let Some((e, t)) = stack.pop() {
                seg.pops += 1;
                if t <= t_max * SLAB_WIDENING {
                    next = Some(e);
                    break;
                }
            }
            if at_leaf || next.is_none() {
                out.push(seg);
                seg = Segment::default();
            }
            match next {
                Some(e) => entry = e,
                None => return (out, best),
            }
        }
    }
}

/// Batches of `lanes` consecutive rays: the per-ray means and the batch counts, as LaneUse.
pub fn lane_use(
    set: SetKind,
    query: &'static str,
    traces: &[Vec<Segment>],
    lanes: usize,
) -> LaneUse {
    let rays = traces.len().max(1) as f64;
    let sum = |f: fn(&Segment) -> u32| -> f64 {
        traces
            .iter()
            .flatten()
            .map(|s| f64::from(f(s)))
            .sum::<f64>()
            / rays
    };
    let mut batch = [0.0f64; 3];
    for b in traces.chunks(lanes.max(1)) {
        let segments = b.iter().map(Vec::len).max().unwrap_or(0);
        for k in 0..segments {
            let most = |f: fn(&Segment) -> u32| b.iter().filter_map(|t| t.get(k)).map(f).max();
            batch[0] += f64::from(most(|s| s.nodes).unwrap_or(0));
            batch[1] += f64::from(most(|s| s.triangles).unwrap_or(0));
            batch[2] += f64::from(most(|s| s.pops).unwrap_or(0));
        }
    }
    // Every batch's iterations hold all `lanes` lanes, a short last batch's too: per ray, the
    // batch counts times lanes / rays.
    let per_ray = lanes.max(1) as f64 / rays;
    let (nodes, triangles, pops) = (sum(|s| s.nodes), sum(|s| s.triangles), sum(|s| s.pops));
    let mut steps: Vec<u32> = traces
        .iter()
        .map(|t| t.iter().map(|s| s.nodes + s.triangles).sum())
        .collect();
    steps.sort_unstable();
    let pct = |p: f64| {
        steps
            .get(((steps.len().max(1) - 1) as f64 * p) as usize)
            .copied()
            .unwrap_or(0)
    };
    let (bn, bt, bp) = (batch[0] * per_ray, batch[1] * per_ray, batch[2] * per_ray);
    LaneUse {
        set,
        query,
        rays: traces.len(),
        nodes,
        triangles,
        pops,
        batch_nodes: bn,
        batch_triangles: bt,
        batch_pops: bp,
        efficiency: if bn + bt > 0.0 {
            (nodes + triangles) / (bn + bt)
        } else {
            1.0
        },
        steps_p50: pct(0.5),
        steps_p95: pct(0.95),
        steps_max: steps.last().copied().unwrap_or(0),
    }
}

/// The model over every set and both queries of `prepared`, on all cores.
pub fn model(prepared: &Prepared, lanes: u32) -> Result<LaneModel, String> {
    let tree = GpuTree::new(&prepared.bvh, &prepared.triangles)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rows = Vec::new();
    for set in SetKind::ALL {
        let rays = prepared.sets.get(set);
        for (query, any_hit) in [("closest", false), ("any_hit", true)] {
            let chunk = rays.len().div_ceil(threads).max(1);
            let traces: Vec<Vec<Segment>> = std::thread::scope(|s| {
                let handles: Vec<_> = rays
                    .chunks(chunk)
                    .map(|part| {
                        let tree = &tree;
                        s.spawn(move || {
                            part.iter()
                                .map(|r| tree.segments(r, any_hit).0)
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .flat_map(|h| h.join().expect("a lane-model thread panicked"))
                    .collect()
            });
            rows.push(lane_use(set, query, &traces, lanes as usize));
        }
    }
    Ok(LaneModel { lanes, rows })
}

impl LaneModel {
    pub fn table(&self) -> String {
        let mut s = format!(
            "lane model, batches of {} rays (per ray: node fetches / triangle tests / pops, each ray's own, then as its batch runs them):\n",
            self.lanes
        );
        for r in &self.rows {
            s += &format!(
                "  {:<8} {:<8} {:>5.2} / {:>5.2} / {:>5.2}  batch {:>5.2} / {:>5.2} / {:>5.2}  efficiency {:.2}  steps p50 {} p95 {} max {}\n",
                r.set.name(),
                r.query,
                r.nodes,
                r.triangles,
                r.pops,
                r.batch_nodes,
                r.batch_triangles,
                r.batch_pops,
                r.efficiency,
                r.steps_p50,
                r.steps_p95,
                r.steps_max
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::prepare;
    use crate::bench::ray_order::RayOrder;
    use crate::bench::ray_sets::RaySetOptions;
    use crate::scene::LoadOptions;
    use crate::scene::builtin::default_scene;

    fn prepared() -> Prepared {
        let scene = default_scene(&LoadOptions::default()).unwrap();
        let options = RaySetOptions {
            width: 24,
            height: 24,
            count: 576,
            seed: 3,
            order: RayOrder::Pixel,
        };
        prepare(&scene, options).unwrap()
    }

    #[test]
    fn the_modelled_traversal_finds_the_cpu_bvhs_hits() {
        let p = prepared();
        let tree = GpuTree::new(&p.bvh, &p.triangles).unwrap();
        let (mut hits, mut occluded) = (0, 0);
        for set in SetKind::ALL {
            for r in p.sets.get(set) {
                let (o, d) = ray_f64(r);
                let reference = p.bvh.intersect(&p.triangles, o, d, 0.0, f64::from(r.t_max));
                let (segs, got) = tree.segments(r, false);
                match (got, reference) {
                    (Some(a), Some(b)) => {
                        hits += 1;
                        assert!(
                            a.0 == b.0 || (a.1 - b.1).abs() <= 1e-6 * b.1.max(1.0),
                            "{set:?} {r:?}: model {a:?}, CPU BVH {b:?}"
                        );
                    }
                    (None, None) => {}
                    (a, b) => panic!("{set:?} {r:?}: model {a:?}, CPU BVH {b:?}"),
                }
                assert!(
                    !segs.is_empty() && segs[0].nodes >= 1,
                    "every ray fetches the root"
                );
                let any = tree.segments(r, true).1.is_some();
                assert_eq!(any, got.is_some(), "any hit and closest hit disagree");
                occluded += usize::from(any);
            }
        }
        assert!(
            hits > 500 && occluded > 500,
            "{hits} hits, {occluded} occluded"
        );
    }

    #[test]
    fn identical_lanes_are_fully_used_and_a_lone_long_ray_is_not() {
        let seg = |nodes, triangles| Segment {
            nodes,
            triangles,
            pops: 1,
        };
        let same: Vec<Vec<Segment>> = (0..16).map(|_| vec![seg(3, 2), seg(1, 1)]).collect();
        let u = lane_use(SetKind::Diffuse, "closest", &same, 8);
        assert_eq!(u.efficiency, 1.0);
        assert_eq!(
            (u.batch_nodes, u.batch_triangles, u.batch_pops),
            (4.0, 3.0, 2.0)
        );
        // One lane of eight with ten times the work: the batch runs it for all eight.
        let mut lone: Vec<Vec<Segment>> = (0..8).map(|_| vec![seg(1, 1)]).collect();
        lone[5] = vec![seg(10, 10)];
        let u = lane_use(SetKind::Diffuse, "closest", &lone, 8);
        assert!(
            (u.efficiency - (34.0 / 8.0) / 20.0).abs() < 1e-12,
            "{}",
            u.efficiency
        );
        // Lockstep is by segment: work in different segments does not overlap.
        let staggered = vec![vec![seg(4, 0), seg(0, 0)], vec![seg(0, 0), seg(4, 0)]];
        let u = lane_use(SetKind::Diffuse, "closest", &staggered, 2);
        assert_eq!(u.efficiency, 0.5);
    }

    #[test]
    fn the_default_scenes_bounces_use_fewer_lanes_than_its_camera_rays() {
        let p = prepared();
        let m = model(&p, 8).unwrap();
        let row = |set, query| {
            m.rows
                .iter()
                .find(|r| r.set == set && r.query == query)
                .unwrap()
                .clone()
        };
        for r in &m.rows {
            assert!(r.efficiency > 1.0 / 8.0 && r.efficiency <= 1.0, "{r:?}");
            assert!(
                r.batch_nodes >= r.nodes && r.batch_triangles >= r.triangles,
                "{r:?}"
            );
        }
        assert!(
            row(SetKind::Diffuse, "closest").efficiency
                < row(SetKind::Primary, "closest").efficiency,
            "{}",
            m.table()
        );
    }
}
