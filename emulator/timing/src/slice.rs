//! Running one thread's slice in time: the engine watches the interpreter loop instruction by
//! instruction (an [`exec::Observer`]), times each instruction before it executes, and stops
//! the slice when the thread reaches the slice's end cycle, waits for DRAM or the stream
//! hardware, stops, or changes the chip's stream state.

use crate::engine::{ChipTiming, Issue};
use crate::params::{Params, Pre};
use crate::time::Cycle;
use machrt_core::exec::{self, Env, Stop};
use machrt_core::hart::Hart;
use machrt_core::trace::run_traced;
use machrt_isa::encoding::Inst;
use std::sync::Arc;

/// The program's decoded code and each word's timing facts, held by the caller for a whole
/// round so that a slice takes no handle of its own.
pub struct Predecoded {
    pub code: Arc<machrt_core::code::Code>,
    pub pre: Arc<Vec<Pre>>,
}

impl ChipTiming {
    pub fn predecoded(&self) -> Predecoded {
        Predecoded { code: Arc::clone(&self.code), pre: Arc::clone(&self.pre) }
    }
}

impl Predecoded {
    /// Whether thread `h` runs the program's code (not a copy of its own after fence.i), so
    /// that the predecoded facts apply.
    fn runs(&self, h: &Hart) -> bool {
        Arc::ptr_eq(&h.code, &self.code)
    }

    /// The timing facts that apply to `h`'s code: none when it runs a copy of its own.
    fn facts_for(&self, h: &Hart) -> &[Pre] {
        if self.runs(h) { &self.pre } else { &[] }
    }

    /// The interpreter loop for `h` under `obs`, taking no handle on the code when it is the
    /// program's.
    #[inline(always)]
    fn run<W: exec::Observer>(&self, h: &mut Hart, env: &mut Env, budget: u64, obs: &mut W) -> (u64, Option<Stop>) {
        if self.runs(h) {
            exec::run_with_code(h, env, &self.code, budget, obs)
        } else {
            exec::run_with(h, env, budget, obs)
        }
    }
}

/// The timing facts of instruction `idx`: predecoded (`pre` is empty for a thread that runs
/// a copy of its own code after fence.i), else worked out into `own`.
#[inline(always)]
fn facts<'p>(pre: &'p [Pre], idx: usize, inst: &Inst, p: &Params, own: &'p mut Option<Pre>) -> &'p Pre {
    match pre.get(idx) {
        Some(f) => f,
        None => own.insert(p.pre(inst)),
    }
}

/// Why [`ChipTiming::run_slice`] returned.
#[derive(Debug)]
pub enum Slice {
    /// The thread reached the slice's end cycle: put it back on the heap.
    Requeue,
    /// The instruction budget ran out (the thread goes back on the heap).
    Budget,
    /// Waiting for DRAM (off the heap until answered).
    MemWait,
    /// Waiting in rt.fetch / rt.sync.
    StreamWait,
    /// The chip's stream state changed: wake the waiting threads, then go on with this one.
    Changed,
    /// The thread stopped (exit, park, tohost, fault).
    Stop(Stop),
}

/// The engine watching one thread's slice inside the interpreter loop.
struct Timed<'a> {
    t: &'a mut ChipTiming,
    local: usize,
    slice_end: Cycle,
    version: u64,
    end: Option<Slice>,
    /// The program's timing facts (empty when the thread runs a copy of its own code after
    /// fence.i), read in place (a copy through the stack cost a store-forwarding stall per
    /// instruction).
    pre: &'a [Pre],
    /// The stream instruction in flight (timed after it runs), if any.
    waiting: Option<Pre>,
    /// The instruction in flight is a stream instruction (it may change the stream state).
    stream: bool,
    slow: bool,
}

impl exec::Observer for Timed<'_> {
    #[inline(always)]
    fn before(&mut self, h: &Hart, idx: usize, inst: &Inst) -> bool {
        let t = &mut *self.t;
        if t.next_cycle(self.local) > self.slice_end {
            self.end = Some(Slice::Requeue);
            return false;
        }
        let mut own = None;
        let pre = facts(self.pre, idx, inst, &t.p, &mut own);
        self.stream = pre.stream;
        if pre.waits {
            self.waiting = Some(*pre);
        } else if t.issue(self.local, h, Some(inst), pre) == Issue::Wait {
            self.end = Some(Slice::MemWait);
            return false;
        }
        true
    }

    #[inline(always)]
    fn after(&mut self, h: &Hart, env: &Env, pc: u32) -> bool {
        // Only a stream instruction changes the stream state or waits on it.
        if !self.stream {
            debug_assert_eq!(env.stream.version, self.version, "a plain instruction changed the stream state");
            return true;
        }
        if let Some(pre) = self.waiting.take() {
            self.t.issue_stream(self.local, pc, &pre, h, env.stream);
        }
        if env.stream.version != self.version {
            self.end = Some(Slice::Changed);
            return false;
        }
        true
    }

    fn undecoded(&mut self) {
        self.slow = true;
    }
}

impl ChipTiming {
    /// Runs thread `local` until its next issue cycle passes `slice_end`, it waits, stops,
    /// changes the chip's stream state, or has run `budget` instructions.
    #[allow(clippy::too_many_arguments)]
    pub fn run_slice(
        &mut self,
        prog: &Predecoded,
        local: usize,
        h: &mut Hart,
        env: &mut Env,
        slice_end: Cycle,
        budget: u64,
        traced: bool,
    ) -> (u64, Slice) {
        let mut executed = 0;
        let version = env.stream.version;
        loop {
            if executed >= budget {
                return (executed, Slice::Budget);
            }
            if !traced {
                let pre = prog.facts_for(h);
                let mut obs = Timed {
                    t: self,
                    local,
                    slice_end,
                    version,
                    end: None,
                    pre,
                    waiting: None,
                    stream: false,
                    slow: false,
                };
                let (n, stop) = prog.run(h, env, budget - executed, &mut obs);
                let (end, slow) = (obs.end.take(), obs.slow);
                executed += n;
                if let Some(stop) = stop {
                    if stop == Stop::Blocked {
                        self.wait_stream(local);
                        return (executed, Slice::StreamWait);
                    }
                    return (executed, Slice::Stop(stop));
                }
                if let Some(end) = end {
                    return (executed, end);
                }
                if !slow {
                    // The budget, or a fence.i: go round again.
                    continue;
                }
            }
            // One instruction the slow way: traced, or not predecoded.
            if self.next_cycle(local) > slice_end {
                return (executed, Slice::Requeue);
            }
            let (inst, pre) = self.current(h);
            if !pre.waits && self.issue(local, h, inst.as_ref(), &pre) == Issue::Wait {
                return (executed, Slice::MemWait);
            }
            let pc = h.pc;
            let (n, stop) = if traced { run_traced(h, env, 1) } else { exec::run_one(h, env, inst) };
            executed += n;
            if pre.waits {
                if stop == Some(Stop::Blocked) {
                    self.wait_stream(local);
                    return (executed, Slice::StreamWait);
                }
                self.issue_stream(local, pc, &pre, h, env.stream);
            }
            if let Some(s) = stop {
                return (executed, Slice::Stop(s));
            }
            if env.stream.version != version {
                return (executed, Slice::Changed);
            }
        }
    }
}

/// The engine watching a thread's turn at latency fidelity: every instruction is timed on the
/// thread's own clock; nothing stops the turn early.
struct Turn<'a> {
    t: &'a mut ChipTiming,
    local: usize,
    version: u64,
    /// The program's timing facts (empty when the thread runs a copy of its own code), read
    /// in place.
    pre: &'a [Pre],
    /// The stream instruction in flight (timed after it runs), if any.
    waiting: Option<Pre>,
    /// The instruction in flight is a stream instruction (it may change the stream state).
    stream: bool,
    slow: bool,
}

impl exec::Observer for Turn<'_> {
    #[inline(always)]
    fn before(&mut self, h: &Hart, idx: usize, inst: &Inst) -> bool {
        let t = &mut *self.t;
        let mut own = None;
        let pre = facts(self.pre, idx, inst, &t.p, &mut own);
        self.stream = pre.stream;
        // Without MSHR limits or DRAM queues nothing waits.
        if pre.waits {
            self.waiting = Some(*pre);
        } else {
            t.issue_latency(self.local, h, inst, pre);
        }
        true
    }

    #[inline(always)]
    fn after(&mut self, h: &Hart, env: &Env, pc: u32) -> bool {
        if !self.stream {
            return true;
        }
        if let Some(pre) = self.waiting.take() {
            self.t.issue_stream(self.local, pc, &pre, h, env.stream);
        }
        if env.stream.version != self.version {
            // Threads waiting on the stream hardware go on from this thread's cycle.
            self.version = env.stream.version;
            let at = self.t.next_cycle(self.local);
            self.t.stream_changed(at);
        }
        true
    }

    fn undecoded(&mut self) {
        self.slow = true;
    }
}

impl ChipTiming {
    /// Latency fidelity: runs up to `budget` instructions of thread `local` (a turn, as in
    /// functional runs), timing each on the thread's clock.
    pub fn run_turn(
        &mut self,
        prog: &Predecoded,
        local: usize,
        h: &mut Hart,
        env: &mut Env,
        budget: u64,
        traced: bool,
    ) -> (u64, Option<Stop>) {
        let mut executed = 0;
        while executed < budget {
            if !traced {
                let version = env.stream.version;
                let pre = prog.facts_for(h);
                let mut obs = Turn { t: self, local, version, pre, waiting: None, stream: false, slow: false };
                let (n, stop) = prog.run(h, env, budget - executed, &mut obs);
                let slow = obs.slow;
                executed += n;
                if stop.is_some() {
                    return (executed, stop);
                }
                if !slow {
                    continue;
                }
            }
            // One instruction the slow way: traced, or not predecoded.
            let (inst, pre) = self.current(h);
            if !pre.waits {
                self.issue(local, h, inst.as_ref(), &pre);
            }
            let pc = h.pc;
            let version = env.stream.version;
            let (n, stop) = if traced { run_traced(h, env, 1) } else { exec::run_one(h, env, inst) };
            executed += n;
            if pre.waits && stop != Some(Stop::Blocked) {
                self.issue_stream(local, pc, &pre, h, env.stream);
            }
            if env.stream.version != version {
                let at = self.next_cycle(local);
                self.stream_changed(at);
            }
            if stop.is_some() {
                return (executed, stop);
            }
        }
        (executed, None)
    }

    /// The instruction at the thread's PC (`None`: not an instruction, or outside the decoded
    /// code) and its timing facts, for the one-at-a-time paths.
    fn current(&self, h: &Hart) -> (Option<Inst>, Pre) {
        let inst = match h.code.get(h.pc) {
            Some(Some(i)) => Some(*i),
            _ => None,
        };
        (inst, inst.map_or(Pre::NONE, |i| self.p.pre(&i)))
    }
}
