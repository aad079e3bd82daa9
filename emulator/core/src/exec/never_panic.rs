//! Tests of `exec`.

use super::*;
use crate::hart::{ThreadId, ThreadIds};
use crate::stream::{Order, StreamUnit};
use proptest::prelude::*;

/// Calls `f` with a one-thread environment on `mem` whose code range is `code`'s.
fn with_env<R>(mem: &Memory, code: Arc<Code>, f: impl FnOnce(&mut Env) -> R) -> R {
    with_env_tohost(mem, code, 0, f)
}

/// [`with_env`] with a `tohost` address.
fn with_env_tohost<R>(mem: &Memory, code: Arc<Code>, tohost: u32, f: impl FnOnce(&mut Env) -> R) -> R {
    let mut stream = StreamUnit::new(0, 1, 1, 4, Order::BreadthFirst, 16);
    let range = (code.base, 4 * code.insts.len() as u32);
    let latest = Mutex::new(code);
    let mut out = Vec::new();
    let mut counts = crate::code::OpCounts::new(machrt_isa::INSTRUCTIONS.len());
    let mut regions = std::collections::BTreeMap::new();
    let mut env = Env {
        mem,
        stream: &mut stream,
        local: 0,
        live: 1,
        tohost,
        out: &mut out,
        counts: &mut counts,
        code_range: range,
        latest_code: &latest,
        regions: &mut regions,
    };
    f(&mut env)
}

/// Memory holding `words` at 0x8000_0000, and their decoded code.
fn program(words: &[u32]) -> (Memory, Arc<Code>) {
    let base = 0x8000_0000;
    let mem = Memory::new();
    for (i, w) in words.iter().enumerate() {
        mem.write_bytes(base + 4 * i as u32, &w.to_le_bytes());
    }
    let code = Arc::new(Code::decode_from(&mem, base, 4 * words.len() as u32));
    (mem, code)
}

/// Thread `tid` of `threads` on one chip, at `pc` in `code`.
fn hart(code: &Arc<Code>, tid: u32, threads: u32, pc: u32) -> Hart {
    let ids = ThreadIds { tid: ThreadId(tid), tp: tid, tm: 0, chip: 0, ntp: threads, ntm: 1, nchips: 1 };
    Hart::new(ids, pc, 0xe000_0000, Arc::clone(code))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(256)))]

    /// Any decodable word, on any register values and with memory or without, executes
    /// to a next PC, a trap or a stop: never a panic.
    #[test]
    fn any_instruction_on_any_state(row in 0..machrt_isa::INSTRUCTIONS.len(), bits in any::<u32>(), regs in proptest::array::uniform32(any::<u32>()), handler in any::<bool>()) {
        // A word of this row with random field values (reserved rounding modes aside).
        let e = machrt_isa::INSTRUCTIONS[row].opcode.encoding();
        let word = (bits & !e.mask) | e.bits;
        let Some(inst) = decode(word) else { return Ok(()) };
        let mem = Memory::new();
        mem.write_bytes(0x8000_0000, &word.to_le_bytes());
        let code = Arc::new(Code::decode_from(&mem, 0x8000_0000, 4));
        let ids = ThreadIds { tid: ThreadId(0), tp: 0, tm: 0, chip: 0, ntp: 1, ntm: 1, nchips: 1 };
        let mut h = Hart::new(ids, 0x8000_0000, 0xe000_0000, Arc::clone(&code));
        h.x = regs;
        h.x[0] = 0;
        h.f = regs;
        h.frm = (regs[1] & 7) as u8;
        if handler {
            h.csr.mtvec = 0x8000_0000;
        }
        with_env(&mem, code, |env| step(&mut h, env, inst));
        prop_assert_eq!(h.x[0], 0);
    }

    /// The functional loop, which runs and counts straight-line runs whole, ends in the same
    /// state with the same counts as the one-at-a-time loop, on random programs of any
    /// instructions (traps into a handler, stops and jumps out of the code included). The
    /// registers hold addresses in the code and in a page not yet allocated, and any float
    /// bits, so that the handlers' fast ways and the full way they fall back to both run.
    #[test]
    fn runs_whole_match_one_at_a_time(words in proptest::collection::vec((0..machrt_isa::INSTRUCTIONS.len(), any::<u32>()), 1..48), regs in proptest::array::uniform32(0u32..128), fregs in proptest::array::uniform32(any::<u32>()), budget in 1u64..400) {
        let base = 0x8000_0000;
        let words: Vec<u32> = words.iter().map(|&(row, bits)| {
            let e = machrt_isa::INSTRUCTIONS[row].opcode.encoding();
            (bits & !e.mask) | e.bits
        }).collect();
        let setup = || {
            let (mem, code) = program(&words);
            let mut h = hart(&code, 0, 1, base);
            h.x = regs.map(|r| if r < 64 { base + 4 * r } else { base + 0x1_0000 + 4 * (r - 64) });
            h.x[0] = 0;
            h.f = fregs;
            h.csr.mtvec = base;
            (mem, code, h)
        };
        let mut outcomes = Vec::new();
        for whole in [true, false] {
            let (mem, code, mut h) = setup();
            let ((n, stop), totals) = with_env(&mem, code, |env| {
                let ran = if whole { run(&mut h, env, budget) } else { run_watched(&mut h, env, budget, &mut NoWatch) };
                (ran, env.counts.totals())
            });
            let data = (mem.read_bytes(base, 4096), mem.read_bytes(base + 0x1_0000, 4096));
            outcomes.push((n, stop, h.pc, h.x, h.f, h.instret, h.fflags, totals, data));
        }
        prop_assert_eq!(&outcomes[0], &outcomes[1]);
    }
}

/// An instruction `op` with fields `rd`, `rs1`, `rs2`, `imm` and rounding mode `rm`, encoded.
fn word(op: O, rd: u8, rs1: u8, rs2: u8, imm: i32, rm: u8) -> u32 {
    let inst = Inst { rd, rs1, rs2, imm, rm, ..Inst::new(op) };
    machrt_isa::encoding::encode(&inst).expect("a valid test instruction")
}

/// Runs `words` at 0x8000_0000 both ways (the functional loop's chained handlers with
/// their fast ways, and one instruction at a time through the full way) with `x1` = an
/// allocated data address, `x2`/`x3` = addresses in pages not yet allocated and `x5` a
/// value; asserts both end alike and returns the functional loop's state and memory.
fn both_ways(words: &[u32], tohost: u32) -> (Option<Stop>, Hart, Vec<u8>) {
    let base = 0x8000_0000;
    let mut outcomes = Vec::new();
    for whole in [true, false] {
        let (mem, code) = program(words);
        let mut h = hart(&code, 0, 1, base);
        (h.x[1], h.x[2], h.x[3], h.x[5]) = (base + 0x800, base + 0x1_0000, base + 0x2_0000, 0x1234_5678);
        let ((n, stop), totals) = with_env_tohost(&mem, code, tohost, |env| {
            let ran = if whole { run(&mut h, env, 1000) } else { run_watched(&mut h, env, 1000, &mut NoWatch) };
            (ran, env.counts.totals())
        });
        let data =
            [mem.read_bytes(base, 4096), mem.read_bytes(base + 0x1_0000, 4096), mem.read_bytes(base + 0x2_0000, 16)]
                .concat();
        outcomes.push((n, stop, h, totals, data));
    }
    let (b, a) = (outcomes.pop().unwrap(), outcomes.pop().unwrap());
    assert_eq!(
        (a.0, &a.1, a.2.pc, a.2.x, a.2.f, a.2.instret, a.2.fflags, &a.3, &a.4),
        (b.0, &b.1, b.2.pc, b.2.x, b.2.f, b.2.instret, b.2.fflags, &b.3, &b.4)
    );
    (a.1, a.2, a.4)
}

/// Every way a handler's fast way gives up (a misaligned access, a page not allocated, a
/// reservation held, a store to tohost, a float operation off round-to-nearest-even or on
/// special operands, a misaligned Xrt record) ends as the one-at-a-time loop ends, and the
/// common ways do what they should.
#[test]
fn handlers_fast_ways_fall_back_to_the_full_way() {
    let (rne, rtz, dynamic) = (0, 1, machrt_isa::encoding::ROUND_DYN);
    let mut p = vec![
        word(O::Sw, 0, 1, 5, 0, 0),   // aligned, allocated: the fast way
        word(O::Sw, 0, 1, 5, 9, 0),   // misaligned
        word(O::Sw, 0, 2, 5, 4, 0),   // a page not yet allocated
        word(O::Lw, 6, 2, 0, 4, 0),   // then read back the fast way
        word(O::Lw, 7, 1, 0, 9, 0),   // misaligned load
        word(O::Lw, 8, 3, 0, 0, 0),   // an unallocated page reads as zero
        word(O::Lh, 9, 1, 0, 2, 0),   // aligned halfword
        word(O::Lbu, 10, 1, 0, 3, 0), // byte
        word(O::Sb, 0, 1, 5, 17, 0),  // byte store (the full way)
        word(O::Sh, 0, 1, 5, 22, 0),  // halfword store
        word(O::LrW, 11, 1, 0, 0, 0), // a reservation makes a word store take the full
        word(O::Sw, 0, 1, 5, 0, 0),   // way, which keeps the thread's own (below: another's)
        word(O::ScW, 12, 1, 5, 0, 0),
        word(O::FmvWX, 1, 5, 0, 0, 0), // f1: a normal value
        word(O::FmvWX, 2, 0, 0, 0, 0), // f2: zero
        word(O::Lui, 13, 0, 0, 0x3f80_0000, 0),
        word(O::FmvWX, 12, 13, 0, 0, 0),     // f12: 1.0
        word(O::FaddS, 13, 1, 12, 0, rne),   // inexact: NX
        word(O::FaddS, 3, 1, 1, 0, rne),     // fast
        word(O::FaddS, 4, 1, 1, 0, rtz),     // off round-to-nearest-even
        word(O::FdivS, 5, 1, 2, 0, dynamic), // division by zero: DZ, the full way
        word(O::FdivS, 6, 2, 2, 0, rne),     // 0/0: NaN, NV
        word(O::FmulS, 7, 5, 1, 0, rne),     // infinity times a value
        word(O::FsqrtS, 8, 1, 0, 0, rne),
        word(O::FsubS, 9, 3, 1, 0, rne),
        word(O::FcvtSW, 10, 5, 0, 0, rne),
        word(O::FcvtSWu, 11, 5, 0, 0, rtz),
        word(O::Sw, 0, 2, 5, 8, 0), // to tohost: the thread stops
    ];
    let tohost = 0x8001_0008;
    let (stop, h, data) = both_ways(&p, tohost);
    assert_eq!(stop, Some(Stop::Tohost(0x1234_5678)));
    assert_eq!(h.pc, 0x8000_0000 + 4 * p.len() as u32, "past the store to tohost");
    let word_at = |off: usize| u32::from_le_bytes(data[off..off + 4].try_into().unwrap());
    assert_eq!(word_at(0x800), 0x1234_5678);
    assert_eq!(word_at(4096 + 4), 0x1234_5678);
    assert_eq!((h.x[6], h.x[8], h.x[12]), (0x1234_5678, 0, 0), "read back, zero page, sc.w held");
    assert_eq!(h.f[13], 0x3f80_0000, "1.0 + a tiny value");
    assert_eq!(h.f[3], (f32::from_bits(0x1234_5678) * 2.0).to_bits());
    assert_eq!(h.f[6], crate::fpu::CANONICAL_NAN);
    assert_ne!(h.fflags & crate::fpu::DZ, 0);
    // A misaligned Xrt record: an unhandled trap.
    p.pop();
    p.push(word(O::Addi, 4, 1, 0, 2, 0));
    p.push(word(O::RtBox, 13, 4, 0, 0, 0));
    let (stop, _, _) = both_ways(&p, 0);
    assert!(matches!(stop, Some(Stop::Fault(_))), "{stop:?}");
}

/// A word store by the functional loop breaks another thread's reservation on its word.
#[test]
fn a_store_in_the_functional_loop_breaks_another_threads_reservation() {
    let base = 0x8000_0000;
    let words = [word(O::LrW, 11, 1, 0, 0, 0), word(O::ScW, 14, 1, 5, 0, 0), word(O::Sw, 0, 1, 5, 0, 0)];
    let (mem, code) = program(&words);
    let thread = |tid: u32, pc: u32| {
        let mut h = hart(&code, tid, 2, pc);
        (h.x[1], h.x[5]) = (base + 0x800, 7);
        h
    };
    let (mut a, mut b) = (thread(0, base), thread(1, base + 8));
    let step_one = |h: &mut Hart| with_env(&mem, Arc::clone(&code), |env| run(h, env, 1));
    step_one(&mut a); // lr.w
    step_one(&mut b); // the other thread's sw to the word
    step_one(&mut a); // sc.w
    assert_eq!(a.x[14], 1, "the reservation was broken");
}
