//! Progress on standard error while the board runs: a spinner with the instructions simulated
//! so far and the simulation rate (the libraries report counts; only the command line draws).

use indicatif::{ProgressBar, ProgressStyle};
use std::time::Instant;

/// A spinner for one simulation, or nothing.
pub struct Spinner {
    bar: Option<ProgressBar>,
    start: Instant,
}

impl Spinner {
    pub fn new(shown: bool) -> Spinner {
        let bar = shown.then(|| {
            let b = ProgressBar::new_spinner();
            b.set_style(
                ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            b
        });
        Spinner { bar, start: Instant::now() }
    }

    /// The board has simulated `total` instructions so far.
    pub fn observe(&self, total: u64) {
        if let Some(b) = &self.bar {
            let secs = self.start.elapsed().as_secs_f64().max(1e-9);
            b.set_message(format!(
                "{:.2} G instructions simulated, {:.0} MIPS",
                total as f64 / 1e9,
                total as f64 / secs / 1e6
            ));
            b.tick();
        }
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
