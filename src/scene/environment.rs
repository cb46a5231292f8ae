//! Equirectangular environment maps (DESIGN.md, "Real assets"): loading `.exr` and `.hdr`
//! files with size caps checked before decoding, the direction ↔ (u, v) convention with the
//! rotation about +Y, the radiance lookup (the texel a direction falls in) and the importance
//! sampling distribution by luminance × sin θ. `shaders/environment.wgsl` is the GPU side and
//! evaluates the same f32 CDFs the same way.
//!
//! Convention: texel (col, row) of a W × H map covers u ∈ [col/W, (col+1)/W],
//! v ∈ [row/H, (row+1)/H]; φ = 2πu, θ = πv, d = (sin φ sin θ, cos θ, −cos φ sin θ). The map is
//! then turned about +Y by the rotation, counter-clockwise seen from above (a right-handed
//! rotation about +Y: +X goes to −Z at 90°).

use super::environment_distribution::Distribution2D;
use anyhow::{Result, anyhow, bail};
use glam::{DVec3, Vec3};
use std::path::PathBuf;

/// The largest file read as an environment map.
pub const MAX_ENVIRONMENT_FILE_BYTES: u64 = 1 << 30;
/// The most texels of a map (4096 × 2048), checked from the header before decoding.
pub const MAX_ENVIRONMENT_TEXELS: u64 = 1 << 23;
/// The largest width or height.
pub const MAX_ENVIRONMENT_SIDE: u64 = 1 << 15;
/// Below this sin θ the map has no density (the poles): no NaN or ∞ from the Jacobian.
pub const MIN_SIN_THETA: f32 = 1e-7;

/// What `--environment`, `--environment-intensity` and `--environment-rotation` ask for.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentOptions {
    pub path: PathBuf,
    /// Radiance = texel × intensity.
    pub intensity: f32,
    /// Degrees about +Y, counter-clockwise seen from above.
    pub rotation_deg: f32,
}

/// A loaded map with its sampling distribution.
#[derive(Clone, PartialEq)]
pub struct EnvironmentMap {
    /// The file, for logs.
    pub name: String,
    pub width: usize,
    pub height: usize,
    /// Linear RGB, row 0 (the top, +Y) first, finite and non-negative.
    pub texels: Vec<[f32; 3]>,
    pub intensity: f32,
    pub rotation_deg: f32,
    pub distribution: Distribution2D,
}

impl std::fmt::Debug for EnvironmentMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "EnvironmentMap({}, {}×{}, intensity {}, rotation {}°)",
            self.name, self.width, self.height, self.intensity, self.rotation_deg
        )
    }
}

fn luminance(c: [f32; 3]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// Decodes `.exr` or `.hdr` (`extension`, lower case) from `bytes` into (width, height,
/// texels), checking the size from the header.
fn decode(bytes: &[u8], extension: Option<&str>) -> Result<(usize, usize, Vec<[f32; 3]>)> {
    let check = |w: u64, h: u64| -> Result<()> {
        if w == 0 || h == 0 {
            bail!("the image is empty ({w}×{h})");
        }
        if w > MAX_ENVIRONMENT_SIDE || h > MAX_ENVIRONMENT_SIDE || w * h > MAX_ENVIRONMENT_TEXELS {
            bail!(
                "the image is {w}×{h}, over the cap of {MAX_ENVIRONMENT_TEXELS} texels (4096×2048)"
            );
        }
        Ok(())
    };
    match extension {
        Some("exr") => {
            use exr::prelude::*;
            let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
                .map_err(|e| anyhow!("not a readable OpenEXR file: {e}"))?;
            let header = meta
                .headers
                .first()
                .ok_or_else(|| anyhow!("the OpenEXR file has no layer"))?;
            let size = header.layer_size;
            check(size.width() as u64, size.height() as u64)?;
            let reader = read()
                .no_deep_data()
                .largest_resolution_level()
                .rgba_channels(
                    |res, _| (res.width(), vec![[0.0f32; 3]; res.width() * res.height()]),
                    |img: &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                        img.1[pos.y() * img.0 + pos.x()] = [r, g, b];
                    },
                )
                .first_valid_layer()
                .all_attributes();
            // A browser page has no threads for exr's parallel decompression.
            #[cfg(target_arch = "wasm32")]
            let reader = reader.non_parallel();
            let image = reader
                .from_buffered(std::io::Cursor::new(bytes))
                .map_err(|e| anyhow!("cannot decode the OpenEXR image: {e}"))?;
            let (w, texels) = image.layer_data.channel_data.pixels;
            Ok((w, texels.len() / w.max(1), texels))
        }
        Some("hdr") => {
            use image::ImageDecoder;
            let decoder = image::codecs::hdr::HdrDecoder::new(std::io::Cursor::new(bytes))
                .map_err(|e| anyhow!("not a readable Radiance .hdr file: {e}"))?;
            let (w, h) = decoder.dimensions();
            check(w as u64, h as u64)?;
            let mut bytes = vec![0u8; decoder.total_bytes() as usize];
            decoder
                .read_image(&mut bytes)
                .map_err(|e| anyhow!("cannot decode the Radiance .hdr image: {e}"))?;
            let floats: &[f32] = bytemuck::try_cast_slice(&bytes)
                .map_err(|e| anyhow!("unexpected .hdr pixel layout: {e}"))?;
            let texels = floats.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            Ok((w as usize, h as usize, texels))
        }
        _ => bail!("unknown environment format; use an equirectangular .exr or .hdr"),
    }
}

impl EnvironmentMap {
    /// Loads `opts.path`. Errors name the file and the problem; a decoder panic is an error.
    pub fn load(opts: &EnvironmentOptions) -> Result<EnvironmentMap> {
        let name = opts.path.display().to_string();
        let bytes = (|| -> Result<Vec<u8>> {
            let meta = std::fs::metadata(&opts.path).map_err(|e| anyhow!("cannot read: {e}"))?;
            if !meta.is_file() {
                bail!("not a file");
            }
            if meta.len() > MAX_ENVIRONMENT_FILE_BYTES {
                bail!("the file is {} bytes, over the cap of 1 GiB", meta.len());
            }
            std::fs::read(&opts.path).map_err(|e| anyhow!("cannot read: {e}"))
        })()
        .map_err(|e| anyhow!("{name}: {e:#}"))?;
        let extension = crate::image::io::extension(&opts.path);
        Self::from_bytes(
            name,
            &bytes,
            extension.as_deref(),
            opts.intensity,
            opts.rotation_deg,
        )
    }

    /// Decodes a map from the bytes of an `.exr` or `.hdr` file (`extension`, lower case):
    /// for a file, or for one dropped on the web page. Errors name `name` and the problem; a
    /// decoder panic is an error.
    pub fn from_bytes(
        name: String,
        bytes: &[u8],
        extension: Option<&str>,
        intensity: f32,
        rotation_deg: f32,
    ) -> Result<EnvironmentMap> {
        let result = (|| -> Result<EnvironmentMap> {
            if !(intensity.is_finite() && intensity >= 0.0) {
                bail!("--environment-intensity must be finite and non-negative");
            }
            if !rotation_deg.is_finite() {
                bail!("--environment-rotation must be finite");
            }
            if bytes.len() as u64 > MAX_ENVIRONMENT_FILE_BYTES {
                bail!("the file is {} bytes, over the cap of 1 GiB", bytes.len());
            }
            let decoded = std::panic::catch_unwind(|| decode(bytes, extension))
                .map_err(|_| anyhow!("the decoder failed on a malformed file"))??;
            let (width, height, texels) = decoded;
            if texels.len() != width * height {
                bail!(
                    "the decoder returned {} texels for {width}×{height}",
                    texels.len()
                );
            }
            Ok(EnvironmentMap::from_texels(
                name.clone(),
                width,
                height,
                texels,
                intensity,
                rotation_deg,
            ))
        })();
        result.map_err(|e| anyhow!("{name}: {e:#}"))
    }

    /// A map from texels in memory (row 0 at the top). Non-finite and negative texel values
    /// become 0, with one warning.
    pub fn from_texels(
        name: String,
        width: usize,
        height: usize,
        mut texels: Vec<[f32; 3]>,
        intensity: f32,
        rotation_deg: f32,
    ) -> EnvironmentMap {
        assert!(width > 0 && height > 0 && texels.len() == width * height);
        let mut clamped = 0usize;
        for t in &mut texels {
            for c in t.iter_mut() {
                if !(c.is_finite() && *c >= 0.0) {
                    *c = 0.0;
                    clamped += 1;
                }
            }
        }
        if clamped > 0 {
            log::warn!("{name}: {clamped} non-finite or negative texel values were set to 0");
        }
        let weights: Vec<f64> = texels
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let theta = std::f64::consts::PI * ((i / width) as f64 + 0.5) / height as f64;
                luminance(t) * theta.sin()
            })
            .collect();
        let distribution = Distribution2D::new(&weights, width, height);
        EnvironmentMap {
            name,
            width,
            height,
            texels,
            intensity,
            rotation_deg,
            distribution,
        }
    }

    /// (cos ρ, sin ρ) of the rotation.
    pub fn rotation(&self) -> (f32, f32) {
        let r = self.rotation_deg.to_radians();
        (r.cos(), r.sin())
    }

    /// The direction of map coordinates (u, v) in the world (rotation applied).
    pub fn direction(&self, u: f64, v: f64) -> DVec3 {
        let (phi, theta) = (2.0 * std::f64::consts::PI * u, std::f64::consts::PI * v);
        let d = DVec3::new(
            phi.sin() * theta.sin(),
            theta.cos(),
            -phi.cos() * theta.sin(),
        );
        let r = (self.rotation_deg as f64).to_radians();
        let (c, s) = (r.cos(), r.sin());
        DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// The map coordinates (u in [0, 1), v in [0, 1]) of a world direction.
    pub fn uv(&self, w: DVec3) -> (f64, f64) {
        let r = (self.rotation_deg as f64).to_radians();
        let (c, s) = (r.cos(), r.sin());
        let d = DVec3::new(c * w.x - s * w.z, w.y, s * w.x + c * w.z).normalize();
        let mut u = d.x.atan2(-d.z) / (2.0 * std::f64::consts::PI);
        if u < 0.0 {
            u += 1.0;
        }
        (
            u.min(1.0 - 1e-12),
            d.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI,
        )
    }

    /// The texel (col, row) a world direction falls in.
    pub fn texel_of(&self, w: DVec3) -> (usize, usize) {
        let (u, v) = self.uv(w);
        (
            ((u * self.width as f64) as usize).min(self.width - 1),
            ((v * self.height as f64) as usize).min(self.height - 1),
        )
    }

    /// Radiance arriving from world direction `w` (texel × intensity).
    pub fn radiance(&self, w: DVec3) -> Vec3 {
        let (col, row) = self.texel_of(w);
        Vec3::from_array(self.texels[row * self.width + col]) * self.intensity
    }

    /// The solid-angle pdf of sampling world direction `w`: p(u, v) / (2π² sin θ).
    pub fn pdf(&self, w: DVec3) -> f64 {
        let (col, row) = self.texel_of(w);
        let w = w.normalize();
        let sin_theta = (w.x * w.x + w.z * w.z).sqrt();
        if sin_theta < MIN_SIN_THETA as f64 {
            return 0.0;
        }
        self.distribution.texel_pdf(col, row) as f64
            / (2.0 * std::f64::consts::PI.powi(2) * sin_theta)
    }

    /// Samples a world direction from two uniforms: (direction, solid-angle pdf), None at the
    /// poles. As environment.wgsl env_sample.
    pub fn sample(&self, u: [f32; 2]) -> Option<(DVec3, f64)> {
        let (col, row, su, sv) = self.distribution.sample(u);
        let sin_theta = (std::f64::consts::PI * sv as f64).sin();
        if sin_theta < MIN_SIN_THETA as f64 {
            return None;
        }
        let pdf = self.distribution.texel_pdf(col, row) as f64
            / (2.0 * std::f64::consts::PI.powi(2) * sin_theta);
        Some((self.direction(su as f64, sv as f64), pdf))
    }

    /// The solid-angle-weighted mean radiance over the sphere (× intensity): with the
    /// constant background's convention, power = luminance(mean) · 4π² R².
    pub fn mean_radiance(&self) -> Vec3 {
        let mut sum = DVec3::ZERO;
        let h = self.height as f64;
        for (i, t) in self.texels.iter().enumerate() {
            let row = (i / self.width) as f64;
            let pi = std::f64::consts::PI;
            // Solid angle of a texel of this row.
            let omega = (2.0 * pi / self.width as f64)
                * ((pi * row / h).cos() - (pi * (row + 1.0) / h).cos());
            sum += Vec3::from_array(*t).as_dvec3() * omega;
        }
        (sum / (4.0 * std::f64::consts::PI)).as_vec3() * self.intensity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn patch_map(col: usize, row: usize, rotation: f32) -> EnvironmentMap {
        let (w, h) = (16, 8);
        let mut t = vec![[0.01f32; 3]; w * h];
        t[row * w + col] = [100.0, 50.0, 25.0];
        EnvironmentMap::from_texels("test".into(), w, h, t, 2.0, rotation)
    }

    #[test]
    fn orientation_follows_design_md() {
        let m = patch_map(4, 4, 0.0);
        let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-9;
        assert!(close(m.direction(0.25, 0.5), DVec3::X));
        assert!(close(m.direction(0.5, 0.5), DVec3::Z));
        assert!(close(m.direction(0.0, 0.5), DVec3::NEG_Z));
        assert!(close(m.direction(0.3, 0.0), DVec3::Y));
        // u = 0.25 at the equator is texel (4, 4) of a 16 × 8 map: +X.
        assert_eq!(m.texel_of(DVec3::new(1.0, -0.01, 0.01)), (4, 4));
        assert_eq!(
            m.radiance(DVec3::new(1.0, -0.01, 0.01)),
            Vec3::new(200.0, 100.0, 50.0)
        );
        // Turned 90° counter-clockwise seen from above, +X moves to −Z.
        let r = patch_map(4, 4, 90.0);
        assert!(close(r.direction(0.25, 0.5), DVec3::NEG_Z));
        assert_eq!(
            r.radiance(DVec3::new(0.01, -0.01, -1.0)),
            Vec3::new(200.0, 100.0, 50.0)
        );
        for (u, v) in [(0.1, 0.2), (0.7, 0.9), (0.99, 0.5)] {
            let (u2, v2) = r.uv(r.direction(u, v));
            assert!((u - u2).abs() < 1e-9 && (v - v2).abs() < 1e-9);
        }
    }

    #[test]
    fn the_pdf_integrates_to_one_and_sampling_finds_the_bright_patch() {
        let m = patch_map(3, 2, 30.0);
        // Midpoint rule over (u, v): ∫ pdf dω = ∫∫ pdf · 2π² sin θ du dv.
        let n = 400;
        let mut total = 0.0;
        for i in 0..n {
            for j in 0..n {
                let (u, v) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                let d = m.direction(u, v);
                total += m.pdf(d)
                    * 2.0
                    * std::f64::consts::PI.powi(2)
                    * (std::f64::consts::PI * v).sin()
                    / (n * n) as f64;
            }
        }
        assert!((total - 1.0).abs() < 1e-3, "∫ pdf = {total}");
        let mut in_patch = 0;
        for i in 0..1000 {
            let u = [
                (i as f32 + 0.5) / 1000.0,
                ((i * 619) % 1000) as f32 / 1000.0,
            ];
            let (d, pdf) = m.sample(u).unwrap();
            assert!(
                (m.pdf(d) / pdf - 1.0).abs() < 1e-3,
                "pdf {pdf} vs {}",
                m.pdf(d)
            );
            in_patch += (m.texel_of(d) == (3, 2)) as usize;
        }
        assert!(
            in_patch > 900,
            "{in_patch} of 1000 samples in the bright texel"
        );
        let mean = m.mean_radiance();
        assert!(mean.x > 0.02 && mean.x.is_finite());
    }

    #[test]
    fn bad_texels_are_zeroed() {
        let t = vec![[f32::NAN, -1.0, f32::INFINITY], [1.0, 1.0, 1.0]];
        let m = EnvironmentMap::from_texels("bad".into(), 2, 1, t, 1.0, 0.0);
        assert_eq!(m.texels[0], [0.0; 3]);
        assert_eq!(m.distribution.texel_pdf(0, 0), 0.0);
    }
}
