//! Error metrics against a reference image (DESIGN.md, "Error and speed"):
//! RMSE, relMSE = mean((x − r)² / (r² + 1e-2)), MAPE, and the per-channel means.

use super::ImageRgb;
use anyhow::{Result, bail};

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    pub rmse: f64,
    pub rel_mse: f64,
    pub mape: f64,
    pub mean: [f64; 3],
    pub reference_mean: [f64; 3],
    /// mean / reference_mean per channel (1 = unbiased on average).
    pub mean_ratio: [f64; 3],
    pub pixels: usize,
}

/// Compares `test` with `reference` over the pixels where `mask` is true (all when None).
pub fn compare(test: &ImageRgb, reference: &ImageRgb, mask: Option<&[bool]>) -> Result<Metrics> {
    if test.width != reference.width || test.height != reference.height {
        bail!(
            "image sizes differ: {}×{} against a {}×{} reference",
            test.width,
            test.height,
            reference.width,
            reference.height
        );
    }
    if let Some(m) = mask
        && m.len() != test.pixels.len()
    {
        bail!(
            "the mask has {} pixels, the images {}",
            m.len(),
            test.pixels.len()
        );
    }
    let mut se = 0.0f64;
    let mut rel = 0.0f64;
    let mut ape = 0.0f64;
    let mut mean = [0.0f64; 3];
    let mut rmean = [0.0f64; 3];
    let mut n = 0usize;
    for (i, (x, r)) in test.pixels.iter().zip(&reference.pixels).enumerate() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        for c in 0..3 {
            let (xv, rv) = (x[c] as f64, r[c] as f64);
            if !xv.is_finite() || !rv.is_finite() {
                let which = if xv.is_finite() {
                    "reference"
                } else {
                    "test image"
                };
                bail!(
                    "pixel ({}, {}) of the {which} is not finite",
                    i % test.width,
                    i / test.width
                );
            }
            let d = xv - rv;
            se += d * d;
            rel += d * d / (rv * rv + 1e-2);
            ape += d.abs() / (rv.abs() + 1e-2);
            mean[c] += xv;
            rmean[c] += rv;
        }
        n += 1;
    }
    if n == 0 {
        bail!("no pixels to compare (the mask is empty)");
    }
    let samples = (3 * n) as f64;
    let mean = mean.map(|m| m / n as f64);
    let reference_mean = rmean.map(|m| m / n as f64);
    Ok(Metrics {
        rmse: (se / samples).sqrt(),
        rel_mse: rel / samples,
        mape: ape / samples,
        mean,
        reference_mean,
        mean_ratio: [0, 1, 2].map(|c| mean[c] / reference_mean[c]),
        pixels: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(p: Vec<[f32; 3]>) -> ImageRgb {
        ImageRgb {
            width: p.len(),
            height: 1,
            pixels: p,
        }
    }

    #[test]
    fn metrics_of_known_images() {
        let r = img(vec![[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]);
        let t = img(vec![[2.0, 1.0, 1.0], [0.0, 0.0, 0.1]]);
        let m = compare(&t, &r, None).unwrap();
        assert!((m.rmse - ((1.0 + 0.01) / 6.0f64).sqrt()).abs() < 1e-6);
        let rel = (1.0 / 1.01 + 0.01 / 0.01) / 6.0;
        assert!((m.rel_mse - rel).abs() < 1e-6, "{}", m.rel_mse);
        assert!((m.mean[0] - 1.0).abs() < 1e-9 && (m.mean_ratio[0] - 2.0).abs() < 1e-9);
        let masked = compare(&t, &r, Some(&[false, true])).unwrap();
        assert_eq!(masked.pixels, 1);
        assert!(compare(&img(vec![[0.0; 3]]), &r, None).is_err());
        let e = compare(&img(vec![[0.0; 3], [0.0, f32::INFINITY, 0.0]]), &r, None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "pixel (1, 0) of the test image is not finite"
        );
        let e = compare(&r, &img(vec![[f32::NAN, 0.0, 0.0], [0.0; 3]]), None).unwrap_err();
        assert_eq!(e.to_string(), "pixel (0, 0) of the reference is not finite");
    }
}
