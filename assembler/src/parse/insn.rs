//! `.insn`: an instruction written by its format and fields rather than its mnemonic, as GNU as
//! and LLVM take it (what stock compilers emit for inline assembly of custom instructions):
//!
//!   .insn r  OPCODE, FUNCT3, FUNCT7, RD, RS1, RS2
//!   .insn r  OPCODE, FUNCT3, FUNCT2, RD, RS1, RS2, RS3      (also `.insn r4`)
//!   .insn i  OPCODE, FUNCT3, RD, RS1, SIMM12                (also `RD, SIMM12(RS1)`)
//!   .insn s  OPCODE, FUNCT3, RS2, SIMM12(RS1)
//!   .insn b  OPCODE, FUNCT3, RS1, RS2, TARGET               (also `sb`)
//!   .insn u  OPCODE, RD, UIMM20
//!   .insn j  OPCODE, RD, TARGET                             (also `uj`)
//!   .insn [4,] VALUE                                        (a whole 32-bit word)
//!
//! OPCODE is a number whose low two bits are 11 or a major opcode's name (`CUSTOM_0`, `OP`,
//! `LOAD_FP`, ...). Registers may be integer or FP registers: only their numbers are encoded.
//! The 16-bit compressed formats are refused: the machine has no C extension.

use super::*;

/// The major opcodes by the names GNU as and LLVM give them.
const OPCODES: &[(&str, u32)] = &[
    ("LOAD", 0x03),
    ("LOAD_FP", 0x07),
    ("CUSTOM_0", 0x0b),
    ("MISC_MEM", 0x0f),
    ("OP_IMM", 0x13),
    ("AUIPC", 0x17),
    ("OP_IMM_32", 0x1b),
    ("STORE", 0x23),
    ("STORE_FP", 0x27),
    ("CUSTOM_1", 0x2b),
    ("AMO", 0x2f),
    ("OP", 0x33),
    ("LUI", 0x37),
    ("OP_32", 0x3b),
    ("MADD", 0x43),
    ("MSUB", 0x47),
    ("NMSUB", 0x4b),
    ("NMADD", 0x4f),
    ("OP_FP", 0x53),
    ("OP_V", 0x57),
    ("CUSTOM_2", 0x5b),
    ("BRANCH", 0x63),
    ("JALR", 0x67),
    ("JAL", 0x6f),
    ("SYSTEM", 0x73),
    ("OP_P", 0x77),
    ("CUSTOM_3", 0x7b),
];

impl Parser {
    /// A constant operand of `bits` bits (unsigned) named `what`.
    fn insn_field(&self, s: &RawStmt, g: (usize, usize), bits: u32, what: &str) -> R<u32> {
        let e = self.expr(s, g)?;
        let max = (1i64 << bits) - 1;
        match self.fold(&e) {
            Some(v) if (0..=max).contains(&v) => Ok(v as u32),
            Some(v) => {
                Err(Diagnostic::error(&group_span(s, g), format!("{what} {v} is out of range: allowed 0..={max}")))
            }
            None => Err(Diagnostic::error(&group_span(s, g), format!("{what} must be a constant"))),
        }
    }

    fn insn_opcode(&self, s: &RawStmt, g: (usize, usize)) -> R<u32> {
        if g.1 == g.0 + 1 && s.toks[g.0].kind == Tok::Ident {
            let name = s.text(g.0);
            if let Some(&(_, v)) = OPCODES.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)) {
                return Ok(v);
            }
            if !self.consts.contains_key(&self.id(name)) {
                let mut d = Diagnostic::error(&group_span(s, g), format!("`{name}` is not a major opcode"));
                if let Some(sug) = suggest(name, OPCODES.iter().map(|(n, _)| *n)) {
                    d = d.with_help(format!("did you mean `{sug}`?"));
                }
                return Err(d);
            }
        }
        let v = self.insn_field(s, g, 7, "the opcode")?;
        if v & 3 != 3 {
            return Err(Diagnostic::error(
                &group_span(s, g),
                format!("opcode {v:#x} is a 16-bit (compressed) opcode: its low two bits must be 11"),
            )
            .with_help("the machine has no C extension; `.insn` takes 32-bit formats"));
        }
        Ok(v)
    }

    /// A register of either file: its number.
    fn insn_reg(&self, s: &RawStmt, g: (usize, usize)) -> R<u32> {
        if g.1 == g.0 + 1 && s.toks[g.0].kind == Tok::Ident {
            let name = s.text(g.0);
            if let Some(r) = parse_x(name).or_else(|| parse_f(name)) {
                return Ok(u32::from(r));
            }
        }
        Err(Diagnostic::error(&group_span(s, g), "expected a register (integer or FP)"))
    }

    /// `.insn ...`: one instruction word.
    pub(super) fn insn(&mut self, s: &RawStmt) -> R<()> {
        let span = s.span(0);
        if s.toks.len() < 2 {
            return Err(Diagnostic::error(&span, "`.insn` needs a format and its fields, or a value")
                .with_help("write `.insn r OPCODE, FUNCT3, FUNCT7, RD, RS1, RS2` or `.insn 0x0000100b`"));
        }
        let format = (s.toks[1].kind == Tok::Ident).then(|| s.text(1).to_ascii_lowercase());
        let groups = split_commas(s, if format.is_some() { 2 } else { 1 });
        let Some(format) = format else { return self.insn_value(s, &groups) };
        let n = groups.len();
        let wants = |k: &[usize], syntax: &str| -> R<()> {
            if k.contains(&n) {
                Ok(())
            } else {
                Err(Diagnostic::error(
                    &group_span(s, (1, s.toks.len())),
                    format!("`.insn {format}` takes {syntax}; found {n} operand{}", if n == 1 { "" } else { "s" }),
                ))
            }
        };
        let g = &groups;
        let (word, imm) = match format.as_str() {
            "r" | "r4" => {
                let r4 = format == "r4" || n == 7;
                if r4 {
                    wants(&[7], "OPCODE, FUNCT3, FUNCT2, RD, RS1, RS2, RS3")?;
                } else {
                    wants(&[6], "OPCODE, FUNCT3, FUNCT7, RD, RS1, RS2 (or seven with RS3)")?;
                }
                let op = self.insn_opcode(s, g[0])?;
                let f3 = self.insn_field(s, g[1], 3, "funct3")?;
                let f = if r4 {
                    self.insn_field(s, g[2], 2, "funct2")? | self.insn_reg(s, g[6])? << 2
                } else {
                    self.insn_field(s, g[2], 7, "funct7")?
                };
                let (rd, rs1, rs2) = (self.insn_reg(s, g[3])?, self.insn_reg(s, g[4])?, self.insn_reg(s, g[5])?);
                (op | rd << 7 | f3 << 12 | rs1 << 15 | rs2 << 20 | f << 25, None)
            }
            "i" => {
                wants(&[4, 5], "OPCODE, FUNCT3, RD, RS1, SIMM12 or OPCODE, FUNCT3, RD, SIMM12(RS1)")?;
                let op = self.insn_opcode(s, g[0])?;
                let f3 = self.insn_field(s, g[1], 3, "funct3")?;
                let rd = self.insn_reg(s, g[2])?;
                let (rs1, e) = if n == 5 {
                    (self.insn_reg(s, g[3])?, self.expr(s, g[4])?)
                } else {
                    let (e, base) = self.mem(s, g[3])?;
                    (u32::from(base), self.imm_expr(s, e)?)
                };
                (op | rd << 7 | f3 << 12 | rs1 << 15, Some((ImmUse::I, e)))
            }
            "s" => {
                wants(&[4], "OPCODE, FUNCT3, RS2, SIMM12(RS1)")?;
                let op = self.insn_opcode(s, g[0])?;
                let f3 = self.insn_field(s, g[1], 3, "funct3")?;
                let rs2 = self.insn_reg(s, g[2])?;
                let (e, base) = self.mem(s, g[3])?;
                (op | f3 << 12 | u32::from(base) << 15 | rs2 << 20, Some((ImmUse::S, self.imm_expr(s, e)?)))
            }
            "b" | "sb" => {
                wants(&[5], "OPCODE, FUNCT3, RS1, RS2, TARGET")?;
                let op = self.insn_opcode(s, g[0])?;
                let f3 = self.insn_field(s, g[1], 3, "funct3")?;
                let (rs1, rs2) = (self.insn_reg(s, g[2])?, self.insn_reg(s, g[3])?);
                (op | f3 << 12 | rs1 << 15 | rs2 << 20, Some((ImmUse::B, self.expr(s, g[4])?)))
            }
            "u" => {
                wants(&[3], "OPCODE, RD, UIMM20")?;
                let op = self.insn_opcode(s, g[0])?;
                let rd = self.insn_reg(s, g[1])?;
                (op | rd << 7, Some((ImmUse::U, self.expr(s, g[2])?)))
            }
            "j" | "uj" => {
                wants(&[3], "OPCODE, RD, TARGET")?;
                let op = self.insn_opcode(s, g[0])?;
                let rd = self.insn_reg(s, g[1])?;
                (op | rd << 7, Some((ImmUse::J, self.expr(s, g[2])?)))
            }
            "cr" | "ci" | "ciw" | "css" | "cl" | "cs" | "ca" | "cb" | "cj" => {
                return Err(Diagnostic::error(&s.span(1), format!("`.insn {format}` is a 16-bit (compressed) format"))
                    .with_help("the machine has no C extension; use r, r4, i, s, b, u or j"));
            }
            _ => {
                let mut d = Diagnostic::error(&s.span(1), format!("`{format}` is not an instruction format"));
                if let Some(sug) = suggest(&format, ["r", "r4", "i", "s", "b", "sb", "u", "j", "uj"]) {
                    d = d.with_help(format!("did you mean `{sug}`?"));
                }
                return Err(d);
            }
        };
        let kind = match imm.as_ref().map(|(u, _)| *u) {
            Some(ImmUse::I) => ImmKind::I,
            Some(ImmUse::S) => ImmKind::S,
            Some(ImmUse::B) => ImmKind::B,
            Some(ImmUse::U) => ImmKind::U,
            Some(ImmUse::J) => ImmKind::J,
            _ => ImmKind::None,
        };
        self.push(StmtKind::Instr(MachInst { word: Word::Raw(word, kind), imm, span: span.clone() }), &span);
        Ok(())
    }

    /// The offset of a memory operand (none written: 0).
    fn imm_expr(&self, s: &RawStmt, e: (usize, usize)) -> R<Expr> {
        if e.0 == e.1 { Ok(Expr::Num(0, group_span(s, e))) } else { self.expr(s, e) }
    }

    /// `.insn VALUE` or `.insn LENGTH, VALUE`: a whole 32-bit instruction word.
    fn insn_value(&mut self, s: &RawStmt, groups: &[(usize, usize)]) -> R<()> {
        let span = s.span(0);
        let value = match groups {
            [v] => *v,
            [len, v] => {
                let n = self.insn_field(s, *len, 8, "the length")?;
                if n != 4 {
                    return Err(Diagnostic::error(
                        &group_span(s, *len),
                        format!("an instruction of {n} bytes: this machine's are 4 bytes long"),
                    ));
                }
                *v
            }
            _ => {
                return Err(Diagnostic::error(&group_span(s, (1, s.toks.len())), "`.insn` takes [LENGTH,] VALUE"));
            }
        };
        let word = self.insn_field(s, value, 32, "the instruction word")?;
        if word & 3 != 3 {
            return Err(Diagnostic::error(
                &group_span(s, value),
                format!("{word:#010x} is not a 32-bit instruction: its low two bits must be 11"),
            ));
        }
        self.push(
            StmtKind::Instr(MachInst { word: Word::Raw(word, ImmKind::None), imm: None, span: span.clone() }),
            &span,
        );
        Ok(())
    }
}
