//! `--strategies DIR`: one EXR per (s,t) technique of path lengths 2..5 with its MIS-weighted
//! contribution (`k3_s1_t3.exr`) and one with its unweighted estimate
//! (`k3_s1_t3_unweighted.exr`), and the two pyramids of Veach's thesis as PNGs
//! (`pyramid_weighted.png`, `pyramid_unweighted.png`).

use crate::image::{ImageRgb, RenderMetadata, write_image};
use crate::render::Renderer;
use crate::render::strategies::{Technique, pyramid};
use anyhow::{Context, Result};
use std::path::Path;

pub fn write_strategy_images(
    dir: &Path,
    renderer: &Renderer,
    meta: &RenderMetadata,
    exposure: f32,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let (w, h) = (renderer.settings().width, renderer.settings().height);
    for unweighted in [false, true] {
        let mut tiles = Vec::new();
        for tech in Technique::all() {
            let img = ImageRgb::from_rgba(w, h, &renderer.read_strategy(tech, unweighted)?);
            let stem = if unweighted {
                format!("{}_unweighted", tech.stem())
            } else {
                tech.stem()
            };
            write_image(&dir.join(format!("{stem}.exr")), &img, meta, exposure)?;
            tiles.push((tech, img));
        }
        let name = if unweighted {
            "pyramid_unweighted.png"
        } else {
            "pyramid_weighted.png"
        };
        let gap = (w.min(h) as usize / 16).max(1);
        write_image(&dir.join(name), &pyramid(&tiles, gap), meta, exposure)?;
    }
    Ok(())
}
