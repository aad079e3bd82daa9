//! Disassembly text: prints a decoded instruction from its row (or its printed alias) in the
//! syntax the assembler reads back, with immediates in hex as llvm-objdump prints them.

use crate::alias::printed_alias;
use crate::csr::csr_name;
use crate::encoding::{Inst, ROUND_DYN};
use crate::reg::{F_ABI, X_ABI, rm_name};
use crate::table::{Field, Operand};

/// How to print.
#[derive(Clone, Copy, Debug, Default)]
pub struct FormatOptions {
    /// Print aliases (`li`, `mv`, `ret`, ...) where one matches, as objdump does by default.
    pub aliases: bool,
    /// The instruction's address: branch and jump targets print as absolute addresses.
    /// Without it they print as offsets, which re-assemble to the same word.
    pub pc: Option<u32>,
}

/// The text of one instruction.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Text {
    pub mnemonic: String,
    pub operands: String,
    /// The absolute target of a branch or jump, when the pc was given.
    pub target: Option<u32>,
}

impl std::fmt::Display for Text {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.operands.is_empty() {
            f.write_str(&self.mnemonic)
        } else {
            write!(f, "{} {}", self.mnemonic, self.operands)
        }
    }
}

/// Signed hex as llvm-objdump writes it: `0x10`, `-0x4`.
pub fn hex(v: i64) -> String {
    if v < 0 { format!("-0x{:x}", -v) } else { format!("0x{v:x}") }
}

/// Fence sets as letters from `iorw`, or `0` for the empty set.
pub fn fence_set(bits: u32) -> String {
    let s: String = "iorw".chars().enumerate().filter(|(i, _)| bits & (8 >> i) != 0).map(|(_, c)| c).collect();
    if s.is_empty() { "0".into() } else { s }
}

fn operand_text(op: Operand, inst: &Inst, pc: Option<u32>, target: &mut Option<u32>) -> Option<String> {
    let x = |r: u8| X_ABI[r as usize & 31].to_string();
    let f = |r: u8| F_ABI[r as usize & 31].to_string();
    Some(match op {
        Operand::Xd => x(inst.rd),
        Operand::Xs1 => x(inst.rs1),
        Operand::Xs2 => x(inst.rs2),
        Operand::Fd => f(inst.rd),
        Operand::Fs1 => f(inst.rs1),
        Operand::Fs2 => f(inst.rs2),
        Operand::Fs3 => f(inst.rs3),
        Operand::ImmI | Operand::Shamt => hex(i64::from(inst.imm)),
        Operand::ImmU => hex(i64::from((inst.imm as u32) >> 12)),
        Operand::Csr => match csr_name(inst.imm as u16) {
            Some(n) => n.to_string(),
            None => hex(i64::from(inst.imm)),
        },
        Operand::Zimm => hex(i64::from(inst.rs1)),
        Operand::BOff | Operand::JOff => match pc {
            Some(pc) => {
                let t = pc.wrapping_add(inst.imm as u32);
                *target = Some(t);
                format!("0x{t:x}")
            }
            None => hex(i64::from(inst.imm)),
        },
        Operand::MemI | Operand::MemS => format!("{}({})", hex(i64::from(inst.imm)), x(inst.rs1)),
        Operand::Amo => format!("({})", x(inst.rs1)),
        Operand::Rm => {
            if inst.rm == ROUND_DYN {
                return None;
            }
            rm_name(inst.rm).unwrap_or("?").to_string()
        }
        Operand::Pred => fence_set((inst.imm as u32 >> 4) & 15),
        Operand::Succ => fence_set(inst.imm as u32 & 15),
    })
}

/// The mnemonic of a row with its ordering suffix (`.aq`, `.rl`, `.aqrl`) where it has one.
pub fn full_mnemonic(inst: &Inst) -> String {
    let spec = inst.op.spec();
    let mut m = spec.mnemonic.to_string();
    if inst.op.encoding().has(Field::Aq) {
        m.push_str(match (inst.aq, inst.rl) {
            (true, true) => ".aqrl",
            (true, false) => ".aq",
            (false, true) => ".rl",
            (false, false) => "",
        });
    }
    m
}

/// Formats one instruction.
pub fn format(inst: &Inst, opts: FormatOptions) -> Text {
    let (mnemonic, ops) = match opts.aliases.then(|| printed_alias(inst)).flatten() {
        Some(a) => (a.mnemonic.to_string(), a.operands),
        None => (full_mnemonic(inst), inst.op.spec().operands),
    };
    let mut target = None;
    let parts: Vec<String> = ops.iter().filter_map(|op| operand_text(*op, inst, opts.pc, &mut target)).collect();
    Text { mnemonic, operands: parts.join(", "), target }
}

impl std::fmt::Display for Inst {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        format(self, FormatOptions { aliases: true, pc: None }).fmt(f)
    }
}
