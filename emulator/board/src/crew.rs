//! The host workers of a run: helper threads that live for the whole run, take jobs (chips)
//! from a shared queue each round beside the caller's thread, and spin between rounds. A round
//! of the 8-chip board at contention fidelity is about a millisecond of host work and a frame
//! has thousands of them, so starting threads or sleeping every round cost a tenth of the run.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// Spins before a waiting thread starts yielding its core (a few tens of microseconds: longer
/// than the board's work between rounds, short enough not to hog a shared machine).
const SPINS: u32 = 1 << 15;

/// One round's jobs shared by the caller's thread and the helpers.
pub struct Crew<J> {
    /// Rounds posted so far; a helper works once for each.
    posted: AtomicU64,
    stop: AtomicBool,
    /// A helper panicked (a bug): the caller stops waiting for it.
    poisoned: AtomicBool,
    /// The jobs not yet taken (taken from the end), with their index in the round.
    queue: Mutex<Vec<(usize, J)>>,
    /// Jobs finished this round.
    done: Mutex<Vec<(usize, J)>>,
    finished: AtomicUsize,
}

impl<J: Send> Default for Crew<J> {
    fn default() -> Self {
        Crew {
            posted: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            poisoned: AtomicBool::new(false),
            queue: Mutex::new(Vec::new()),
            done: Mutex::new(Vec::new()),
            finished: AtomicUsize::new(0),
        }
    }
}

/// Marks the crew poisoned if a helper unwinds, so that the caller does not wait forever.
struct PanicFlag<'a>(&'a AtomicBool);

impl Drop for PanicFlag<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Release);
        }
    }
}

/// Stops the helpers when the caller leaves its scope, by any path.
pub struct StopGuard<'a, J>(pub &'a Crew<J>);

impl<J> Drop for StopGuard<'_, J> {
    fn drop(&mut self) {
        self.0.stop.store(true, Ordering::Release);
    }
}

fn wait(spins: &mut u32) {
    *spins += 1;
    if *spins < SPINS {
        std::hint::spin_loop();
    } else {
        std::thread::yield_now();
    }
}

impl<J: Send> Crew<J> {
    /// A helper thread's life: every posted round, take jobs and run them with `work` until
    /// none is left; return once stopped.
    pub fn serve(&self, work: &(dyn Fn(&mut J) + Sync)) {
        let _flag = PanicFlag(&self.poisoned);
        let mut seen = 0;
        loop {
            let mut spins = 0;
            loop {
                if self.stop.load(Ordering::Acquire) {
                    return;
                }
                let posted = self.posted.load(Ordering::Acquire);
                if posted != seen {
                    seen = posted;
                    break;
                }
                wait(&mut spins);
            }
            self.take_jobs(work);
        }
    }

    fn take_jobs(&self, work: &(dyn Fn(&mut J) + Sync)) {
        loop {
            let job = self.queue.lock().expect("crew queue").pop();
            let Some((i, mut job)) = job else { return };
            work(&mut job);
            self.done.lock().expect("crew results").push((i, job));
            self.finished.fetch_add(1, Ordering::AcqRel);
        }
    }

    /// Runs one round: every job once, by whichever thread is free (the caller's among them),
    /// the first jobs first. Returns the jobs in their order. Which thread ran a job must not
    /// matter to its result; the caller's jobs are what make that true.
    pub fn round(&self, jobs: Vec<J>, work: &(dyn Fn(&mut J) + Sync)) -> Vec<J> {
        let n = jobs.len();
        self.queue.lock().expect("crew queue").extend(jobs.into_iter().enumerate().rev());
        self.posted.fetch_add(1, Ordering::AcqRel);
        self.take_jobs(work);
        let mut spins = 0;
        while self.finished.load(Ordering::Acquire) < n {
            assert!(!self.poisoned.load(Ordering::Acquire), "a host worker panicked");
            wait(&mut spins);
        }
        self.finished.store(0, Ordering::Release);
        let mut done = std::mem::take(&mut *self.done.lock().expect("crew results"));
        done.sort_unstable_by_key(|(i, _)| *i);
        done.into_iter().map(|(_, j)| j).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_job_runs_once_a_round_and_comes_back_in_order() {
        let crew: Crew<(u32, u32)> = Crew::default();
        let work = |j: &mut (u32, u32)| {
            j.1 += j.0;
            // Uneven jobs, so that the threads interleave.
            std::thread::sleep(std::time::Duration::from_micros(u64::from(j.0 % 3) * 50));
        };
        std::thread::scope(|s| {
            let _stop = StopGuard(&crew);
            for _ in 0..2 {
                s.spawn(|| crew.serve(&work));
            }
            let mut jobs: Vec<(u32, u32)> = (0..9).map(|i| (i, 0)).collect();
            for _ in 0..50 {
                jobs = crew.round(jobs, &work);
            }
            let want: Vec<(u32, u32)> = (0..9).map(|i| (i, 50 * i)).collect();
            assert_eq!(jobs, want);
            assert_eq!(crew.round(Vec::new(), &work), Vec::new(), "an empty round ends at once");
        });
    }

    #[test]
    fn a_panicking_helper_does_not_hang_the_caller() {
        let crew: Crew<u32> = Crew::default();
        let work = |j: &mut u32| {
            if *j == 7 && std::thread::current().name() == Some("helper") {
                panic!("a bug in a job");
            }
            // Slow enough that the helper takes job 7 while the caller is busy.
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            std::thread::scope(|s| {
                let _stop = StopGuard(&crew);
                std::thread::Builder::new().name("helper".into()).spawn_scoped(s, || crew.serve(&work)).unwrap();
                // The caller takes the first job; the helper, spinning, takes job 7 while the
                // caller sleeps (or, should it be late, a later round gives it another chance).
                for _ in 0..20 {
                    crew.round(vec![1, 7], &work);
                }
            })
        }));
        assert!(caught.is_err(), "the caller or the scope reports the panic");
    }
}
