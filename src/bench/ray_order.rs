//! The order bench-rays hands a set's rays to the GPU in: as made (pixel order, the rays of
//! neighbouring pixels side by side), or sorted so that neighbours share an origin and a
//! direction.
//!
//! A SIMD backend such as lavapipe traces the rays of one batch of lanes together and waits
//! for the slowest, so the same rays traverse faster when a batch's rays visit the same nodes.
//! In pixel order a batch of primary rays is coherent, but the diffuse bounces from their
//! hits leave in unrelated directions. Sorted, the set measures how much of the incoherent
//! rays' cost is divergence: the headroom of a renderer that sorts its rays between bounces
//! (issue 14's wavefront candidate). The rays are the same, only their order differs.
//!
//! The key, most significant first: the origin's cell on a 32³ grid over the set's origins
//! (in Morton order), the direction's octant, then the direction's cell on a 16³ grid over
//! [−1, 1]³ (Morton order).

use super::ray_sets::Ray;
use glam::Vec3;

/// The order of the diffuse and shadow sets (the primary set is coherent as made).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum RayOrder {
    /// As made: the ray of pixel k at k.
    #[default]
    Pixel,
    /// Sorted by origin cell, direction octant and direction cell (see the module docs).
    Sorted,
}

/// Bits per axis of the origin's and the direction's cells.
const ORIGIN_BITS: u32 = 5;
const DIRECTION_BITS: u32 = 4;

/// Sorts `rays` by the key of the module docs (stable: equal keys keep their order).
pub fn sort_coherent(rays: &mut [Ray]) {
    if rays.is_empty() {
        return;
    }
    let (lo, hi) = rays.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), r| (lo.min(r.origin()), hi.max(r.origin())),
    );
    rays.sort_by_cached_key(|r| coherence_key(r, lo, hi));
}

/// The sort key of a ray whose origin lies in the box [lo, hi].
fn coherence_key(r: &Ray, lo: Vec3, hi: Vec3) -> u32 {
    let d = r.dir();
    let octant = u32::from(d.x < 0.0) | u32::from(d.y < 0.0) << 1 | u32::from(d.z < 0.0) << 2;
    let origin = morton3(cell(r.origin(), lo, hi, ORIGIN_BITS));
    let direction = morton3(cell(d, Vec3::NEG_ONE, Vec3::ONE, DIRECTION_BITS));
    origin << (3 + 3 * DIRECTION_BITS) | octant << (3 * DIRECTION_BITS) | direction
}

/// The cell of p on a grid of 2^bits cells per axis over [lo, hi] (clamped into it).
fn cell(p: Vec3, lo: Vec3, hi: Vec3, bits: u32) -> [u32; 3] {
    let cells = (1u32 << bits) as f32;
    let extent = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
    let q = ((p - lo) / extent * cells).clamp(Vec3::ZERO, Vec3::splat(cells - 1.0));
    [q.x as u32, q.y as u32, q.z as u32]
}

/// Interleaves the bits of three coordinates of up to 10 bits: x in bit 0, y in bit 1, z in bit 2.
fn morton3(c: [u32; 3]) -> u32 {
    fn spread(v: u32) -> u32 {
        let mut x = v & 0x3ff;
        x = (x | x << 16) & 0x0300_00ff;
        x = (x | x << 8) & 0x0300_f00f;
        x = (x | x << 4) & 0x030c_30c3;
        (x | x << 2) & 0x0924_9249
    }
    spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(origin: [f32; 3], dir: Vec3) -> Ray {
        Ray {
            origin,
            t_min: 0.0,
            dir: dir.normalize().to_array(),
            t_max: f32::MAX,
        }
    }

    #[test]
    fn morton_interleaves_the_bits() {
        assert_eq!(morton3([1, 0, 0]), 0b001);
        assert_eq!(morton3([0, 1, 0]), 0b010);
        assert_eq!(morton3([0, 0, 1]), 0b100);
        assert_eq!(morton3([0b11, 0, 0b10]), 0b101_001);
        assert_eq!(morton3([1023, 1023, 1023]), (1 << 30) - 1);
    }

    /// Sorting keeps every ray, and rays that share an origin cell and octant come out side
    /// by side, whatever order they went in: 32 origins with 128 random directions each, in
    /// batches of 8, hold about 5 distinct octants before and 1 to 2 after.
    #[test]
    fn sorting_permutes_and_groups_rays_by_origin_and_direction() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut unit = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut rays: Vec<Ray> = (0..4096)
            .map(|k| {
                let origin = [(k % 4) as f32, (k / 4 % 8) as f32, 0.0];
                let dir = Vec3::new(2.0 * unit() - 1.0, 2.0 * unit() - 1.0, 2.0 * unit() - 1.0);
                ray(origin, dir + Vec3::splat(1e-3))
            })
            .collect();
        let distinct_octants_per_batch = |rays: &[Ray]| -> f64 {
            let batches = rays.chunks(8).map(|b| {
                let mut octants: Vec<u32> = b
                    .iter()
                    .map(|r| coherence_key(r, Vec3::ZERO, Vec3::ONE) >> 12 & 7)
                    .collect();
                octants.sort_unstable();
                octants.dedup();
                octants.len() as f64
            });
            batches.sum::<f64>() / (rays.len() / 8) as f64
        };
        let before = distinct_octants_per_batch(&rays);
        let mut sorted = rays.clone();
        sort_coherent(&mut sorted);
        let after = distinct_octants_per_batch(&sorted);
        assert!(
            before > 4.0 && after < 2.0,
            "octants per batch of 8: {before} → {after}"
        );
        let bits = |v: &[Ray]| {
            let mut b: Vec<[u32; 8]> = v.iter().map(|r| bytemuck::cast(*r)).collect();
            b.sort_unstable();
            b
        };
        assert_eq!(bits(&rays), bits(&sorted));
        let (lo, hi) = sorted.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), r| (lo.min(r.origin()), hi.max(r.origin())),
        );
        let keys: Vec<u32> = sorted.iter().map(|r| coherence_key(r, lo, hi)).collect();
        assert!(keys.windows(2).all(|w| w[0] <= w[1]));
        rays.clear();
        sort_coherent(&mut rays);
    }
}
