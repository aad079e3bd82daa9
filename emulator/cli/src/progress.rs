//! Progress on standard error while the board runs (the libraries report counts; only the
//! command line draws): a header line before the work starts, then on a terminal a bar (or,
//! with no yardstick, a spinner) with the elapsed time, the instructions simulated so far, the
//! rate and an estimate of the time left; off a terminal (a log, a batch job) the same figures
//! as a plain line every few seconds; nothing at all with `--quiet`.
//!
//! The yardstick of a frame is its rays: the host reference counts them before the simulation
//! starts (`machrt::frame::expected_rays`) and the kernels' ray counters say how many are done,
//! so the fraction done and the time left follow. Rays are not equally costly (a frame's
//! first rays are camera rays, the cheapest), so the estimate is a guide, not a promise.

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

/// How often the bar on a terminal is redrawn (reading the rays costs a pass over every
/// thread's counters, so not every round).
const REDRAW: Duration = Duration::from_millis(200);

/// Progress of one simulation.
pub struct Spinner {
    how: How,
    start: Instant,
    /// When the figures were last shown.
    last: Mutex<Instant>,
    /// The rays the work will trace, when known.
    work: Option<u64>,
}

enum How {
    Quiet,
    Bar(ProgressBar),
    /// How often a line is written.
    Lines(Duration),
}

/// A duration for people: `42 s`, `3 min 05 s`, `2 h 10 min`.
fn human(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, s / 60 % 60),
    }
}

impl Spinner {
    /// Prints `header` (what is about to run) and starts showing progress, unless `quiet`.
    /// `work` is the number of rays the work will trace, for the estimate of what is left.
    pub fn new(header: &str, quiet: bool, work: impl FnOnce() -> Option<u64>) -> Spinner {
        let start = Instant::now();
        let long_ago = start.checked_sub(Duration::from_secs(3600)).unwrap_or(start);
        if quiet {
            return Spinner { how: How::Quiet, start, last: Mutex::new(long_ago), work: None };
        }
        eprintln!("{header}");
        let work = work().filter(|&w| w > 0);
        let how = if std::io::stderr().is_terminal() {
            let b = match work {
                Some(_) => {
                    let b = ProgressBar::new(1000);
                    b.set_style(
                        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {msg}")
                            .unwrap_or_else(|_| ProgressStyle::default_bar()),
                    );
                    b
                }
                None => {
                    let b = ProgressBar::new_spinner();
                    b.set_style(
                        ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
                            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                    );
                    b
                }
            };
            How::Bar(b)
        } else {
            How::Lines(line_every())
        };
        // The first line off a terminal comes one interval after the start.
        Spinner { how, start, last: Mutex::new(start), work }
    }

    /// The fraction of the work done, from the rays done so far.
    fn fraction(&self, rays: &dyn Fn() -> u64) -> Option<f64> {
        self.work.map(|w| (rays() as f64 / w as f64).clamp(0.0, 1.0))
    }

    fn figures(&self, total: u64, done: Option<f64>) -> String {
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let mut s =
            format!("{:.2} G instructions simulated, {:.0} MIPS", total as f64 / 1e9, total as f64 / secs / 1e6);
        if let Some(f) = done {
            s.push_str(&format!(", {:.0}% of the rays", 100.0 * f));
            // Too early a guess is noise; say nothing until a percent is done.
            if (0.01..1.0).contains(&f) {
                s.push_str(&format!(", about {} left", human(secs * (1.0 - f) / f)));
            }
        }
        s
    }

    /// The board has simulated `total` instructions so far; `rays` counts the rays done (read
    /// only when the figures are shown).
    pub fn observe(&self, total: u64, rays: &dyn Fn() -> u64) {
        let every = match &self.how {
            How::Quiet => return,
            How::Bar(_) => REDRAW,
            How::Lines(every) => *every,
        };
        {
            let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
            if last.elapsed() < every {
                if let How::Bar(b) = &self.how {
                    b.tick();
                }
                return;
            }
            *last = Instant::now();
        }
        let done = self.fraction(rays);
        match &self.how {
            How::Quiet => {}
            How::Bar(b) => {
                if let Some(f) = done {
                    b.set_position((f * 1000.0) as u64);
                }
                b.set_message(self.figures(total, done));
                b.tick();
            }
            How::Lines(_) => {
                eprintln!("  {:.0} s: {}", self.start.elapsed().as_secs_f64(), self.figures(total, done));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_for_people() {
        assert_eq!(human(0.4), "0 s");
        assert_eq!(human(59.0), "59 s");
        assert_eq!(human(185.0), "3 min 05 s");
        assert_eq!(human(7800.0), "2 h 10 min");
    }

    #[test]
    fn the_estimate_follows_the_fraction_done() {
        let s = Spinner {
            how: How::Lines(Duration::ZERO),
            start: Instant::now(),
            last: Mutex::new(Instant::now()),
            work: Some(1000),
        };
        assert_eq!(s.fraction(&|| 250), Some(0.25));
        assert_eq!(s.fraction(&|| 5000), Some(1.0));
        let f = s.figures(2_000_000_000, Some(0.25));
        assert!(f.starts_with("2.00 G instructions simulated") && f.contains("25% of the rays, about "), "{f}");
        assert!(!s.figures(1, Some(0.001)).contains("left"), "no guess before a percent is done");
        assert!(!s.figures(1, None).contains("rays"));
    }
}
