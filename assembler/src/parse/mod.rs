//! Statement parsing: turns preprocessed statements into the assembler's IR — labels,
//! directives, and instructions matched against the table's rows, its aliases and the
//! multi-instruction pseudo-instructions (`li`, `la`, `call`, ...).

mod directive;
mod insn;
mod instruction;

use crate::diag::{Diagnostic, Span, suggest};
use crate::expr::{Expr, ExprParser, Interner, LocalLabels, RelocOp};
use crate::lexer::Tok;
use crate::preprocess::RawStmt;
use machrt_isa::alias::{ALIASES, Alias};
use machrt_isa::encoding::{ImmKind, ROUND_DYN};
use machrt_isa::fxhash::FxHashMap as HashMap;
use machrt_isa::reg::{parse_f, parse_rm, parse_x};
use machrt_isa::table::Field;
use machrt_isa::{INSTRUCTIONS, Inst, Opcode, Operand};
use std::cell::RefCell;
use std::sync::LazyLock;

/// How an instruction's immediate expression is to be used once its value is known.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImmUse {
    I,
    S,
    B,
    J,
    U,
    Shamt,
    Csr,
    Zimm,
    /// `auipc` of a `call`/`tail` pair: one R_RISCV_CALL_PLT over both instructions.
    CallPlt,
    /// `auipc` of a `jump` pair: R_RISCV_CALL.
    Call,
}

/// One machine instruction, with the immediate still an expression where it needs symbols.
#[derive(Clone, Debug)]
pub struct MachInst {
    pub word: Word,
    pub imm: Option<(ImmUse, Expr)>,
    pub span: Span,
}

/// What an instruction's word is made from.
#[derive(Clone, Copy, Debug)]
pub enum Word {
    /// A row of the table, encoded from its fields.
    Inst(Inst),
    /// `.insn`: every bit but the immediate's, which goes where the kind says.
    Raw(u32, ImmKind),
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SectionSpec {
    pub name: String,
    pub alloc: bool,
    pub write: bool,
    pub exec: bool,
    pub nobits: bool,
}

impl SectionSpec {
    /// The flags a section gets from its name when none are given.
    pub fn named(name: &str) -> SectionSpec {
        let starts = |p: &str| name == p || name.starts_with(&format!("{p}."));
        let exec = starts(".text") || starts(".init") || starts(".fini");
        let nobits = starts(".bss") || starts(".sbss") || starts(".tbss");
        let write = nobits
            || starts(".data")
            || starts(".sdata")
            || starts(".tohost")
            || starts(".init_array")
            || starts(".fini_array");
        let alloc = exec || write || starts(".rodata") || starts(".srodata");
        SectionSpec { name: name.to_string(), alloc, write, exec, nobits }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    Global,
    Local,
    Weak,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymType {
    Func,
    Object,
    NoType,
}

#[derive(Clone, Debug)]
pub enum StmtKind {
    Label(u32),
    Section(SectionSpec),
    PushSection(SectionSpec),
    PopSection,
    Previous,
    Data {
        width: u8,
        values: Vec<Expr>,
    },
    Bytes(Vec<u8>),
    Zero {
        size: Expr,
        fill: Option<Expr>,
    },
    /// Align to `1 << pow` bytes.
    Align {
        pow: Expr,
        fill: Option<Expr>,
        bytes: bool,
    },
    Equ(u32, Expr),
    Bind(u32, Binding),
    Type(u32, SymType),
    Size(u32, Expr),
    Comm {
        name: u32,
        size: Expr,
        align: Option<Expr>,
        local: bool,
    },
    Instr(MachInst),
}

#[derive(Clone, Debug)]
pub struct Stmt {
    pub kind: StmtKind,
    pub span: Span,
}

/// Sequential parser state: local labels and constants known so far.
pub struct Parser {
    pub locals: LocalLabels,
    /// Constants defined by `.equ`/`.set` so far (for `li` and other size-determining uses).
    pub consts: HashMap<u32, i64>,
    /// Every symbol name of the run.
    pub names: RefCell<Interner>,
    pcrel_labels: u32,
    pub out: Vec<Stmt>,
    pub errors: Vec<Diagnostic>,
}

type R<T> = Result<T, Diagnostic>;

/// Decodes the escapes of a string or char literal body.
pub(crate) fn unescape(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] != b'\\' {
            out.push(b[i]);
            i += 1;
            continue;
        }
        i += 1;
        let c = *b.get(i).ok_or("a string ends in `\\`")?;
        i += 1;
        match c {
            b'n' => out.push(b'\n'),
            b't' => out.push(b'\t'),
            b'r' => out.push(b'\r'),
            b'b' => out.push(8),
            b'f' => out.push(12),
            b'v' => out.push(11),
            b'a' => out.push(7),
            b'\\' | b'"' | b'\'' => out.push(c),
            b'x' => {
                let start = i;
                while i < b.len() && b[i].is_ascii_hexdigit() && i - start < 2 {
                    i += 1;
                }
                let v = u8::from_str_radix(&s[start..i], 16).map_err(|_| "`\\x` needs hex digits".to_string())?;
                out.push(v);
            }
            b'0'..=b'7' => {
                let start = i - 1;
                while i < b.len() && (b'0'..=b'7').contains(&b[i]) && i - start < 3 {
                    i += 1;
                }
                let v = u32::from_str_radix(&s[start..i], 8).unwrap_or(0);
                out.push(v as u8);
            }
            _ => return Err(format!("unknown escape `\\{}`", c as char)),
        }
    }
    Ok(out)
}

/// Splits `toks[start..]` at top-level commas into `(start, end)` token index ranges.
fn split_commas(s: &RawStmt, start: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    if start >= s.toks.len() {
        return out;
    }
    let (mut depth, mut begin) = (0i32, start);
    for i in start..s.toks.len() {
        match s.toks[i].kind {
            Tok::LParen => depth += 1,
            Tok::RParen => depth -= 1,
            Tok::Comma if depth == 0 => {
                out.push((begin, i));
                begin = i + 1;
            }
            _ => {}
        }
    }
    out.push((begin, s.toks.len()));
    out
}

fn group_span(s: &RawStmt, (a, b): (usize, usize)) -> Span {
    if a < b {
        s.span(a).to(&s.span(b - 1))
    } else {
        let at = if a < s.toks.len() { s.toks[a].start } else { s.toks.last().map_or(0, |t| t.end) };
        Span::new(&s.line, at, at)
    }
}

impl Parser {
    pub fn new() -> Parser {
        let mut names = Interner::default();
        Parser {
            locals: LocalLabels::default(),
            consts: machrt_isa::xrt::predefined_constants().map(|(n, v)| (names.intern(n), i64::from(v))).collect(),
            names: RefCell::new(names),
            pcrel_labels: 0,
            out: Vec::new(),
            errors: Vec::new(),
        }
    }

    fn push(&mut self, kind: StmtKind, span: &Span) {
        self.out.push(Stmt { kind, span: span.clone() });
    }

    pub fn statement(&mut self, s: &RawStmt) {
        if let Err(d) = self.statement_inner(s) {
            self.errors.push(d);
        }
    }

    fn expr(&self, s: &RawStmt, (a, b): (usize, usize)) -> R<Expr> {
        if a >= b {
            return Err(Diagnostic::error(&group_span(s, (a, b)), "expected an expression"));
        }
        let mut p = ExprParser::new(s, (a, b), Some(&self.locals), Some(&self.names));
        let mut e = p.expr()?;
        if p.pos != b {
            return Err(Diagnostic::error(&s.span(p.pos).to(&s.span(b - 1)), "unexpected text after the expression"));
        }
        self.substitute_consts(&mut e);
        Ok(e)
    }

    fn statement_inner(&mut self, s: &RawStmt) -> R<()> {
        let span0 = s.span(0);
        let head = s.text(0).to_string();
        // Labels.
        if s.toks.len() == 2 && s.toks[1].kind == Tok::Colon {
            let name = match s.toks[0].kind {
                Tok::Dec => {
                    let n: u64 = head.parse().map_err(|_| Diagnostic::error(&span0, "bad local label number"))?;
                    self.locals.define(n)
                }
                _ => head,
            };
            let id = self.id(&name);
            self.push(StmtKind::Label(id), &span0);
            return Ok(());
        }
        if s.toks[0].kind != Tok::Ident {
            return Err(Diagnostic::error(
                &span0,
                format!("expected a label, directive or instruction, found `{head}`"),
            ));
        }
        // `name = expr`
        if s.toks.len() >= 2 && s.toks[1].kind == Tok::Assign {
            let e = self.expr(s, (2, s.toks.len()))?;
            let id = self.id(&head);
            self.define_const(id, &e);
            self.push(StmtKind::Equ(id, e), &span0);
            return Ok(());
        }
        if head.starts_with('.') && !head.starts_with(".L") {
            return self.directive(s, &head);
        }
        self.instruction(s, &head)
    }

    fn id(&self, name: &str) -> u32 {
        self.names.borrow_mut().intern(name)
    }

    fn define_const(&mut self, id: u32, e: &Expr) {
        match self.fold(e) {
            Some(v) => {
                self.consts.insert(id, v);
            }
            None => {
                self.consts.remove(&id);
            }
        }
    }

    /// Replaces constants defined so far by their values, so a later `.set` of the same name
    /// does not change what this expression meant (GNU semantics).
    fn substitute_consts(&self, e: &mut Expr) {
        match e {
            Expr::Sym(n, span) => {
                if let Some(v) = self.consts.get(n) {
                    *e = Expr::Num(*v, span.clone());
                }
            }
            Expr::Unary(_, a, _) | Expr::Reloc(_, a, _) => self.substitute_consts(a),
            Expr::Binary(_, a, b, _) => {
                self.substitute_consts(a);
                self.substitute_consts(b);
            }
            Expr::Num(..) | Expr::Dot(_) => {}
        }
    }

    /// Folds an expression of numbers and constants defined so far.
    pub fn fold(&self, e: &Expr) -> Option<i64> {
        use crate::expr::{binop_value, unop};
        match e {
            Expr::Num(v, _) => Some(*v),
            Expr::Sym(n, _) => self.consts.get(n).copied(),
            Expr::Unary(op, a, _) => Some(unop(*op, self.fold(a)?)),
            Expr::Binary(op, a, b, s) => binop_value(*op, self.fold(a)?, self.fold(b)?, s).ok(),
            Expr::Dot(_) | Expr::Reloc(..) => None,
        }
    }

    fn names(&self, s: &RawStmt) -> R<Vec<(String, Span)>> {
        let mut v = Vec::new();
        for g in split_commas(s, 1) {
            if g.1 != g.0 + 1 || s.toks[g.0].kind != Tok::Ident {
                return Err(Diagnostic::error(&group_span(s, g), "expected a symbol name"));
            }
            v.push((s.text(g.0).to_string(), s.span(g.0)));
        }
        if v.is_empty() {
            return Err(Diagnostic::error(&s.span(0), format!("`{}` needs at least one symbol name", s.text(0))));
        }
        Ok(v)
    }
}

impl Default for Parser {
    fn default() -> Self {
        Parser::new()
    }
}
