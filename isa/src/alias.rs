//! Single-instruction pseudo-instructions (aliases): each maps a mnemonic and operand list
//! onto one table row with some fields fixed. The assembler parses them and the
//! disassembler prints them from this one list, so an alias always re-assembles to the word
//! it was printed from.

use crate::encoding::Inst;
use crate::table::{Opcode, Operand};

/// An `Inst` slot an alias constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    Rd,
    Rs1,
    Rs2,
    Imm,
}

impl Slot {
    pub fn get(self, inst: &Inst) -> i32 {
        match self {
            Slot::Rd => i32::from(inst.rd),
            Slot::Rs1 => i32::from(inst.rs1),
            Slot::Rs2 => i32::from(inst.rs2),
            Slot::Imm => inst.imm,
        }
    }
    pub fn set(self, inst: &mut Inst, v: i32) {
        match self {
            Slot::Rd => inst.rd = v as u8,
            Slot::Rs1 => inst.rs1 = v as u8,
            Slot::Rs2 => inst.rs2 = v as u8,
            Slot::Imm => inst.imm = v,
        }
    }
}

/// One alias row.
#[derive(Debug)]
pub struct Alias {
    pub mnemonic: &'static str,
    pub base: Opcode,
    pub operands: &'static [Operand],
    /// Slots with a fixed value.
    pub fixed: &'static [(Slot, i32)],
    /// `(a, b)`: slot `a` takes the value parsed for slot `b`.
    pub tie: Option<(Slot, Slot)>,
    /// Whether the disassembler prints this alias (else it is accepted on input only).
    pub print: bool,
}

impl Alias {
    /// Whether `inst` is an instance of this alias.
    pub fn matches(&self, inst: &Inst) -> bool {
        inst.op == self.base
            && self.fixed.iter().all(|(s, v)| s.get(inst) == *v)
            && self.tie.is_none_or(|(a, b)| a.get(inst) == b.get(inst))
    }

    /// Fills in the fixed and tied slots after the operands were parsed.
    pub fn complete(&self, inst: &mut Inst) {
        for (s, v) in self.fixed {
            s.set(inst, *v);
        }
        if let Some((a, b)) = self.tie {
            let v = b.get(inst);
            a.set(inst, v);
        }
    }
}

macro_rules! aliases {
    ($( $print:ident $mnem:literal => $base:ident [$($op:ident),*] {$($slot:ident = $val:expr),*} $(tie $a:ident = $b:ident)?; )*) => {
        /// Every alias, in printing priority order (the first match is printed).
        pub static ALIASES: &[Alias] = &[ $( Alias {
            mnemonic: $mnem,
            base: Opcode::$base,
            operands: &[$(Operand::$op),*],
            fixed: &[$((Slot::$slot, $val)),*],
            tie: aliases!(@tie $($a $b)?),
            print: aliases!(@print $print),
        } ),* ];
    };
    (@tie) => { None };
    (@tie $a:ident $b:ident) => { Some((Slot::$a, Slot::$b)) };
    (@print show) => { true };
    (@print input) => { false };
}

use crate::csr::{CYCLE, CYCLEH, FCSR, FFLAGS, FRM, INSTRET, INSTRETH, TIME, TIMEH};
const CYC: i32 = CYCLE as i32;
const CYCH: i32 = CYCLEH as i32;
const INS: i32 = INSTRET as i32;
const INSH: i32 = INSTRETH as i32;
const TIM: i32 = TIME as i32;
const TIMH: i32 = TIMEH as i32;
const FFL: i32 = FFLAGS as i32;
const FRMV: i32 = FRM as i32;
const FCS: i32 = FCSR as i32;

aliases! {
    show "nop" => Addi [] {Rd = 0, Rs1 = 0, Imm = 0};
    show "li" => Addi [Xd, ImmI] {Rs1 = 0};
    show "mv" => Addi [Xd, Xs1] {Imm = 0};
    show "not" => Xori [Xd, Xs1] {Imm = -1};
    show "neg" => Sub [Xd, Xs2] {Rs1 = 0};
    show "seqz" => Sltiu [Xd, Xs1] {Imm = 1};
    show "snez" => Sltu [Xd, Xs2] {Rs1 = 0};
    show "sltz" => Slt [Xd, Xs1] {Rs2 = 0};
    show "sgtz" => Slt [Xd, Xs2] {Rs1 = 0};
    input "zext.b" => Andi [Xd, Xs1] {Imm = 255};
    show "beqz" => Beq [Xs1, BOff] {Rs2 = 0};
    show "bnez" => Bne [Xs1, BOff] {Rs2 = 0};
    show "blez" => Bge [Xs2, BOff] {Rs1 = 0};
    show "bgez" => Bge [Xs1, BOff] {Rs2 = 0};
    show "bltz" => Blt [Xs1, BOff] {Rs2 = 0};
    show "bgtz" => Blt [Xs2, BOff] {Rs1 = 0};
    input "bgt" => Blt [Xs2, Xs1, BOff] {};
    input "ble" => Bge [Xs2, Xs1, BOff] {};
    input "bgtu" => Bltu [Xs2, Xs1, BOff] {};
    input "bleu" => Bgeu [Xs2, Xs1, BOff] {};
    show "j" => Jal [JOff] {Rd = 0};
    show "jal" => Jal [JOff] {Rd = 1};
    show "ret" => Jalr [] {Rd = 0, Rs1 = 1, Imm = 0};
    show "jr" => Jalr [Xs1] {Rd = 0, Imm = 0};
    show "jalr" => Jalr [Xs1] {Rd = 1, Imm = 0};
    show "jr" => Jalr [MemI] {Rd = 0};
    show "jalr" => Jalr [MemI] {Rd = 1};
    input "jalr" => Jalr [Xd, Xs1] {Imm = 0};
    show "fence" => Fence [] {Imm = 0xff};
    show "unimp" => Csrrw [] {Rd = 0, Imm = CYC, Rs1 = 0};
    show "rdcycle" => Csrrs [Xd] {Imm = CYC, Rs1 = 0};
    show "rdtime" => Csrrs [Xd] {Imm = TIM, Rs1 = 0};
    show "rdinstret" => Csrrs [Xd] {Imm = INS, Rs1 = 0};
    show "rdcycleh" => Csrrs [Xd] {Imm = CYCH, Rs1 = 0};
    show "rdtimeh" => Csrrs [Xd] {Imm = TIMH, Rs1 = 0};
    show "rdinstreth" => Csrrs [Xd] {Imm = INSH, Rs1 = 0};
    show "frflags" => Csrrs [Xd] {Imm = FFL, Rs1 = 0};
    show "frrm" => Csrrs [Xd] {Imm = FRMV, Rs1 = 0};
    show "frcsr" => Csrrs [Xd] {Imm = FCS, Rs1 = 0};
    show "fsflags" => Csrrw [Xs1] {Rd = 0, Imm = FFL};
    show "fsflags" => Csrrw [Xd, Xs1] {Imm = FFL};
    show "fsrm" => Csrrw [Xs1] {Rd = 0, Imm = FRMV};
    show "fsrm" => Csrrw [Xd, Xs1] {Imm = FRMV};
    show "fscsr" => Csrrw [Xs1] {Rd = 0, Imm = FCS};
    show "fscsr" => Csrrw [Xd, Xs1] {Imm = FCS};
    show "fsflagsi" => Csrrwi [Zimm] {Rd = 0, Imm = FFL};
    show "fsflagsi" => Csrrwi [Xd, Zimm] {Imm = FFL};
    show "fsrmi" => Csrrwi [Zimm] {Rd = 0, Imm = FRMV};
    show "fsrmi" => Csrrwi [Xd, Zimm] {Imm = FRMV};
    show "csrr" => Csrrs [Xd, Csr] {Rs1 = 0};
    show "csrw" => Csrrw [Csr, Xs1] {Rd = 0};
    show "csrs" => Csrrs [Csr, Xs1] {Rd = 0};
    show "csrc" => Csrrc [Csr, Xs1] {Rd = 0};
    show "csrwi" => Csrrwi [Csr, Zimm] {Rd = 0};
    show "csrsi" => Csrrsi [Csr, Zimm] {Rd = 0};
    show "csrci" => Csrrci [Csr, Zimm] {Rd = 0};
    show "fmv.s" => FsgnjS [Fd, Fs1] {} tie Rs2 = Rs1;
    show "fneg.s" => FsgnjnS [Fd, Fs1] {} tie Rs2 = Rs1;
    show "fabs.s" => FsgnjxS [Fd, Fs1] {} tie Rs2 = Rs1;
    input "fmv.x.s" => FmvXW [Xd, Fs1] {};
    input "fmv.s.x" => FmvWX [Fd, Xs1] {};
}

/// The alias the disassembler prints for `inst`, if any.
pub fn printed_alias(inst: &Inst) -> Option<&'static Alias> {
    ALIASES.iter().find(|a| a.print && a.matches(inst))
}
