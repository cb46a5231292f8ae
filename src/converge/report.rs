//! The outputs of `bidir converge`: the CSV of every checkpoint, the markdown table, and the
//! equal-time crop strip (the same crops of each algorithm's image at the budget, with the
//! reference's in the last column).

use super::AlgorithmRun;
use crate::image::ImageRgb;
use std::fmt::Write;

/// One row per checkpoint: algorithm, seconds, spp, RMSE, relMSE, mean ratio per channel.
pub fn checkpoints_csv(runs: &[AlgorithmRun]) -> String {
    let mut s =
        String::from("algorithm,seconds,spp,rmse,rel_mse,mean_ratio_r,mean_ratio_g,mean_ratio_b\n");
    for run in runs {
        for c in &run.checkpoints {
            let _ = writeln!(
                s,
                "{},{:.4},{},{:.6e},{:.6e},{:.5},{:.5},{:.5}",
                run.label(),
                c.seconds,
                c.spp,
                c.rmse,
                c.rel_mse,
                c.mean_ratio[0],
                c.mean_ratio[1],
                c.mean_ratio[2]
            );
        }
    }
    s
}

/// The markdown table of speed and equal-time error.
pub fn markdown_table(runs: &[AlgorithmRun]) -> String {
    let mut s = String::new();
    s.push_str("| algorithm | spp | samples/s | rays/s | GPU ms per iteration | RMSE | relMSE | mean ratio R/G/B | efficiency 1/(MSE·t) | RMSE slope (time) | relMSE slope (spp) | shader compile |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for run in runs {
        let Some(c) = run.at_budget() else {
            continue;
        };
        let passes: Vec<String> = run
            .pass_ms
            .iter()
            .map(|(p, ms)| format!("{p} {ms:.1}"))
            .collect();
        let passes = if passes.is_empty() {
            "—".to_string()
        } else {
            passes.join("<br>")
        };
        let slope = run.rmse_slope().map_or("—".into(), |v| format!("{v:.2}"));
        let spp_slope = run
            .rel_mse_spp_slope()
            .map_or("—".into(), |v| format!("{v:.2}"));
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} M | {:.2} M | {} | {:.5} | {:.5} | {:.4} / {:.4} / {:.4} | {:.4e} | {} | {} | {:.2} s |",
            run.label().to_uppercase(),
            c.spp,
            run.samples_per_second() * 1e-6,
            run.rays_per_second() * 1e-6,
            passes,
            c.rmse,
            c.rel_mse,
            c.mean_ratio[0],
            c.mean_ratio[1],
            c.mean_ratio[2],
            run.efficiency(),
            slope,
            spp_slope,
            run.shader_compile_seconds
        );
    }
    s
}

/// A square crop: top-left corner and side, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crop {
    pub x: usize,
    pub y: usize,
    pub size: usize,
}

impl Crop {
    /// Three crops of a quarter of the smaller side, at fixed places: upper left, centre,
    /// lower right.
    pub fn defaults(width: usize, height: usize) -> Vec<Crop> {
        let size = (width.min(height) / 4).max(1);
        [(0.15, 0.15), (0.5, 0.5), (0.8, 0.75)]
            .iter()
            .map(|&(fx, fy)| Crop {
                x: ((fx * width as f64) as usize)
                    .saturating_sub(size / 2)
                    .min(width - size),
                y: ((fy * height as f64) as usize)
                    .saturating_sub(size / 2)
                    .min(height - size),
                size,
            })
            .collect()
    }

    /// Parses "X,Y,SIZE".
    pub fn parse(s: &str) -> Result<Crop, String> {
        let v: Vec<usize> = s
            .split(',')
            .map(|p| {
                p.trim()
                    .parse()
                    .map_err(|_| format!("'{p}' is not a pixel count"))
            })
            .collect::<Result<_, _>>()?;
        match v[..] {
            [x, y, size] if size > 0 => Ok(Crop { x, y, size }),
            _ => Err(format!("expected X,Y,SIZE with SIZE > 0, got '{s}'")),
        }
    }
}

/// Rows = crops, columns = the images (algorithms, then the reference), each tile scaled up
/// by `zoom` (nearest neighbour) with `gap` black pixels between tiles.
pub fn crop_strip(images: &[&ImageRgb], crops: &[Crop], zoom: usize, gap: usize) -> ImageRgb {
    let tile = |c: &Crop| c.size * zoom;
    let width = images.len() * (crops.iter().map(tile).max().unwrap_or(1) + gap) + gap;
    let height = crops.iter().map(|c| tile(c) + gap).sum::<usize>() + gap;
    let mut out = ImageRgb::new(width, height);
    let side = crops.iter().map(tile).max().unwrap_or(1);
    let mut y0 = gap;
    for crop in crops {
        for (col, img) in images.iter().enumerate() {
            let x0 = gap + col * (side + gap);
            for y in 0..tile(crop) {
                for x in 0..tile(crop) {
                    let (sx, sy) = (crop.x + x / zoom, crop.y + y / zoom);
                    if sx < img.width && sy < img.height {
                        out.set(x0 + x, y0 + y, img.get(sx, sy));
                    }
                }
            }
        }
        y0 += tile(crop) + gap;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crops_parse_and_stay_inside() {
        assert_eq!(
            Crop::parse("3, 4,5"),
            Ok(Crop {
                x: 3,
                y: 4,
                size: 5
            })
        );
        assert!(Crop::parse("3,4").is_err());
        assert!(Crop::parse("3,4,0").is_err());
        for c in Crop::defaults(256, 128) {
            assert!(c.x + c.size <= 256 && c.y + c.size <= 128);
        }
    }

    #[test]
    fn strip_copies_each_crop_of_each_image() {
        let mut a = ImageRgb::new(8, 8);
        a.set(2, 3, [1.0, 2.0, 3.0]);
        let b = ImageRgb::new(8, 8);
        let crop = Crop {
            x: 2,
            y: 3,
            size: 2,
        };
        let s = crop_strip(&[&a, &b], &[crop], 2, 1);
        assert_eq!((s.width, s.height), (2 * (4 + 1) + 1, 4 + 2));
        assert_eq!(s.get(1, 1), [1.0, 2.0, 3.0]);
        assert_eq!(s.get(2, 2), [1.0, 2.0, 3.0]);
        assert_eq!(s.get(6, 1), [0.0; 3]);
    }
}
