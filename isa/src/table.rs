//! The instruction table: one row per instruction, the single source of truth from which
//! encoding, decoding, operand syntax, disassembly, timing class and `ISA.md` are derived.
//!
//! A row is `Variant => "mnemonic", "pattern", [operands], TimingClass, Extension, { effects },
//! "semantics"`, where the effects say what it does beyond its register operands (memory bytes
//! and kind, the ray state, waiting on the stream hardware); fields left out are [`Effects::NONE`]'s.
//! The pattern lists the 32 bits from bit 31 down to bit 0, as fixed `0`/`1` runs and named
//! fields (see [`Field`]); the operand list is the assembly syntax, and every field the pattern
//! names must be reached by exactly one operand (checked by tests), so nothing is said twice.

/// How an instruction's operands are written in assembly; each kind owns fixed bit fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Operand {
    /// Integer destination register (`rd`).
    Xd,
    /// Integer source register 1 (`rs1`).
    Xs1,
    /// Integer source register 2 (`rs2`).
    Xs2,
    /// FP destination register (`rd`).
    Fd,
    /// FP source register 1 (`rs1`).
    Fs1,
    /// FP source register 2 (`rs2`).
    Fs2,
    /// FP source register 3 (`rs3`).
    Fs3,
    /// Signed 12-bit immediate (`imm12`).
    ImmI,
    /// 20-bit upper immediate (`imm20`), written as the 20-bit field value.
    ImmU,
    /// 5-bit shift amount (`shamt`).
    Shamt,
    /// 12-bit CSR number or name (`csr`).
    Csr,
    /// 5-bit unsigned immediate of the CSR immediate forms (`zimm`, in the rs1 bits).
    Zimm,
    /// PC-relative branch target, +-4 KiB (`bimm12hi`, `bimm12lo`).
    BOff,
    /// PC-relative jump target, +-1 MiB (`jimm20`).
    JOff,
    /// Load-style memory operand `imm12(rs1)`.
    MemI,
    /// Store-style memory operand `imm12(rs1)` (`imm12hi`, `imm12lo`, `rs1`).
    MemS,
    /// Atomic memory operand `(rs1)`.
    Amo,
    /// Optional rounding mode (`rm`); omitted means `dyn`.
    Rm,
    /// Fence predecessor set (`pred`), letters from `iorw`.
    Pred,
    /// Fence successor set (`succ`), letters from `iorw`.
    Succ,
}

/// A named bit field of an encoding, at a fixed position in every row that uses it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Field {
    Rd,
    Rs1,
    Rs2,
    Rs3,
    Imm12,
    Imm12Hi,
    Imm12Lo,
    BImm12Hi,
    BImm12Lo,
    Imm20,
    JImm20,
    Shamt,
    Csr,
    Zimm,
    Rm,
    Aq,
    Rl,
    Pred,
    Succ,
}

impl Field {
    /// Every field, for tests and docs.
    pub const ALL: [Field; 19] = [
        Field::Rd,
        Field::Rs1,
        Field::Rs2,
        Field::Rs3,
        Field::Imm12,
        Field::Imm12Hi,
        Field::Imm12Lo,
        Field::BImm12Hi,
        Field::BImm12Lo,
        Field::Imm20,
        Field::JImm20,
        Field::Shamt,
        Field::Csr,
        Field::Zimm,
        Field::Rm,
        Field::Aq,
        Field::Rl,
        Field::Pred,
        Field::Succ,
    ];

    /// The name used in patterns and in `ISA.md`.
    pub fn name(self) -> &'static str {
        match self {
            Field::Rd => "rd",
            Field::Rs1 => "rs1",
            Field::Rs2 => "rs2",
            Field::Rs3 => "rs3",
            Field::Imm12 => "imm12",
            Field::Imm12Hi => "imm12hi",
            Field::Imm12Lo => "imm12lo",
            Field::BImm12Hi => "bimm12hi",
            Field::BImm12Lo => "bimm12lo",
            Field::Imm20 => "imm20",
            Field::JImm20 => "jimm20",
            Field::Shamt => "shamt",
            Field::Csr => "csr",
            Field::Zimm => "zimm",
            Field::Rm => "rm",
            Field::Aq => "aq",
            Field::Rl => "rl",
            Field::Pred => "pred",
            Field::Succ => "succ",
        }
    }

    /// The lowest bit and the width of the field: the same in every row.
    pub fn position(self) -> (u32, u32) {
        match self {
            Field::Rd | Field::Imm12Lo | Field::BImm12Lo => (7, 5),
            Field::Rs1 | Field::Zimm => (15, 5),
            Field::Rs2 | Field::Shamt => (20, 5),
            Field::Rs3 => (27, 5),
            Field::Imm12 | Field::Csr => (20, 12),
            Field::Imm12Hi | Field::BImm12Hi => (25, 7),
            Field::Imm20 | Field::JImm20 => (12, 20),
            Field::Rm => (12, 3),
            Field::Aq => (26, 1),
            Field::Rl => (25, 1),
            Field::Pred => (24, 4),
            Field::Succ => (20, 4),
        }
    }

    /// Looks a field up by its pattern name.
    pub fn from_name(name: &str) -> Option<Field> {
        Field::ALL.into_iter().find(|f| f.name() == name)
    }
}

impl Operand {
    /// The fields this operand kind fills.
    pub fn fields(self) -> &'static [Field] {
        match self {
            Operand::Xd | Operand::Fd => &[Field::Rd],
            Operand::Xs1 | Operand::Fs1 | Operand::Amo => &[Field::Rs1],
            Operand::Xs2 | Operand::Fs2 => &[Field::Rs2],
            Operand::Fs3 => &[Field::Rs3],
            Operand::ImmI => &[Field::Imm12],
            Operand::ImmU => &[Field::Imm20],
            Operand::Shamt => &[Field::Shamt],
            Operand::Csr => &[Field::Csr],
            Operand::Zimm => &[Field::Zimm],
            Operand::BOff => &[Field::BImm12Hi, Field::BImm12Lo],
            Operand::JOff => &[Field::JImm20],
            Operand::MemI => &[Field::Imm12, Field::Rs1],
            Operand::MemS => &[Field::Imm12Hi, Field::Imm12Lo, Field::Rs1],
            Operand::Rm => &[Field::Rm],
            Operand::Pred => &[Field::Pred],
            Operand::Succ => &[Field::Succ],
        }
    }

    /// How the operand is written in `ISA.md` syntax lines.
    pub fn placeholder(self) -> &'static str {
        match self {
            Operand::Xd => "rd",
            Operand::Xs1 => "rs1",
            Operand::Xs2 => "rs2",
            Operand::Fd => "fd",
            Operand::Fs1 => "fs1",
            Operand::Fs2 => "fs2",
            Operand::Fs3 => "fs3",
            Operand::ImmI => "imm12",
            Operand::ImmU => "imm20",
            Operand::Shamt => "shamt",
            Operand::Csr => "csr",
            Operand::Zimm => "uimm5",
            Operand::BOff => "target",
            Operand::JOff => "target",
            Operand::MemI | Operand::MemS => "imm12(rs1)",
            Operand::Amo => "(rs1)",
            Operand::Rm => "[rm]",
            Operand::Pred => "pred",
            Operand::Succ => "succ",
        }
    }
}

/// Which kind of functional unit executes an instruction; the timing models key on this.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TimingClass {
    IntAlu,
    IntMul,
    IntDiv,
    Branch,
    Jump,
    Load,
    Store,
    Atomic,
    FpLoad,
    FpStore,
    FpAdd,
    FpMul,
    FpFma,
    FpDiv,
    FpSqrt,
    FpMisc,
    Csr,
    System,
    Fence,
    RayState,
    RayBox,
    RayTri,
    Stream,
}

impl TimingClass {
    pub const ALL: [TimingClass; 23] = [
        TimingClass::IntAlu,
        TimingClass::IntMul,
        TimingClass::IntDiv,
        TimingClass::Branch,
        TimingClass::Jump,
        TimingClass::Load,
        TimingClass::Store,
        TimingClass::Atomic,
        TimingClass::FpLoad,
        TimingClass::FpStore,
        TimingClass::FpAdd,
        TimingClass::FpMul,
        TimingClass::FpFma,
        TimingClass::FpDiv,
        TimingClass::FpSqrt,
        TimingClass::FpMisc,
        TimingClass::Csr,
        TimingClass::System,
        TimingClass::Fence,
        TimingClass::RayState,
        TimingClass::RayBox,
        TimingClass::RayTri,
        TimingClass::Stream,
    ];

    /// Stable snake_case name, used in configs and reports.
    pub fn name(self) -> &'static str {
        match self {
            TimingClass::IntAlu => "int_alu",
            TimingClass::IntMul => "int_mul",
            TimingClass::IntDiv => "int_div",
            TimingClass::Branch => "branch",
            TimingClass::Jump => "jump",
            TimingClass::Load => "load",
            TimingClass::Store => "store",
            TimingClass::Atomic => "atomic",
            TimingClass::FpLoad => "fp_load",
            TimingClass::FpStore => "fp_store",
            TimingClass::FpAdd => "fp_add",
            TimingClass::FpMul => "fp_mul",
            TimingClass::FpFma => "fp_fma",
            TimingClass::FpDiv => "fp_div",
            TimingClass::FpSqrt => "fp_sqrt",
            TimingClass::FpMisc => "fp_misc",
            TimingClass::Csr => "csr",
            TimingClass::System => "system",
            TimingClass::Fence => "fence",
            TimingClass::RayState => "ray_state",
            TimingClass::RayBox => "ray_box",
            TimingClass::RayTri => "ray_tri",
            TimingClass::Stream => "stream",
        }
    }
}

/// The ISA extension an instruction belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Extension {
    I,
    M,
    A,
    F,
    Zicsr,
    Zifencei,
    Priv,
    Xrt,
}

impl Extension {
    pub const ALL: [Extension; 8] = [
        Extension::I,
        Extension::M,
        Extension::A,
        Extension::F,
        Extension::Zicsr,
        Extension::Zifencei,
        Extension::Priv,
        Extension::Xrt,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Extension::I => "RV32I base integer",
            Extension::M => "M: integer multiply and divide",
            Extension::A => "A: atomics",
            Extension::F => "F: single-precision floating point",
            Extension::Zicsr => "Zicsr: control and status registers",
            Extension::Zifencei => "Zifencei: instruction fence",
            Extension::Priv => "Machine-mode privileged instructions",
            Extension::Xrt => "Xrt: the ray-tracing extension",
        }
    }
}

/// One row of the table.
#[derive(Debug)]
pub struct InstrSpec {
    pub opcode: Opcode,
    pub mnemonic: &'static str,
    pub pattern: &'static str,
    pub operands: &'static [Operand],
    pub class: TimingClass,
    pub ext: Extension,
    /// What it does beyond its register operands: memory, the ray state, waiting.
    pub effects: Effects,
    pub semantics: &'static str,
}

/// What an instruction does to memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mem {
    /// Nothing.
    Nothing,
    /// Loads this many bytes at x[rs1] + imm12.
    Load(u8),
    /// Stores this many bytes at x[rs1] + imm12.
    Store(u8),
    /// LR, SC and the AMOs: a word at x[rs1], read and (but for LR) written.
    Atomic,
    /// Reads a record of this many bytes at x[rs1] (a node's two boxes, a triangle's vertices).
    Record(u8),
}

/// How an instruction uses the thread's ray state (one more register to the scoreboard).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayUse {
    Untouched,
    Read,
    /// Reads it and writes some of it.
    ReadWrite,
}

/// An instruction's effects beyond its register operands (`InstrSpec::effects`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Effects {
    pub mem: Mem,
    pub ray: RayUse,
    /// May wait for the chip's stream hardware (`rt.fetch`, `rt.sync`).
    pub waits: bool,
}

impl Effects {
    /// No memory, no ray state, no waiting: the default of a row.
    pub const NONE: Effects = Effects { mem: Mem::Nothing, ray: RayUse::Untouched, waits: false };
}

/// Bytes `rt.box` reads at x[rs1]: the two child boxes, min then max, as twelve floats.
pub const BOX_PAIR_BYTES: u8 = 48;
/// Bytes `rt.tri` and `rt.tria` read at x[rs1]: three vertices, nine floats.
pub const TRIANGLE_BYTES: u8 = 36;

macro_rules! instruction_table {
    ($( $variant:ident => $mnem:literal, $pattern:literal, [$($op:ident),*], $class:ident, $ext:ident,
        { $($fx:ident: $fv:expr),* }, $sem:literal; )*) => {
        /// Every instruction, in table order; `Opcode as usize` indexes [`INSTRUCTIONS`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u16)]
        pub enum Opcode { $($variant),* }

        impl Opcode {
            /// Every opcode, in table order (`Opcode::ALL[op as usize] == op`).
            pub const ALL: &'static [Opcode] = &[$(Opcode::$variant),*];
        }

        /// Calls macro `$m` with every opcode's variant name, in table order: for code that
        /// needs one item per opcode (the interpreter's per-opcode handlers).
        #[macro_export]
        macro_rules! with_opcodes {
            ($m:ident) => { $m!($($variant),*) };
        }

        /// The table itself.
        pub static INSTRUCTIONS: &[InstrSpec] = &[
            $( InstrSpec {
                opcode: Opcode::$variant,
                mnemonic: $mnem,
                pattern: $pattern,
                operands: &[$(Operand::$op),*],
                class: TimingClass::$class,
                ext: Extension::$ext,
                effects: Effects { $($fx: $fv,)* ..Effects::NONE },
                semantics: $sem,
            } ),*
        ];
    };
}

impl Opcode {
    /// This instruction's row.
    pub fn spec(self) -> &'static InstrSpec {
        &INSTRUCTIONS[self as usize]
    }
    pub fn mnemonic(self) -> &'static str {
        self.spec().mnemonic
    }
    pub fn class(self) -> TimingClass {
        self.spec().class
    }
}

instruction_table! {
    // ---- RV32I ----
    Lui => "lui", "imm20 rd 0110111", [Xd, ImmU], IntAlu, I, {}, "x[rd] = imm20 << 12";
    Auipc => "auipc", "imm20 rd 0010111", [Xd, ImmU], IntAlu, I, {}, "x[rd] = pc + (imm20 << 12)";
    Jal => "jal", "jimm20 rd 1101111", [Xd, JOff], Jump, I, {}, "x[rd] = pc + 4; pc = target";
    Jalr => "jalr", "imm12 rs1 000 rd 1100111", [Xd, MemI], Jump, I, {}, "t = pc + 4; pc = (x[rs1] + imm12) & ~1; x[rd] = t";
    Beq => "beq", "bimm12hi rs2 rs1 000 bimm12lo 1100011", [Xs1, Xs2, BOff], Branch, I, {}, "if x[rs1] == x[rs2] then pc = target";
    Bne => "bne", "bimm12hi rs2 rs1 001 bimm12lo 1100011", [Xs1, Xs2, BOff], Branch, I, {}, "if x[rs1] != x[rs2] then pc = target";
    Blt => "blt", "bimm12hi rs2 rs1 100 bimm12lo 1100011", [Xs1, Xs2, BOff], Branch, I, {}, "if x[rs1] <s x[rs2] then pc = target";
    Bge => "bge", "bimm12hi rs2 rs1 101 bimm12lo 1100011", [Xs1, Xs2, BOff], Branch, I, {}, "if x[rs1] >=s x[rs2] then pc = target";
    Bltu => "bltu", "bimm12hi rs2 rs1 110 bimm12lo 1100011", [Xs1, Xs2, BOff], Branch, I, {}, "if x[rs1] <u x[rs2] then pc = target";
    Bgeu => "bgeu", "bimm12hi rs2 rs1 111 bimm12lo 1100011", [Xs1, Xs2, BOff], Branch, I, {}, "if x[rs1] >=u x[rs2] then pc = target";
    Lb => "lb", "imm12 rs1 000 rd 0000011", [Xd, MemI], Load, I, { mem: Mem::Load(1) }, "x[rd] = sext(mem8[x[rs1] + imm12])";
    Lh => "lh", "imm12 rs1 001 rd 0000011", [Xd, MemI], Load, I, { mem: Mem::Load(2) }, "x[rd] = sext(mem16[x[rs1] + imm12])";
    Lw => "lw", "imm12 rs1 010 rd 0000011", [Xd, MemI], Load, I, { mem: Mem::Load(4) }, "x[rd] = mem32[x[rs1] + imm12]";
    Lbu => "lbu", "imm12 rs1 100 rd 0000011", [Xd, MemI], Load, I, { mem: Mem::Load(1) }, "x[rd] = zext(mem8[x[rs1] + imm12])";
    Lhu => "lhu", "imm12 rs1 101 rd 0000011", [Xd, MemI], Load, I, { mem: Mem::Load(2) }, "x[rd] = zext(mem16[x[rs1] + imm12])";
    Sb => "sb", "imm12hi rs2 rs1 000 imm12lo 0100011", [Xs2, MemS], Store, I, { mem: Mem::Store(1) }, "mem8[x[rs1] + imm12] = x[rs2][7:0]";
    Sh => "sh", "imm12hi rs2 rs1 001 imm12lo 0100011", [Xs2, MemS], Store, I, { mem: Mem::Store(2) }, "mem16[x[rs1] + imm12] = x[rs2][15:0]";
    Sw => "sw", "imm12hi rs2 rs1 010 imm12lo 0100011", [Xs2, MemS], Store, I, { mem: Mem::Store(4) }, "mem32[x[rs1] + imm12] = x[rs2]";
    Addi => "addi", "imm12 rs1 000 rd 0010011", [Xd, Xs1, ImmI], IntAlu, I, {}, "x[rd] = x[rs1] + imm12";
    Slti => "slti", "imm12 rs1 010 rd 0010011", [Xd, Xs1, ImmI], IntAlu, I, {}, "x[rd] = x[rs1] <s imm12";
    Sltiu => "sltiu", "imm12 rs1 011 rd 0010011", [Xd, Xs1, ImmI], IntAlu, I, {}, "x[rd] = x[rs1] <u sext(imm12)";
    Xori => "xori", "imm12 rs1 100 rd 0010011", [Xd, Xs1, ImmI], IntAlu, I, {}, "x[rd] = x[rs1] ^ imm12";
    Ori => "ori", "imm12 rs1 110 rd 0010011", [Xd, Xs1, ImmI], IntAlu, I, {}, "x[rd] = x[rs1] | imm12";
    Andi => "andi", "imm12 rs1 111 rd 0010011", [Xd, Xs1, ImmI], IntAlu, I, {}, "x[rd] = x[rs1] & imm12";
    Slli => "slli", "0000000 shamt rs1 001 rd 0010011", [Xd, Xs1, Shamt], IntAlu, I, {}, "x[rd] = x[rs1] << shamt";
    Srli => "srli", "0000000 shamt rs1 101 rd 0010011", [Xd, Xs1, Shamt], IntAlu, I, {}, "x[rd] = x[rs1] >>u shamt";
    Srai => "srai", "0100000 shamt rs1 101 rd 0010011", [Xd, Xs1, Shamt], IntAlu, I, {}, "x[rd] = x[rs1] >>s shamt";
    Add => "add", "0000000 rs2 rs1 000 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] + x[rs2]";
    Sub => "sub", "0100000 rs2 rs1 000 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] - x[rs2]";
    Sll => "sll", "0000000 rs2 rs1 001 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] << x[rs2][4:0]";
    Slt => "slt", "0000000 rs2 rs1 010 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] <s x[rs2]";
    Sltu => "sltu", "0000000 rs2 rs1 011 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] <u x[rs2]";
    Xor => "xor", "0000000 rs2 rs1 100 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] ^ x[rs2]";
    Srl => "srl", "0000000 rs2 rs1 101 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] >>u x[rs2][4:0]";
    Sra => "sra", "0100000 rs2 rs1 101 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] >>s x[rs2][4:0]";
    Or => "or", "0000000 rs2 rs1 110 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] | x[rs2]";
    And => "and", "0000000 rs2 rs1 111 rd 0110011", [Xd, Xs1, Xs2], IntAlu, I, {}, "x[rd] = x[rs1] & x[rs2]";
    Fence => "fence", "0000 pred succ 00000 000 00000 0001111", [Pred, Succ], Fence, I, {}, "order memory accesses in pred before those in succ";
    FenceTso => "fence.tso", "1000 0011 0011 00000 000 00000 0001111", [], Fence, I, {}, "order loads and stores before later ones, except stores before loads";
    Ecall => "ecall", "000000000000 00000 000 00000 1110011", [], System, I, {}, "environment call: host service or trap (cause 11)";
    Ebreak => "ebreak", "000000000001 00000 000 00000 1110011", [], System, I, {}, "breakpoint trap (cause 3)";
    // ---- Zifencei ----
    FenceI => "fence.i", "000000000000 00000 001 00000 0001111", [], Fence, Zifencei, {}, "later fetches see earlier stores (flushes decoded code)";
    // ---- Machine mode ----
    Mret => "mret", "0011000 00010 00000 000 00000 1110011", [], System, Priv, {}, "pc = mepc; restore mstatus.MIE from MPIE";
    Wfi => "wfi", "0001000 00101 00000 000 00000 1110011", [], System, Priv, {}, "wait for interrupt (a hint: continues)";
    // ---- Zicsr ----
    Csrrw => "csrrw", "csr rs1 001 rd 1110011", [Xd, Csr, Xs1], Csr, Zicsr, {}, "t = csr; csr = x[rs1]; x[rd] = t";
    Csrrs => "csrrs", "csr rs1 010 rd 1110011", [Xd, Csr, Xs1], Csr, Zicsr, {}, "t = csr; csr = t | x[rs1]; x[rd] = t";
    Csrrc => "csrrc", "csr rs1 011 rd 1110011", [Xd, Csr, Xs1], Csr, Zicsr, {}, "t = csr; csr = t & ~x[rs1]; x[rd] = t";
    Csrrwi => "csrrwi", "csr zimm 101 rd 1110011", [Xd, Csr, Zimm], Csr, Zicsr, {}, "x[rd] = csr; csr = uimm5";
    Csrrsi => "csrrsi", "csr zimm 110 rd 1110011", [Xd, Csr, Zimm], Csr, Zicsr, {}, "t = csr; csr = t | uimm5; x[rd] = t";
    Csrrci => "csrrci", "csr zimm 111 rd 1110011", [Xd, Csr, Zimm], Csr, Zicsr, {}, "t = csr; csr = t & ~uimm5; x[rd] = t";
    // ---- M ----
    Mul => "mul", "0000001 rs2 rs1 000 rd 0110011", [Xd, Xs1, Xs2], IntMul, M, {}, "x[rd] = (x[rs1] * x[rs2])[31:0]";
    Mulh => "mulh", "0000001 rs2 rs1 001 rd 0110011", [Xd, Xs1, Xs2], IntMul, M, {}, "x[rd] = (sext(x[rs1]) * sext(x[rs2]))[63:32]";
    Mulhsu => "mulhsu", "0000001 rs2 rs1 010 rd 0110011", [Xd, Xs1, Xs2], IntMul, M, {}, "x[rd] = (sext(x[rs1]) * zext(x[rs2]))[63:32]";
    Mulhu => "mulhu", "0000001 rs2 rs1 011 rd 0110011", [Xd, Xs1, Xs2], IntMul, M, {}, "x[rd] = (zext(x[rs1]) * zext(x[rs2]))[63:32]";
    Div => "div", "0000001 rs2 rs1 100 rd 0110011", [Xd, Xs1, Xs2], IntDiv, M, {}, "x[rd] = x[rs1] /s x[rs2] (x/0 = -1, MIN/-1 = MIN)";
    Divu => "divu", "0000001 rs2 rs1 101 rd 0110011", [Xd, Xs1, Xs2], IntDiv, M, {}, "x[rd] = x[rs1] /u x[rs2] (x/0 = 2^32-1)";
    Rem => "rem", "0000001 rs2 rs1 110 rd 0110011", [Xd, Xs1, Xs2], IntDiv, M, {}, "x[rd] = x[rs1] %s x[rs2] (x%0 = x, MIN%-1 = 0)";
    Remu => "remu", "0000001 rs2 rs1 111 rd 0110011", [Xd, Xs1, Xs2], IntDiv, M, {}, "x[rd] = x[rs1] %u x[rs2] (x%0 = x)";
    // ---- A ----
    LrW => "lr.w", "00010 aq rl 00000 rs1 010 rd 0101111", [Xd, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; reserve x[rs1]";
    ScW => "sc.w", "00011 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "if reserved: mem32[x[rs1]] = x[rs2], x[rd] = 0 else x[rd] = 1";
    AmoswapW => "amoswap.w", "00001 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] = x[rs2]";
    AmoaddW => "amoadd.w", "00000 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] += x[rs2]";
    AmoxorW => "amoxor.w", "00100 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] ^= x[rs2]";
    AmoandW => "amoand.w", "01100 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] &= x[rs2]";
    AmoorW => "amoor.w", "01000 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] |= x[rs2]";
    AmominW => "amomin.w", "10000 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] = min_s(that, x[rs2])";
    AmomaxW => "amomax.w", "10100 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] = max_s(that, x[rs2])";
    AmominuW => "amominu.w", "11000 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] = min_u(that, x[rs2])";
    AmomaxuW => "amomaxu.w", "11100 aq rl rs2 rs1 010 rd 0101111", [Xd, Xs2, Amo], Atomic, A, { mem: Mem::Atomic }, "x[rd] = mem32[x[rs1]]; mem32[x[rs1]] = max_u(that, x[rs2])";
    // ---- F ----
    Flw => "flw", "imm12 rs1 010 rd 0000111", [Fd, MemI], FpLoad, F, { mem: Mem::Load(4) }, "f[rd] = mem32[x[rs1] + imm12]";
    Fsw => "fsw", "imm12hi rs2 rs1 010 imm12lo 0100111", [Fs2, MemS], FpStore, F, { mem: Mem::Store(4) }, "mem32[x[rs1] + imm12] = f[rs2]";
    FmaddS => "fmadd.s", "rs3 00 rs2 rs1 rm rd 1000011", [Fd, Fs1, Fs2, Fs3, Rm], FpFma, F, {}, "f[rd] = f[rs1] * f[rs2] + f[rs3] (one rounding)";
    FmsubS => "fmsub.s", "rs3 00 rs2 rs1 rm rd 1000111", [Fd, Fs1, Fs2, Fs3, Rm], FpFma, F, {}, "f[rd] = f[rs1] * f[rs2] - f[rs3] (one rounding)";
    FnmsubS => "fnmsub.s", "rs3 00 rs2 rs1 rm rd 1001011", [Fd, Fs1, Fs2, Fs3, Rm], FpFma, F, {}, "f[rd] = -(f[rs1] * f[rs2]) + f[rs3] (one rounding)";
    FnmaddS => "fnmadd.s", "rs3 00 rs2 rs1 rm rd 1001111", [Fd, Fs1, Fs2, Fs3, Rm], FpFma, F, {}, "f[rd] = -(f[rs1] * f[rs2]) - f[rs3] (one rounding)";
    FaddS => "fadd.s", "0000000 rs2 rs1 rm rd 1010011", [Fd, Fs1, Fs2, Rm], FpAdd, F, {}, "f[rd] = f[rs1] + f[rs2]";
    FsubS => "fsub.s", "0000100 rs2 rs1 rm rd 1010011", [Fd, Fs1, Fs2, Rm], FpAdd, F, {}, "f[rd] = f[rs1] - f[rs2]";
    FmulS => "fmul.s", "0001000 rs2 rs1 rm rd 1010011", [Fd, Fs1, Fs2, Rm], FpMul, F, {}, "f[rd] = f[rs1] * f[rs2]";
    FdivS => "fdiv.s", "0001100 rs2 rs1 rm rd 1010011", [Fd, Fs1, Fs2, Rm], FpDiv, F, {}, "f[rd] = f[rs1] / f[rs2]";
    FsqrtS => "fsqrt.s", "0101100 00000 rs1 rm rd 1010011", [Fd, Fs1, Rm], FpSqrt, F, {}, "f[rd] = sqrt(f[rs1])";
    FsgnjS => "fsgnj.s", "0010000 rs2 rs1 000 rd 1010011", [Fd, Fs1, Fs2], FpMisc, F, {}, "f[rd] = |f[rs1]| with the sign of f[rs2]";
    FsgnjnS => "fsgnjn.s", "0010000 rs2 rs1 001 rd 1010011", [Fd, Fs1, Fs2], FpMisc, F, {}, "f[rd] = |f[rs1]| with the opposite sign of f[rs2]";
    FsgnjxS => "fsgnjx.s", "0010000 rs2 rs1 010 rd 1010011", [Fd, Fs1, Fs2], FpMisc, F, {}, "f[rd] = f[rs1] with its sign xor the sign of f[rs2]";
    FminS => "fmin.s", "0010100 rs2 rs1 000 rd 1010011", [Fd, Fs1, Fs2], FpMisc, F, {}, "f[rd] = min(f[rs1], f[rs2]) (-0 < +0; the non-NaN operand wins)";
    FmaxS => "fmax.s", "0010100 rs2 rs1 001 rd 1010011", [Fd, Fs1, Fs2], FpMisc, F, {}, "f[rd] = max(f[rs1], f[rs2]) (-0 < +0; the non-NaN operand wins)";
    FcvtWS => "fcvt.w.s", "1100000 00000 rs1 rm rd 1010011", [Xd, Fs1, Rm], FpMisc, F, {}, "x[rd] = f32 -> i32 (saturating)";
    FcvtWuS => "fcvt.wu.s", "1100000 00001 rs1 rm rd 1010011", [Xd, Fs1, Rm], FpMisc, F, {}, "x[rd] = f32 -> u32 (saturating)";
    FmvXW => "fmv.x.w", "1110000 00000 rs1 000 rd 1010011", [Xd, Fs1], FpMisc, F, {}, "x[rd] = bits of f[rs1]";
    FeqS => "feq.s", "1010000 rs2 rs1 010 rd 1010011", [Xd, Fs1, Fs2], FpMisc, F, {}, "x[rd] = f[rs1] == f[rs2] (quiet)";
    FltS => "flt.s", "1010000 rs2 rs1 001 rd 1010011", [Xd, Fs1, Fs2], FpMisc, F, {}, "x[rd] = f[rs1] < f[rs2] (signaling)";
    FleS => "fle.s", "1010000 rs2 rs1 000 rd 1010011", [Xd, Fs1, Fs2], FpMisc, F, {}, "x[rd] = f[rs1] <= f[rs2] (signaling)";
    FclassS => "fclass.s", "1110000 00000 rs1 001 rd 1010011", [Xd, Fs1], FpMisc, F, {}, "x[rd] = class mask of f[rs1] (one of 10 bits)";
    FcvtSW => "fcvt.s.w", "1101000 00000 rs1 rm rd 1010011", [Fd, Xs1, Rm], FpMisc, F, {}, "f[rd] = i32 x[rs1] -> f32";
    FcvtSWu => "fcvt.s.wu", "1101000 00001 rs1 rm rd 1010011", [Fd, Xs1, Rm], FpMisc, F, {}, "f[rd] = u32 x[rs1] -> f32";
    FmvWX => "fmv.w.x", "1111000 00000 rs1 000 rd 1010011", [Fd, Xs1], FpMisc, F, {}, "f[rd] = bits of x[rs1]";
    // ---- Xrt: ray state and intersection (custom-0) ----
    RtOrig => "rt.orig", "rs3 00 rs2 rs1 000 00000 0001011", [Fs1, Fs2, Fs3], RayState, Xrt, { ray: RayUse::ReadWrite }, "ray.origin = (f[rs1], f[rs2], f[rs3])";
    RtDir => "rt.dir", "rs3 00 rs2 rs1 001 00000 0001011", [Fs1, Fs2, Fs3], RayState, Xrt, { ray: RayUse::ReadWrite }, "ray.dir = (f[rs1], f[rs2], f[rs3]); precompute 1/dir and the watertight shear";
    RtTlim => "rt.tlim", "00000 00 rs2 rs1 010 00000 0001011", [Fs1, Fs2], RayState, Xrt, { ray: RayUse::ReadWrite }, "ray.tmin = f[rs1]; ray.tmax = f[rs2]; clear the hit";
    RtBox => "rt.box", "0000000 00000 rs1 011 rd 0001011", [Xd, Xs1], RayBox, Xrt, { mem: Mem::Record(BOX_PAIR_BYTES), ray: RayUse::ReadWrite }, "test both child boxes of the node at x[rs1] over [tmin, tmax], or once a hit is recorded over [tmin, cull_distance(hit t)]; x[rd] = hit mask (bit0 child 0, bit1 child 1) | near-first order (bit2: child 1 first); entry distances to ray state";
    RtTri => "rt.tri", "0000000 rs2 rs1 100 rd 0001011", [Xd, Xs1, Xs2], RayTri, Xrt, { mem: Mem::Record(TRIANGLE_BYTES), ray: RayUse::ReadWrite }, "watertight test of the triangle at x[rs1] over the ray's (tmin, tmax); if hit and there is no hit yet or (t, x[rs2]) < (hit t, hit prim) (equal t: the lower primitive id wins): hit = (t, u, v, prim x[rs2]), x[rd] = 1; else x[rd] = 0";
    RtTria => "rt.tria", "0000000 00000 rs1 101 rd 0001011", [Xd, Xs1], RayTri, Xrt, { mem: Mem::Record(TRIANGLE_BYTES), ray: RayUse::Read }, "any-hit: x[rd] = 1 if the triangle at x[rs1] is hit with tmin < t < tmax, else 0";
    RtGetf => "rt.getf", "imm12 00000 110 rd 0001011", [Fd, ImmI], RayState, Xrt, { ray: RayUse::Read }, "f[rd] = ray-state float selected by imm12 (origin, dir, tmin, tmax, hit t/u/v, box entry distances)";
    RtGeti => "rt.geti", "imm12 00000 111 rd 0001011", [Xd, ImmI], RayState, Xrt, { ray: RayUse::Read }, "x[rd] = ray-state integer selected by imm12 (hit primitive, ray id, treelet, tag, kind)";
    // ---- Xrt: streams (custom-1) ----
    RtFetch => "rt.fetch", "0000000 00000 00000 000 rd 0101011", [Xd], Stream, Xrt, { ray: RayUse::ReadWrite, waits: true }, "take the next ray from the chip's stream scheduler into ray state; x[rd] = its treelet id; once traversal is over, -2 with each ray and its hit record handed out once for shading; -1 when none is left (waits while rays are still in flight)";
    RtEnq => "rt.enq", "0000000 00000 rs1 001 00000 0101011", [Xs1], Stream, Xrt, { ray: RayUse::Read }, "enqueue the current ray (its index, not a copy) into the queue of treelet x[rs1]";
    RtCommit => "rt.commit", "0000000 00000 00000 010 rd 0101011", [Xd], Stream, Xrt, { ray: RayUse::Read }, "commit the current hit to the ray's hit record, keeping the closer (ties: lower primitive id); x[rd] = 1 if it was kept";
    RtLdhit => "rt.ldhit", "0000000 00000 00000 011 rd 0101011", [Xd], Stream, Xrt, { ray: RayUse::ReadWrite }, "if the current ray's hit record holds a hit, it becomes the ray's hit (later rt.box tests cull at it); x[rd] = the record's primitive id, or -1 when it holds none (the ray's hit is then unchanged)";
    RtEmit => "rt.emit", "0000000 rs2 rs1 100 00000 0101011", [Xs1, Xs2], Stream, Xrt, { ray: RayUse::Read }, "emit the current ray into the next wavefront with tag x[rs1] and kind x[rs2]";
    RtAccum => "rt.accum", "rs3 00 rs2 rs1 110 00000 0101011", [Fs1, Fs2, Fs3], Stream, Xrt, { ray: RayUse::Read }, "add (f[rs1], f[rs2], f[rs3]) to the pixel accumulator of the current ray's tag (a pixel of this chip); applied at the wavefront's end in ray order";
    RtSync => "rt.sync", "0000000 00000 00000 101 rd 0101011", [Xd], Stream, Xrt, { ray: RayUse::Read, waits: true }, "end-of-wavefront barrier for the chip's live threads; the emitted rays become the new wavefront, queued at treelet 0; x[rd] = its size (0: done)";
}
