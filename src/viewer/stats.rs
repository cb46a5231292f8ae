//! Frame-time statistics: how long frames take while the viewer renders, the number the
//! responsiveness goal (< 100 ms) is about.

use std::time::Instant;

#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    last: Option<Instant>,
    /// Intervals between frames that rendered, in milliseconds.
    rendering_ms: Vec<f32>,
    rendering_now: bool,
    frames: u64,
}

impl FrameStats {
    /// Called at the start of every frame.
    pub fn frame_started(&mut self) {
        let now = Instant::now();
        if let (Some(last), true) = (self.last, self.rendering_now) {
            self.rendering_ms.push((now - last).as_secs_f32() * 1e3);
        }
        self.last = Some(now);
        self.rendering_now = false;
        self.frames += 1;
    }

    /// The current frame rendered a chunk: its interval to the next frame counts.
    pub fn rendered(&mut self) {
        self.rendering_now = true;
    }

    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Mean, 95th percentile and maximum frame time while rendering, in ms, after the first
    /// few frames (startup and the first display upload).
    pub fn rendering_ms(&self) -> Option<(f32, f32, f32)> {
        let v: Vec<f32> = self.rendering_ms.iter().skip(3).copied().collect();
        if v.is_empty() {
            return None;
        }
        let mut sorted = v.clone();
        sorted.sort_by(f32::total_cmp);
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        let p95 = sorted[((sorted.len() - 1) as f32 * 0.95).round() as usize];
        Some((mean, p95, *sorted.last().expect("not empty")))
    }

    /// The most recent frame time while rendering.
    pub fn last_ms(&self) -> Option<f32> {
        self.rendering_ms.last().copied()
    }

    pub fn summary(&self) -> String {
        match self.rendering_ms() {
            Some((mean, p95, max)) => format!(
                "{} frames, frame time while rendering: mean {mean:.1} ms, p95 {p95:.1} ms, max {max:.1} ms",
                self.frames
            ),
            None => format!("{} frames", self.frames),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_frames_that_rendered_count() {
        let mut s = FrameStats::default();
        for i in 0..10 {
            s.frame_started();
            if i % 2 == 0 {
                s.rendered();
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        s.frame_started();
        assert_eq!(s.frames(), 11);
        let (mean, p95, max) = s.rendering_ms().expect("some frames rendered");
        assert!(mean >= 1.5 && p95 >= mean * 0.5 && max >= p95);
        assert_eq!(s.rendering_ms.len(), 5);
    }
}
