//! The render thread: renders chunk after chunk of the session's accumulation, so the
//! throughput does not depend on how often egui paints, and asks egui for a repaint when an
//! iteration completes (the image changed) and a few times a second (the readouts).
//!
//! The UI thread takes the same session lock for each frame; a chunk holds it for one frame
//! budget at most, and the lock is handed over fairly, so a click waits for one chunk at
//! worst. wgpu's queue is shared: the UI's submissions run between the chunks.

use super::session::Session;
use parking_lot::{Mutex, MutexGuard};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Readouts refresh at least this often while rendering.
const READOUT_PERIOD: Duration = Duration::from_millis(500);

pub struct RenderThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl RenderThread {
    pub fn spawn(
        session: Arc<Mutex<Session>>,
        repaint: Arc<Mutex<Option<egui::Context>>>,
    ) -> RenderThread {
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = stop.clone();
        let handle = std::thread::Builder::new()
            .name("bidir render".into())
            .spawn(move || {
                let mut last_repaint = Instant::now();
                while !stop_flag.load(Ordering::Relaxed) {
                    let mut s = session.lock();
                    let changed = s.poll();
                    let outcome = s.render_chunk();
                    let (worked, image_changed) = match &outcome {
                        Ok(Some(o)) => (true, o.iteration_done),
                        Ok(None) => (false, false),
                        Err(e) => {
                            s.error = Some(format!("rendering failed: {e:#}"));
                            s.set_paused(true);
                            (false, true)
                        }
                    };
                    MutexGuard::unlock_fair(s);
                    let now = Instant::now();
                    if changed || image_changed || (worked && now - last_repaint >= READOUT_PERIOD)
                    {
                        if let Some(ctx) = repaint.lock().as_ref() {
                            ctx.request_repaint();
                        }
                        last_repaint = now;
                    }
                    if !worked {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                }
            })
            .expect("spawn the render thread");
        RenderThread {
            stop,
            handle: Some(handle),
        }
    }
}

impl Drop for RenderThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
