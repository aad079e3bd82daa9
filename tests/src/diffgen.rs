//! A seeded generator of random straight-line programs for differential testing against QEMU:
//! every base instruction (RV32IMAF, forward branches and jumps that skip one instruction,
//! loads, stores and atomics on a scratch block), edge-case operands (0, -1, INT_MIN, NaNs,
//! infinities, subnormals, ...), random static and dynamic rounding modes. After each sequence
//! the program saves every register, fcsr and the scratch block to its signature.

use machrt_isa::format::{FormatOptions, format};
use machrt_isa::table::{Extension, INSTRUCTIONS, Opcode, Operand, TimingClass};
use machrt_isa::{Inst, encode};

/// A small PCG32 (seeded, reproducible).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut r = Rng(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407));
        r.next_u32();
        r
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let x = (((old >> 18) ^ old) >> 27) as u32;
        x.rotate_right((old >> 59) as u32)
    }
    pub fn below(&mut self, n: u32) -> u32 {
        ((u64::from(self.next_u32()) * u64::from(n)) >> 32) as u32
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[self.below(v.len() as u32) as usize]
    }
}

const INT_EDGES: &[u32] =
    &[0, 1, 2, 0xffff_ffff, 0x8000_0000, 0x7fff_ffff, 0x8000_0001, 0xffff_fffe, 31, 32, 0xffff_f800, 0x7ff];
const FP_EDGES: &[u32] = &[
    0x0000_0000,
    0x8000_0000,
    0x3f80_0000,
    0xbf80_0000,
    0x7f80_0000,
    0xff80_0000,
    0x7fc0_0000,
    0x7f80_0001,
    0xffc0_0001,
    0x0000_0001,
    0x807f_ffff,
    0x0080_0000,
    0x7f7f_ffff,
    0xff7f_ffff,
    0x3eaa_aaab,
    0x4f00_0000,
    0xcf00_0000,
    0x4f80_0000,
    0x3f00_0000,
    0x4040_0000,
    0x3400_0000,
    0x4b80_0001,
];

/// Integer registers the sequences may write: not ra (x1), sp (x2, which differs between
/// environments), the scratch base (x26) or the signature pointer (x27).
fn writable() -> Vec<u8> {
    (3..=31).filter(|r| *r != 26 && *r != 27).collect()
}

fn int_value(r: &mut Rng) -> u32 {
    if r.below(3) == 0 { r.next_u32() } else { r.pick(INT_EDGES) }
}

fn fp_value(r: &mut Rng) -> u32 {
    match r.below(4) {
        0 => r.next_u32(),
        1 => (r.next_u32() & 0x807f_ffff) | ((120 + r.below(16)) << 23),
        _ => r.pick(FP_EDGES),
    }
}

/// Opcodes the generator uses: the base ISA without CSRs, system instructions or jalr.
pub fn opcodes() -> Vec<Opcode> {
    INSTRUCTIONS
        .iter()
        .filter(|s| matches!(s.ext, Extension::I | Extension::M | Extension::A | Extension::F))
        .filter(|s| !matches!(s.class, TimingClass::Csr | TimingClass::System))
        .filter(|s| !matches!(s.opcode, Opcode::Jalr | Opcode::FenceTso))
        .map(|s| s.opcode)
        .collect()
}

fn random_inst(r: &mut Rng, op: Opcode) -> Inst {
    let w = writable();
    let mut i = Inst::new(op);
    let spec = op.spec();
    let mem_size = match op {
        Opcode::Lb | Opcode::Lbu | Opcode::Sb => 1,
        Opcode::Lh | Opcode::Lhu | Opcode::Sh => 2,
        _ => 4,
    };
    for operand in spec.operands {
        match operand {
            Operand::Xd => i.rd = if r.below(16) == 0 { 0 } else { r.pick(&w) },
            Operand::Xs1 => i.rs1 = r.pick(&w),
            Operand::Xs2 => i.rs2 = r.pick(&w),
            Operand::Fd => i.rd = r.below(32) as u8,
            Operand::Fs1 => i.rs1 = r.below(32) as u8,
            Operand::Fs2 => i.rs2 = r.below(32) as u8,
            Operand::Fs3 => i.rs3 = r.below(32) as u8,
            Operand::ImmI => {
                i.imm =
                    if r.below(2) == 0 { r.pick(&[0, 1, -1, 2047, -2048, 31, 32]) } else { r.below(4096) as i32 - 2048 }
            }
            Operand::ImmU => i.imm = (r.next_u32() & 0xffff_f000) as i32,
            Operand::Shamt => i.imm = r.below(32) as i32,
            Operand::MemI | Operand::MemS => {
                i.rs1 = 26;
                i.imm = (r.below(64 / mem_size) * mem_size) as i32;
            }
            Operand::Amo => i.rs1 = 26,
            Operand::Rm => i.rm = r.pick(&[0, 1, 2, 3, 4, 7, 7, 7]),
            Operand::BOff | Operand::JOff => i.imm = 8,
            Operand::Pred | Operand::Succ => i.imm = 0xff,
            Operand::Csr | Operand::Zimm => unreachable!("no CSR instructions are generated"),
        }
    }
    if matches!(op, Opcode::LrW | Opcode::ScW | Opcode::AmoswapW) || spec.class == TimingClass::Atomic {
        i.aq = r.below(2) == 0;
        i.rl = r.below(2) == 0;
    }
    debug_assert!(encode(&i).is_ok(), "{op:?}");
    i
}

/// Signature words each sequence saves: the writable integer registers, 32 FP registers,
/// fcsr and the 16 scratch words.
pub const WORDS_PER_SEQUENCE: usize = 27 + 32 + 1 + 16;

/// The assembly text of a program of `sequences` random sequences of `len` instructions
/// each, to be linked with tests/conformance/common.s's entry and one environment file.
pub fn program(seed: u64, sequences: usize, len: usize) -> String {
    let mut r = Rng::new(seed);
    let ops = opcodes();
    let mut s = String::new();
    s += "\t.include \"common.s\"\ntest_main:\n\tsw ra, saved_ra, t0\n\tla x26, scratch\n";
    for _ in 0..sequences {
        for k in 0..16 {
            s += &format!("\tli t0, {:#x}\n\tsw t0, {}(x26)\n", int_value(&mut r), 4 * k);
        }
        for reg in writable() {
            s += &format!("\tli x{reg}, {:#x}\n", int_value(&mut r));
        }
        for f in 0..32 {
            s += &format!("\tli t0, {:#x}\n\tfmv.w.x f{f}, t0\n", fp_value(&mut r));
        }
        // A random frm (0..4) and cleared flags.
        s += &format!("\tcsrwi fflags, 0\n\tcsrwi frm, {}\n", r.below(5));
        s += &format!("\tli t0, {:#x}\n", int_value(&mut r));
        for _ in 0..len {
            let op = r.pick(&ops);
            let text = |i: &Inst| format(i, FormatOptions { aliases: false, pc: None }).to_string();
            if matches!(op, Opcode::LrW | Opcode::ScW) {
                // Only a constrained pair (lr.w directly followed by sc.w) has one defined
                // outcome; a lone sc.w depends on the implementation's reservation policy.
                s += &format!(
                    "\t{}\n\t{}\n",
                    text(&random_inst(&mut r, Opcode::LrW)),
                    text(&random_inst(&mut r, Opcode::ScW))
                );
            } else {
                s += &format!("\t{}\n", text(&random_inst(&mut r, op)));
            }
        }
        // Branch and jump targets skip one instruction: make sure one follows.
        s += "\tnop\n";
        for reg in writable() {
            s += &format!("\tsave x{reg}\n");
        }
        for f in 0..32 {
            s += &format!("\tfmv.x.w t0, f{f}\n\tsave t0\n");
        }
        s += "\tcsrr t0, fcsr\n\tsave t0\n";
        for k in 0..16 {
            s += &format!("\tlw t0, {}(x26)\n\tsave t0\n", 4 * k);
        }
    }
    debug_assert_eq!(writable().len() + 32 + 1 + 16, WORDS_PER_SEQUENCE);
    let words = sequences * WORDS_PER_SEQUENCE;
    s += "\tlw ra, saved_ra\n\tret\n\t.data\nsaved_ra: .word 0\n\t.p2align 6\nscratch: .zero 64\n";
    s += &format!("\t.p2align 4\nbegin_signature:\n\t.zero {}\nend_signature:\n", 4 * words);
    s
}
