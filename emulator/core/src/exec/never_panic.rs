//! Tests of `exec`.

use super::*;
use crate::hart::{ThreadId, ThreadIds};
use crate::stream::{Order, StreamUnit};
use proptest::prelude::*;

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
        let mut stream = StreamUnit::new(0, 1, 1, 4, Order::BreadthFirst, 16);
        let latest = Mutex::new(code);
        let mut out = Vec::new();
        let mut counts = vec![0; machrt_isa::INSTRUCTIONS.len()];
        let mut regions = std::collections::BTreeMap::new();
        let mut env = Env {
            mem: &mem,
            stream: &mut stream,
            local: 0,
            live: 1,
            tohost: 0,
            out: &mut out,
            op_counts: &mut counts,
            code_range: (0x8000_0000, 4),
            latest_code: &latest,
            regions: &mut regions,
        };
        let _ = step(&mut h, &mut env, inst);
        prop_assert_eq!(h.x[0], 0);
    }
}
