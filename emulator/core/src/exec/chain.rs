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
/// `fence.i` go one instruction at a time. It keeps its own copy of [`super::run_with_code`]'s
/// run loop (`super::run_with_code`): built on that with an observer that lets everything run, the Mach-RT bunny frame
/// took 16% more host instructions.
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
        // The run's handlers chain into one another as far as it goes (see [`handle`]).
        let ended = (run[0].handler)(h, env, run, &mut stop);
        let done = len - ended.left();
        if ended.ran() == Ran::Stopped {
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

/// One opcode's [`super::step`] for the first instruction of `run`, chaining into the handler
/// of the next while the run goes on: how the run ended and how many of its instructions are
/// left after the one it ended at (0 when it ran to its end).
type Handler = fn(&mut Hart, &mut Env, &[Op], &mut Option<Stop>) -> Ended;

/// How a chain of handlers ended: the [`Ran`] of the instruction it ended at and how many of
/// the run's instructions were left after it, in one word (a pair would come back in two
/// registers, and the compiler then keeps the handler's call to the next as a call).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(super) struct Ended(usize);

impl Ended {
    #[inline(always)]
    fn new(ran: Ran, left: usize) -> Ended {
        Ended(left << 2 | ran as usize)
    }

    #[inline(always)]
    pub(super) fn ran(self) -> Ran {
        match self.0 & 3 {
            0 => Ran::Next,
            1 => Ran::Left,
            _ => Ran::Stopped,
        }
    }

    #[inline(always)]
    fn left(self) -> usize {
        self.0 >> 2
    }
}

/// A decoded instruction with its opcode's handler, as the functional loop runs it (the
/// handler read beside the instruction, not looked up in [`HANDLERS`] by opcode).
#[derive(Clone, Copy)]
pub(crate) struct Op {
    handler: Handler,
    pub(crate) inst: Inst,
}

impl Op {
    pub(crate) fn of(inst: Inst) -> Op {
        Op { handler: HANDLERS[inst.op as usize], inst }
    }

    /// Runs this instruction alone (its chain ends with it): for the loops that go one
    /// instruction at a time.
    #[inline(always)]
    pub(super) fn run_alone(&self, h: &mut Hart, env: &mut Env, stop: &mut Option<Stop>) -> Ran {
        (self.handler)(h, env, std::slice::from_ref(self), stop).ran()
    }
}

/// [`super::step`] for opcode `OP`, its match folded away. The functional loop calls these
/// through [`HANDLERS`], so that each opcode's code is a small function of its own: registers
/// are allocated per opcode, not across the whole match with its 110 arms. An instruction
/// that goes on to the next calls the next one's handler last, which the compiler makes a
/// jump: the run goes from handler to handler with no loop between them (in an unoptimised
/// build these are calls, at most [`MAX_RUN`] deep).
#[inline(never)]
fn handle<const OP: u16>(h: &mut Hart, env: &mut Env, run: &[Op], stop: &mut Option<Stop>) -> Ended {
    chain::<OP, true>(h, env, run, stop)
}

/// [`handle`] the full way, for an instruction its fast way could not run ([`Flow::Slow`]).
#[cold]
#[inline(never)]
fn handle_slow<const OP: u16>(h: &mut Hart, env: &mut Env, run: &[Op], stop: &mut Option<Stop>) -> Ended {
    chain::<OP, false>(h, env, run, stop)
}

/// The body of [`handle`] and [`handle_slow`].
#[inline(always)]
fn chain<const OP: u16, const FAST: bool>(h: &mut Hart, env: &mut Env, run: &[Op], stop: &mut Option<Stop>) -> Ended {
    let Some((op, rest)) = run.split_first() else { return Ended::new(Ran::Next, 0) };
    match step_raw::<FAST>(h, env, Inst { op: O::ALL[OP as usize], ..op.inst }) {
        Flow::Next => match rest.first() {
            Some(next) => (next.handler)(h, env, rest, stop),
            None => Ended::new(Ran::Next, 0),
        },
        Flow::Left => Ended::new(Ran::Left, rest.len()),
        Flow::Stop(s) => stopped(s, stop, rest.len()),
        Flow::Trap(cause, tval) => trapped(h, env, cause, tval, stop, rest.len()),
        Flow::Slow => handle_slow::<OP>(h, env, run, stop),
    }
}

/// A handler's stop, out of its way (storing it drops the slot's old value, a call that
/// would make every handler save registers): `left` instructions of the run were not run.
#[cold]
#[inline(never)]
fn stopped(s: Stop, stop: &mut Option<Stop>, left: usize) -> Ended {
    *stop = Some(s);
    Ended::new(Ran::Stopped, left)
}

/// A handler's trap, out of its way: taken, into the trap handler or to a stop.
#[cold]
#[inline(never)]
fn trapped(h: &mut Hart, env: &mut Env, cause: Cause, tval: u32, stop: &mut Option<Stop>, left: usize) -> Ended {
    match trap(h, env.mem, cause, tval) {
        Flow::Stop(s) => stopped(s, stop, left),
        _ => Ended::new(Ran::Left, left),
    }
}

macro_rules! handlers {
    ($($v:ident),*) => { [$(handle::<{ O::$v as u16 }> as Handler),*] };
}

/// Every opcode's handler, indexed by `Opcode as usize`.
static HANDLERS: [Handler; O::ALL.len()] = machrt_isa::with_opcodes!(handlers);

/// Executes `inst` (at `h.pc`) through its opcode's handler, for the one-at-a-time loops:
/// whether it retired (all do but one that waits) and the stop it came to, if any.
#[inline(always)]
pub(super) fn dispatch(h: &mut Hart, env: &mut Env, inst: &Inst) -> (bool, Option<Stop>) {
    let mut stop = None;
    Op::of(*inst).run_alone(h, env, &mut stop);
    (stop != Some(Stop::Blocked), stop)
}
