//! The board's timed round: each chip's threads issue in cycle order, the chip's timing
//! engine picking who runs next, until every thread is past the round's end cycle, waiting or
//! done.

use super::*;

impl RoundCtx<'_> {
    /// A timed round: threads of the chip issue in cycle order (the engine picks who is next)
    /// until every one is past `until`, waiting, or done.
    pub(super) fn run_chip_timed(&self, chip: &mut Chip) -> (u64, Option<Outcome>) {
        let mut executed = 0;
        let mut timing = chip.timing.take().expect("a timed chip");
        timing.deliver_posted();
        let prog = timing.predecoded();
        let result = loop {
            if executed >= self.budget {
                break None;
            }
            let Some((local, slice_end)) = timing.next_thread(self.until) else { break None };
            if let Some(n) = timing.upcoming()
                && let Some(h) = chip.harts.get(n)
            {
                machrt_core::prefetch::prefetch(h, std::mem::size_of::<machrt_core::hart::Hart>());
            }
            let h = &mut chip.harts[local];
            if matches!(h.state, HartState::Exited(_) | HartState::Parked) {
                continue;
            }
            let traced = !self.trace.is_empty() && self.trace.contains(&h.ids.tid);
            if !traced && timing.waits_on_stream(local) && refetch_waits(h, &chip.stream) {
                // Woken by a change of the stream state that gives it nothing: its rt.fetch
                // waits again, as running it would have it, without the run.
                h.blocked_at = chip.stream.version;
                h.state = HartState::Blocked;
                timing.wait_stream(local);
                continue;
            }
            h.state = HartState::Running;
            let mut stop_run = None;
            loop {
                let version = chip.stream.version;
                let (h, mut env) = self.thread(chip, local);
                let budget = self.budget - executed;
                let (n, end) = timing.run_slice(&prog, local, h, &mut env, slice_end, budget, traced);
                executed += n;
                let mut more = false;
                match end {
                    Slice::Requeue | Slice::Budget => timing.requeue(local),
                    Slice::MemWait => {}
                    Slice::StreamWait => stop_run = self.settle(chip, local, Stop::Blocked),
                    Slice::Changed => more = true,
                    Slice::Stop(stop) => {
                        let ended = matches!(stop, Stop::Exit(_) | Stop::Parked);
                        stop_run = self.settle(chip, local, stop);
                        if ended {
                            timing.finish(local);
                        }
                    }
                }
                if chip.stream.version != version {
                    self.wake(chip, &mut timing, local);
                }
                if !more || stop_run.is_some() {
                    break;
                }
            }
            if stop_run.is_some() {
                break stop_run;
            }
        };
        chip.timing = Some(timing);
        (executed, result)
    }

    /// The stream state changed: threads waiting on it try again from the cycle of the thread
    /// that changed it.
    fn wake(&self, chip: &mut Chip, timing: &mut ChipTiming, by: usize) {
        let t = timing.next_cycle(by);
        for l in timing.stream_changed(t) {
            let h = &mut chip.harts[l as usize];
            if h.state == HartState::Blocked {
                h.state = HartState::Running;
            }
        }
    }
}

/// Whether thread `h`, woken while waiting in rt.fetch, would wait again if it ran it now.
fn refetch_waits(h: &Hart, stream: &StreamUnit) -> bool {
    matches!(h.code.get(h.pc), Some(Some(i)) if i.op == machrt_isa::table::Opcode::RtFetch)
        && stream.fetch_would_wait(&h.ray, h.ids.tm as usize)
}
