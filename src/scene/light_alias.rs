//! Light picking in O(1): Walker's alias table, built by Vose's method (1991), over the lights'
//! pick probabilities. `pick_light` in `shaders/scene.wgsl` reads it (binding `light_alias`);
//! [`AliasTable::pick`] is its CPU twin.
//!
//! With n entries, a uniform u picks column i = ⌊u·n⌋ and, within it, light i where the
//! fraction u·n − i is below the column's threshold, else the column's alias. Each column
//! holds probability mass 1/n, split between at most two lights. Compared with the binary
//! search of a CDF that it replaces, it costs one load instead of ⌈log2 n⌉ dependent ones
//! (17 for 100 000 emissive triangles). Both spend the same 24 bits of u, so the pick
//! probabilities are resolved equally finely.
//!
//! Hand-written: it is twenty lines, and the GPU needs this exact layout and lookup (the
//! alias crates on crates.io sample with their own RNG and keep their tables private).

use bytemuck::{Pod, Zeroable};

/// One column: light `index`'s share of the column is `threshold` (in [0, 1]), the rest
/// belongs to light `alias`. The GPU reads it as a `vec2<u32>` (threshold as f32 bits).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct AliasEntry {
    pub threshold: f32,
    pub alias: u32,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct AliasTable {
    pub entries: Vec<AliasEntry>,
}

impl AliasTable {
    /// The table for `probabilities` (non-negative; normalised here, in f64). An empty or
    /// all-zero input gives a table that picks uniformly.
    pub fn build(probabilities: &[f32]) -> AliasTable {
        let n = probabilities.len();
        let total: f64 = probabilities
            .iter()
            .map(|&p| f64::from(p.max(0.0)))
            .filter(|p| p.is_finite())
            .sum();
        let scaled: Vec<f64> = probabilities
            .iter()
            .map(|&p| {
                let p = f64::from(p.max(0.0));
                if total > 0.0 && p.is_finite() {
                    p / total * n as f64
                } else if total > 0.0 {
                    0.0
                } else {
                    1.0
                }
            })
            .collect();
        let mut entries: Vec<AliasEntry> = (0..n as u32)
            .map(|i| AliasEntry {
                threshold: 1.0,
                alias: i,
            })
            .collect();
        let mut mass = scaled;
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| mass[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            entries[s] = AliasEntry {
                threshold: mass[s] as f32,
                alias: l as u32,
            };
            mass[l] -= 1.0 - mass[s];
            if mass[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left is 1 up to rounding: those columns are their own light entirely.
        AliasTable { entries }
    }

    /// The light that `u` in [0, 1) picks, as `pick_light` in scene.wgsl does (in f32).
    pub fn pick(&self, u: f32) -> usize {
        let n = self.entries.len();
        let x = u * n as f32;
        let i = (x as usize).min(n - 1);
        let e = self.entries[i];
        if x - (i as f32) < e.threshold {
            i
        } else {
            e.alias as usize
        }
    }

    /// The probability with which the table picks each light (for a continuous u).
    pub fn probabilities(&self) -> Vec<f64> {
        let n = self.entries.len() as f64;
        let mut p = vec![0.0; self.entries.len()];
        for (i, e) in self.entries.iter().enumerate() {
            let t = f64::from(e.threshold).clamp(0.0, 1.0);
            p[i] += t / n;
            p[e.alias as usize] += (1.0 - t) / n;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_picks_each_light_with_its_probability() {
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as f32 / 16777216.0
        };
        for n in [1usize, 2, 3, 17, 1000, 100_000] {
            // Powers spread over six orders of magnitude, some zero.
            let p: Vec<f32> = (0..n)
                .map(|i| {
                    if i % 7 == 3 {
                        0.0
                    } else {
                        10f32.powf(6.0 * next())
                    }
                })
                .collect();
            let total: f64 = p.iter().map(|&x| f64::from(x)).sum();
            let table = AliasTable::build(&p);
            for (i, q) in table.probabilities().iter().enumerate() {
                let want = f64::from(p[i]) / total;
                assert!(
                    (q - want).abs() <= 1e-6 * want + 1e-12,
                    "n {n}, light {i}: {q} vs {want}"
                );
            }
        }
    }

    #[test]
    fn picks_follow_the_table_and_never_pick_a_zero_light() {
        let p = [0.5f32, 0.0, 0.25, 0.125, 0.125];
        let table = AliasTable::build(&p);
        let m = 1 << 20;
        let mut counts = [0u32; 5];
        for k in 0..m {
            counts[table.pick((k as f32 + 0.5) / m as f32)] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            let share = f64::from(c) / m as f64;
            assert!((share - f64::from(p[i])).abs() < 1e-5, "light {i}: {share}");
        }
        assert_eq!(counts[1], 0);
        assert_eq!(table.pick(0.999_999_94), table.pick(0.999_999_9));
    }

    #[test]
    fn degenerate_inputs_give_a_uniform_table() {
        let table = AliasTable::build(&[0.0, 0.0, 0.0]);
        assert_eq!(table.probabilities(), vec![1.0 / 3.0; 3]);
        assert!(AliasTable::build(&[]).entries.is_empty());
    }
}
