//! The functional hot loop and the per-opcode handlers it runs: each handler runs its
//! instruction and jumps to the next one's, to the end of a straight-line run.

use super::{Env, Flow, Stop, run_singly, step_raw, trap};
use crate::code::{Code, MAX_RUN};
use crate::hart::{Cause, Hart};
use machrt_isa::encoding::Inst;
use machrt_isa::table::Opcode as O;
use std::sync::Arc;

/// Runs up to `budget` instructions; returns how many ran and why it stopped early, if it did.
///
/// The functional hot loop: one code lookup per straight-line run ([`Code::runs`]), which
/// then executes without a per-instruction fetch check, budget check or count (as far as the
/// budget goes), and is counted once. A word outside the decoded code and code replaced by
/// `fence.i` go one instruction at a time. It keeps its own copy of the timed loops' run
/// loop (`super::run_with_code`): built on that with an observer that lets everything run,
/// the Mach-RT bunny frame took 16% more host instructions.
pub fn run(h: &mut Hart, env: &mut Env, budget: u64) -> (u64, Option<Stop>) {
    let code = Arc::clone(&h.code);
    if !env.counts.counts_runs_of(&code) {
        return run_singly(h, env, budget);
    }
    // The handlers never count: the run counts are held here while the loop runs.
    let mut diff = env.counts.take_runs();
    let out = run_code(h, env, &code, &mut diff, budget);
    env.counts.put_runs(diff);
    out
}

/// [`run`]'s loop, on the thread's code and the chip's run counts, held in locals so that
/// they are not read again after every run's handlers.
#[inline(always)]
fn run_code(h: &mut Hart, env: &mut Env, code: &Code, diff: &mut [u64], budget: u64) -> (u64, Option<Stop>) {
    let (base, runs, flat) = (code.base, &code.runs[..], &code.flat[..]);
    let mut left = budget;
    // A handler's stop lands here (it is `None` until one stops, and then the loop returns).
    let mut stop = None;
    while left > 0 {
        let idx = (h.pc.wrapping_sub(base) >> 2) as usize;
        let whole = runs.get(idx).copied().unwrap_or(0) as usize;
        debug_assert!(whole <= MAX_RUN);
        // A run longer than the budget left runs as far as the budget goes.
        let len = whole.min(usize::try_from(left).unwrap_or(usize::MAX));
        if len == 0 {
            let (ran, alone) = run_singly(h, env, 1);
            left -= ran;
            if alone.is_some() || ran == 0 {
                return (budget - left, alone);
            }
            continue;
        }
        let run = &flat[idx..idx + len];
        let (ran, done) = if len == whole {
            // The run's handlers jump from one to the next to its end (see [`handle`]); the
            // pointer reaches to the end of the code, past which no chain goes.
            let first = flat[idx..].as_ptr();
            let ended = (run[0].handler)(h, env, first, &mut stop);
            (ended.ran(), ended.done_from(first))
        } else {
            // The budget ends inside the run: as far as it goes, one at a time.
            run_partly(h, env, run, &mut stop)
        };
        debug_assert!((1..=len).contains(&done));
        if ran == Ran::Stopped {
            let s = stop.take().expect("a stopped handler leaves its stop");
            // A waiting instruction is counted (the machine takes the count back when it
            // retries it) but does not retire.
            for op in &run[..done] {
                env.counts.add(op.inst.op);
            }
            let retired = done as u64 - u64::from(s == Stop::Blocked);
            h.instret += retired;
            return (budget - left + retired, Some(s));
        }
        crate::code::add_run(diff, idx, done);
        left -= done as u64;
        h.instret += done as u64;
        if len == 1 && run[0].inst.op == O::FenceI {
            // fence.i replaced this thread's code: pick up the new copy.
            return (budget - left, None);
        }
    }
    (budget, None)
}

/// The first instructions of `run`, one at a time until one leaves it or stops: how the last
/// ended and how many ran.
#[cold]
#[inline(never)]
fn run_partly(h: &mut Hart, env: &mut Env, run: &[Op], stop: &mut Option<Stop>) -> (Ran, usize) {
    for (i, op) in run.iter().enumerate() {
        let ran = op.run_alone(h, env, stop);
        if ran != Ran::Next {
            return (ran, i + 1);
        }
    }
    (Ran::Next, run.len())
}

/// What one instruction did, for the functional loop (a stop's details go to the caller's
/// slot, so that this comes back in a register).
#[derive(Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(super) enum Ran {
    Next,
    /// A taken branch or a trap: the run ends after this instruction.
    Left,
    Stopped,
}

/// One opcode's [`super::step`] for the instruction at `op`, jumping to the next one's
/// handler while its run goes on ([`handle`]): how the chain ended, and where.
type Handler = fn(&mut Hart, &mut Env, *const Op, &mut Option<Stop>) -> Ended;

/// How a chain of handlers ended: the [`Ran`] of the instruction it ended at, and that
/// instruction's address, in one word (a pair would come back in two registers, and the
/// compiler then keeps the handler's call to the next as a call).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(super) struct Ended(usize);

impl Ended {
    #[inline(always)]
    fn new(ran: Ran, at: *const Op) -> Ended {
        const { assert!(std::mem::align_of::<Op>() >= 4) };
        Ended(at.addr() | ran as usize)
    }

    #[inline(always)]
    pub(super) fn ran(self) -> Ran {
        match self.0 & 3 {
            0 => Ran::Next,
            1 => Ran::Left,
            _ => Ran::Stopped,
        }
    }

    /// Instructions run from `first` (the chain's first) to where it ended, that one included.
    #[inline(always)]
    fn done_from(self, first: *const Op) -> usize {
        ((self.0 & !3) - first.addr()) / std::mem::size_of::<Op>() + 1
    }
}

/// A decoded instruction with its opcode's handler, as the functional loop runs it (the
/// handler read beside the instruction, not looked up by opcode).
#[derive(Clone, Copy)]
pub(crate) struct Op {
    handler: Handler,
    /// The handler that ends the chain with this instruction (the same as `handler` for
    /// the last of a run): what the loops that go one instruction at a time call.
    alone: Handler,
    pub(crate) inst: Inst,
}

impl Op {
    /// `inst` with the handler that ends its chain with it: the one an instruction alone runs.
    pub(crate) fn of(inst: Inst) -> Op {
        let end = ENDS[inst.op as usize];
        Op { handler: end, alone: end, inst }
    }

    /// `inst` with the handler that goes on to the next instruction: only for an instruction
    /// that a run goes on from, in the code's `flat` array (the next is there).
    pub(crate) fn going_on(inst: Inst) -> Op {
        Op { handler: GOES_ON[inst.op as usize], alone: ENDS[inst.op as usize], inst }
    }

    /// Whether this op's handler goes on to the next instruction.
    #[cfg(test)]
    pub(crate) fn goes_on(&self) -> bool {
        std::ptr::fn_addr_eq(self.handler, GOES_ON[self.inst.op as usize])
    }

    /// Runs this instruction alone (its chain ends with it): for the loops that go one
    /// instruction at a time.
    #[inline(always)]
    pub(super) fn run_alone(&self, h: &mut Hart, env: &mut Env, stop: &mut Option<Stop>) -> Ran {
        (self.alone)(h, env, self, stop).ran()
    }
}

/// [`super::step`] for opcode `OP`, its match folded away, on the instruction at `op`. The
/// functional loop calls these through the ops of the code's `flat` array, so that each
/// opcode's code is a small function of its own: registers are allocated per opcode, not
/// across the whole match with its 110 arms. `GOES_ON` (an instruction its run goes on from):
/// one that goes on to the next calls the next one's handler last, which the compiler makes
/// a jump, so that a run goes from handler to handler with no loop between them (in an
/// unoptimised build these are calls, at most [`MAX_RUN`] deep).
#[inline(never)]
fn handle<const OP: u16, const GOES_ON: bool>(
    h: &mut Hart,
    env: &mut Env,
    op: *const Op,
    stop: &mut Option<Stop>,
) -> Ended {
    chain::<OP, true, GOES_ON>(h, env, op, stop)
}

/// [`handle`] the full way, for an instruction its fast way could not run ([`Flow::Slow`]).
#[cold]
#[inline(never)]
fn handle_slow<const OP: u16, const GOES_ON: bool>(
    h: &mut Hart,
    env: &mut Env,
    op: *const Op,
    stop: &mut Option<Stop>,
) -> Ended {
    chain::<OP, false, GOES_ON>(h, env, op, stop)
}

/// The body of [`handle`] and [`handle_slow`].
#[inline(always)]
fn chain<const OP: u16, const FAST: bool, const GOES_ON: bool>(
    h: &mut Hart,
    env: &mut Env,
    op: *const Op,
    stop: &mut Option<Stop>,
) -> Ended {
    // SAFETY: `op` points at a live `Op`: one the caller holds, or (for `GOES_ON`) the one
    // after an op of a code's `flat` array that its run goes on from, derived from a pointer
    // into that array (see below).
    let inst = unsafe { (*op).inst };
    match step_raw::<FAST>(h, env, Inst { op: O::ALL[OP as usize], ..inst }) {
        Flow::Next if GOES_ON => {
            // SAFETY: an op with a `GOES_ON` handler stands in a code's `flat` array before
            // another instruction of its run (`Code::decode_from` gives every other op, the
            // last among them, [`Op::of`]'s handler), and the run loop passes a pointer into
            // that array that reaches to its end (the code the loop holds keeps it alive), so
            // the next op is in the same array and within the pointer's reach.
            let next = unsafe { op.add(1) };
            (unsafe { (*next).handler })(h, env, next, stop)
        }
        Flow::Next => Ended::new(Ran::Next, op),
        Flow::Left => Ended::new(Ran::Left, op),
        Flow::Stop(s) => stopped(s, stop, op),
        Flow::Trap(cause, tval) => trapped(h, env, cause, tval, stop, op),
        Flow::Slow => handle_slow::<OP, GOES_ON>(h, env, op, stop),
    }
}

/// A handler's stop, out of its way (storing it drops the slot's old value, a call that
/// would make every handler save registers) at the instruction at `at`.
#[cold]
#[inline(never)]
fn stopped(s: Stop, stop: &mut Option<Stop>, at: *const Op) -> Ended {
    *stop = Some(s);
    Ended::new(Ran::Stopped, at)
}

/// A handler's trap, out of its way: taken, into the trap handler or to a stop.
#[cold]
#[inline(never)]
fn trapped(h: &mut Hart, env: &mut Env, cause: Cause, tval: u32, stop: &mut Option<Stop>, at: *const Op) -> Ended {
    match trap(h, env.mem, cause, tval) {
        Flow::Stop(s) => stopped(s, stop, at),
        _ => Ended::new(Ran::Left, at),
    }
}

macro_rules! going_on {
    ($($v:ident),*) => { [$(handle::<{ O::$v as u16 }, true> as Handler),*] };
}
macro_rules! ending {
    ($($v:ident),*) => { [$(handle::<{ O::$v as u16 }, false> as Handler),*] };
}

/// Every opcode's handler that goes on to the next instruction, indexed by `Opcode as usize`.
static GOES_ON: [Handler; O::ALL.len()] = machrt_isa::with_opcodes!(going_on);

/// Every opcode's handler that ends its chain, indexed by `Opcode as usize`.
static ENDS: [Handler; O::ALL.len()] = machrt_isa::with_opcodes!(ending);

/// Executes `inst` (at `h.pc`) through its opcode's handler, for the one-at-a-time loops:
/// whether it retired (all do but one that waits) and the stop it came to, if any.
#[inline(always)]
pub(super) fn dispatch(h: &mut Hart, env: &mut Env, inst: &Inst) -> (bool, Option<Stop>) {
    let mut stop = None;
    Op::of(*inst).run_alone(h, env, &mut stop);
    (stop != Some(Stop::Blocked), stop)
}
