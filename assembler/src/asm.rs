//! The two-pass assembler: lays out sections and symbols (pass 1), then encodes instructions
//! and data, resolving what it can and emitting RISC-V relocations for the rest (pass 2).

use crate::diag::{Diagnostic, Span};
use crate::expr::{BinOp, Expr, LocalLabels, RelocOp, UnOp, binop_value, unop};
use crate::object_file::{Bind, Kind, ObjReloc, ObjSection, ObjSymbol, ObjectFile, SymSection};
use crate::parse::{Binding, ImmUse, MachInst, SectionSpec, Stmt, StmtKind, SymType};
use crate::reloc::*;
use machrt_isa::fxhash::FxHashMap as HashMap;
use machrt_isa::memmap::{EF_MACHRT_XRT, EF_RISCV_FLOAT_ABI_SINGLE};
use machrt_isa::{Extension, encode};

#[derive(Clone, Debug)]
enum Def {
    Undefined,
    Label { section: usize, offset: u64 },
    Abs(i64),
    Deferred(Expr),
    Common { size: u64, align: u64 },
}

#[derive(Clone, Debug)]
struct Symbol {
    name: String,
    def: Def,
    def_span: Option<Span>,
    bind: Option<Binding>,
    ty: SymType,
    size: Option<Expr>,
    in_reloc: bool,
    first_use: Option<Span>,
}

#[derive(Clone, Copy, Debug)]
enum Val {
    Abs(i64),
    Rel { sym: usize, add: i64 },
}

struct Sect {
    spec: SectionSpec,
    data: Vec<u8>,
    size: u64,
    align: u64,
    relocs: Vec<ObjReloc>,
}

/// One source line per instruction address, for profiles and error messages.
#[derive(Clone, Debug)]
pub struct LineEntry {
    /// Index into the object's sections.
    pub section: usize,
    pub offset: u64,
    pub file: std::rc::Rc<str>,
    pub line: u32,
}

/// The result of assembling: the object and its line table.
pub struct Assembled {
    pub object: ObjectFile,
    pub lines: Vec<LineEntry>,
}

struct Asm {
    sections: Vec<Sect>,
    by_name: HashMap<String, usize>,
    symbols: Vec<Symbol>,
    errors: Vec<Diagnostic>,
    uses_xrt: bool,
    dot_labels: u32,
}

const NOP: u32 = 0x0000_0013;

impl Asm {
    fn section(&mut self, spec: &SectionSpec) -> usize {
        if let Some(&i) = self.by_name.get(&spec.name) {
            return i;
        }
        self.by_name.insert(spec.name.clone(), self.sections.len());
        self.sections.push(Sect { spec: spec.clone(), data: Vec::new(), size: 0, align: 4, relocs: Vec::new() });
        self.sections.len() - 1
    }

    /// A new symbol of this run (the parser's symbols come first, by their ids).
    fn new_symbol(&mut self, name: &str) -> usize {
        self.symbols.push(Symbol {
            name: name.to_string(),
            def: Def::Undefined,
            def_span: None,
            bind: None,
            ty: SymType::NoType,
            size: None,
            in_reloc: false,
            first_use: None,
        });
        self.symbols.len() - 1
    }

    fn define(&mut self, id: u32, def: Def, span: &Span) {
        let i = id as usize;
        let s = &mut self.symbols[i];
        let redefinable =
            matches!(s.def, Def::Abs(_) | Def::Deferred(_)) && matches!(def, Def::Abs(_) | Def::Deferred(_));
        if !matches!(s.def, Def::Undefined) && !redefinable {
            let prev = s
                .def_span
                .as_ref()
                .map(|p| format!(" (first defined at {}:{}:{})", p.line.file, p.line.line, p.col()))
                .unwrap_or_default();
            let shown = LocalLabels::display(&s.name);
            self.errors.push(Diagnostic::error(span, format!("symbol `{shown}` is already defined{prev}")));
            return;
        }
        s.def = def;
        s.def_span = Some(span.clone());
    }

    /// Evaluates an expression; `dot` is the current location.
    fn eval(&mut self, e: &Expr, dot: (usize, u64), depth: u32) -> Result<Val, Diagnostic> {
        if depth > 100 {
            return Err(Diagnostic::error(e.span(), "symbol definitions refer to each other in a cycle"));
        }
        Ok(match e {
            Expr::Num(v, _) => Val::Abs(*v),
            Expr::Dot(_) => {
                let name = format!(".Ldot{}", self.dot_labels);
                self.dot_labels += 1;
                let i = self.new_symbol(&name);
                self.symbols[i].def = Def::Label { section: dot.0, offset: dot.1 };
                Val::Rel { sym: i, add: 0 }
            }
            Expr::Sym(name, span) => {
                let i = *name as usize;
                if self.symbols[i].first_use.is_none() {
                    self.symbols[i].first_use = Some(span.clone());
                }
                match self.symbols[i].def.clone() {
                    Def::Abs(v) => Val::Abs(v),
                    Def::Deferred(inner) => self.eval(&inner, dot, depth + 1)?,
                    Def::Undefined | Def::Label { .. } | Def::Common { .. } => Val::Rel { sym: i, add: 0 },
                }
            }
            Expr::Unary(op, a, span) => match self.eval(a, dot, depth)? {
                Val::Abs(v) => Val::Abs(unop(*op, v)),
                Val::Rel { .. } if *op == UnOp::Neg => {
                    return Err(Diagnostic::error(span, "cannot negate a symbol address"));
                }
                Val::Rel { .. } => {
                    return Err(Diagnostic::error(span, "this operator cannot apply to a symbol address"));
                }
            },
            Expr::Binary(op, a, b, span) => {
                let (x, y) = (self.eval(a, dot, depth)?, self.eval(b, dot, depth)?);
                match (op, x, y) {
                    (_, Val::Abs(x), Val::Abs(y)) => Val::Abs(binop_value(*op, x, y, span)?),
                    (BinOp::Add, Val::Rel { sym, add }, Val::Abs(v))
                    | (BinOp::Add, Val::Abs(v), Val::Rel { sym, add }) => Val::Rel { sym, add: add.wrapping_add(v) },
                    (BinOp::Sub, Val::Rel { sym, add }, Val::Abs(v)) => Val::Rel { sym, add: add.wrapping_sub(v) },
                    (BinOp::Sub, Val::Rel { sym: s1, add: a1 }, Val::Rel { sym: s2, add: a2 }) => {
                        match (&self.symbols[s1].def, &self.symbols[s2].def) {
                            (Def::Label { section: x, offset: o1 }, Def::Label { section: y, offset: o2 })
                                if x == y =>
                            {
                                Val::Abs((*o1 as i64 + a1) - (*o2 as i64 + a2))
                            }
                            _ => {
                                return Err(Diagnostic::error(
                                    span,
                                    "can only subtract symbols defined in the same section",
                                ));
                            }
                        }
                    }
                    _ => {
                        return Err(Diagnostic::error(
                            span,
                            "an expression with a symbol must be `symbol + constant` or the difference of two symbols",
                        ));
                    }
                }
            }
            Expr::Reloc(op, _, span) => {
                return Err(Diagnostic::error(
                    span,
                    format!("`{}` is only allowed as a whole instruction immediate", op.name()),
                ));
            }
        })
    }

    /// Evaluates to a constant in pass 1 (sizes, alignments).
    fn eval_const(&mut self, e: &Expr, dot: (usize, u64), what: &str) -> Result<i64, Diagnostic> {
        match self.eval(e, dot, 0)? {
            Val::Abs(v) => Ok(v),
            Val::Rel { .. } => Err(Diagnostic::error(e.span(), format!("{what} must be a constant"))),
        }
    }

    fn reloc(&mut self, section: usize, offset: u64, rtype: u32, target: Option<(usize, i64)>) {
        let (symbol, addend) = match target {
            Some((s, a)) => {
                self.symbols[s].in_reloc = true;
                (Some(s), a)
            }
            None => (None, 0),
        };
        self.sections[section].relocs.push(ObjReloc { offset, rtype, symbol, addend });
    }

    /// Resolves an instruction's immediate to a value or a relocation; returns the encoded word.
    fn encode_inst(&mut self, mi: &MachInst, section: usize, offset: u64) -> Result<u32, Diagnostic> {
        let mut inst = mi.inst;
        if inst.op.spec().ext == Extension::Xrt {
            self.uses_xrt = true;
        }
        if let Some((usage, expr)) = &mi.imm {
            let span = expr.span().clone();
            let dot = (section, offset);
            let range_err = |v: i64, lo: i64, hi: i64, extra: &str| {
                Diagnostic::error(&span, format!("immediate {v} is out of range: allowed {lo}..={hi}{extra}"))
            };
            let local_offset = |this: &Self, sym: usize, add: i64| -> Option<i64> {
                match this.symbols[sym].def {
                    Def::Label { section: s, offset: o }
                        if s == section && this.symbols[sym].bind != Some(Binding::Weak) =>
                    {
                        Some(o as i64 + add - offset as i64)
                    }
                    _ => None,
                }
            };
            match (usage, expr.reloc_op()) {
                (ImmUse::I | ImmUse::S, Some(op)) => {
                    let Expr::Reloc(_, inner, _) = expr else { unreachable!("reloc_op implies Reloc") };
                    let store = *usage == ImmUse::S;
                    match (op, self.eval(inner, dot, 0)?) {
                        (RelocOp::Lo, Val::Abs(v)) => inst.imm = ((v as i32) << 20) >> 20,
                        (RelocOp::Lo, Val::Rel { sym, add }) => self.reloc(
                            section,
                            offset,
                            if store { R_RISCV_LO12_S } else { R_RISCV_LO12_I },
                            Some((sym, add)),
                        ),
                        (RelocOp::PcrelLo, Val::Rel { sym, add }) => self.reloc(
                            section,
                            offset,
                            if store { R_RISCV_PCREL_LO12_S } else { R_RISCV_PCREL_LO12_I },
                            Some((sym, add)),
                        ),
                        (RelocOp::PcrelLo, Val::Abs(_)) => {
                            return Err(Diagnostic::error(
                                &span,
                                "`%pcrel_lo` takes the label of the matching `auipc`",
                            ));
                        }
                        (RelocOp::Hi | RelocOp::PcrelHi, _) => {
                            return Err(Diagnostic::error(
                                &span,
                                format!(
                                    "`{}` gives a 20-bit value; a 12-bit immediate takes `%lo` or `%pcrel_lo`",
                                    op.name()
                                ),
                            ));
                        }
                    }
                }
                (ImmUse::U, Some(op)) => {
                    let Expr::Reloc(_, inner, _) = expr else { unreachable!("reloc_op implies Reloc") };
                    match (op, self.eval(inner, dot, 0)?) {
                        (RelocOp::Hi, Val::Abs(v)) => {
                            inst.imm = ((v as i32).wrapping_add(0x800) as u32 & 0xffff_f000) as i32
                        }
                        (RelocOp::Hi, Val::Rel { sym, add }) => {
                            self.reloc(section, offset, R_RISCV_HI20, Some((sym, add)))
                        }
                        (RelocOp::PcrelHi, Val::Rel { sym, add }) => {
                            self.reloc(section, offset, R_RISCV_PCREL_HI20, Some((sym, add)))
                        }
                        (RelocOp::PcrelHi, Val::Abs(v)) => {
                            self.reloc(section, offset, R_RISCV_PCREL_HI20, None);
                            if let Some(r) = self.sections[section].relocs.last_mut() {
                                r.addend = v;
                            }
                        }
                        (RelocOp::Lo | RelocOp::PcrelLo, _) => {
                            return Err(Diagnostic::error(
                                &span,
                                format!(
                                    "`{}` gives a 12-bit value; a 20-bit immediate takes `%hi` or `%pcrel_hi`",
                                    op.name()
                                ),
                            ));
                        }
                    }
                }
                (_, Some(op)) => {
                    return Err(Diagnostic::error(&span, format!("`{}` is not allowed in this operand", op.name())));
                }
                (ImmUse::I | ImmUse::S, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (-2048..=2047).contains(&v) => inst.imm = v as i32,
                    Val::Abs(v) => return Err(range_err(v, -2048, 2047, "")),
                    Val::Rel { .. } => {
                        return Err(Diagnostic::error(&span, "a symbol address does not fit a 12-bit immediate")
                            .with_help("write %lo(symbol) after a %hi, or %pcrel_lo(label) after an auipc"));
                    }
                },
                (ImmUse::U, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (0..=0xfffff).contains(&v) => inst.imm = (v << 12) as u32 as i32,
                    Val::Abs(v) => return Err(range_err(v, 0, 0xfffff, "")),
                    Val::Rel { .. } => {
                        return Err(Diagnostic::error(&span, "a symbol address does not fit a 20-bit immediate")
                            .with_help("write %hi(symbol) or %pcrel_hi(symbol)"));
                    }
                },
                (ImmUse::Shamt, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (0..=31).contains(&v) => inst.imm = v as i32,
                    Val::Abs(v) => return Err(range_err(v, 0, 31, "")),
                    Val::Rel { .. } => return Err(Diagnostic::error(&span, "a shift amount must be a constant")),
                },
                (ImmUse::Csr, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (0..=4095).contains(&v) => inst.imm = v as i32,
                    Val::Abs(v) => return Err(range_err(v, 0, 4095, "")),
                    Val::Rel { .. } => return Err(Diagnostic::error(&span, "a CSR number must be a constant")),
                },
                (ImmUse::Zimm, None) => unreachable!("Zimm operands are folded by the parser"),
                (ImmUse::B | ImmUse::J, None) => {
                    let (lo, hi, rtype) = if *usage == ImmUse::B {
                        (-4096, 4094, R_RISCV_BRANCH)
                    } else {
                        (-(1 << 20), (1 << 20) - 2, R_RISCV_JAL)
                    };
                    let v = match self.eval(expr, dot, 0)? {
                        Val::Abs(v) => Some(v),
                        Val::Rel { sym, add } => match local_offset(self, sym, add) {
                            Some(v) => Some(v),
                            None => {
                                self.reloc(section, offset, rtype, Some((sym, add)));
                                None
                            }
                        },
                    };
                    if let Some(v) = v {
                        if !(lo..=hi).contains(&v) || v % 2 != 0 {
                            return Err(Diagnostic::error(
                                &span,
                                format!("branch offset {v} is out of range: allowed {lo}..={hi} in multiples of 2"),
                            ));
                        }
                        inst.imm = v as i32;
                    }
                }
                (ImmUse::CallPlt | ImmUse::Call, None) => {
                    let rtype = if *usage == ImmUse::Call { R_RISCV_CALL } else { R_RISCV_CALL_PLT };
                    match self.eval(expr, dot, 0)? {
                        Val::Rel { sym, add } => self.reloc(section, offset, rtype, Some((sym, add))),
                        Val::Abs(v) => {
                            self.reloc(section, offset, rtype, None);
                            if let Some(r) = self.sections[section].relocs.last_mut() {
                                r.addend = v;
                            }
                        }
                    }
                }
            }
        }
        encode(&inst).map_err(|e| Diagnostic::error(&mi.span, e.to_string()))
    }
}

/// The current section and the ones `.previous` and `.popsection` return to.
struct Cursor {
    cur: usize,
    prev: usize,
    stack: Vec<usize>,
}

impl Cursor {
    /// Applies a section directive; `Ok(false)` when the statement is not one.
    fn apply(&mut self, a: &mut Asm, kind: &StmtKind, span: &Span) -> Result<bool, Diagnostic> {
        match kind {
            StmtKind::Section(spec) => {
                let i = a.section(spec);
                if a.sections[i].spec != *spec {
                    return Err(Diagnostic::error(
                        span,
                        format!("section `{}` was declared with other flags before", spec.name),
                    ));
                }
                self.prev = self.cur;
                self.cur = i;
            }
            StmtKind::PushSection(spec) => {
                self.stack.push(self.cur);
                self.prev = self.cur;
                self.cur = a.section(spec);
            }
            StmtKind::PopSection => {
                let Some(top) = self.stack.pop() else {
                    return Err(Diagnostic::error(span, "`.popsection` without `.pushsection`"));
                };
                self.prev = self.cur;
                self.cur = top;
            }
            StmtKind::Previous => std::mem::swap(&mut self.cur, &mut self.prev),
            _ => return Ok(false),
        }
        Ok(true)
    }
}

fn sect_dot(cur: usize, sects: &[Sect]) -> (usize, u64) {
    (cur, sects[cur].size)
}

/// Assembles parsed statements into an object.
pub fn assemble_stmts(stmts: &[Stmt], names: &[String]) -> Result<Assembled, Vec<Diagnostic>> {
    let mut a = Asm {
        sections: Vec::new(),
        by_name: HashMap::default(),
        symbols: Vec::new(),
        errors: Vec::new(),
        uses_xrt: false,
        dot_labels: 0,
    };
    for n in names {
        a.new_symbol(n);
    }
    let text = a.section(&SectionSpec::named(".text"));

    // ---- pass 1: layout ----
    let mut cursor = Cursor { cur: text, prev: text, stack: Vec::new() };
    let mut pads: Vec<u64> = Vec::with_capacity(stmts.len());
    for st in stmts {
        let mut pad = 0;
        let r: Result<(), Diagnostic> = (|| {
            if cursor.apply(&mut a, &st.kind, &st.span)? {
                return Ok(());
            }
            let cur = cursor.cur;
            match &st.kind {
                StmtKind::Label(n) => {
                    let off = a.sections[cur].size;
                    a.define(*n, Def::Label { section: cur, offset: off }, &st.span);
                }
                StmtKind::Section(_) | StmtKind::PushSection(_) | StmtKind::PopSection | StmtKind::Previous => {}
                StmtKind::Data { width, values } => a.sections[cur].size += u64::from(*width) * values.len() as u64,
                StmtKind::Bytes(b) => a.sections[cur].size += b.len() as u64,
                StmtKind::Zero { size, .. } => {
                    let n = a.eval_const(size, sect_dot(cur, &a.sections), "a `.zero`/`.space` size")?;
                    if !(0..=1 << 26).contains(&n) {
                        return Err(Diagnostic::error(
                            size.span(),
                            format!("size {n} is out of range: allowed 0..=67108864"),
                        ));
                    }
                    a.sections[cur].size += n as u64;
                }
                StmtKind::Align { pow, bytes, .. } => {
                    let v = a.eval_const(pow, sect_dot(cur, &a.sections), "an alignment")?;
                    let align = if *bytes {
                        if v <= 0 || v & (v - 1) != 0 || v > 1 << 16 {
                            return Err(Diagnostic::error(
                                pow.span(),
                                format!("alignment {v} is not a power of two in 1..=65536"),
                            ));
                        }
                        v as u64
                    } else {
                        if !(0..=16).contains(&v) {
                            return Err(Diagnostic::error(
                                pow.span(),
                                format!("alignment exponent {v} is out of range: allowed 0..=16"),
                            ));
                        }
                        1u64 << v
                    };
                    let s = &mut a.sections[cur];
                    s.align = s.align.max(align);
                    pad = s.size.next_multiple_of(align) - s.size;
                    s.size += pad;
                }
                StmtKind::Equ(n, e) => {
                    let def = match e {
                        Expr::Num(v, _) => Def::Abs(*v),
                        _ => Def::Deferred(e.clone()),
                    };
                    a.define(*n, def, &st.span);
                }
                StmtKind::Bind(n, b) => {
                    let i = *n as usize;
                    a.symbols[i].bind = Some(*b);
                }
                StmtKind::Type(n, t) => {
                    let i = *n as usize;
                    a.symbols[i].ty = *t;
                }
                StmtKind::Size(n, e) => {
                    let i = *n as usize;
                    a.symbols[i].size = Some(e.clone());
                }
                StmtKind::Comm { name, size, align, local } => {
                    let n = a.eval_const(size, sect_dot(cur, &a.sections), "a common symbol's size")?;
                    let al = match align {
                        Some(e) => a.eval_const(e, sect_dot(cur, &a.sections), "an alignment")?,
                        None => 4,
                    };
                    if n < 0 || al <= 0 || al & (al - 1) != 0 {
                        return Err(Diagnostic::error(
                            &st.span,
                            "common symbols need a size >= 0 and a power-of-two alignment",
                        ));
                    }
                    if *local {
                        let bss = a.section(&SectionSpec::named(".bss"));
                        let s = &mut a.sections[bss];
                        s.align = s.align.max(al as u64);
                        let off = s.size.next_multiple_of(al as u64);
                        s.size = off + n as u64;
                        a.define(*name, Def::Label { section: bss, offset: off }, &st.span);
                    } else {
                        a.define(*name, Def::Common { size: n as u64, align: al as u64 }, &st.span);
                        let i = *name as usize;
                        a.symbols[i].bind.get_or_insert(Binding::Global);
                    }
                }
                StmtKind::Instr(_) => {
                    let s = &mut a.sections[cur];
                    if s.spec.nobits {
                        return Err(Diagnostic::error(
                            &st.span,
                            format!("instructions cannot go into `{}`, a section without contents", s.spec.name),
                        ));
                    }
                    s.size += 4;
                }
            }
            Ok(())
        })();
        if let Err(d) = r {
            a.errors.push(d);
        }
        pads.push(pad);
    }

    // ---- pass 2: contents ----
    for s in &mut a.sections {
        s.size = 0;
    }
    let mut cursor = Cursor { cur: text, prev: text, stack: Vec::new() };
    let mut lines = Vec::new();
    for (st, pad) in stmts.iter().zip(pads) {
        let r: Result<(), Diagnostic> = (|| {
            // Pass 1 reported any error of a section directive; follow the same path.
            if cursor.apply(&mut a, &st.kind, &st.span).unwrap_or(true) {
                return Ok(());
            }
            let cur = cursor.cur;
            match &st.kind {
                StmtKind::Section(_) | StmtKind::PushSection(_) | StmtKind::PopSection | StmtKind::Previous => {}
                StmtKind::Data { width, values } => {
                    if a.sections[cur].spec.nobits {
                        // Zeros are fine in a section without contents (compilers emit `.word 0`
                        // in .sbss); anything else has nowhere to go.
                        a.sections[cur].size += u64::from(*width) * values.len() as u64;
                        for v in values {
                            if !matches!(a.eval(v, (cur, 0), 0)?, Val::Abs(0)) {
                                return Err(Diagnostic::error(
                                    v.span(),
                                    format!(
                                        "only zeros can go into `{}`, a section without contents",
                                        a.sections[cur].spec.name
                                    ),
                                ));
                            }
                        }
                        return Ok(());
                    }
                    for v in values {
                        let off = a.sections[cur].size;
                        let bytes: u64 = match a.eval(v, (cur, off), 0)? {
                            Val::Abs(x) => {
                                let bits = u32::from(*width) * 8;
                                if bits < 64 && (x >= 1i64 << bits || x < -(1i64 << (bits - 1))) {
                                    return Err(Diagnostic::error(
                                        v.span(),
                                        format!(
                                            "value {x} does not fit in {width} byte{}",
                                            if *width == 1 { "" } else { "s" }
                                        ),
                                    ));
                                }
                                x as u64
                            }
                            Val::Rel { sym, add } if *width == 4 => {
                                a.reloc(cur, off, R_RISCV_32, Some((sym, add)));
                                0
                            }
                            Val::Rel { .. } => {
                                return Err(Diagnostic::error(
                                    v.span(),
                                    "only 4-byte data (.word) may hold a symbol address",
                                ));
                            }
                        };
                        let s = &mut a.sections[cur];
                        s.data.extend_from_slice(&bytes.to_le_bytes()[..*width as usize]);
                        s.size += u64::from(*width);
                    }
                }
                StmtKind::Bytes(b) => {
                    let s = &mut a.sections[cur];
                    s.size += b.len() as u64;
                    if s.spec.nobits {
                        return Err(Diagnostic::error(
                            &st.span,
                            format!("data cannot go into `{}`, a section without contents", s.spec.name),
                        ));
                    }
                    s.data.extend_from_slice(b);
                }
                StmtKind::Zero { size, fill } => {
                    let n = a.eval_const(size, sect_dot(cur, &a.sections), "a size")?.max(0) as u64;
                    let f = match fill {
                        Some(e) => a.eval_const(e, sect_dot(cur, &a.sections), "a fill byte")?,
                        None => 0,
                    };
                    let s = &mut a.sections[cur];
                    s.size += n;
                    if !s.spec.nobits {
                        s.data.resize(s.size as usize, f as u8);
                    } else if f != 0 {
                        return Err(Diagnostic::error(&st.span, "a section without contents can only be zero-filled"));
                    }
                }
                StmtKind::Align { fill, .. } => {
                    let f = match fill {
                        Some(e) => Some(a.eval_const(e, sect_dot(cur, &a.sections), "a fill value")?),
                        None => None,
                    };
                    let s = &mut a.sections[cur];
                    s.size += pad;
                    if !s.spec.nobits {
                        let start = s.data.len();
                        match f {
                            Some(f) => s.data.resize(start + pad as usize, f as u8),
                            None if s.spec.exec => {
                                // Zero bytes up to a word boundary, then nops, as GNU as pads code.
                                let words_from = start.next_multiple_of(4);
                                let end = start + pad as usize;
                                s.data.resize(words_from.min(end), 0);
                                while s.data.len() + 4 <= end {
                                    s.data.extend_from_slice(&NOP.to_le_bytes());
                                }
                                s.data.resize(end, 0);
                            }
                            None => s.data.resize(start + pad as usize, 0),
                        }
                    }
                }
                StmtKind::Instr(mi) => {
                    let off = a.sections[cur].size;
                    a.sections[cur].size += 4;
                    lines.push(LineEntry {
                        section: cur,
                        offset: off,
                        file: mi.span.line.file.clone(),
                        line: mi.span.line.line,
                    });
                    let w = a.encode_inst(mi, cur, off);
                    let w = match w {
                        Ok(w) => w,
                        Err(e) => {
                            a.sections[cur].data.extend_from_slice(&[0; 4]);
                            return Err(e);
                        }
                    };
                    a.sections[cur].data.extend_from_slice(&w.to_le_bytes());
                }
                StmtKind::Label(_)
                | StmtKind::Equ(..)
                | StmtKind::Bind(..)
                | StmtKind::Type(..)
                | StmtKind::Size(..)
                | StmtKind::Comm { .. } => {}
            }
            Ok(())
        })();
        if let Err(d) = r {
            a.errors.push(d);
        }
    }
    finish(a, lines)
}

fn finish(mut a: Asm, lines: Vec<LineEntry>) -> Result<Assembled, Vec<Diagnostic>> {
    // Undefined local labels are errors here; other undefined symbols are the linker's.
    for s in &a.symbols {
        if matches!(s.def, Def::Undefined) && s.name.starts_with(".L") && (s.in_reloc || s.first_use.is_some()) {
            let span = s.first_use.clone();
            let msg = match (&span, s.name.strip_prefix(".L").and_then(|r| r.split_once('\u{2}'))) {
                (Some(sp), Some((n, _))) => {
                    format!("`{}` refers forward to local label {n}, but none is defined after it", sp.text())
                }
                _ => format!("undefined local label `{}`", s.name),
            };
            a.errors.push(match span {
                Some(sp) => Diagnostic::error(&sp, msg),
                None => Diagnostic::bare(msg),
            });
        }
    }
    let mut sizes = Vec::new();
    for i in 0..a.symbols.len() {
        let size = match a.symbols[i].size.clone() {
            Some(e) => match a.eval(&e, (0, 0), 0) {
                Ok(Val::Abs(v)) => v.max(0) as u64,
                Ok(_) => {
                    a.errors.push(Diagnostic::error(e.span(), "`.size` must be a constant"));
                    0
                }
                Err(d) => {
                    a.errors.push(d);
                    0
                }
            },
            None => 0,
        };
        sizes.push(size);
    }
    if !a.errors.is_empty() {
        a.errors.sort_by_key(|d| d.span.as_ref().map(|s| (s.line.file.to_string(), s.line.line, s.start)));
        return Err(a.errors);
    }
    // Resolve deferred definitions to absolute values or aliases of labels.
    let mut obj = ObjectFile {
        sections: Vec::new(),
        symbols: Vec::new(),
        flags: EF_RISCV_FLOAT_ABI_SINGLE | if a.uses_xrt { EF_MACHRT_XRT } else { 0 },
    };
    for s in &a.sections {
        obj.sections.push(ObjSection {
            name: s.spec.name.clone(),
            alloc: s.spec.alloc,
            write: s.spec.write,
            exec: s.spec.exec,
            nobits: s.spec.nobits,
            align: s.align,
            data: if s.spec.nobits { Vec::new() } else { s.data.clone() },
            size: s.size,
            relocs: Vec::new(),
        });
    }
    let mut map = vec![None; a.symbols.len()];
    let mut errors = Vec::new();
    for i in 0..a.symbols.len() {
        let s = a.symbols[i].clone();
        let bind = match s.bind {
            Some(Binding::Global) => Bind::Global,
            Some(Binding::Weak) => Bind::Weak,
            Some(Binding::Local) | None => Bind::Local,
        };
        let kind = match s.ty {
            SymType::Func => Kind::Func,
            SymType::Object => Kind::Object,
            SymType::NoType => Kind::NoType,
        };
        let (section, value) = match &s.def {
            Def::Undefined => {
                if !(s.in_reloc || s.bind.is_some_and(|b| b != Binding::Local)) {
                    continue;
                }
                (SymSection::Undefined, 0)
            }
            Def::Label { section, offset } => (SymSection::Section(*section), *offset),
            Def::Abs(v) => (SymSection::Absolute, *v as u64),
            Def::Deferred(e) => match a.eval(e, (0, 0), 0) {
                Ok(Val::Abs(v)) => (SymSection::Absolute, v as u32 as u64),
                Ok(Val::Rel { sym, add }) => match a.symbols[sym].def {
                    Def::Label { section, offset } => (SymSection::Section(section), (offset as i64 + add) as u64),
                    _ => {
                        errors.push(Diagnostic::error(
                            e.span(),
                            format!(
                                "`{}` is defined as an undefined symbol, which an object file cannot express",
                                s.name
                            ),
                        ));
                        continue;
                    }
                },
                Err(d) => {
                    errors.push(d);
                    continue;
                }
            },
            Def::Common { align, .. } => (SymSection::Common { align: *align }, 0),
        };
        let is_temp = s.name.starts_with(".L");
        let keep = bind != Bind::Local || s.in_reloc || (!is_temp && !matches!(section, SymSection::Absolute));
        if !keep {
            continue;
        }
        let size = match &s.def {
            Def::Common { size, .. } => *size,
            _ => sizes[i],
        };
        let bind = if matches!(section, SymSection::Undefined) && bind == Bind::Local { Bind::Global } else { bind };
        map[i] = Some(obj.symbols.len());
        obj.symbols.push(ObjSymbol { name: s.name.clone(), section, value, size, bind, kind });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    for (si, s) in a.sections.iter().enumerate() {
        for r in &s.relocs {
            obj.sections[si].relocs.push(ObjReloc { symbol: r.symbol.and_then(|i| map[i]), ..r.clone() });
        }
    }
    Ok(Assembled { object: obj, lines })
}
