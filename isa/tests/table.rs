//! Invariants of the instruction table and round trips of encode/decode/format.

use machrt_isa::alias::ALIASES;
use machrt_isa::encoding::{ImmKind, imm_range, parse_pattern};
use machrt_isa::table::Field;
use machrt_isa::{FormatOptions, INSTRUCTIONS, Inst, Opcode, decode, encode, format};
use proptest::prelude::*;
use std::collections::BTreeSet;

#[test]
fn every_pattern_covers_32_bits_with_fields_at_their_positions() {
    for r in INSTRUCTIONS {
        let e = parse_pattern(r.pattern).unwrap_or_else(|e| panic!("{}: {}", r.mnemonic, e.0));
        let mut covered = e.mask;
        for f in &e.fields {
            let (lo, w) = f.position();
            let bits = (((1u64 << w) - 1) as u32) << lo;
            assert_eq!(covered & bits, 0, "{}: field {} overlaps", r.mnemonic, f.name());
            covered |= bits;
        }
        assert_eq!(covered, u32::MAX, "{}: bits not accounted for", r.mnemonic);
        assert_eq!(e.bits & !e.mask, 0);
        assert_eq!(e.bits & 3, 3, "{}: 32-bit encodings end in 11", r.mnemonic);
    }
}

#[test]
fn operands_reach_exactly_the_pattern_fields() {
    for r in INSTRUCTIONS {
        let e = r.opcode.encoding();
        let mut from_ops: Vec<Field> = r.operands.iter().flat_map(|o| o.fields().iter().copied()).collect();
        if e.has(Field::Aq) {
            from_ops.extend([Field::Aq, Field::Rl]); // spelled as a mnemonic suffix
        }
        let a: BTreeSet<Field> = from_ops.iter().copied().collect();
        let b: BTreeSet<Field> = e.fields.iter().copied().collect();
        assert_eq!(a, b, "{}", r.mnemonic);
        // Each field is reached once, except rs1 which MemI/MemS/Amo share with nothing else.
        assert_eq!(a.len(), from_ops.len(), "{}: a field is reached twice", r.mnemonic);
    }
}

#[test]
fn no_two_rows_overlap_and_mnemonics_are_unique() {
    for (i, a) in INSTRUCTIONS.iter().enumerate() {
        assert_eq!(a.opcode as usize, i);
        for b in &INSTRUCTIONS[i + 1..] {
            let (ea, eb) = (a.opcode.encoding(), b.opcode.encoding());
            let common = ea.mask & eb.mask;
            assert_ne!(ea.bits & common, eb.bits & common, "{} and {} overlap", a.mnemonic, b.mnemonic);
            assert_ne!(a.mnemonic, b.mnemonic);
        }
    }
}

#[test]
fn aliases_name_real_rows_and_printed_ones_do_not_shadow_rows() {
    for a in ALIASES {
        let e = a.base.encoding();
        for op in a.operands {
            for f in op.fields() {
                assert!(e.has(*f), "alias {} uses {} which {} lacks", a.mnemonic, f.name(), a.base.mnemonic());
            }
        }
        if a.print {
            // A printed alias must not take the name of a row with a different meaning.
            if let Some(op) = machrt_isa::opcode_by_mnemonic(a.mnemonic) {
                assert_eq!(op, a.base, "alias {}", a.mnemonic);
            }
        }
    }
}

#[test]
fn isa_md_is_up_to_date() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/ISA.md");
    let want = machrt_isa::doc::isa_markdown();
    if std::env::var_os("MACHRT_BLESS").is_some() {
        std::fs::write(path, &want).unwrap();
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(have == want, "isa/ISA.md drifted from the table; refresh with MACHRT_BLESS=1 cargo test -p machrt-isa");
}

fn arb_inst() -> impl Strategy<Value = Inst> {
    (0..INSTRUCTIONS.len(), any::<[u8; 4]>(), any::<i32>(), 0u8..6, any::<bool>(), any::<bool>()).prop_map(
        |(i, regs, imm, rm, aq, rl)| {
            let op = INSTRUCTIONS[i].opcode;
            let e = op.encoding();
            let mut inst = Inst::new(op);
            let has = |f| e.has(f);
            if has(Field::Rd) {
                inst.rd = regs[0] & 31;
            }
            if has(Field::Rs1) || has(Field::Zimm) {
                inst.rs1 = regs[1] & 31;
            }
            if has(Field::Rs2) {
                inst.rs2 = regs[2] & 31;
            }
            if has(Field::Rs3) {
                inst.rs3 = regs[3] & 31;
            }
            if has(Field::Rm) {
                inst.rm = [0, 1, 2, 3, 4, 7][rm as usize];
            }
            if has(Field::Aq) {
                inst.aq = aq;
                inst.rl = rl;
            }
            let (min, max, align) = imm_range(e.imm);
            if e.imm != ImmKind::None {
                let span = (max - min) / align + 1;
                inst.imm = (min + (i64::from(imm).rem_euclid(span)) * align) as i32;
            }
            inst
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn encode_decode_round_trip(inst in arb_inst()) {
        let word = encode(&inst).unwrap();
        prop_assert_eq!(decode(word), Some(inst));
    }

    #[test]
    fn decoding_any_word_never_panics_and_re_encodes(word in any::<u32>()) {
        if let Some(inst) = decode(word) {
            prop_assert_eq!(encode(&inst).unwrap(), word);
            let _ = format(&inst, FormatOptions { aliases: true, pc: Some(0x8000_0000) });
        }
    }
}

#[test]
fn known_encodings() {
    let w = |op: Opcode, f: &dyn Fn(&mut Inst)| {
        let mut i = Inst::new(op);
        f(&mut i);
        encode(&i).unwrap()
    };
    assert_eq!(
        w(Opcode::Addi, &|i| {
            i.rd = 10;
            i.imm = 5
        }),
        0x0050_0513
    );
    assert_eq!(
        w(Opcode::Lui, &|i| {
            i.rd = 10;
            i.imm = 0x12345 << 12
        }),
        0x1234_5537
    );
    assert_eq!(w(Opcode::FenceTso, &|_| {}), 0x8330_000f);
    assert_eq!(w(Opcode::Fence, &|i| i.imm = 0xff), 0x0ff0_000f);
    assert_eq!(decode(0x0000_0000), None);
    assert_eq!(decode(0xffff_ffff), None);
}

#[test]
fn each_row_states_its_memory_ray_and_wait_effects() {
    use machrt_isa::table::{BOX_PAIR_BYTES, Extension, Mem, RayUse, TRIANGLE_BYTES, TimingClass};
    for r in INSTRUCTIONS {
        let fx = r.effects;
        let memory_class = matches!(
            r.class,
            TimingClass::Load | TimingClass::FpLoad | TimingClass::Store | TimingClass::FpStore | TimingClass::Atomic
        );
        // The width a load or store names in its semantics (`mem8[`, `mem16[`, `mem32[`).
        let width = ["mem8[", "mem16[", "mem32["].iter().position(|w| r.semantics.contains(w)).map(|k| 1u8 << k);
        match fx.mem {
            Mem::Load(n) => {
                assert!(matches!(r.class, TimingClass::Load | TimingClass::FpLoad), "{}", r.mnemonic);
                assert_eq!(Some(n), width, "{}: the width its semantics name", r.mnemonic);
            }
            Mem::Store(n) => {
                assert!(matches!(r.class, TimingClass::Store | TimingClass::FpStore), "{}", r.mnemonic);
                assert_eq!(Some(n), width, "{}: the width its semantics name", r.mnemonic);
            }
            Mem::Atomic => assert_eq!(r.class, TimingClass::Atomic, "{}", r.mnemonic),
            Mem::Record(n) => {
                let want = if r.class == TimingClass::RayBox { BOX_PAIR_BYTES } else { TRIANGLE_BYTES };
                assert!(matches!(r.class, TimingClass::RayBox | TimingClass::RayTri), "{}", r.mnemonic);
                assert_eq!(n, want, "{}", r.mnemonic);
            }
            Mem::Nothing => assert!(
                !memory_class && !matches!(r.class, TimingClass::RayBox | TimingClass::RayTri),
                "{} touches memory but says nothing",
                r.mnemonic
            ),
        }
        // Every Xrt instruction works on the ray state; nothing else touches it.
        assert_eq!(fx.ray != RayUse::Untouched, r.ext == Extension::Xrt, "{}", r.mnemonic);
        // Those that set it say so in their semantics ("ray." on the left of an assignment, or
        // the hit, what goes to or into the ray state).
        if fx.ray == RayUse::ReadWrite {
            let s = r.semantics;
            assert!(
                s.contains("ray.") || s.contains("hit =") || s.contains("ray state") || s.contains("ray's hit"),
                "{}: writes the ray state but its semantics do not say how",
                r.mnemonic
            );
        }
        // Only rt.fetch and rt.sync wait for the stream hardware.
        assert_eq!(fx.waits, matches!(r.opcode, Opcode::RtFetch | Opcode::RtSync), "{}", r.mnemonic);
    }
}
