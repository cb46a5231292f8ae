//! The 2D piecewise-constant distribution an environment map is importance-sampled with:
//! a marginal CDF over the rows and one conditional CDF per row, built in f64 and kept as the
//! f32 CDFs the GPU reads. The pdf and the sampler here evaluate those f32 CDFs exactly as
//! `shaders/environment.wgsl` does, so the CPU and GPU agree on what is sampled.

/// Over `[0,1]²`: `width` columns in u, `height` rows in v, row 0 at v = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution2D {
    pub width: usize,
    pub height: usize,
    /// `height + 1` values from 0 to exactly 1.
    pub marginal: Vec<f32>,
    /// Per row `width + 1` values from 0 to exactly 1 (uniform where the row has no weight).
    pub conditional: Vec<f32>,
}

/// Cumulative sums of non-negative weights, normalised to end at exactly 1 (uniform when the
/// weights sum to 0). f32 rounding of a monotone f64 sequence stays monotone.
fn cdf(weights: &[f64]) -> (Vec<f32>, f64) {
    let total: f64 = weights.iter().sum();
    let n = weights.len();
    let mut out = Vec::with_capacity(n + 1);
    out.push(0.0f32);
    let mut acc = 0.0f64;
    for (i, &w) in weights.iter().enumerate() {
        acc += w;
        let x = if total > 0.0 {
            acc / total
        } else {
            (i + 1) as f64 / n as f64
        };
        out.push(x.min(1.0) as f32);
    }
    if let Some(last) = out.last_mut() {
        *last = 1.0;
    }
    (out, total)
}

/// The last index i < n with cdf[i] <= u (cdf has n + 1 entries, cdf[0] = 0, cdf[n] = 1),
/// by the same bisection as environment.wgsl env_search.
fn search(cdf: &[f32], u: f32) -> usize {
    let (mut lo, mut hi) = (0usize, cdf.len() - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if cdf[mid] <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl Distribution2D {
    /// From `weights[row * width + col]`, all finite and non-negative.
    pub fn new(weights: &[f64], width: usize, height: usize) -> Distribution2D {
        assert_eq!(weights.len(), width * height);
        let mut conditional = Vec::with_capacity(height * (width + 1));
        let mut row_sums = Vec::with_capacity(height);
        for row in weights.chunks(width) {
            let (c, total) = cdf(row);
            conditional.extend(c);
            row_sums.push(total);
        }
        let (marginal, _) = cdf(&row_sums);
        Distribution2D {
            width,
            height,
            marginal,
            conditional,
        }
    }

    fn row_cdf(&self, row: usize) -> &[f32] {
        &self.conditional[row * (self.width + 1)..(row + 1) * (self.width + 1)]
    }

    /// The density over `[0,1]²` in texel (col, row), from the f32 CDFs as the GPU does.
    pub fn texel_pdf(&self, col: usize, row: usize) -> f32 {
        let c = self.row_cdf(row);
        (self.marginal[row + 1] - self.marginal[row])
            * self.height as f32
            * ((c[col + 1] - c[col]) * self.width as f32)
    }

    /// Samples (u, v) from two uniforms in [0, 1): returns (col, row, u, v).
    pub fn sample(&self, u: [f32; 2]) -> (usize, usize, f32, f32) {
        let row = search(&self.marginal, u[0]);
        let (m0, m1) = (self.marginal[row], self.marginal[row + 1]);
        let dv = ((u[0] - m0) / (m1 - m0)).clamp(0.0, 1.0);
        let c = self.row_cdf(row);
        let col = search(c, u[1]);
        let (c0, c1) = (c[col], c[col + 1]);
        let du = ((u[1] - c0) / (c1 - c0)).clamp(0.0, 1.0);
        (
            col,
            row,
            (col as f32 + du) / self.width as f32,
            (row as f32 + dv) / self.height as f32,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdfs_end_at_one_and_skip_empty_cells() {
        let w = [0.0, 1.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0];
        let d = Distribution2D::new(&w, 4, 2);
        assert_eq!(d.marginal, vec![0.0, 1.0, 1.0]);
        assert_eq!(&d.conditional[..5], &[0.0, 0.0, 0.25, 0.25, 1.0]);
        // The empty row is uniform within, and never picked.
        assert_eq!(&d.conditional[5..], &[0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(d.texel_pdf(3, 0), 0.75 * 2.0 * 4.0);
        assert_eq!(d.texel_pdf(0, 0), 0.0);
        assert_eq!(d.texel_pdf(1, 1), 0.0);
        for i in 0..1000 {
            let (col, row, u, v) = d.sample([i as f32 / 1000.0, (i * 7 % 1000) as f32 / 1000.0]);
            assert_eq!(row, 0);
            assert!(col == 1 || col == 3, "col {col}");
            assert!((0.0..=1.0).contains(&u) && (0.0..=0.5).contains(&v));
            assert!(d.texel_pdf(col, row) > 0.0);
        }
    }
}
