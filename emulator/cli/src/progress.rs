//! Progress on standard error while the board runs (the libraries report counts; only the
//! command line draws): a header line before the work starts, then on a terminal a spinner
//! with the elapsed time, the instructions simulated so far and the rate; off a terminal
//! (a log, a batch job) the same figures as a plain line every few seconds; nothing at all
//! with `--quiet`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a line is written off a terminal: every 5 s, or every `MACHRT_PROGRESS_EVERY`
/// seconds.
fn line_every() -> Duration {
    let secs = std::env::var("MACHRT_PROGRESS_EVERY").ok().and_then(|v| v.parse::<f64>().ok());
    Duration::from_secs_f64(secs.filter(|s| s.is_finite() && *s >= 0.0).unwrap_or(5.0))
}

/// Progress of one simulation.
pub struct Spinner {
    how: How,
    start: Instant,
}

enum How {
    Quiet,
    Bar(ProgressBar),
    /// When the last line was written, and how often one is.
    Lines(Mutex<Instant>, Duration),
}

impl Spinner {
    /// Prints `header` (what is about to run) and starts showing progress, unless `quiet`.
    pub fn new(header: &str, quiet: bool) -> Spinner {
        let start = Instant::now();
        if quiet {
            return Spinner { how: How::Quiet, start };
        }
        eprintln!("{header}");
        let how = if std::io::stderr().is_terminal() {
            let b = ProgressBar::new_spinner();
            b.set_style(
                ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            How::Bar(b)
        } else {
            How::Lines(Mutex::new(start), line_every())
        };
        Spinner { how, start }
    }

    fn figures(&self, total: u64) -> String {
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        format!("{:.2} G instructions simulated, {:.0} MIPS", total as f64 / 1e9, total as f64 / secs / 1e6)
    }

    /// The board has simulated `total` instructions so far.
    pub fn observe(&self, total: u64) {
        match &self.how {
            How::Quiet => {}
            How::Bar(b) => {
                b.set_message(self.figures(total));
                b.tick();
            }
            How::Lines(last, every) => {
                let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
                if last.elapsed() >= *every {
                    *last = Instant::now();
                    eprintln!("  {:.0} s: {}", self.start.elapsed().as_secs_f64(), self.figures(total));
                }
            }
        }
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        if let How::Bar(b) = &self.how {
            b.finish_and_clear();
        }
    }
}
