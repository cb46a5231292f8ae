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
/// `per_path_bytes`·count ≤ `limit`; pixel waves are multiples of 64. Only BPT stores its
/// eye subpaths (`eye_vertices`): PT evaluates them as it traces them, so without
/// `stores_eye_vertices` the pixels need no vertex buffer and only the light subpaths bound
/// the waves.
pub fn plan_waves(
    pixels: u64,
    lights: u64,
    per_path_bytes: u64,
    limit: u64,
    stores_eye_vertices: bool,
) -> Option<Vec<Wave>> {
    let max_paths = limit / per_path_bytes;
    let max_pixels = if stores_eye_vertices {
        max_paths / 64 * 64
    } else {
        pixels.next_multiple_of(64)
    };
    if max_pixels == 0 || (lights > 0 && max_paths == 0) {
        return None;
    }
    let n = pixels
        .div_ceil(max_pixels)
        .max(lights.div_ceil(max_paths.max(1)))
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

/// The fewest pixels a chunk of `wave` may hold so that it traces at least one light
/// subpath (its pixels connect only to its own light subpaths): ⌈pixels/lights⌉, in whole
/// groups of 64.
pub fn min_chunk_pixels(wave: Wave) -> u32 {
    if wave.lights == 0 {
        return 64;
    }
    wave.pixels.div_ceil(wave.lights).next_multiple_of(64)
}

/// The chunk of `wave` that starts `done` pixels in and holds about `max_pixels` pixels
/// (whole groups of 64, at least `min_pixels`), with the wave's light subpaths in
/// proportion. A remainder smaller than `min_pixels` joins the chunk before it, so every
/// chunk of a wave with light subpaths has at least one.
pub fn chunk_of_wave(wave: Wave, done: u32, max_pixels: u32, min_pixels: u32) -> Wave {
    let left = wave.pixels - done;
    let mut n = (max_pixels / 64 * 64).max(min_pixels).min(left);
    if left - n < min_pixels {
        n = left;
    }
    let share = |p: u32| (wave.lights as u64 * p as u64 / wave.pixels.max(1) as u64) as u32;
    let (l0, l1) = (share(done), share(done + n));
    Wave {
        pixel_offset: wave.pixel_offset + done,
        pixels: n,
        light_offset: wave.light_offset + l0,
        lights: l1 - l0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_the_wave_and_each_traces_a_light_subpath() {
        for (pixels, lights, max) in [
            (512 * 512, 512 * 512, 3000),
            (512 * 512, 1000, 64),
            (65536, 7, 100),
            (4096, 1, 64),
            (1000, 0, 64),
            (100, 100, u32::MAX),
        ] {
            let wave = Wave {
                pixel_offset: 128,
                pixels,
                light_offset: 5,
                lights,
            };
            let min = min_chunk_pixels(wave);
            let (mut done, mut light) = (0, wave.light_offset);
            let mut chunks = 0;
            while done < pixels {
                let c = chunk_of_wave(wave, done, max, min);
                assert_eq!(c.pixel_offset, wave.pixel_offset + done);
                assert_eq!(c.light_offset, light, "light subpaths must be contiguous");
                assert!(c.pixels > 0);
                assert!(
                    lights == 0 || c.lights >= 1,
                    "{c:?} of {wave:?} has no light subpath"
                );
                done += c.pixels;
                light += c.lights;
                chunks += 1;
            }
            assert_eq!((done, light), (pixels, wave.light_offset + lights));
            let expected = pixels.div_ceil((max / 64 * 64).max(min));
            assert!(
                chunks <= expected,
                "{chunks} chunks for {pixels} pixels of {max}"
            );
        }
    }

    #[test]
    fn one_light_subpath_per_pixel_keeps_the_pixel_to_light_pairing() {
        let wave = Wave {
            pixel_offset: 0,
            pixels: 4096,
            light_offset: 0,
            lights: 4096,
        };
        let c = chunk_of_wave(wave, 640, 1000, min_chunk_pixels(wave));
        assert_eq!((c.pixel_offset, c.light_offset), (640, 640));
        assert_eq!((c.pixels, c.lights), (960, 960));
    }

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
        let w = plan_waves(256 * 256, 256 * 256, 8 * 64, 128 << 20, true).unwrap();
        assert_eq!(w.len(), 1);
        check_cover(&w, 256 * 256, 256 * 256);
    }

    /// PT at 4K stores no subpath, so it needs no waves, however deep its paths; BPT does.
    #[test]
    fn pixels_without_stored_eye_vertices_need_no_waves() {
        let pixels = 3840 * 2160;
        for per_path in [8 * 64, 100 * 64, 1 << 30] {
            let w = plan_waves(pixels, 0, per_path, 128 << 20, false).unwrap();
            assert_eq!(w.len(), 1);
            check_cover(&w, pixels, 0);
        }
        assert!(
            plan_waves(pixels, pixels, 8 * 64, 128 << 20, true)
                .unwrap()
                .len()
                > 1
        );
        // LT's light subpaths still split the image, in proportion.
        let lt = plan_waves(pixels, pixels, 8 * 64, 128 << 20, false).unwrap();
        assert!(lt.len() > 1);
        check_cover(&lt, pixels, pixels);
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
            let w = plan_waves(pixels, lights, per_path, limit, true).unwrap();
            check_cover(&w, pixels, lights);
            for wave in &w {
                assert!(wave.pixels as u64 * per_path <= limit);
                assert!(wave.lights as u64 * per_path <= limit);
            }
        }
    }

    #[test]
    fn no_plan_when_one_path_does_not_fit() {
        assert!(plan_waves(64, 64, 1 << 20, 1 << 10, true).is_none());
        assert!(plan_waves(64, 64, 1 << 20, 1 << 10, false).is_none());
        assert!(plan_waves(64, 0, 1 << 20, 1 << 10, false).is_some());
    }
}
