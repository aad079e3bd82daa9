//! The two-pass assembler: lays out sections and symbols (pass 1), then encodes instructions
//! and data, resolving what it can and emitting RISC-V relocations for the rest (pass 2).

mod encode;
mod finish;

use finish::finish;

use crate::diag::{Diagnostic, Span};
use crate::expr::{BinOp, Expr, LocalLabels, RelocOp, UnOp, binop_value, unop};
use crate::object_file::{Bind, Kind, ObjReloc, ObjSection, ObjSymbol, ObjectFile, SymSection};
use crate::parse::{Binding, ImmUse, MachInst, SectionSpec, Stmt, StmtKind, SymType, Word};
use crate::reloc::*;
use machrt_isa::encoding::{decode, place_imm};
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

/// How many `.set` definitions an evaluation may go through: each level evaluates its own
/// expression tree recursively, so this and the expression limits bound the host stack.
const MAX_DEFINITION_DEPTH: u32 = 32;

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

    /// Evaluates an expression; `dot` is the current location. `depth` counts the `.set`
    /// definitions it has gone through.
    fn eval(&mut self, e: &Expr, dot: (usize, u64), depth: u32) -> Result<Val, Diagnostic> {
        if depth > MAX_DEFINITION_DEPTH {
            return Err(Diagnostic::error(
                e.span(),
                format!(
                    "symbol definitions refer to each other in a cycle, or nest more than {MAX_DEFINITION_DEPTH} deep"
                ),
            ));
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

/// The most bytes of contents one section may hold (256 MiB); sections without contents may
/// span the 32-bit address space.
const MAX_CONTENTS: u64 = 256 << 20;

/// Assembles parsed statements into an object, in two passes over them.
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
    // Pass 1 lays out: section sizes, label offsets, alignment padding.
    let mut cursor = Cursor { cur: text, prev: text, stack: Vec::new() };
    let mut pads: Vec<u64> = Vec::with_capacity(stmts.len());
    for st in stmts {
        let pad = match cursor.apply(&mut a, &st.kind, &st.span) {
            Ok(true) => Ok(0),
            Ok(false) => a.lay_out(st, cursor.cur),
            Err(d) => Err(d),
        };
        pads.push(pad.unwrap_or_else(|d| {
            a.errors.push(d);
            0
        }));
    }
    // Pass 2 writes the contents, every symbol's value now known.
    for s in &mut a.sections {
        s.size = 0;
    }
    let mut cursor = Cursor { cur: text, prev: text, stack: Vec::new() };
    let mut lines = Vec::new();
    for (st, pad) in stmts.iter().zip(pads) {
        // Pass 1 reported any error of a section directive; follow the same path.
        if cursor.apply(&mut a, &st.kind, &st.span).unwrap_or(true) {
            continue;
        }
        if let Err(d) = a.emit(st, cursor.cur, pad, &mut lines) {
            a.errors.push(d);
        }
    }
    finish(a, lines)
}

impl Asm {
    /// Pass 1 for one statement in section `cur`: its size and the symbols it defines; returns
    /// the alignment padding it adds.
    fn lay_out(&mut self, st: &Stmt, cur: usize) -> Result<u64, Diagnostic> {
        let mut pad = 0;
        match &st.kind {
            StmtKind::Label(n) => {
                let off = self.sections[cur].size;
                self.define(*n, Def::Label { section: cur, offset: off }, &st.span);
            }
            StmtKind::Section(_) | StmtKind::PushSection(_) | StmtKind::PopSection | StmtKind::Previous => {}
            StmtKind::Data { width, values } => self.sections[cur].size += u64::from(*width) * values.len() as u64,
            StmtKind::Bytes(b) => self.sections[cur].size += b.len() as u64,
            StmtKind::Zero { size, .. } => {
                let n = self.eval_const(size, sect_dot(cur, &self.sections), "a `.zero`/`.space` size")?;
                if !(0..=1 << 26).contains(&n) {
                    return Err(Diagnostic::error(
                        size.span(),
                        format!("size {n} is out of range: allowed 0..=67108864"),
                    ));
                }
                self.sections[cur].size += n as u64;
            }
            StmtKind::Align { pow, bytes, .. } => {
                let v = self.eval_const(pow, sect_dot(cur, &self.sections), "an alignment")?;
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
                let s = &mut self.sections[cur];
                s.align = s.align.max(align);
                pad = s.size.next_multiple_of(align) - s.size;
                s.size += pad;
            }
            StmtKind::Equ(n, e) => {
                let def = match e {
                    Expr::Num(v, _) => Def::Abs(*v),
                    _ => Def::Deferred(e.clone()),
                };
                self.define(*n, def, &st.span);
            }
            StmtKind::Bind(n, b) => {
                let i = *n as usize;
                self.symbols[i].bind = Some(*b);
            }
            StmtKind::Type(n, t) => {
                let i = *n as usize;
                self.symbols[i].ty = *t;
            }
            StmtKind::Size(n, e) => {
                let i = *n as usize;
                self.symbols[i].size = Some(e.clone());
            }
            StmtKind::Comm { name, size, align, local } => {
                let n = self.eval_const(size, sect_dot(cur, &self.sections), "a common symbol's size")?;
                let al = match align {
                    Some(e) => self.eval_const(e, sect_dot(cur, &self.sections), "an alignment")?,
                    None => 4,
                };
                if n < 0 || al <= 0 || al & (al - 1) != 0 {
                    return Err(Diagnostic::error(
                        &st.span,
                        "common symbols need a size >= 0 and a power-of-two alignment",
                    ));
                }
                if *local {
                    let bss = self.section(&SectionSpec::named(".bss"));
                    let s = &mut self.sections[bss];
                    s.align = s.align.max(al as u64);
                    let off = s.size.next_multiple_of(al as u64);
                    s.size = off + n as u64;
                    self.define(*name, Def::Label { section: bss, offset: off }, &st.span);
                } else {
                    self.define(*name, Def::Common { size: n as u64, align: al as u64 }, &st.span);
                    let i = *name as usize;
                    self.symbols[i].bind.get_or_insert(Binding::Global);
                }
            }
            StmtKind::Instr(_) => {
                let s = &mut self.sections[cur];
                if s.spec.nobits {
                    return Err(Diagnostic::error(
                        &st.span,
                        format!("instructions cannot go into `{}`, a section without contents", s.spec.name),
                    ));
                }
                s.size += 4;
            }
        }
        Ok(pad)
    }

    /// Pass 2 for one statement in section `cur` (`pad`: its padding from pass 1): its bytes
    /// and relocations, and a line-table entry for an instruction.
    fn emit(&mut self, st: &Stmt, cur: usize, pad: u64, lines: &mut Vec<LineEntry>) -> Result<(), Diagnostic> {
        match &st.kind {
            StmtKind::Section(_) | StmtKind::PushSection(_) | StmtKind::PopSection | StmtKind::Previous => {}
            StmtKind::Data { width, values } => {
                if self.sections[cur].spec.nobits {
                    // Zeros are fine in a section without contents (compilers emit `.word 0`
                    // in .sbss); anything else has nowhere to go.
                    self.sections[cur].size += u64::from(*width) * values.len() as u64;
                    for v in values {
                        if !matches!(self.eval(v, (cur, 0), 0)?, Val::Abs(0)) {
                            return Err(Diagnostic::error(
                                v.span(),
                                format!(
                                    "only zeros can go into `{}`, a section without contents",
                                    self.sections[cur].spec.name
                                ),
                            ));
                        }
                    }
                    return Ok(());
                }
                for v in values {
                    let off = self.sections[cur].size;
                    let bytes: u64 = match self.eval(v, (cur, off), 0)? {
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
                            self.reloc(cur, off, R_RISCV_32, Some((sym, add)));
                            0
                        }
                        Val::Rel { .. } => {
                            return Err(Diagnostic::error(
                                v.span(),
                                "only 4-byte data (.word) may hold a symbol address",
                            ));
                        }
                    };
                    let s = &mut self.sections[cur];
                    s.data.extend_from_slice(&bytes.to_le_bytes()[..*width as usize]);
                    s.size += u64::from(*width);
                }
            }
            StmtKind::Bytes(b) => {
                let s = &mut self.sections[cur];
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
                let n = self.eval_const(size, sect_dot(cur, &self.sections), "a size")?.max(0) as u64;
                let f = match fill {
                    Some(e) => self.eval_const(e, sect_dot(cur, &self.sections), "a fill byte")?,
                    None => 0,
                };
                let s = &mut self.sections[cur];
                // The address space is 32-bit; contents are held in memory while assembling.
                let limit = if s.spec.nobits { 1 << 32 } else { MAX_CONTENTS };
                if s.size + n > limit {
                    return Err(Diagnostic::error(
                        &st.span,
                        format!(
                            "`{}` would grow to {} bytes; at most {limit} bytes fit in this section",
                            s.spec.name,
                            s.size + n
                        ),
                    ));
                }
                s.size += n;
                if !s.spec.nobits {
                    s.data.resize(s.size as usize, f as u8);
                } else if f != 0 {
                    return Err(Diagnostic::error(&st.span, "a section without contents can only be zero-filled"));
                }
            }
            StmtKind::Align { fill, .. } => {
                let f = match fill {
                    Some(e) => Some(self.eval_const(e, sect_dot(cur, &self.sections), "a fill value")?),
                    None => None,
                };
                let s = &mut self.sections[cur];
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
                let off = self.sections[cur].size;
                self.sections[cur].size += 4;
                lines.push(LineEntry {
                    section: cur,
                    offset: off,
                    file: mi.span.line.file.clone(),
                    line: mi.span.line.line,
                });
                let w = self.encode_inst(mi, cur, off);
                let w = match w {
                    Ok(w) => w,
                    Err(e) => {
                        self.sections[cur].data.extend_from_slice(&[0; 4]);
                        return Err(e);
                    }
                };
                self.sections[cur].data.extend_from_slice(&w.to_le_bytes());
            }
            StmtKind::Label(_)
            | StmtKind::Equ(..)
            | StmtKind::Bind(..)
            | StmtKind::Type(..)
            | StmtKind::Size(..)
            | StmtKind::Comm { .. } => {}
        }
        Ok(())
    }
}
