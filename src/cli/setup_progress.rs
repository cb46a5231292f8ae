//! A spinner on stderr for the setup steps that can take long on big scenes (loading the
//! glTF, building the BVH, uploading, compiling kernels). It appears only once a step has
//! taken more than a second, so small scenes print nothing extra.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::Duration;

/// How long a step runs before the spinner shows.
const SHOW_AFTER: Duration = Duration::from_secs(1);

pub struct SetupProgress {
    bar: ProgressBar,
}

impl SetupProgress {
    /// Starts timing `message`; hidden for good when `quiet`.
    pub fn start(message: &str, quiet: bool) -> SetupProgress {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").expect("valid template"),
        );
        bar.set_message(message.to_string());
        if !quiet {
            let shown = bar.clone();
            std::thread::spawn(move || {
                std::thread::sleep(SHOW_AFTER);
                if !shown.is_finished() {
                    shown.set_draw_target(ProgressDrawTarget::stderr());
                    shown.enable_steady_tick(Duration::from_millis(120));
                }
            });
        }
        SetupProgress { bar }
    }

    /// The next step.
    pub fn step(&self, message: &str) {
        self.bar.set_message(message.to_string());
    }
}

impl Drop for SetupProgress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
