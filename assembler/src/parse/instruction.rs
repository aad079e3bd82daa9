//! Instructions: operands parsed by the kind each table row or alias names, and the
//! multi-instruction pseudo-instructions (`li`, `la`, `call`, loads and stores of a symbol).

use super::*;

/// A way to write a mnemonic: a row (with its ordering suffix) or an alias.
#[derive(Clone, Copy)]
struct Form {
    op: Opcode,
    operands: &'static [Operand],
    alias: Option<&'static Alias>,
    aq: bool,
    rl: bool,
}

impl Form {
    fn syntax(&self, mnemonic: &str) -> String {
        machrt_isa::doc::syntax(mnemonic, self.operands, false)
    }
}

/// Every way to write each mnemonic, built once from the table and the aliases.
static FORMS: LazyLock<HashMap<String, Vec<Form>>> = LazyLock::new(|| {
    let mut m: HashMap<String, Vec<Form>> = HashMap::default();
    for r in INSTRUCTIONS {
        let mut add = |name: String, aq, rl| {
            m.entry(name).or_default().push(Form { op: r.opcode, operands: r.operands, alias: None, aq, rl });
        };
        add(r.mnemonic.to_string(), false, false);
        if r.opcode.encoding().has(Field::Aq) {
            add(format!("{}.aq", r.mnemonic), true, false);
            add(format!("{}.rl", r.mnemonic), false, true);
            add(format!("{}.aqrl", r.mnemonic), true, true);
        }
    }
    for a in ALIASES {
        m.entry(a.mnemonic.to_string()).or_default().push(Form {
            op: a.base,
            operands: a.operands,
            alias: Some(a),
            aq: false,
            rl: false,
        });
    }
    m
});

fn forms(mnemonic: &str) -> &'static [Form] {
    FORMS.get(mnemonic).map_or(&[], Vec::as_slice)
}

const PSEUDOS: &[&str] =
    &["li", "la", "lla", "call", "tail", "jump", "lb", "lh", "lw", "lbu", "lhu", "flw", "sb", "sh", "sw", "fsw"];

/// Every mnemonic the assembler accepts, for suggestions.
fn all_mnemonics() -> Vec<String> {
    let mut v: Vec<String> = INSTRUCTIONS.iter().map(|r| r.mnemonic.to_string()).collect();
    v.extend(ALIASES.iter().map(|a| a.mnemonic.to_string()));
    v.extend(PSEUDOS.iter().map(|s| s.to_string()));
    v.sort();
    v.dedup();
    v
}

impl Parser {
    fn reg(&self, s: &RawStmt, g: (usize, usize), fp: bool) -> R<u8> {
        let span = group_span(s, g);
        if g.1 == g.0 + 1 && s.toks[g.0].kind == Tok::Ident {
            let name = s.text(g.0);
            let r = if fp { parse_f(name) } else { parse_x(name) };
            if let Some(r) = r {
                return Ok(r);
            }
            let other = if fp { parse_x(name) } else { parse_f(name) };
            if other.is_some() {
                let (is, want) = if fp { ("an integer", "an FP") } else { ("an FP", "an integer") };
                return Err(Diagnostic::error(
                    &span,
                    format!("`{name}` is {is} register, but this operand is {want} register"),
                ));
            }
            let mut e = Diagnostic::error(
                &span,
                format!("`{name}` is not {}", if fp { "an FP register" } else { "an integer register" }),
            );
            let names: Vec<String> = if fp {
                machrt_isa::reg::F_ABI.iter().map(|s| s.to_string()).chain((0..32).map(|i| format!("f{i}"))).collect()
            } else {
                machrt_isa::reg::X_ABI.iter().map(|s| s.to_string()).chain((0..32).map(|i| format!("x{i}"))).collect()
            };
            if let Some(sug) = suggest(name, names.iter().map(|s| s.as_str())) {
                e = e.with_help(format!("did you mean `{sug}`?"));
            }
            return Err(e);
        }
        Err(Diagnostic::error(&span, format!("expected {}", if fp { "an FP register" } else { "an integer register" })))
    }

    /// Splits `expr(reg)`; returns the expression range and the base register.
    pub(super) fn mem(&self, s: &RawStmt, g: (usize, usize)) -> R<((usize, usize), u8)> {
        let (a, b) = g;
        if b >= a + 3
            && s.toks[b - 1].kind == Tok::RParen
            && s.toks[b - 3].kind == Tok::LParen
            && s.toks[b - 2].kind == Tok::Ident
        {
            let base = self.reg(s, (b - 2, b - 1), false)?;
            return Ok(((a, b - 3), base));
        }
        Err(Diagnostic::error(&group_span(s, g), "expected a memory operand such as `8(sp)` or `%lo(sym)(a0)`"))
    }

    fn fence_set(&self, s: &RawStmt, g: (usize, usize)) -> R<i32> {
        let span = group_span(s, g);
        let text = if g.1 == g.0 + 1 { s.text(g.0) } else { "" };
        if text == "0" {
            return Ok(0);
        }
        let mut v = 0;
        let mut last = -1i32;
        for c in text.chars() {
            let i = "iorw".find(c).map(|i| i as i32).unwrap_or(-1);
            if i < 0 || i <= last {
                return Err(Diagnostic::error(&span, format!("`{text}` is not a fence set"))
                    .with_help("write the letters of `iorw` in that order, or 0"));
            }
            last = i;
            v |= 8 >> i;
        }
        if text.is_empty() {
            return Err(Diagnostic::error(&span, "expected a fence set such as `rw`"));
        }
        Ok(v)
    }

    /// Parses the operands of one form into an instruction.
    fn parse_form(&self, s: &RawStmt, form: &Form, groups: &[(usize, usize)], mspan: &Span) -> R<MachInst> {
        let mut inst = Inst::new(form.op);
        inst.aq = form.aq;
        inst.rl = form.rl;
        let mut imm = None;
        for (op, g) in form.operands.iter().zip(groups.iter().copied()) {
            match op {
                Operand::Xd => inst.rd = self.reg(s, g, false)?,
                Operand::Xs1 => inst.rs1 = self.reg(s, g, false)?,
                Operand::Xs2 => inst.rs2 = self.reg(s, g, false)?,
                Operand::Fd => inst.rd = self.reg(s, g, true)?,
                Operand::Fs1 => inst.rs1 = self.reg(s, g, true)?,
                Operand::Fs2 => inst.rs2 = self.reg(s, g, true)?,
                Operand::Fs3 => inst.rs3 = self.reg(s, g, true)?,
                Operand::ImmI => imm = Some((ImmUse::I, self.expr(s, g)?)),
                Operand::ImmU => imm = Some((ImmUse::U, self.expr(s, g)?)),
                Operand::Shamt => imm = Some((ImmUse::Shamt, self.expr(s, g)?)),
                Operand::Zimm => {
                    let e = self.expr(s, g)?;
                    match self.fold(&e) {
                        Some(v) if (0..32).contains(&v) => inst.rs1 = v as u8,
                        Some(v) => {
                            return Err(Diagnostic::error(
                                e.span(),
                                format!("immediate {v} is out of range: allowed 0..=31"),
                            ));
                        }
                        None => return Err(Diagnostic::error(e.span(), "expected a constant 0..=31")),
                    }
                }
                Operand::Csr => {
                    if g.1 == g.0 + 1 && s.toks[g.0].kind == Tok::Ident {
                        let name = s.text(g.0);
                        if let Some(n) = machrt_isa::csr::csr_number(name) {
                            inst.imm = i32::from(n);
                            continue;
                        }
                        let known = self.names.borrow().get(name).is_some_and(|id| self.consts.contains_key(&id));
                        if !known {
                            let mut e = Diagnostic::error(&s.span(g.0), format!("unknown CSR `{name}`"));
                            if let Some(sug) = suggest(name, machrt_isa::csr::CSRS.iter().map(|c| c.name)) {
                                e = e.with_help(format!("did you mean `{sug}`?"));
                            }
                            return Err(e);
                        }
                    }
                    imm = Some((ImmUse::Csr, self.expr(s, g)?));
                }
                Operand::BOff => imm = Some((ImmUse::B, self.expr(s, g)?)),
                Operand::JOff => imm = Some((ImmUse::J, self.expr(s, g)?)),
                Operand::MemI | Operand::MemS => {
                    let (eg, base) = self.mem(s, g)?;
                    inst.rs1 = base;
                    let e = if eg.0 == eg.1 { Expr::Num(0, group_span(s, g)) } else { self.expr(s, eg)? };
                    imm = Some((if *op == Operand::MemI { ImmUse::I } else { ImmUse::S }, e));
                }
                Operand::Amo => {
                    let (eg, base) = self.mem(s, g)?;
                    if eg.0 != eg.1 {
                        let e = self.expr(s, eg)?;
                        if self.fold(&e) != Some(0) {
                            return Err(Diagnostic::error(
                                e.span(),
                                "atomic memory operands take no offset other than 0",
                            ));
                        }
                    }
                    inst.rs1 = base;
                }
                Operand::Rm => {
                    let name = if g.1 == g.0 + 1 { s.text(g.0) } else { "" };
                    inst.rm = parse_rm(name).ok_or_else(|| {
                        Diagnostic::error(&group_span(s, g), format!("`{name}` is not a rounding mode"))
                            .with_help("use rne, rtz, rdn, rup, rmm or dyn")
                    })?;
                }
                Operand::Pred => inst.imm |= self.fence_set(s, g)? << 4,
                Operand::Succ => inst.imm |= self.fence_set(s, g)?,
            }
        }
        if let Some(a) = form.alias {
            a.complete(&mut inst);
            if a.fixed.iter().any(|(slot, _)| *slot == machrt_isa::alias::Slot::Imm) {
                imm = None;
            }
        }
        Ok(MachInst { word: Word::Inst(inst), imm, span: mspan.clone() })
    }

    pub(super) fn instruction(&mut self, s: &RawStmt, mnemonic: &str) -> R<()> {
        let mspan = s.span(0);
        let groups = split_commas(s, 1);
        for g in &groups {
            if g.0 == g.1 {
                return Err(Diagnostic::error(&group_span(s, *g), "empty operand"));
            }
        }
        if self.pseudo(s, mnemonic, &groups, &mspan)? {
            return Ok(());
        }
        let forms = forms(mnemonic);
        if forms.is_empty() {
            let mut e = Diagnostic::error(&mspan, format!("unknown mnemonic `{mnemonic}`"));
            let all = all_mnemonics();
            if let Some(sug) = suggest(mnemonic, all.iter().map(|s| s.as_str())) {
                e = e.with_help(format!("did you mean `{sug}`?"));
            }
            return Err(e);
        }
        let mut first_err = None;
        for f in forms {
            let n = f.operands.len();
            let optional_rm = f.operands.last() == Some(&Operand::Rm);
            let fits = groups.len() == n || (optional_rm && groups.len() + 1 == n);
            if !fits {
                continue;
            }
            match self.parse_form(s, f, &groups, &mspan) {
                Ok(mut mi) => {
                    if optional_rm
                        && groups.len() + 1 == n
                        && let Word::Inst(inst) = &mut mi.word
                    {
                        inst.rm = ROUND_DYN;
                    }
                    self.push(StmtKind::Instr(mi), &mspan);
                    return Ok(());
                }
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
        if let Some(e) = first_err {
            return Err(e);
        }
        let syntaxes: Vec<String> = forms.iter().map(|f| format!("`{}`", f.syntax(mnemonic))).collect();
        let counts: Vec<usize> = forms.iter().map(|f| f.operands.len()).collect();
        let span =
            if groups.is_empty() { mspan.clone() } else { group_span(s, (groups[0].0, groups[groups.len() - 1].1)) };
        let nwant = if counts.iter().all(|c| *c == counts[0]) {
            format!("{} operand{}", counts[0], if counts[0] == 1 { "" } else { "s" })
        } else {
            "a different number of operands".into()
        };
        Err(Diagnostic::error(
            &span,
            format!(
                "`{mnemonic}` takes {nwant}, but {} {} given",
                groups.len(),
                if groups.len() == 1 { "was" } else { "were" }
            ),
        )
        .with_help(format!("write {}", syntaxes.join(" or "))))
    }

    fn emit(&mut self, inst: Inst, imm: Option<(ImmUse, Expr)>, span: &Span) {
        self.push(StmtKind::Instr(MachInst { word: Word::Inst(inst), imm, span: span.clone() }), span);
    }

    /// `auipc base, %pcrel_hi(target)` under a fresh label, then `second` (whose rs1 is set to
    /// `base`) with `%pcrel_lo` of that label as its immediate of kind `usage`: the pair behind
    /// `la`, `lla` and the loads and stores of a symbol.
    fn pcrel_pair(&mut self, base: u8, target: Expr, mut second: Inst, usage: ImmUse, span: &Span) {
        let sp = target.span().clone();
        let label = self.pcrel_label(span);
        let mut auipc = Inst::new(Opcode::Auipc);
        auipc.rd = base;
        self.emit(auipc, Some((ImmUse::U, Expr::Reloc(RelocOp::PcrelHi, Box::new(target), sp.clone()))), span);
        second.rs1 = base;
        self.emit(second, Some((usage, Expr::Reloc(RelocOp::PcrelLo, Box::new(label), sp))), span);
    }

    fn pcrel_label(&mut self, span: &Span) -> Expr {
        let name = format!(".Lpcrel_hi{}", self.pcrel_labels);
        self.pcrel_labels += 1;
        let id = self.id(&name);
        self.push(StmtKind::Label(id), span);
        Expr::Sym(id, span.clone())
    }

    /// The multi-instruction pseudo-instructions. Returns false when `mnemonic` with these
    /// operands is not one of them (then the table and aliases are tried).
    fn pseudo(&mut self, s: &RawStmt, mnemonic: &str, g: &[(usize, usize)], span: &Span) -> R<bool> {
        // The shape `expr(name)`, whether or not `name` is a register (mem() says which).
        let is_mem = |_: &Self, (a, b): (usize, usize)| {
            b >= a + 3
                && s.toks[b - 1].kind == Tok::RParen
                && s.toks[b - 3].kind == Tok::LParen
                && s.toks[b - 2].kind == Tok::Ident
        };
        let no_register = |grp: (usize, usize)| -> R<()> {
            if grp.1 == grp.0 + 1 && s.toks[grp.0].kind == Tok::Ident {
                let n = s.text(grp.0);
                if parse_x(n).is_some() || parse_f(n).is_some() {
                    return Err(Diagnostic::error(
                        &s.span(grp.0),
                        format!("expected a memory operand such as `0({n})`, found the register `{n}`"),
                    ));
                }
            }
            Ok(())
        };
        let arity = |n: usize, syntax: &str| -> R<()> {
            if g.len() == n {
                Ok(())
            } else {
                let sp = if g.is_empty() { span.clone() } else { group_span(s, (g[0].0, g[g.len() - 1].1)) };
                Err(Diagnostic::error(
                    &sp,
                    format!(
                        "`{mnemonic}` takes {n} operand{}, but {} {} given",
                        if n == 1 { "" } else { "s" },
                        g.len(),
                        if g.len() == 1 { "was" } else { "were" }
                    ),
                )
                .with_help(format!("write `{syntax}`")))
            }
        };
        match mnemonic {
            "li" => {
                arity(2, "li rd, constant")?;
                let rd = self.reg(s, g[0], false)?;
                let e = self.expr(s, g[1])?;
                let Some(v) = self.fold(&e) else {
                    return Err(Diagnostic::error(e.span(), "`li` needs a constant known at this point").with_help(
                        "for the address of a symbol use `la`; define constants with .equ before their use",
                    ));
                };
                if !(i64::from(i32::MIN)..=i64::from(u32::MAX)).contains(&v) {
                    return Err(Diagnostic::error(
                        e.span(),
                        format!("immediate {v} is out of range: allowed {}..={} (a 32-bit value)", i32::MIN, u32::MAX),
                    ));
                }
                let v = v as i32;
                let lo = (v << 20) >> 20;
                let hi = v.wrapping_sub(lo);
                let mut addi = Inst::new(Opcode::Addi);
                addi.rd = rd;
                if hi == 0 {
                    addi.imm = lo;
                    self.emit(addi, None, span);
                } else {
                    let mut lui = Inst::new(Opcode::Lui);
                    lui.rd = rd;
                    lui.imm = hi;
                    self.emit(lui, None, span);
                    if lo != 0 {
                        addi.rs1 = rd;
                        addi.imm = lo;
                        self.emit(addi, None, span);
                    }
                }
            }
            "la" | "lla" => {
                arity(2, &format!("{mnemonic} rd, symbol"))?;
                let rd = self.reg(s, g[0], false)?;
                let target = self.expr(s, g[1])?;
                let mut addi = Inst::new(Opcode::Addi);
                addi.rd = rd;
                self.pcrel_pair(rd, target, addi, ImmUse::I, span);
            }
            "call" | "tail" | "jump" => {
                let (link, target_g) = match (mnemonic, g.len()) {
                    ("call", 1) => (1u8, g[0]),
                    ("call", 2) => (self.reg(s, g[0], false)?, g[1]),
                    ("tail", 1) => (6u8, g[0]),
                    ("jump", 2) => (self.reg(s, g[1], false)?, g[0]),
                    _ => {
                        arity(
                            if mnemonic == "jump" { 2 } else { 1 },
                            match mnemonic {
                                "call" => "call symbol",
                                "tail" => "tail symbol",
                                _ => "jump symbol, temp",
                            },
                        )?;
                        unreachable!("arity rejected the operand count")
                    }
                };
                let target = self.expr(s, target_g)?;
                let mut auipc = Inst::new(Opcode::Auipc);
                auipc.rd = link;
                let kind = if mnemonic == "jump" { ImmUse::Call } else { ImmUse::CallPlt };
                self.emit(auipc, Some((kind, target)), span);
                let mut jalr = Inst::new(Opcode::Jalr);
                jalr.rd = if mnemonic == "call" { link } else { 0 };
                jalr.rs1 = link;
                self.emit(jalr, None, span);
            }
            "lb" | "lh" | "lw" | "lbu" | "lhu" | "flw" if g.len() >= 2 && !is_mem(self, g[1]) => {
                let fp = mnemonic == "flw";
                let (rd, tmp) = if fp {
                    arity(3, "flw fd, symbol, temp")?;
                    (self.reg(s, g[0], true)?, self.reg(s, g[2], false)?)
                } else {
                    arity(2, &format!("{mnemonic} rd, symbol"))?;
                    let r = self.reg(s, g[0], false)?;
                    (r, r)
                };
                no_register(g[1])?;
                let target = self.expr(s, g[1])?;
                let mut ld = Inst::new(machrt_isa::opcode_by_mnemonic(mnemonic).expect("load rows exist"));
                ld.rd = rd;
                self.pcrel_pair(tmp, target, ld, ImmUse::I, span);
            }
            "sb" | "sh" | "sw" | "fsw" if g.len() == 3 => {
                let src = self.reg(s, g[0], mnemonic == "fsw")?;
                no_register(g[1])?;
                let target = self.expr(s, g[1])?;
                let tmp = self.reg(s, g[2], false)?;
                let mut st = Inst::new(machrt_isa::opcode_by_mnemonic(mnemonic).expect("store rows exist"));
                st.rs2 = src;
                self.pcrel_pair(tmp, target, st, ImmUse::S, span);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }
}
