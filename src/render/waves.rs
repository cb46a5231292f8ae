//! Waves: when the vertex buffers of a whole iteration would exceed the adapter's storage
//! binding limit, the pixels (and the light subpaths, in proportion) are split into waves
//! that each fit, and run the per-wave passes one after another.

/// A slice of one iteration: a range of pixels and the light subpaths traced with them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wave {
    pub pixel_offset: u32,
    pub pixels: u32,
    pub light_offset: u32,
    pub lights: u32,
}

/// Splits `pixels` pixels and `lights` light subpaths into waves whose vertex buffers fit
/// `per_path_bytes`·count ≤ `limit`; pixel waves are multiples of 64.
pub fn plan_waves(pixels: u64, lights: u64, per_path_bytes: u64, limit: u64) -> Option<Vec<Wave>> {
    let max_paths = limit / per_path_bytes;
    let max_pixels = max_paths / 64 * 64;
    if max_pixels == 0 {
        return None;
    }
    let n = pixels
        .div_ceil(max_pixels)
        .max(lights.div_ceil(max_paths))
        .max(1);
    let wave_pixels = pixels.div_ceil(n).next_multiple_of(64).min(max_pixels);
    let waves: Vec<Wave> = (0..pixels)
        .step_by(wave_pixels as usize)
        .map(|start| {
            let end = (start + wave_pixels).min(pixels);
            let (l0, l1) = (lights * start / pixels, lights * end / pixels);
            Wave {
                pixel_offset: start as u32,
                pixels: (end - start) as u32,
                light_offset: l0 as u32,
                lights: (l1 - l0) as u32,
            }
        })
        .collect();
    waves
        .iter()
        .all(|w| w.lights as u64 <= max_paths)
        .then_some(waves)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_cover(waves: &[Wave], pixels: u64, lights: u64) {
        let (mut p, mut l) = (0u64, 0u64);
        for w in waves {
            assert_eq!(w.pixel_offset as u64, p, "pixel waves must be contiguous");
            assert_eq!(w.light_offset as u64, l, "light waves must be contiguous");
            p += w.pixels as u64;
            l += w.lights as u64;
        }
        assert_eq!((p, l), (pixels, lights));
    }

    #[test]
    fn one_wave_when_everything_fits() {
        let w = plan_waves(256 * 256, 256 * 256, 8 * 64, 128 << 20).unwrap();
        assert_eq!(w.len(), 1);
        check_cover(&w, 256 * 256, 256 * 256);
    }

    #[test]
    fn waves_fit_the_limit_and_cover_every_pixel_and_light_path() {
        let limit = 128u64 << 20;
        let per_path = 8 * 64;
        for (pixels, lights) in [
            (1024 * 1024, 1024 * 1024),
            (512 * 512, 4 << 20),
            (1000 * 999, 0),
            (4096, 7),
        ] {
            let w = plan_waves(pixels, lights, per_path, limit).unwrap();
            check_cover(&w, pixels, lights);
            for wave in &w {
                assert!(wave.pixels as u64 * per_path <= limit);
                assert!(wave.lights as u64 * per_path <= limit);
            }
        }
    }

    #[test]
    fn no_plan_when_one_path_does_not_fit() {
        assert!(plan_waves(64, 64, 1 << 20, 1 << 10).is_none());
    }
}
