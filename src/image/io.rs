//! Writing and reading the renderer's images. EXR holds linear Rec.709 RGB as f32; PNG holds
//! `clamp(x · 2^EV)` encoded with the sRGB transfer curve.

use anyhow::{Context, Result, bail};
use std::path::Path;

/// A linear RGB image, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageRgb {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 3]>,
}

impl ImageRgb {
    pub fn from_rgba(width: u32, height: u32, rgba: &[[f32; 4]]) -> ImageRgb {
        ImageRgb {
            width: width as usize,
            height: height as usize,
            pixels: rgba.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        }
    }

    /// A black image.
    pub fn new(width: usize, height: usize) -> ImageRgb {
        ImageRgb {
            width,
            height,
            pixels: vec![[0.0; 3]; width * height],
        }
    }

    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        self.pixels[y * self.width + x]
    }

    pub fn set(&mut self, x: usize, y: usize, v: [f32; 3]) {
        self.pixels[y * self.width + x] = v;
    }

    /// Mean of each channel.
    pub fn mean(&self) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for p in &self.pixels {
            for c in 0..3 {
                m[c] += p[c] as f64;
            }
        }
        m.map(|v| v / self.pixels.len().max(1) as f64)
    }
}

/// What the renderer records in the EXR header, so renders can be merged and traced back.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderMetadata {
    pub spp: u32,
    pub seed: u32,
    pub algorithm: String,
    pub scene: String,
    pub max_depth: u32,
    /// The seeds of the renders a merged image averages (empty for a single render).
    pub merged_seeds: Vec<u32>,
}

pub fn write_exr(path: &Path, image: &ImageRgb, meta: &RenderMetadata) -> Result<()> {
    let bytes = exr_bytes(image, meta)?;
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// The EXR file of `image` (linear float, lossless), in memory: for a file, or for a browser
/// download.
pub fn exr_bytes(image: &ImageRgb, meta: &RenderMetadata) -> Result<Vec<u8>> {
    use exr::meta::attribute::{AttributeValue, Text};
    use exr::prelude::*;
    let w = image.width;
    let pixels = &image.pixels;
    let mut attributes = LayerAttributes::named("rgb");
    attributes.software_name = Some(Text::from("bidir"));
    let mut put = |k: &str, v: AttributeValue| {
        attributes.other.insert(Text::from(k), v);
    };
    put("bidir.spp", AttributeValue::I32(meta.spp as i32));
    put("bidir.seed", AttributeValue::I32(meta.seed as i32));
    put(
        "bidir.max_depth",
        AttributeValue::I32(meta.max_depth as i32),
    );
    put(
        "bidir.algorithm",
        AttributeValue::Text(Text::from(meta.algorithm.as_str())),
    );
    put(
        "bidir.scene",
        AttributeValue::Text(Text::new_or_panic(sanitize(&meta.scene))),
    );
    if !meta.merged_seeds.is_empty() {
        let seeds: Vec<String> = meta.merged_seeds.iter().map(u32::to_string).collect();
        put(
            "bidir.merged_seeds",
            AttributeValue::Text(Text::new_or_panic(seeds.join(","))),
        );
    }
    let layer = Layer::new(
        (image.width, image.height),
        attributes,
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgb(|p: Vec2<usize>| {
            let v = pixels[p.y() * w + p.x()];
            (v[0], v[1], v[2])
        }),
    );
    let mut out = std::io::Cursor::new(Vec::new());
    let image = Image::from_layer(layer);
    let write = image.write();
    // A browser page has no threads for exr's parallel compression.
    #[cfg(target_arch = "wasm32")]
    let write = write.non_parallel();
    write.to_buffered(&mut out).context("encoding the EXR")?;
    Ok(out.into_inner())
}

/// EXR text attributes must be Latin-1; keep ASCII and replace the rest.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii() { c } else { '?' })
        .collect()
}

fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.0031308 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

pub fn write_png(path: &Path, image: &ImageRgb, exposure_ev: f32) -> Result<()> {
    let bytes = png_bytes(image, exposure_ev)?;
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// The PNG file of `image` exposed by `exposure_ev` stops, clamped and sRGB-encoded, in
/// memory.
pub fn png_bytes(image: &ImageRgb, exposure_ev: f32) -> Result<Vec<u8>> {
    let scale = exposure_ev.exp2();
    let mut out = image::RgbImage::new(image.width as u32, image.height as u32);
    for (i, px) in out.pixels_mut().enumerate() {
        let v = image.pixels[i];
        *px = image::Rgb(v.map(|c| {
            let c = if c.is_finite() {
                (c * scale).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (srgb_encode(c) * 255.0 + 0.5) as u8
        }));
    }
    let mut bytes = std::io::Cursor::new(Vec::new());
    out.write_to(&mut bytes, image::ImageFormat::Png)
        .context("encoding the PNG")?;
    Ok(bytes.into_inner())
}

/// Writes by extension: `.exr` (linear float) or `.png` (tonemapped).
pub fn write_image(
    path: &Path,
    image: &ImageRgb,
    meta: &RenderMetadata,
    exposure_ev: f32,
) -> Result<()> {
    match extension(path).as_deref() {
        Some("exr") => write_exr(path, image, meta),
        Some("png") => write_png(path, image, exposure_ev),
        _ => bail!("{}: unknown image format; use .png or .exr", path.display()),
    }
}

pub fn extension(path: &Path) -> Option<String> {
    path.extension().map(|e| e.to_string_lossy().to_lowercase())
}

/// Reads the first RGB(A) layer of an EXR as linear RGB.
pub fn read_exr(path: &Path) -> Result<ImageRgb> {
    Ok(read_exr_with_metadata(path)?.0)
}

/// As [`read_exr`], with the renderer's metadata when the file has it (`bidir.spp` present).
pub fn read_exr_with_metadata(path: &Path) -> Result<(ImageRgb, Option<RenderMetadata>)> {
    use exr::meta::attribute::AttributeValue;
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| ImageRgb {
            width: res.width(),
            height: res.height(),
            pixels: vec![[0.0; 3]; res.width() * res.height()],
        },
        |img: &mut ImageRgb, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            img.pixels[pos.y() * w + pos.x()] = [r, g, b];
        },
    )
    .with_context(|| format!("reading {}", path.display()))?;
    let other = &image.layer_data.attributes.other;
    let int = |k: &str| match other.get(&Text::from(k)) {
        Some(AttributeValue::I32(v)) => Some(*v),
        _ => None,
    };
    let text = |k: &str| match other.get(&Text::from(k)) {
        Some(AttributeValue::Text(t)) => Some(t.to_string()),
        _ => None,
    };
    let meta = int("bidir.spp").map(|spp| RenderMetadata {
        spp: spp.max(0) as u32,
        seed: int("bidir.seed").unwrap_or(0) as u32,
        algorithm: text("bidir.algorithm").unwrap_or_default(),
        scene: text("bidir.scene").unwrap_or_default(),
        max_depth: int("bidir.max_depth").unwrap_or(0).max(0) as u32,
        merged_seeds: text("bidir.merged_seeds")
            .map(|t| t.split(',').filter_map(|v| v.trim().parse().ok()).collect())
            .unwrap_or_default(),
    });
    Ok((image.layer_data.channel_data.pixels, meta))
}
