//! How many pixels the page submits per frame. A browser gives no way to wait for the GPU
//! and, without timestamp queries, no GPU time: what the page sees is when a chunk came back
//! (`Queue::on_submitted_work_done`, observed at the next frame). The chunk grows while it
//! comes back within the target and shrinks in proportion when it does not, so one chunk
//! holds the GPU for about the target. A chunk costs a latency besides its pixels (the
//! passes' dispatches, the next frame): where even the fastest chunk takes longer than the
//! target, the target becomes twice that latency, so that pixels, not latency, fill it.
//!
//! The native viewer's `viewer::budget` instead sets the next chunk from the last one's
//! pixels per second. In a page that rate includes the wait for the next frame, however
//! little the GPU did, so on a software rasteriser whose frames are slow the chunks shrank to
//! one workgroup, which runs on one thread: SwiftShader rendered 250 samples/s so, against
//! 3 200 with whole 4096-pixel iterations (64², PT, Chromium on Xvfb).

use std::time::Duration;

/// Chunks grow by at most this factor per chunk.
const GROWTH: f64 = 1.5;
/// Below this a chunk is all overhead.
pub const MIN_PIXELS: u32 = 64;

#[derive(Clone, Debug)]
pub struct ChunkPacing {
    target: Duration,
    pixels: f64,
    max_pixels: u32,
    /// The fastest chunk yet, in seconds: the latency.
    fastest: f64,
}

impl ChunkPacing {
    /// Starts at `first` pixels; aims for chunks that come back within `target`; never
    /// exceeds `max_pixels` (an iteration).
    pub fn new(target: Duration, first: u32, max_pixels: u32) -> ChunkPacing {
        let max_pixels = max_pixels.max(MIN_PIXELS);
        ChunkPacing {
            target,
            pixels: first.clamp(MIN_PIXELS, max_pixels) as f64,
            max_pixels,
            fastest: f64::INFINITY,
        }
    }

    /// Pixels for the next chunk.
    pub fn next(&self) -> u32 {
        self.pixels as u32
    }

    /// Records that the last chunk came back `elapsed` after it was submitted.
    pub fn record(&mut self, elapsed: Duration) {
        let e = elapsed.as_secs_f64().max(1e-6);
        self.fastest = self.fastest.min(e);
        let t = self.target.as_secs_f64().max(2.0 * self.fastest);
        let p = if e <= t {
            self.pixels * GROWTH
        } else {
            self.pixels * t / e
        };
        self.pixels = p.clamp(MIN_PIXELS as f64, self.max_pixels as f64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_grow_while_they_come_back_in_time_and_shrink_when_late() {
        let ms = Duration::from_millis;
        let mut p = ChunkPacing::new(ms(200), 1000, 100_000);
        p.record(ms(50));
        assert_eq!(p.next(), 1500);
        p.record(ms(200));
        assert_eq!(p.next(), 2250);
        p.record(ms(600));
        assert_eq!(p.next(), 750);
        for _ in 0..100 {
            p.record(ms(10));
        }
        assert_eq!(p.next(), 100_000, "never more than an iteration");
        for _ in 0..100 {
            p.record(ms(5000));
        }
        assert_eq!(p.next(), MIN_PIXELS);
        assert_eq!(ChunkPacing::new(ms(1), 1, 10).next(), MIN_PIXELS);
    }

    #[test]
    fn a_latency_over_the_target_raises_the_target() {
        let ms = Duration::from_millis;
        let mut p = ChunkPacing::new(ms(200), 64, 100_000);
        // Every chunk costs 250 ms plus 1 ms per 10 pixels.
        for _ in 0..50 {
            let e = 250 + p.next() as u64 / 10;
            p.record(ms(e));
        }
        let settled = p.next();
        assert!(
            (2000..=7500).contains(&settled),
            "chunks of {settled} pixels against a 250 ms latency"
        );
    }
}
