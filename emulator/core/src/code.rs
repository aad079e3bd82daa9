//! Decoded code: the executable segments decoded once into the compact [`Inst`] form, so the
//! interpreter indexes an array instead of decoding every fetch. `fence.i` builds a fresh copy
//! from memory for the thread that executes it (other threads keep theirs until their own
//! `fence.i`, as the ISA allows).
//!
//! Each decoded word also knows the straight-line run that starts at it: how many
//! instructions follow one another in memory from there up to a jump, the longest stretch the
//! functional interpreter may run per lookup. A taken branch or a trap leaves it early. Each
//! run is counted once however far it went ([`OpCounts`]).

use crate::memory::Memory;
use machrt_isa::encoding::{Inst, decode};
use machrt_isa::table::{Opcode, TimingClass};
use std::sync::Arc;

/// The longest run counted as one: a longer straight-line stretch is cut into runs of this
/// length counted from its end (its first run is the shorter), so that every instruction of a
/// run ends its chain at the same place.
pub const MAX_RUN: usize = 64;

/// A decoded code range; `None` marks words that are not instructions.
#[derive(Clone)]
pub struct Code {
    pub base: u32,
    pub insts: Vec<Option<Inst>>,
    /// `insts` without the option, each with its opcode's handler, for the functional loop:
    /// words that are not instructions hold a `fence.i` there, never run (their run length
    /// is 0).
    pub(crate) flat: Vec<crate::exec::Op>,
    /// `runs[i]`: the length of the straight-line run that starts at `insts[i]` (0 where it is
    /// not an instruction).
    pub runs: Vec<u8>,
}

/// How an instruction sits in a straight-line run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RunPlace {
    /// Any place: the next instruction follows it, or (a taken branch) the run ends there.
    Inside,
    /// Last: it goes elsewhere (jumps).
    Last,
    /// A run of its own: it reads or changes what a run keeps for its end (the retired
    /// instruction count read by CSRs and host services), or it may wait or replace the code.
    Alone,
}

/// Where `op` may stand in a run, from its timing class and effects in the table.
fn run_place(op: Opcode) -> RunPlace {
    let s = op.spec();
    if s.effects.waits {
        return RunPlace::Alone;
    }
    match s.class {
        TimingClass::Jump => RunPlace::Last,
        TimingClass::Csr | TimingClass::System | TimingClass::Fence => RunPlace::Alone,
        _ => RunPlace::Inside,
    }
}

/// The run lengths of `insts` (see [`Code::runs`]): each instruction's natural run (to the
/// jump or the word that ends it), with a stretch longer than [`MAX_RUN`] cut into runs of
/// that length counted from its end, so that a run from anywhere ends where the run from
/// each instruction in it ends (the last instruction of a run is the same from every start).
fn run_lengths(insts: &[Option<Inst>]) -> Vec<u8> {
    let mut natural = vec![0usize; insts.len()];
    for i in (0..insts.len()).rev() {
        let Some(inst) = insts[i] else { continue };
        let next = natural.get(i + 1).copied().unwrap_or(0);
        let next_alone = insts.get(i + 1).copied().flatten().is_some_and(|n| run_place(n.op) == RunPlace::Alone);
        natural[i] = match run_place(inst.op) {
            RunPlace::Inside if next > 0 && !next_alone => next + 1,
            _ => 1,
        };
    }
    natural.iter().map(|&n| if n == 0 { 0 } else { ((n - 1) % MAX_RUN + 1) as u8 }).collect()
}

impl Code {
    /// Decodes `[base, base + len)` from memory.
    pub fn decode_from(mem: &Memory, base: u32, len: u32) -> Code {
        let insts: Vec<Option<Inst>> = (0..len / 4).map(|i| decode(mem.peek_word(base + 4 * i))).collect();
        let runs = run_lengths(&insts);
        // An instruction its run goes on from gets the handler that goes on to the next
        // (which is then the next in `flat`); the others, the one that ends the chain.
        let flat = insts
            .iter()
            .zip(&runs)
            .map(|(i, &run)| {
                let inst = i.unwrap_or(Inst::new(Opcode::FenceI));
                if run > 1 { crate::exec::Op::going_on(inst) } else { crate::exec::Op::of(inst) }
            })
            .collect();
        Code { base, insts, flat, runs }
    }

    /// The decoded instruction at `pc`, if `pc` lies in this range.
    #[inline(always)]
    pub fn get(&self, pc: u32) -> Option<&Option<Inst>> {
        self.insts.get((pc.wrapping_sub(self.base) >> 2) as usize)
    }
}

/// [`OpCounts::add_run`] on counts lent out ([`OpCounts::take_runs`]).
#[inline(always)]
pub(crate) fn add_run(run_diff: &mut [u64], idx: usize, done: usize) {
    run_diff[idx] = run_diff[idx].wrapping_add(1);
    run_diff[idx + done] = run_diff[idx + done].wrapping_sub(1);
}

/// A chip's executed-instruction counts by opcode. Single instructions are counted by opcode.
/// Straight-line runs of the chip's code are counted in a difference array, up at the index of
/// their first executed instruction and down just past their last, and folded into opcodes
/// when read: the interpreter pays two updates of one array a run instead of an increment an
/// instruction, however far the run went.
/// Words of padding after each count array: the chips' counts are written by different host
/// workers, and padding past a cache line (and the line the hardware prefetches beside it)
/// keeps one chip's arrays off the lines of another's.
const PAD: usize = 16;

#[derive(Clone)]
pub struct OpCounts {
    by_op: Vec<u64>,
    /// The code the run counts index (the first a thread ran; a thread that replaced its code
    /// with `fence.i` is counted instruction by instruction).
    code: Option<Arc<Code>>,
    /// Per instruction: runs that began there less runs that ended just before it (modulo
    /// 2^64: the running sum over the code is what counts).
    run_diff: Vec<u64>,
}

impl OpCounts {
    pub fn new(opcodes: usize) -> OpCounts {
        OpCounts { by_op: vec![0; opcodes + PAD], code: None, run_diff: Vec::new() }
    }

    /// One execution of `op`.
    #[inline(always)]
    pub fn add(&mut self, op: Opcode) {
        self.by_op[op as usize] += 1;
    }

    /// Takes back one execution of `op` (an instruction that waited and will be retried).
    pub fn take_back(&mut self, op: Opcode) {
        self.by_op[op as usize] -= 1;
    }

    /// Whether runs of `code` can be counted here (adopting it if no code is yet).
    #[inline(always)]
    pub fn counts_runs_of(&mut self, code: &Arc<Code>) -> bool {
        match &self.code {
            Some(c) => Arc::ptr_eq(c, code),
            None => {
                self.run_diff = vec![0; code.insts.len() + 1 + PAD];
                self.code = Some(Arc::clone(code));
                true
            }
        }
    }

    /// One execution of the `done` (at least one) instructions of the adopted code from
    /// instruction `idx` on.
    #[inline(always)]
    pub fn add_run(&mut self, idx: usize, done: usize) {
        add_run(&mut self.run_diff, idx, done);
    }

    /// The run counts, lent to a loop that holds them for its length ([`add_run`]), so that
    /// it need not read them through its caller's state after every handler; they must come
    /// back ([`OpCounts::put_runs`]) before anything else counts or reads.
    pub(crate) fn take_runs(&mut self) -> Vec<u64> {
        std::mem::take(&mut self.run_diff)
    }

    pub(crate) fn put_runs(&mut self, runs: Vec<u64>) {
        self.run_diff = runs;
    }

    /// Executions per opcode (the table's order).
    pub fn totals(&self) -> Vec<u64> {
        let mut t = self.by_op[..self.by_op.len() - PAD].to_vec();
        if let Some(code) = &self.code {
            // Runs covering instruction i: those that began at or before it, less those
            // that ended before it.
            let mut covering = 0u64;
            for (inst, &d) in code.insts.iter().zip(&self.run_diff) {
                covering = covering.wrapping_add(d);
                if let Some(inst) = inst {
                    t[inst.op as usize] += covering;
                }
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use machrt_isa::encoding::encode;

    fn code_of(ops: &[Option<Opcode>]) -> Code {
        let mem = Memory::new();
        for (i, op) in ops.iter().enumerate() {
            let word = op.map_or(0, |op| {
                let mut inst = Inst::new(op);
                inst.imm = if matches!(op, Opcode::Beq | Opcode::Jal) { 8 } else { 0 };
                encode(&inst).expect("encodable")
            });
            mem.write_bytes(0x8000_0000 + 4 * i as u32, &word.to_le_bytes());
        }
        Code::decode_from(&mem, 0x8000_0000, 4 * ops.len() as u32)
    }

    #[test]
    fn runs_end_at_jumps_stand_alone_at_csrs_and_stop_at_undecoded_words() {
        use Opcode::*;
        let c = code_of(&[Some(Addi), Some(Lw), Some(Beq), Some(Add), Some(Csrrs), Some(Add), None, Some(Jal)]);
        assert_eq!(c.runs, vec![4, 3, 2, 1, 1, 1, 0, 1]);
        let j = code_of(&[Some(Addi), Some(Jal), Some(Add)]);
        assert_eq!(j.runs, vec![2, 1, 1], "a jump ends its run");
        // A longer stretch is cut into runs of MAX_RUN from its end: every run from
        // anywhere ends at the same places.
        let long = code_of(&[Some(Addi); MAX_RUN + 3]);
        assert_eq!(long.runs[0], 3);
        assert_eq!(long.runs[2], 1);
        assert_eq!(long.runs[3] as usize, MAX_RUN);
        assert_eq!(long.runs[MAX_RUN + 2], 1);
        // The handlers that go on to the next instruction are exactly those of instructions
        // a run goes on from, and the last word's never does (the chain relies on it).
        for c in [&c, &j, &long] {
            for (op, &run) in c.flat.iter().zip(&c.runs) {
                assert_eq!(op.goes_on(), run > 1);
            }
            assert!(!c.flat.last().expect("code").goes_on());
        }
    }

    #[test]
    fn folded_runs_count_each_of_their_instructions() {
        use Opcode::*;
        let c = Arc::new(code_of(&[Some(Addi), Some(Addi), Some(Beq), Some(Add)]));
        let mut n = OpCounts::new(machrt_isa::table::INSTRUCTIONS.len());
        assert!(n.counts_runs_of(&c));
        assert!(!n.counts_runs_of(&Arc::new((*c).clone())), "another copy is counted one by one");
        n.add_run(0, 3); // left at the taken branch
        n.add_run(0, 4);
        n.add_run(1, 3);
        n.add_run(3, 1);
        n.add_run(1, 1); // a trap at the second instruction
        n.add(Addi);
        let t = n.totals();
        assert_eq!((t[Addi as usize], t[Beq as usize], t[Add as usize]), (7, 3, 3));
    }
}
