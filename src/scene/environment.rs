//! Equirectangular environment maps (DESIGN.md, "Real assets"): loading `.exr` and `.hdr`
//! files with size caps checked before decoding, the direction ↔ (u, v) convention with the
//! rotation about +Y, the radiance lookup (the texel a direction falls in) and the two
//! importance-sampling distributions. `shaders/environment.wgsl` is the GPU side and
//! evaluates the same f32 CDFs the same way.
//!
//! Convention: texel (col, row) of a W × H map covers u ∈ [col/W, (col+1)/W],
//! v ∈ [row/H, (row+1)/H]; φ = 2πu, θ = πv, d = (sin φ sin θ, cos θ, −cos φ sin θ). The map is
//! then turned about +Y by the rotation, counter-clockwise seen from above (a right-handed
//! rotation about +Y: +X goes to −Z at 90°).
//!
//! The two distributions, both piecewise constant over (u, v) with a texel's weight times
//! sin θ at its row's centre (the Jacobian of the equirectangular map):
//! - `distribution` (plain): weight luminance(L). It is the pdf of *emitting*: light
//!   subpaths (LT, BPT) start from it (lights.wgsl sample_emission), and every emission pdf
//!   of the background (pick × p_plain(ω) × the disk's area pdf) is evaluated with it.
//! - `compensated` (Karlík et al. 2019, "MIS compensation", as pbrt-v4's
//!   ImageInfiniteLight::compensatedDistribution): weight max(0, luminance(L) − L̄), with
//!   L̄ the solid-angle mean of the luminance over the sphere. Next-event estimation, the one
//!   technique that is combined by MIS with BSDF sampling, samples it, so it spends no
//!   samples on the dim texels that BSDF sampling already handles well; every pdf that means
//!   "next-event estimation chooses this direction" is the compensated one (lights.wgsl
//!   sample_light, background_light_pdf, and the direct pdf with which sample_emission starts
//!   the recursive MIS). Its pdf is 0 on the texels at or below the mean, where BSDF
//!   sampling (or, in BPT, the light subpaths) carries the whole estimate. When no texel is
//!   above the mean (a constant map), `compensated` is None and the plain distribution is
//!   used for both.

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
    /// The plain distribution, by luminance × sin θ: what light subpaths emit with.
    pub distribution: Distribution2D,
    /// The compensated distribution, by max(0, luminance − mean) × sin θ: what next-event
    /// estimation samples. None when no texel is above the mean (then it is `distribution`).
    pub compensated: Option<Distribution2D>,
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

/// A luminance within this share of the mean above it counts as not above it: the f64
/// rounding of a constant map's mean must not leave a few texels a spurious compensated
/// weight (and with it, all of next-event estimation's samples).
const COMPENSATION_TOLERANCE: f64 = 1e-6;

/// The solid-angle mean over the sphere of per-texel values `lum` (row-major, `width` ×
/// `height`): Σ lum · Ω(row) / Σ Ω(row), with a row's exact texel solid angle.
fn solid_angle_mean(lum: &[f64], width: usize, height: usize) -> f64 {
    let pi = std::f64::consts::PI;
    let h = height as f64;
    let (mut sum, mut total) = (0.0, 0.0);
    for (r, row) in lum.chunks(width).enumerate() {
        let omega = (pi * r as f64 / h).cos() - (pi * (r as f64 + 1.0) / h).cos();
        sum += row.iter().sum::<f64>() * omega;
        total += omega * width as f64;
    }
    if total > 0.0 { sum / total } else { 0.0 }
}

/// The compensated weights max(0, lum − mean) × sin θ, or None when none is positive.
fn compensated_weights(
    lum: &[f64],
    sin_theta: &[f64],
    width: usize,
    mean: f64,
) -> Option<Vec<f64>> {
    let threshold = mean * (1.0 + COMPENSATION_TOLERANCE);
    let weights: Vec<f64> = lum
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            if l > threshold {
                (l - mean) * sin_theta[i / width]
            } else {
                0.0
            }
        })
        .collect();
    weights.iter().any(|&w| w > 0.0).then_some(weights)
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
        let sin_theta: Vec<f64> = (0..height)
            .map(|row| (std::f64::consts::PI * (row as f64 + 0.5) / height as f64).sin())
            .collect();
        let lum: Vec<f64> = texels.iter().map(|&t| luminance(t)).collect();
        let weights: Vec<f64> = lum
            .iter()
            .enumerate()
            .map(|(i, &l)| l * sin_theta[i / width])
            .collect();
        let distribution = Distribution2D::new(&weights, width, height);
        let mean = solid_angle_mean(&lum, width, height);
        let compensated = compensated_weights(&lum, &sin_theta, width, mean)
            .map(|w| Distribution2D::new(&w, width, height));
        EnvironmentMap {
            name,
            width,
            height,
            texels,
            intensity,
            rotation_deg,
            distribution,
            compensated,
        }
    }

    /// The distribution next-event estimation samples: the compensated one, or the plain one
    /// where the map has none (a constant map).
    pub fn nee_distribution(&self) -> &Distribution2D {
        self.compensated.as_ref().unwrap_or(&self.distribution)
    }

    /// The solid-angle mean of the texels' luminance (without the intensity): what the
    /// compensated distribution subtracts.
    pub fn mean_luminance(&self) -> f64 {
        let lum: Vec<f64> = self.texels.iter().map(|&t| luminance(t)).collect();
        solid_angle_mean(&lum, self.width, self.height)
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

    /// The solid-angle pdf with which `d` samples world direction `w`: p(u, v) / (2π² sin θ).
    fn pdf_in(&self, d: &Distribution2D, w: DVec3) -> f64 {
        let (col, row) = self.texel_of(w);
        let w = w.normalize();
        let sin_theta = (w.x * w.x + w.z * w.z).sqrt();
        if sin_theta < MIN_SIN_THETA as f64 {
            return 0.0;
        }
        d.texel_pdf(col, row) as f64 / (2.0 * std::f64::consts::PI.powi(2) * sin_theta)
    }

    /// Samples a world direction from `d` with two uniforms: (direction, solid-angle pdf),
    /// None at the poles.
    fn sample_in(&self, d: &Distribution2D, u: [f32; 2]) -> Option<(DVec3, f64)> {
        let (col, row, su, sv) = d.sample(u);
        let sin_theta = (std::f64::consts::PI * sv as f64).sin();
        if sin_theta < MIN_SIN_THETA as f64 {
            return None;
        }
        let pdf = d.texel_pdf(col, row) as f64 / (2.0 * std::f64::consts::PI.powi(2) * sin_theta);
        Some((self.direction(su as f64, sv as f64), pdf))
    }

    /// The solid-angle pdf of sampling world direction `w` from the plain distribution (the
    /// emission's): p(u, v) / (2π² sin θ). As environment.wgsl env_pdf_w.
    pub fn pdf(&self, w: DVec3) -> f64 {
        self.pdf_in(&self.distribution, w)
    }

    /// Samples a world direction from the plain distribution with two uniforms: (direction,
    /// solid-angle pdf), None at the poles. As environment.wgsl env_sample.
    pub fn sample(&self, u: [f32; 2]) -> Option<(DVec3, f64)> {
        self.sample_in(&self.distribution, u)
    }

    /// The solid-angle pdf with which next-event estimation samples world direction `w` (the
    /// compensated distribution; the plain one for a constant map). As environment.wgsl
    /// env_compensated_pdf_w.
    pub fn compensated_pdf(&self, w: DVec3) -> f64 {
        self.pdf_in(self.nee_distribution(), w)
    }

    /// Samples a world direction as next-event estimation does (the compensated
    /// distribution): (direction, solid-angle pdf), None at the poles. As environment.wgsl
    /// env_sample_compensated.
    pub fn sample_compensated(&self, u: [f32; 2]) -> Option<(DVec3, f64)> {
        self.sample_in(self.nee_distribution(), u)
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

    /// A dim sky with a gradient, a bright band and a sun: about half the texels lie below the
    /// mean luminance, and none within 1% of it.
    fn varied_map(rotation: f32) -> EnvironmentMap {
        let (w, h) = (24, 12);
        let mut t: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let (col, row) = (i % w, i / w);
                let l = if row == 3 || row == 4 {
                    6.0
                } else {
                    0.2 + 0.02 * col as f32
                };
                [l, 0.9 * l, 0.6 * l]
            })
            .collect();
        t[2 * w + 7] = [400.0, 300.0, 200.0];
        EnvironmentMap::from_texels("varied".into(), w, h, t, 1.5, rotation)
    }

    /// ∫ pdf dω by the midpoint rule over (u, v): ∫∫ pdf · 2π² sin θ du dv (a map of 24 × 12
    /// texels, or any whose sides divide 480).
    fn sphere_integral(m: &EnvironmentMap, pdf: impl Fn(DVec3) -> f64) -> f64 {
        // A whole number of cells per texel, so that a dominant texel is counted exactly.
        let n = 480;
        let mut total = 0.0;
        for i in 0..n {
            for j in 0..n {
                let (u, v) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                total += pdf(m.direction(u, v))
                    * 2.0
                    * std::f64::consts::PI.powi(2)
                    * (std::f64::consts::PI * v).sin()
                    / (n * n) as f64;
            }
        }
        total
    }

    /// splitmix64 uniforms in [0, 1).
    struct Uniforms(u64);

    impl Uniforms {
        fn next(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// Pearson's chi-square p-value with the cells of expected count < 5 pooled, as
    /// tests/gpu/chi2.rs chi2_p_value; a cell of expected count 0 must have no sample at all.
    fn chi2_p_value(observed: &[f64], expected: &[f64]) -> f64 {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        let (mut stat, mut dof) = (0.0, 0usize);
        let (mut pooled_o, mut pooled_e) = (0.0, 0.0);
        for (&o, &e) in observed.iter().zip(expected) {
            if e == 0.0 {
                assert_eq!(o, 0.0, "{o} samples where the pdf is 0");
            } else if e < 5.0 {
                pooled_o += o;
                pooled_e += e;
            } else {
                stat += (o - e) * (o - e) / e;
                dof += 1;
            }
        }
        if pooled_e > 0.0 {
            stat += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
            dof += 1;
        }
        assert!(dof >= 2, "too few cells for a chi-square test");
        1.0 - ChiSquared::new((dof - 1) as f64).unwrap().cdf(stat)
    }

    #[test]
    fn the_compensated_pdf_integrates_to_one_and_is_zero_at_or_below_the_mean() {
        let m = varied_map(30.0);
        let c = m
            .compensated
            .as_ref()
            .expect("a varied map has a compensated distribution");
        let total = sphere_integral(&m, |d| m.compensated_pdf(d));
        assert!((total - 1.0).abs() < 1e-3, "∫ compensated pdf dω = {total}");
        let (w, h) = (m.width, m.height);
        let unit_square: f64 = (0..w * h)
            .map(|i| c.texel_pdf(i % w, i / w) as f64)
            .sum::<f64>()
            / (w * h) as f64;
        assert!(
            (unit_square - 1.0).abs() < 1e-5,
            "∫∫ p(u, v) du dv = {unit_square}"
        );
        // The mean subtracted is the solid-angle mean of the luminance, mean_radiance's.
        let mean = m.mean_luminance();
        let r = m.mean_radiance() / m.intensity;
        let from_radiance = luminance([r.x, r.y, r.z]);
        assert!(
            (mean / from_radiance - 1.0).abs() < 1e-5,
            "{mean} vs {from_radiance}"
        );
        let mut below = 0;
        for row in 0..h {
            for col in 0..w {
                let l = luminance(m.texels[row * w + col]);
                let p = c.texel_pdf(col, row);
                if l <= mean {
                    assert_eq!(p, 0.0, "texel ({col}, {row}) at {l} ≤ mean {mean}");
                    below += 1;
                } else {
                    assert!(p > 0.0, "texel ({col}, {row}) at {l} > mean {mean}");
                    // Proportional to (L − mean) sin θ against the plain pdf's L sin θ.
                    let ratio = p as f64 / m.distribution.texel_pdf(col, row) as f64;
                    let scale = c.texel_pdf(7, 2) as f64 / m.distribution.texel_pdf(7, 2) as f64
                        * luminance(m.texels[2 * w + 7])
                        / (luminance(m.texels[2 * w + 7]) - mean);
                    let want = scale * (l - mean) / l;
                    assert!((ratio / want - 1.0).abs() < 1e-4, "{ratio} vs {want}");
                }
            }
        }
        assert!(below > w * h / 3, "only {below} texels below the mean");
        // Sampled directions carry the compensated pdf, and never a dim texel.
        let mut rng = Uniforms(17);
        for _ in 0..2000 {
            let (d, pdf) = m.sample_compensated([rng.next(), rng.next()]).unwrap();
            assert!(pdf > 0.0);
            assert!((m.compensated_pdf(d) / pdf - 1.0).abs() < 1e-3);
            let (col, row) = m.texel_of(d);
            assert!(luminance(m.texels[row * w + col]) > mean);
        }
        // The plain distribution is unchanged and still covers every texel.
        assert!((sphere_integral(&m, |d| m.pdf(d)) - 1.0).abs() < 1e-3);
        assert!((0..w * h).all(|i| m.distribution.texel_pdf(i % w, i / w) > 0.0));
    }

    #[test]
    fn a_constant_map_falls_back_to_the_plain_distribution() {
        for (w, h, rgb) in [(16, 8, [0.7, 0.5, 0.2]), (37, 19, [3.1, 3.1, 3.1])] {
            let m = EnvironmentMap::from_texels("flat".into(), w, h, vec![rgb; w * h], 1.0, 10.0);
            assert!(
                m.compensated.is_none(),
                "{w}×{h}: no texel is above the mean"
            );
            assert_eq!(m.nee_distribution(), &m.distribution);
            let mut rng = Uniforms(5);
            for _ in 0..200 {
                let u = [rng.next(), rng.next()];
                assert_eq!(m.sample_compensated(u), m.sample(u));
                let (d, _) = m.sample(u).unwrap();
                assert_eq!(m.compensated_pdf(d), m.pdf(d));
            }
        }
        let black = EnvironmentMap::from_texels("black".into(), 4, 2, vec![[0.0; 3]; 8], 1.0, 0.0);
        assert!(black.compensated.is_none());
    }

    /// The compensated sampler's directions follow its pdf: a chi-square test over
    /// half-texel cells of (u, v), the map turned so that the rotation is in the loop.
    #[test]
    fn the_compensated_sampler_follows_its_pdf() {
        let m = varied_map(75.0);
        let c = m.nee_distribution();
        let (w, h) = (m.width, m.height);
        let (cells_u, cells_v) = (2 * w, 2 * h);
        let n = 200_000;
        let mut observed = vec![0.0; cells_u * cells_v];
        let mut rng = Uniforms(0xc0ffee);
        for _ in 0..n {
            let (d, _) = m.sample_compensated([rng.next(), rng.next()]).unwrap();
            let (u, v) = m.uv(d);
            let (cu, cv) = (
                ((u * cells_u as f64) as usize).min(cells_u - 1),
                ((v * cells_v as f64) as usize).min(cells_v - 1),
            );
            observed[cv * cells_u + cu] += 1.0;
        }
        let expected: Vec<f64> = (0..cells_u * cells_v)
            .map(|i| {
                let (col, row) = ((i % cells_u) / 2, (i / cells_u) / 2);
                n as f64 * c.texel_pdf(col, row) as f64 / (cells_u * cells_v) as f64
            })
            .collect();
        let p = chi2_p_value(&observed, &expected);
        assert!(
            p > 1e-3,
            "the compensated samples do not follow its pdf (p = {p:.2e})"
        );
    }

    #[test]
    fn bad_texels_are_zeroed() {
        let t = vec![[f32::NAN, -1.0, f32::INFINITY], [1.0, 1.0, 1.0]];
        let m = EnvironmentMap::from_texels("bad".into(), 2, 1, t, 1.0, 0.0);
        assert_eq!(m.texels[0], [0.0; 3]);
        assert_eq!(m.distribution.texel_pdf(0, 0), 0.0);
    }
}
