//! The log-log plot of RMSE against render time, one curve per algorithm, with a −½ slope
//! guide. plotters draws it as SVG; resvg rasterises the same SVG to PNG with the DejaVu Sans
//! font embedded in the binary. (plotters' own bitmap backend needs a system font through
//! font-kit, which a bare CI machine does not have; the SVG backend needs none.)

use super::AlgorithmRun;
use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const SIZE: (u32, u32) = (720, 480);

fn colour(i: usize) -> RGBColor {
    [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
    ][i % 5]
}

/// The plot as an SVG document.
pub fn error_plot_svg(runs: &[AlgorithmRun], title: &str) -> Result<String> {
    let points: Vec<(f64, f64)> = runs
        .iter()
        .flat_map(|r| r.checkpoints.iter().map(|c| (c.seconds, c.rmse)))
        .filter(|(t, e)| *t > 0.0 && *e > 0.0)
        .collect();
    if points.is_empty() {
        return Err(anyhow!("no checkpoints to plot"));
    }
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
    for &(t, e) in &points {
        (t0, t1, e0, e1) = (t0.min(t), t1.max(t), e0.min(e), e1.max(e));
    }
    let (t0, t1, e0, e1) = (t0 / 1.2, t1 * 1.2, e0 / 1.5, e1 * 1.5);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("render time (s)")
            .y_desc("RMSE against the reference")
            .x_labels(8)
            .y_labels(8)
            .light_line_style(WHITE)
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.3}"))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for (i, run) in runs.iter().enumerate() {
            let c = colour(i);
            let series: Vec<(f64, f64)> = run
                .checkpoints
                .iter()
                .filter(|c| c.rmse > 0.0)
                .map(|c| (c.seconds, c.rmse))
                .collect();
            chart
                .draw_series(LineSeries::new(series.clone(), c.stroke_width(2)))
                .map_err(|e| anyhow!("{e}"))?
                .label(run.label().to_uppercase())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            chart
                .draw_series(series.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|e| anyhow!("{e}"))?;
        }
        // The −½ guide through the geometric centre of the first run's curve.
        if let Some(first) = runs.first().filter(|r| !r.checkpoints.is_empty()) {
            let n = first.checkpoints.len() as f64;
            let lt = first
                .checkpoints
                .iter()
                .map(|c| c.seconds.ln())
                .sum::<f64>()
                / n;
            let le = first
                .checkpoints
                .iter()
                .map(|c| c.rmse.max(1e-30).ln())
                .sum::<f64>()
                / n;
            let guide = |t: f64| (le - 0.5 * (t.ln() - lt)).exp();
            chart
                .draw_series(LineSeries::new(
                    [(t0, guide(t0)), (t1, guide(t1))],
                    BLACK.mix(0.5).stroke_width(1),
                ))
                .map_err(|e| anyhow!("{e}"))?
                .label("slope −½")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.5)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    Ok(svg)
}

/// Rasterises an SVG document to a PNG file.
pub fn svg_to_png(svg: &str, path: &Path) -> Result<()> {
    use resvg::{tiny_skia, usvg};
    let mut options = usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_font_data(FONT.to_vec());
    fonts.set_sans_serif_family("DejaVu Sans");
    let tree = usvg::Tree::from_str(svg, &options).context("parsing the plot's SVG")?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| anyhow!("the plot has no area"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    // Opaque (white background), so the premultiplied RGBA is plain RGBA.
    let img = image::RgbaImage::from_raw(size.width(), size.height(), pixmap.data().to_vec())
        .ok_or_else(|| anyhow!("pixmap size mismatch"))?;
    img.save(path)
        .with_context(|| format!("writing {}", path.display()))
}
