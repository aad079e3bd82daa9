//! Encoding and decoding: derives each row's mask, match bits and fields from its pattern,
//! and converts between 32-bit words and the decoded [`Inst`] form.

use crate::table::{Field, INSTRUCTIONS, Opcode};
use std::sync::LazyLock;

/// A decoded instruction: the opcode plus every field it may use (unused ones are zero).
///
/// `imm` holds the operand value as the assembler writes it, sign-extended: the I/S/B/J
/// immediate, the U immediate *already shifted* (`imm20 << 12`), the shift amount, the CSR
/// number, or `pred << 4 | succ` for `fence`. The CSR immediate forms keep their 5-bit
/// immediate in `rs1`, where the encoding keeps it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Inst {
    pub op: Opcode,
    pub rd: u8,
    pub rs1: u8,
    pub rs2: u8,
    pub rs3: u8,
    pub rm: u8,
    pub aq: bool,
    pub rl: bool,
    pub imm: i32,
}

impl Inst {
    /// An instruction with every field zero (rounding mode `dyn`).
    pub fn new(op: Opcode) -> Inst {
        Inst { op, rd: 0, rs1: 0, rs2: 0, rs3: 0, rm: ROUND_DYN, aq: false, rl: false, imm: 0 }
    }
}

/// The dynamic rounding mode (use `frm`), the default when `rm` is omitted.
pub const ROUND_DYN: u8 = 7;

/// Which kind of immediate a row carries in [`Inst::imm`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImmKind {
    None,
    I,
    S,
    B,
    U,
    J,
    Shamt,
    Csr,
    Fence,
}

/// The derived encoding of one row.
#[derive(Debug, Clone)]
pub struct Encoding {
    pub mask: u32,
    pub bits: u32,
    /// The named fields, most significant first.
    pub fields: Vec<Field>,
    pub imm: ImmKind,
    /// `fields` as a bit set indexed by `Field as u32`, for fast membership tests.
    pub field_set: u32,
}

impl Encoding {
    pub fn has(&self, f: Field) -> bool {
        self.field_set & (1 << f as u32) != 0
    }
}

/// A malformed pattern: a bug in the table, reported by tests.
#[derive(Debug, PartialEq, Eq)]
pub struct PatternError(pub String);

/// Parses a pattern into mask, match and fields, checking widths and canonical positions.
pub fn parse_pattern(pattern: &str) -> Result<Encoding, PatternError> {
    let mut hi: i64 = 32; // next free bit + 1, counting down
    let (mut mask, mut bits) = (0u32, 0u32);
    let mut fields = Vec::new();
    for tok in pattern.split_whitespace() {
        if tok.chars().all(|c| c == '0' || c == '1') {
            for c in tok.chars() {
                hi -= 1;
                if hi < 0 {
                    return Err(PatternError(format!("`{pattern}` is longer than 32 bits")));
                }
                mask |= 1 << hi;
                if c == '1' {
                    bits |= 1 << hi;
                }
            }
        } else {
            let f =
                Field::from_name(tok).ok_or_else(|| PatternError(format!("unknown field `{tok}` in `{pattern}`")))?;
            let (lo, width) = f.position();
            hi -= i64::from(width);
            if hi != i64::from(lo) {
                return Err(PatternError(format!(
                    "field `{tok}` of `{pattern}` is at bit {hi}, but belongs at bit {lo}"
                )));
            }
            if fields.contains(&f) {
                return Err(PatternError(format!("field `{tok}` repeated in `{pattern}`")));
            }
            fields.push(f);
        }
    }
    if hi != 0 {
        return Err(PatternError(format!("`{pattern}` covers {} bits, not 32", 32 - hi)));
    }
    let has = |f| fields.contains(&f);
    let imm = if has(Field::Imm12) && has(Field::Csr) {
        return Err(PatternError(format!("`{pattern}` has two immediates")));
    } else if has(Field::Imm12) {
        ImmKind::I
    } else if has(Field::Imm12Hi) {
        ImmKind::S
    } else if has(Field::BImm12Hi) {
        ImmKind::B
    } else if has(Field::Imm20) {
        ImmKind::U
    } else if has(Field::JImm20) {
        ImmKind::J
    } else if has(Field::Shamt) {
        ImmKind::Shamt
    } else if has(Field::Csr) {
        ImmKind::Csr
    } else if has(Field::Pred) {
        ImmKind::Fence
    } else {
        ImmKind::None
    };
    let field_set = fields.iter().fold(0, |acc, f| acc | (1u32 << *f as u32));
    Ok(Encoding { mask, bits, fields, imm, field_set })
}

struct Tables {
    encodings: Vec<Encoding>,
    /// Rows indexed by the 7-bit major opcode, so decoding scans a handful of candidates.
    by_major: Vec<Vec<Opcode>>,
}

static TABLES: LazyLock<Tables> = LazyLock::new(|| {
    let encodings: Vec<Encoding> = INSTRUCTIONS
        .iter()
        .map(|row| parse_pattern(row.pattern).unwrap_or_else(|e| panic!("bad pattern for {}: {}", row.mnemonic, e.0)))
        .collect();
    let mut by_major = vec![Vec::new(); 128];
    for (row, enc) in INSTRUCTIONS.iter().zip(&encodings) {
        by_major[(enc.bits & 0x7f) as usize].push(row.opcode);
    }
    Tables { encodings, by_major }
});

impl Opcode {
    /// This row's derived encoding.
    pub fn encoding(self) -> &'static Encoding {
        &TABLES.encodings[self as usize]
    }
}

fn get(word: u32, f: Field) -> u32 {
    let (lo, w) = f.position();
    (word >> lo) & ((1u32 << w) - 1)
}

fn sext(v: u32, bits: u32) -> i32 {
    ((v << (32 - bits)) as i32) >> (32 - bits)
}

/// Decodes a word; `None` for anything that is not exactly one row (or uses a reserved
/// rounding mode, which the F extension makes an illegal instruction).
pub fn decode(word: u32) -> Option<Inst> {
    let t = &*TABLES;
    let op = *t.by_major[(word & 0x7f) as usize].iter().find(|op| {
        let e = &t.encodings[**op as usize];
        word & e.mask == e.bits
    })?;
    let e = &t.encodings[op as usize];
    let mut inst = Inst::new(op);
    for &f in &e.fields {
        let v = get(word, f);
        match f {
            Field::Rd => inst.rd = v as u8,
            Field::Rs1 | Field::Zimm => inst.rs1 = v as u8,
            Field::Rs2 => inst.rs2 = v as u8,
            Field::Rs3 => inst.rs3 = v as u8,
            Field::Rm => {
                if v == 5 || v == 6 {
                    return None;
                }
                inst.rm = v as u8
            }
            Field::Aq => inst.aq = v == 1,
            Field::Rl => inst.rl = v == 1,
            Field::Imm12
            | Field::Imm12Hi
            | Field::Imm12Lo
            | Field::BImm12Hi
            | Field::BImm12Lo
            | Field::Imm20
            | Field::JImm20
            | Field::Shamt
            | Field::Csr
            | Field::Pred
            | Field::Succ => {}
        }
    }
    inst.imm = match e.imm {
        ImmKind::None => 0,
        ImmKind::I => sext(get(word, Field::Imm12), 12),
        ImmKind::S => sext((get(word, Field::Imm12Hi) << 5) | get(word, Field::Imm12Lo), 12),
        ImmKind::B => {
            let hi = get(word, Field::BImm12Hi);
            let lo = get(word, Field::BImm12Lo);
            let v = ((hi >> 6) << 12) | ((lo & 1) << 11) | ((hi & 0x3f) << 5) | (lo & 0x1e);
            sext(v, 13)
        }
        ImmKind::U => (word & 0xffff_f000) as i32,
        ImmKind::J => {
            let f = get(word, Field::JImm20);
            let v = ((f >> 19) << 20) | ((f & 0xff) << 12) | (((f >> 8) & 1) << 11) | (((f >> 9) & 0x3ff) << 1);
            sext(v, 21)
        }
        ImmKind::Shamt => get(word, Field::Shamt) as i32,
        ImmKind::Csr => get(word, Field::Csr) as i32,
        ImmKind::Fence => ((get(word, Field::Pred) << 4) | get(word, Field::Succ)) as i32,
    };
    Some(inst)
}

/// Why an [`Inst`] cannot be encoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EncodeError {
    /// A register number above 31.
    Register { field: &'static str, value: u8 },
    /// An immediate outside its range, or misaligned; `min..=max` in steps of `align`.
    Immediate { value: i64, min: i64, max: i64, align: i64 },
    /// A reserved rounding mode.
    RoundingMode(u8),
}

impl std::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EncodeError::Register { field, value } => write!(f, "register {field} = {value} is not 0..31"),
            EncodeError::Immediate { value, min, max, align } => {
                write!(f, "immediate {value} is out of range: allowed {min}..={max}")?;
                if *align > 1 {
                    write!(f, " in multiples of {align}")?;
                }
                Ok(())
            }
            EncodeError::RoundingMode(rm) => write!(f, "rounding mode {rm} is reserved"),
        }
    }
}

impl std::error::Error for EncodeError {}

/// The range and alignment the immediate of a kind accepts, as `(min, max, align)`.
pub fn imm_range(kind: ImmKind) -> (i64, i64, i64) {
    match kind {
        ImmKind::None => (0, 0, 1),
        ImmKind::I | ImmKind::S => (-2048, 2047, 1),
        ImmKind::B => (-4096, 4094, 2),
        ImmKind::U => (i32::MIN as i64, i32::MAX as i64, 4096),
        ImmKind::J => (-(1 << 20), (1 << 20) - 2, 2),
        ImmKind::Shamt => (0, 31, 1),
        ImmKind::Csr => (0, 4095, 1),
        ImmKind::Fence => (0, 255, 1),
    }
}

fn put(word: &mut u32, f: Field, v: u32) {
    let (lo, w) = f.position();
    *word |= (v & ((1u32 << w) - 1)) << lo;
}

/// Encodes an instruction, checking every field's range.
pub fn encode(inst: &Inst) -> Result<u32, EncodeError> {
    let e = inst.op.encoding();
    let mut word = e.bits;
    let reg = |field: &'static str, value: u8| {
        if value < 32 { Ok(u32::from(value)) } else { Err(EncodeError::Register { field, value }) }
    };
    for &f in &e.fields {
        match f {
            Field::Rd => put(&mut word, f, reg("rd", inst.rd)?),
            Field::Rs1 | Field::Zimm => put(&mut word, f, reg("rs1", inst.rs1)?),
            Field::Rs2 => put(&mut word, f, reg("rs2", inst.rs2)?),
            Field::Rs3 => put(&mut word, f, reg("rs3", inst.rs3)?),
            Field::Rm => {
                if inst.rm > 7 || inst.rm == 5 || inst.rm == 6 {
                    return Err(EncodeError::RoundingMode(inst.rm));
                }
                put(&mut word, f, u32::from(inst.rm))
            }
            Field::Aq => put(&mut word, f, u32::from(inst.aq)),
            Field::Rl => put(&mut word, f, u32::from(inst.rl)),
            Field::Imm12
            | Field::Imm12Hi
            | Field::Imm12Lo
            | Field::BImm12Hi
            | Field::BImm12Lo
            | Field::Imm20
            | Field::JImm20
            | Field::Shamt
            | Field::Csr
            | Field::Pred
            | Field::Succ => {}
        }
    }
    let (min, max, align) = imm_range(e.imm);
    let v = i64::from(inst.imm);
    if v < min || v > max || v % align != 0 {
        return Err(EncodeError::Immediate { value: v, min, max, align });
    }
    Ok(place_imm(e.imm, word, inst.imm))
}

/// Replaces the immediate fields of kind `kind` in `word` by `imm` (no range check), as the
/// linker patches relocated instructions.
pub fn place_imm(kind: ImmKind, mut word: u32, imm: i32) -> u32 {
    let u = imm as u32;
    let clear = |word: &mut u32, fields: &[Field]| {
        for f in fields {
            let (lo, w) = f.position();
            *word &= !((((1u64 << w) - 1) as u32) << lo);
        }
    };
    match kind {
        ImmKind::I => clear(&mut word, &[Field::Imm12]),
        ImmKind::S => clear(&mut word, &[Field::Imm12Hi, Field::Imm12Lo]),
        ImmKind::B => clear(&mut word, &[Field::BImm12Hi, Field::BImm12Lo]),
        ImmKind::U | ImmKind::J => clear(&mut word, &[Field::Imm20]),
        ImmKind::Shamt => clear(&mut word, &[Field::Shamt]),
        ImmKind::Csr => clear(&mut word, &[Field::Csr]),
        ImmKind::Fence => clear(&mut word, &[Field::Pred, Field::Succ]),
        ImmKind::None => {}
    }
    match kind {
        ImmKind::None => {}
        ImmKind::I => put(&mut word, Field::Imm12, u),
        ImmKind::S => {
            put(&mut word, Field::Imm12Hi, u >> 5);
            put(&mut word, Field::Imm12Lo, u);
        }
        ImmKind::B => {
            put(&mut word, Field::BImm12Hi, ((u >> 12) & 1) << 6 | ((u >> 5) & 0x3f));
            put(&mut word, Field::BImm12Lo, (u & 0x1e) | ((u >> 11) & 1));
        }
        ImmKind::U => put(&mut word, Field::Imm20, u >> 12),
        ImmKind::J => {
            let f = ((u >> 20) & 1) << 19 | ((u >> 1) & 0x3ff) << 9 | ((u >> 11) & 1) << 8 | ((u >> 12) & 0xff);
            put(&mut word, Field::JImm20, f);
        }
        ImmKind::Shamt => put(&mut word, Field::Shamt, u),
        ImmKind::Csr => put(&mut word, Field::Csr, u),
        ImmKind::Fence => {
            put(&mut word, Field::Pred, u >> 4);
            put(&mut word, Field::Succ, u);
        }
    }
    word
}
