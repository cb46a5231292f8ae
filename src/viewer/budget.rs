//! How many pixels of an iteration one GPU submission may take, so that a frame stays within
//! its budget: the cost per pixel is measured on every chunk (wall time of the submission,
//! which is what the UI waits for) and the next chunk is sized to the budget from it.
//! The estimate falls at once when a chunk is slower than expected and rises gradually, so a
//! slow scene or a slow path length never holds the UI for more than one chunk.

use std::time::Duration;

#[derive(Clone, Debug)]
pub struct ChunkBudget {
    /// GPU time a frame may spend on rendering.
    pub target: Duration,
    /// Measured pixels per second; None until the first chunk.
    rate: Option<f64>,
    /// The first chunk, before anything is measured.
    initial_pixels: u32,
}

/// The rate rises by at most this factor per chunk.
const MAX_RISE: f64 = 1.5;

impl ChunkBudget {
    pub fn new(target: Duration) -> ChunkBudget {
        ChunkBudget {
            target,
            rate: None,
            // 4096 pixels is a few ms of BPT on any GPU and ~40 ms on lavapipe.
            initial_pixels: 4096,
        }
    }

    /// Pixels for the next chunk, given that `spent` of this frame's budget is gone; 0 when
    /// the frame has no room for another chunk.
    pub fn next_chunk(&self, spent: Duration) -> u32 {
        let left = self.target.saturating_sub(spent).as_secs_f64();
        match self.rate {
            None if spent.is_zero() => self.initial_pixels,
            None => 0,
            Some(rate) => {
                let pixels = rate * left;
                // Below 64 pixels a chunk is all overhead: leave it to the next frame.
                if pixels < 64.0 {
                    0
                } else {
                    pixels.min(u32::MAX as f64) as u32
                }
            }
        }
    }

    /// Records that `pixels` took `elapsed`.
    pub fn record(&mut self, pixels: u32, elapsed: Duration) {
        let seconds = elapsed.as_secs_f64().max(1e-6);
        let measured = pixels as f64 / seconds;
        self.rate = Some(match self.rate {
            None => measured,
            Some(old) if measured < old => measured,
            Some(old) => measured.min(old * MAX_RISE),
        });
    }

    /// Measured pixels per second, once a chunk has run.
    pub fn pixels_per_second(&self) -> Option<f64> {
        self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A GPU whose chunk costs `overhead + pixels / rate`.
    fn simulate(budget: &mut ChunkBudget, rate: f64, overhead: f64, frames: usize) -> Vec<f64> {
        let mut frame_times = Vec::new();
        for _ in 0..frames {
            let mut spent = Duration::ZERO;
            loop {
                let n = budget.next_chunk(spent);
                if n == 0 {
                    break;
                }
                let t = Duration::from_secs_f64(overhead + n as f64 / rate);
                budget.record(n, t);
                spent += t;
            }
            frame_times.push(spent.as_secs_f64());
        }
        frame_times
    }

    #[test]
    fn frames_settle_within_the_budget() {
        let target = Duration::from_millis(40);
        for rate in [5e4, 1e6, 1e9] {
            let mut b = ChunkBudget::new(target);
            let times = simulate(&mut b, rate, 2e-3, 30);
            for t in &times[3..] {
                assert!(*t <= 0.040 * 1.1 + 2e-3, "frame of {t} s at {rate} px/s");
            }
            // The budget is used, not wasted: the last frames spend most of it.
            assert!(times[29] > 0.5 * 0.040, "{times:?}");
        }
    }

    #[test]
    fn a_sudden_slowdown_costs_one_chunk_at_most() {
        let target = Duration::from_millis(40);
        let mut b = ChunkBudget::new(target);
        simulate(&mut b, 1e6, 0.0, 10);
        // The GPU becomes 10× slower (a harder scene): the next chunk is sized for the old
        // speed, the one after it for the new.
        let n = b.next_chunk(Duration::ZERO);
        b.record(n, Duration::from_secs_f64(n as f64 / 1e5));
        let n2 = b.next_chunk(Duration::ZERO);
        assert!(
            n2 as f64 / 1e5 <= 0.0401,
            "second chunk takes {} s",
            n2 as f64 / 1e5
        );
    }

    #[test]
    fn nothing_more_once_the_frame_is_spent() {
        let mut b = ChunkBudget::new(Duration::from_millis(40));
        b.record(1000, Duration::from_millis(10));
        assert_eq!(b.next_chunk(Duration::from_millis(40)), 0);
        assert_eq!(b.next_chunk(Duration::from_micros(39_500)), 0);
        assert!(b.next_chunk(Duration::ZERO) >= 3900);
    }
}
