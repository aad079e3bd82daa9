//! A run under a debugger: the board's own deterministic schedule (functional fidelity, chips
//! one after another on the caller's thread), paused before an instruction where a breakpoint
//! or a single step says, and resumed exactly where it stopped: the paused round goes on from
//! the paused thread with what was left of its turn, so pausing changes no result.

use super::{Chip, Machine, Outcome, RoundCtx};
use machrt_core::exec::{self, Stop, Watch};
use machrt_core::hart::{Hart, ThreadId};
use machrt_timing::Fidelity;
use std::collections::BTreeSet;
use std::io::Write;

/// What the debugger asks of a run, and where a paused run stands.
#[derive(Debug, Default)]
pub struct Debugger {
    /// Pause any thread before it executes an instruction at one of these addresses.
    pub breakpoints: BTreeSet<u32>,
    /// Single step: pause this thread once it has executed one instruction (the others run
    /// meanwhile, as the schedule has them).
    step: Option<(ThreadId, u64)>,
    /// Threads that must execute one instruction before they may pause again (the paused one,
    /// the stepped one): (thread, its instret when held).
    held: Vec<(ThreadId, u64)>,
    /// The paused round: where it goes on.
    cursor: Option<Cursor>,
    /// Why the last pause happened.
    last: Option<Paused>,
    /// Pause a thread after it reads or writes a watched range.
    pub watchpoints: Vec<Watchpoint>,
    /// A thread whose instruction at instret `.1` touched a watched address: it pauses
    /// before its next instruction.
    touched: Vec<(ThreadId, u64, u32, bool)>,
    /// Return [`Event::Round`] after every round, so that the caller can look for a
    /// debugger's interrupt.
    pub yield_each_round: bool,
}

/// Where a paused round goes on: chip, thread and what is left of that thread's turn, with
/// what the round had done before the pause.
#[derive(Clone, Debug)]
struct Cursor {
    chip: usize,
    local: usize,
    turn_left: u64,
    executed: u64,
    versions: Vec<u64>,
}

/// A watched range of memory: a thread that reads (`read`) or writes (`write`) any of its
/// bytes pauses after that instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Watchpoint {
    pub addr: u32,
    pub len: u32,
    pub read: bool,
    pub write: bool,
}

/// Why a thread paused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Why {
    Breakpoint,
    Step,
    /// The instruction before touched `addr` of a watched range (`write`: a store or an
    /// atomic; else a load).
    Watch {
        addr: u32,
        write: bool,
    },
}

/// Where and why a thread paused: before the instruction at `pc`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Paused {
    pub tid: ThreadId,
    pub pc: u32,
    pub why: Why,
}

/// What a debugged run did when it returned.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    Paused(Paused),
    /// A round ended and the run goes on (with [`Debugger::yield_each_round`]).
    Round,
    Ended(Outcome),
}

impl Debugger {
    /// Steps `tid` (whose instret is `instret`) by one instruction when the run resumes.
    pub fn step(&mut self, tid: ThreadId, instret: u64) {
        self.step = Some((tid, instret));
        self.hold(tid, instret);
    }

    /// Continue: no thread is being stepped.
    pub fn clear_step(&mut self) {
        self.step = None;
    }

    fn hold(&mut self, tid: ThreadId, instret: u64) {
        if !self.held.iter().any(|h| h.0 == tid) {
            self.held.push((tid, instret));
        }
    }

    /// The watched address the instruction `h` is about to execute touches, if any, and
    /// whether it writes it.
    fn watched_access(&self, h: &Hart) -> Option<(u32, bool)> {
        let Some(Some(inst)) = h.code.get(h.pc) else { return None };
        let a = exec::access(inst.op.spec().effects.mem, h, inst)?;
        let write = a.kind != exec::AccessKind::Load;
        let (lo, hi) = (u64::from(a.addr.get()), u64::from(a.addr.get()) + u64::from(a.bytes));
        self.watchpoints.iter().find_map(|w| {
            let (wlo, whi) = (u64::from(w.addr), u64::from(w.addr) + u64::from(w.len.max(1)));
            let kind = if write { w.write || (a.kind == exec::AccessKind::Atomic && w.read) } else { w.read };
            (kind && lo < whi && wlo < hi).then_some((lo.max(wlo) as u32, write))
        })
    }

    /// Before an instruction runs: remember whether it touches a watched range.
    #[inline]
    fn note_access(&mut self, h: &Hart) {
        if self.watchpoints.is_empty() {
            return;
        }
        if let Some((addr, write)) = self.watched_access(h) {
            self.touched.push((h.ids.tid, h.instret, addr, write));
        }
    }
}

impl Watch for Debugger {
    #[inline]
    fn pause(&mut self, h: &Hart, _n: u64) -> bool {
        let tid = h.ids.tid;
        // A watched access by this thread's last instruction: pause now, after it.
        if let Some(i) = self.touched.iter().position(|t| t.0 == tid && h.instret > t.1) {
            let (_, _, addr, write) = self.touched.swap_remove(i);
            self.last = Some(Paused { tid, pc: h.pc, why: Why::Watch { addr, write } });
            self.hold(tid, h.instret);
            return true;
        }
        if let Some(i) = self.held.iter().position(|x| x.0 == tid) {
            if self.held[i].1 == h.instret {
                self.note_access(h);
                return false;
            }
            self.held.swap_remove(i);
        }
        let stepped = self.step.is_some_and(|(t, base)| t == tid && h.instret > base);
        let hit = self.breakpoints.contains(&h.pc);
        if !(stepped || hit) {
            self.note_access(h);
            return false;
        }
        if stepped {
            self.step = None;
        }
        self.last = Some(Paused { tid, pc: h.pc, why: if stepped { Why::Step } else { Why::Breakpoint } });
        self.hold(tid, h.instret);
        true
    }
}

impl Machine {
    /// Runs (or resumes) the program until a thread pauses or the run ends. A debugged run is
    /// functional and runs its chips one after another; it gives the results an undebugged
    /// functional run gives, however often it pauses.
    pub fn debug_run(&mut self, out: &mut dyn Write, dbg: &mut Debugger) -> Result<Event, String> {
        if self.config.run.fidelity != Fidelity::Functional {
            return Err("a debugger runs the program at functional fidelity (no timing)".into());
        }
        let limit = self.config.run.max_instructions;
        loop {
            let (versions, mut executed, mut from) = match dbg.cursor.take() {
                Some(c) => (c.versions, c.executed, Some((c.chip, c.local, c.turn_left))),
                None => (self.chips.iter().map(|c| c.stream.version).collect(), 0, None),
            };
            let start_chip = from.map_or(0, |f| f.0);
            for ci in start_chip..self.chips.len() {
                let budget = if limit == 0 { u64::MAX } else { limit.saturating_sub(self.total) };
                let ctx = RoundCtx {
                    mem: &self.mem,
                    tohost: self.tohost,
                    code_range: self.code_range,
                    latest_code: &self.latest_code,
                    trace: &self.trace,
                    quantum: self.config.run.quantum,
                    until: machrt_timing::time::Cycle::ZERO,
                    budget,
                };
                let start = from.take().map(|(_, l, t)| (l, t));
                let (n, stop) = ctx.run_chip_debug(&mut self.chips[ci], start, dbg);
                executed += n;
                self.total += n;
                let _ = out.write_all(&self.chips[ci].out);
                self.chips[ci].out.clear();
                match stop {
                    Some(ChipStop::Paused { local, turn_left }) => {
                        dbg.cursor = Some(Cursor { chip: ci, local, turn_left, executed, versions });
                        let _ = out.flush();
                        return Ok(Event::Paused(dbg.last.expect("a pause says why")));
                    }
                    Some(ChipStop::End(o)) => return Ok(Event::Ended(o)),
                    None => {}
                }
            }
            let _ = out.flush();
            if let Some(o) =
                super::round_over(&self.chips, &self.board, &self.mem, self.total, limit, executed, &versions)
            {
                return Ok(Event::Ended(o));
            }
            if dbg.yield_each_round {
                return Ok(Event::Round);
            }
        }
    }

    /// Every thread's state (for a debugger's thread list and registers), in thread order.
    pub fn harts(&self) -> impl Iterator<Item = &Hart> {
        self.chips.iter().flat_map(|c| &c.harts)
    }

    /// A thread's state, to change (a debugger writing registers).
    pub fn hart_mut(&mut self, tid: ThreadId) -> Option<&mut Hart> {
        let (chip, local) = self.locate(tid)?;
        self.chips.get_mut(chip)?.harts.get_mut(local)
    }
}

/// Why a chip's debugged turn stopped early.
enum ChipStop {
    Paused { local: usize, turn_left: u64 },
    End(Outcome),
}

impl RoundCtx<'_> {
    /// One chip's round under a debugger, from thread `start.0` with `start.1` left of its
    /// turn (a resumed round) or from its first thread.
    fn run_chip_debug(
        &self,
        chip: &mut Chip,
        start: Option<(usize, u64)>,
        dbg: &mut Debugger,
    ) -> (u64, Option<ChipStop>) {
        let mut executed = 0;
        let first = start.map_or(0, |s| s.0);
        for local in first..chip.harts.len() {
            let mut quantum = self.quantum.min(self.budget - executed);
            if let Some((l, left)) = start
                && l == local
            {
                quantum = left.min(quantum);
            }
            if quantum == 0 {
                break;
            }
            if !chip.runnable(local) {
                continue;
            }
            let (h, mut env) = self.thread(chip, local);
            let (n, stop) = exec::run_watched(h, &mut env, quantum, dbg);
            executed += n;
            match stop {
                Some(Stop::Paused) => return (executed, Some(ChipStop::Paused { local, turn_left: quantum - n })),
                Some(stop) => {
                    if let Some(o) = self.settle(chip, local, stop) {
                        return (executed, Some(ChipStop::End(o)));
                    }
                }
                None => {}
            }
        }
        (executed, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BoardConfig;
    use machrt_asm::link::LinkInput;
    use machrt_asm::{LinkOptions, assemble_source, link};

    /// Sixteen threads on two chips counting to 40, taking a ticket from their chip's atomic
    /// counter each turn (chips share no word, as the kernels' do not: chips run side by side
    /// on host workers): who gets which ticket depends on the schedule, so a change to it
    /// shows.
    const PROGRAM: &str = "
        .globl _start
_start: li a0, 0
        li a1, 40
        la a2, tickets
        csrr t1, rt.chip
        slli t1, t1, 2
        add a2, a2, t1
        csrr a4, mhartid
        slli a4, a4, 2
        la a5, mine
        add a5, a5, a4
loop:   addi a0, a0, 1
        li t0, 1
        amoadd.w a3, t0, (a2)
        add a6, a6, a3
        sw a6, 0(a5)
        blt a0, a1, loop
        li a0, 0
        li a7, 93
        ecall
        .data
tickets: .word 0, 0
mine:   .zero 64
";

    fn machine() -> (Machine, u32) {
        let a = assemble_source("t.s", PROGRAM).unwrap_or_else(|d| panic!("{}", d.render()));
        let linked = link(&[LinkInput { name: "t.s".into(), object: a.object }], &LinkOptions::default()).unwrap();
        let program = machrt_core::elf::parse(&linked.elf).unwrap();
        let loop_pc = linked.symbols.iter().find(|s| s.0 == "loop").unwrap().1;
        let mut config = BoardConfig::default().with_threads(16).unwrap();
        config.board.chips = 2;
        config.board.tms_per_chip = 2;
        config.board.tps_per_tm = 4;
        config.run.quantum = 7;
        (Machine::new(config, &program).unwrap(), loop_pc)
    }

    fn state(m: &Machine) -> Vec<([u32; 32], u32, u64)> {
        m.harts().map(|h| (h.x, h.pc, h.instret)).collect()
    }

    /// Paused at every pass of a breakpoint (and stepped a few times), the run ends as an
    /// undebugged one does: every thread's registers, the memory, the counts.
    #[test]
    fn pausing_and_stepping_change_no_result() {
        let (mut plain, _) = machine();
        let want = plain.run(&mut std::io::sink());
        let (mut m, loop_pc) = machine();
        let mut dbg = Debugger::default();
        dbg.breakpoints.insert(loop_pc + 8); // the amoadd
        let mut pauses = 0;
        let end = loop {
            match m.debug_run(&mut std::io::sink(), &mut dbg).unwrap() {
                Event::Paused(p) => {
                    pauses += 1;
                    let h = m.harts().find(|h| h.ids.tid == p.tid).unwrap();
                    assert_eq!(h.pc, p.pc, "the thread waits before the instruction it paused at");
                    if p.why == Why::Breakpoint {
                        assert_eq!(p.pc, loop_pc + 8);
                    }
                    // Now and then, step this thread or another.
                    if pauses % 97 == 0 {
                        let other = m.harts().nth(pauses % 16).unwrap();
                        let (tid, instret) = (other.ids.tid, other.instret);
                        dbg.step(tid, instret);
                    } else {
                        dbg.clear_step();
                    }
                }
                Event::Round => {}
                Event::Ended(o) => break o,
            }
        };
        assert_eq!(end, want);
        assert!(pauses >= 16 * 40, "{pauses} pauses: every pass of every thread");
        assert_eq!(state(&m), state(&plain));
        let (a, b) = (m.stats(), plain.stats());
        assert_eq!((a.instructions, &a.per_opcode, &a.per_thread), (b.instructions, &b.per_opcode, &b.per_thread));
        let words = |m: &Machine| (0..18).map(|i| m.mem.peek_word(0x8000_1000 + 4 * i)).collect::<Vec<_>>();
        assert_eq!(words(&m), words(&plain));
    }

    /// A single step runs the stepped thread one instruction and pauses it there.
    #[test]
    fn a_step_is_one_instruction_of_its_thread() {
        let (mut m, loop_pc) = machine();
        let mut dbg = Debugger::default();
        dbg.breakpoints.insert(loop_pc);
        let Event::Paused(p) = m.debug_run(&mut std::io::sink(), &mut dbg).unwrap() else { panic!("no pause") };
        dbg.breakpoints.clear();
        let mut pc = p.pc;
        for _ in 0..5 {
            let h = m.harts().find(|h| h.ids.tid == p.tid).unwrap();
            let instret = h.instret;
            dbg.step(p.tid, instret);
            let Event::Paused(s) = m.debug_run(&mut std::io::sink(), &mut dbg).unwrap() else { panic!("no step") };
            let h = m.harts().find(|h| h.ids.tid == p.tid).unwrap();
            assert_eq!((s.tid, s.why, h.instret), (p.tid, Why::Step, instret + 1));
            assert_eq!(h.pc, pc + 4, "straight-line code");
            pc = h.pc;
        }
        dbg.clear_step();
        assert_eq!(m.debug_run(&mut std::io::sink(), &mut dbg).unwrap(), Event::Ended(Outcome::Exited(0)));
    }

    /// A watched word pauses the thread that wrote it, after the store, at the next
    /// instruction; reads are watched apart from writes.
    #[test]
    fn a_watchpoint_pauses_after_the_access() {
        let (mut m, _) = machine();
        let mut dbg = Debugger::default();
        // `mine` of thread 3: the word after the two tickets, then three slots on.
        let slot = 0x8000_1000 + 8 + 3 * 4;
        dbg.watchpoints.push(Watchpoint { addr: slot, len: 4, read: false, write: true });
        let mut writes = 0;
        loop {
            match m.debug_run(&mut std::io::sink(), &mut dbg).unwrap() {
                Event::Paused(p) => {
                    assert_eq!((p.tid, p.why), (ThreadId(3), Why::Watch { addr: slot, write: true }));
                    let h = m.harts().find(|h| h.ids.tid == p.tid).unwrap();
                    // Paused after `sw a6, 0(a5)`: the word holds the thread's sum so far.
                    assert_eq!(m.mem.peek_word(slot), h.x[16]);
                    writes += 1;
                }
                Event::Round => {}
                Event::Ended(o) => {
                    assert_eq!(o, Outcome::Exited(0));
                    break;
                }
            }
        }
        assert_eq!(writes, 40, "one store a pass");
        // A read watch on the same word: nothing reads it.
        let (mut m, _) = machine();
        let mut dbg = Debugger::default();
        dbg.watchpoints.push(Watchpoint { addr: slot, len: 4, read: true, write: false });
        assert_eq!(m.debug_run(&mut std::io::sink(), &mut dbg).unwrap(), Event::Ended(Outcome::Exited(0)));
    }

    #[test]
    fn a_timed_run_cannot_be_debugged() {
        let (mut m, _) = machine();
        m.config.run.fidelity = Fidelity::Latency;
        assert!(m.debug_run(&mut std::io::sink(), &mut Debugger::default()).is_err());
    }
}
