//! Tests of `exec`.

use super::*;
use crate::hart::{ThreadId, ThreadIds};
use crate::stream::{Order, StreamUnit};
use proptest::prelude::*;

/// Calls `f` with a one-thread environment on `mem` whose code range is `code`'s.
fn with_env<R>(mem: &Memory, code: Arc<Code>, f: impl FnOnce(&mut Env) -> R) -> R {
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
        tohost: 0,
        out: &mut out,
        counts: &mut counts,
        code_range: range,
        latest_code: &latest,
        regions: &mut regions,
    };
    f(&mut env)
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
    /// instructions (traps into a handler, stops and jumps out of the code included).
    #[test]
    fn runs_whole_match_one_at_a_time(words in proptest::collection::vec((0..machrt_isa::INSTRUCTIONS.len(), any::<u32>()), 1..48), regs in proptest::array::uniform32(0u32..64), budget in 1u64..400) {
        let base = 0x8000_0000;
        let words: Vec<u32> = words.iter().map(|&(row, bits)| {
            let e = machrt_isa::INSTRUCTIONS[row].opcode.encoding();
            (bits & !e.mask) | e.bits
        }).collect();
        let setup = || {
            let mem = Memory::new();
            for (i, w) in words.iter().enumerate() {
                mem.write_bytes(base + 4 * i as u32, &w.to_le_bytes());
            }
            let code = Arc::new(Code::decode_from(&mem, base, 4 * words.len() as u32));
            let ids = ThreadIds { tid: ThreadId(0), tp: 0, tm: 0, chip: 0, ntp: 1, ntm: 1, nchips: 1 };
            let mut h = Hart::new(ids, base, 0xe000_0000, Arc::clone(&code));
            h.x = regs.map(|r| base + 4 * r);
            h.x[0] = 0;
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
            outcomes.push((n, stop, h.pc, h.x, h.f, h.instret, h.fflags, totals, mem.read_bytes(base, 4 * words.len())));
        }
        prop_assert_eq!(&outcomes[0], &outcomes[1]);
    }
}
