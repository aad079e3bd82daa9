//! Statement parsing: turns preprocessed statements into the assembler's IR — labels,
//! directives, and instructions matched against the table's rows, its aliases and the
//! multi-instruction pseudo-instructions (`li`, `la`, `call`, ...).

use crate::diag::{Diagnostic, Span, suggest};
use crate::expr::{Expr, ExprParser, Interner, LocalLabels, RelocOp};
use crate::lexer::Tok;
use crate::preprocess::RawStmt;
use machrt_isa::alias::{ALIASES, Alias};
use machrt_isa::encoding::ROUND_DYN;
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
    pub inst: Inst,
    pub imm: Option<(ImmUse, Expr)>,
    pub span: Span,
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
pub fn unescape(s: &str) -> Result<Vec<u8>, String> {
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

const DIRECTIVES: &[&str] = &[
    ".text",
    ".data",
    ".rodata",
    ".bss",
    ".section",
    ".pushsection",
    ".popsection",
    ".previous",
    ".globl",
    ".global",
    ".local",
    ".weak",
    ".hidden",
    ".protected",
    ".internal",
    ".type",
    ".size",
    ".align",
    ".p2align",
    ".balign",
    ".word",
    ".4byte",
    ".long",
    ".int",
    ".half",
    ".2byte",
    ".short",
    ".byte",
    ".dword",
    ".8byte",
    ".quad",
    ".float",
    ".single",
    ".double",
    ".zero",
    ".space",
    ".skip",
    ".string",
    ".asciz",
    ".ascii",
    ".equ",
    ".set",
    ".option",
    ".file",
    ".ident",
    ".attribute",
    ".addrsig",
    ".addrsig_sym",
    ".loc",
    ".comm",
    ".lcomm",
    ".end",
    ".macro",
    ".endm",
    ".rept",
    ".endr",
    ".include",
];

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
        let mut p = ExprParser { stmt: s, pos: a, end: b, locals: Some(&self.locals), names: Some(&self.names) };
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

    fn section_spec(&self, s: &RawStmt) -> R<SectionSpec> {
        let groups = split_commas(s, 1);
        let Some(&first) = groups.first() else {
            return Err(Diagnostic::error(&s.span(0), "`.section` needs a section name"));
        };
        if first.1 != first.0 + 1 || !matches!(s.toks[first.0].kind, Tok::Ident | Tok::Str) {
            return Err(Diagnostic::error(&group_span(s, first), "expected a section name"));
        }
        let mut name = s.text(first.0).to_string();
        if name.starts_with('"') {
            name = name[1..name.len() - 1].to_string();
        }
        let mut spec = SectionSpec::named(&name);
        if let Some(&g) = groups.get(1) {
            if g.1 != g.0 + 1 || s.toks[g.0].kind != Tok::Str {
                return Err(Diagnostic::error(
                    &group_span(s, g),
                    "section flags must be a quoted string such as \"ax\"",
                ));
            }
            let flags = s.text(g.0).trim_matches('"');
            spec.alloc = false;
            spec.write = false;
            spec.exec = false;
            for c in flags.chars() {
                match c {
                    'a' => spec.alloc = true,
                    'w' => spec.write = true,
                    'x' => spec.exec = true,
                    'M' | 'S' | 'G' | 'T' | 'o' | 'R' => {}
                    _ => {
                        return Err(Diagnostic::error(&s.span(g.0), format!("unknown section flag `{c}`"))
                            .with_help("flags are a (alloc), w (write), x (exec)"));
                    }
                }
            }
        }
        if let Some(&g) = groups.get(2) {
            let text: String = (g.0..g.1).map(|i| s.text(i)).collect();
            match text.trim_start_matches(['@', '%']) {
                "progbits" => spec.nobits = false,
                "nobits" => spec.nobits = true,
                "note" | "init_array" | "fini_array" | "preinit_array" => {}
                t => {
                    return Err(Diagnostic::error(&group_span(s, g), format!("unknown section type `{t}`"))
                        .with_help("use @progbits or @nobits"));
                }
            }
        }
        Ok(spec)
    }

    fn directive(&mut self, s: &RawStmt, d: &str) -> R<()> {
        let span = s.span(0);
        let groups = split_commas(s, 1);
        let nargs = groups.len();
        let want = |lo: usize, hi: usize, what: &str| -> R<()> {
            if nargs < lo || nargs > hi {
                Err(Diagnostic::error(
                    &if nargs > 0 { group_span(s, (1, s.toks.len())) } else { span.clone() },
                    format!("`{d}` takes {what}"),
                ))
            } else {
                Ok(())
            }
        };
        match d {
            ".text" | ".data" | ".rodata" | ".bss" => {
                want(0, 0, "no arguments")?;
                self.push(StmtKind::Section(SectionSpec::named(d)), &span);
            }
            ".section" => {
                let spec = self.section_spec(s)?;
                self.push(StmtKind::Section(spec), &span);
            }
            ".pushsection" => {
                let spec = self.section_spec(s)?;
                self.push(StmtKind::PushSection(spec), &span);
            }
            ".popsection" => self.push(StmtKind::PopSection, &span),
            ".previous" => self.push(StmtKind::Previous, &span),
            ".globl" | ".global" | ".local" | ".weak" => {
                let b = match d {
                    ".local" => Binding::Local,
                    ".weak" => Binding::Weak,
                    _ => Binding::Global,
                };
                for (n, sp) in self.names(s)? {
                    let id = self.id(&n);
                    self.out.push(Stmt { kind: StmtKind::Bind(id, b), span: sp });
                }
            }
            ".hidden" | ".protected" | ".internal" => {
                self.names(s)?;
            }
            ".type" => {
                want(2, 2, "a symbol and a type, e.g. `.type f, @function`")?;
                let (n, _) =
                    self.names(&RawStmt { line: s.line.clone(), toks: s.toks[..groups[0].1].to_vec() })?.remove(0);
                let g = groups[1];
                let text: String = (g.0..g.1).map(|i| s.text(i)).collect();
                let t = match text.trim_start_matches(['@', '%']) {
                    "function" | "STT_FUNC" => SymType::Func,
                    "object" | "STT_OBJECT" => SymType::Object,
                    "notype" | "STT_NOTYPE" => SymType::NoType,
                    other => {
                        return Err(Diagnostic::error(&group_span(s, g), format!("unknown symbol type `{other}`"))
                            .with_help("use @function, @object or @notype"));
                    }
                };
                let id = self.id(&n);
                self.push(StmtKind::Type(id, t), &span);
            }
            ".size" => {
                want(2, 2, "a symbol and a size expression")?;
                if groups[0].1 != groups[0].0 + 1 || s.toks[groups[0].0].kind != Tok::Ident {
                    return Err(Diagnostic::error(&group_span(s, groups[0]), "expected a symbol name"));
                }
                let e = self.expr(s, groups[1])?;
                let id = self.id(s.text(groups[0].0));
                self.push(StmtKind::Size(id, e), &span);
            }
            ".align" | ".p2align" | ".balign" => {
                want(1, 3, "an alignment, an optional fill value and an optional maximum")?;
                let e = self.expr(s, groups[0])?;
                let fill = groups.get(1).filter(|g| g.1 > g.0).map(|g| self.expr(s, *g)).transpose()?;
                self.push(StmtKind::Align { pow: e, fill, bytes: d == ".balign" }, &span);
            }
            ".word" | ".4byte" | ".long" | ".int" | ".half" | ".2byte" | ".short" | ".byte" | ".dword" | ".8byte"
            | ".quad" => {
                let width = match d {
                    ".half" | ".2byte" | ".short" => 2,
                    ".byte" => 1,
                    ".dword" | ".8byte" | ".quad" => 8,
                    _ => 4,
                };
                if nargs == 0 {
                    return Err(Diagnostic::error(&span, format!("`{d}` needs at least one value")));
                }
                let values = groups.iter().map(|g| self.expr(s, *g)).collect::<R<Vec<_>>>()?;
                self.push(StmtKind::Data { width, values }, &span);
            }
            ".float" | ".single" | ".double" => {
                if nargs == 0 {
                    return Err(Diagnostic::error(&span, format!("`{d}` needs at least one value")));
                }
                let mut bytes = Vec::new();
                for g in groups {
                    let text: String = (g.0..g.1).map(|i| s.text(i)).collect();
                    let v: f64 = match text.as_str() {
                        "inf" | "+inf" | "infinity" => f64::INFINITY,
                        "-inf" | "-infinity" => f64::NEG_INFINITY,
                        "nan" | "+nan" => f64::NAN,
                        "-nan" => -f64::NAN,
                        t => {
                            let ok = (g.0..g.1)
                                .all(|i| matches!(s.toks[i].kind, Tok::Float | Tok::Dec | Tok::Minus | Tok::Plus));
                            match t.parse::<f64>() {
                                Ok(v) if ok => v,
                                _ => {
                                    return Err(Diagnostic::error(
                                        &group_span(s, g),
                                        format!("`{t}` is not a floating-point number"),
                                    ));
                                }
                            }
                        }
                    };
                    if d == ".double" {
                        bytes.extend_from_slice(&v.to_le_bytes());
                    } else {
                        // Parse the text as f32 directly so the rounding is the single correct one.
                        let f: f32 = text.parse::<f32>().unwrap_or(v as f32);
                        bytes.extend_from_slice(&f.to_le_bytes());
                    }
                }
                self.push(StmtKind::Bytes(bytes), &span);
            }
            ".zero" | ".space" | ".skip" => {
                want(1, 2, "a size and an optional fill byte")?;
                let size = self.expr(s, groups[0])?;
                let fill = groups.get(1).map(|g| self.expr(s, *g)).transpose()?;
                self.push(StmtKind::Zero { size, fill }, &span);
            }
            ".string" | ".asciz" | ".ascii" => {
                if nargs == 0 {
                    return Err(Diagnostic::error(&span, format!("`{d}` needs a quoted string")));
                }
                let mut bytes = Vec::new();
                for g in groups {
                    if g.1 != g.0 + 1 || s.toks[g.0].kind != Tok::Str {
                        return Err(Diagnostic::error(&group_span(s, g), format!("`{d}` takes quoted strings")));
                    }
                    let raw = s.text(g.0);
                    let b = unescape(&raw[1..raw.len() - 1]).map_err(|m| Diagnostic::error(&s.span(g.0), m))?;
                    bytes.extend_from_slice(&b);
                    if d != ".ascii" {
                        bytes.push(0);
                    }
                }
                self.push(StmtKind::Bytes(bytes), &span);
            }
            ".equ" | ".set" => {
                want(2, 2, "a name and a value, e.g. `.equ N, 16`")?;
                if groups[0].1 != groups[0].0 + 1 || s.toks[groups[0].0].kind != Tok::Ident {
                    return Err(Diagnostic::error(&group_span(s, groups[0]), "expected a symbol name"));
                }
                let name = self.id(s.text(groups[0].0));
                let e = self.expr(s, groups[1])?;
                self.define_const(name, &e);
                self.push(StmtKind::Equ(name, e), &span);
            }
            ".option" => {
                want(1, 2, "an option name")?;
                let opt = s.text(groups[0].0);
                match opt {
                    "push" | "pop" | "norvc" | "relax" | "norelax" | "pic" | "nopic" | "arch" => {}
                    "rvc" => {
                        return Err(Diagnostic::error(
                            &s.span(groups[0].0),
                            "the compressed extension (rvc) is not supported by machrt",
                        ));
                    }
                    _ => {
                        return Err(Diagnostic::error(&s.span(groups[0].0), format!("unknown option `{opt}`"))
                            .with_help("known: push, pop, norvc, relax, norelax, pic, nopic, arch"));
                    }
                }
            }
            // Metadata that does not change the program's bytes.
            ".file" | ".ident" | ".attribute" | ".addrsig" | ".addrsig_sym" | ".loc" | ".end" => {}
            _ if d.starts_with(".cfi_") => {}
            ".comm" | ".lcomm" => {
                want(2, 3, "a name, a size and an optional alignment")?;
                if groups[0].1 != groups[0].0 + 1 || s.toks[groups[0].0].kind != Tok::Ident {
                    return Err(Diagnostic::error(&group_span(s, groups[0]), "expected a symbol name"));
                }
                let size = self.expr(s, groups[1])?;
                let align = groups.get(2).map(|g| self.expr(s, *g)).transpose()?;
                self.push(
                    StmtKind::Comm { name: self.id(s.text(groups[0].0)), size, align, local: d == ".lcomm" },
                    &span,
                );
            }
            _ => {
                let mut e = Diagnostic::error(&span, format!("unknown directive `{d}`"));
                if let Some(sug) = suggest(d, DIRECTIVES.iter().copied()) {
                    e = e.with_help(format!("did you mean `{sug}`?"));
                }
                return Err(e);
            }
        }
        Ok(())
    }

    // ---- instructions ----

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
    fn mem(&self, s: &RawStmt, g: (usize, usize)) -> R<((usize, usize), u8)> {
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
        Ok(MachInst { inst, imm, span: mspan.clone() })
    }

    fn instruction(&mut self, s: &RawStmt, mnemonic: &str) -> R<()> {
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
                    if optional_rm && groups.len() + 1 == n {
                        mi.inst.rm = ROUND_DYN;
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
        self.push(StmtKind::Instr(MachInst { inst, imm, span: span.clone() }), span);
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
                let label = self.pcrel_label(span);
                let mut auipc = Inst::new(Opcode::Auipc);
                auipc.rd = rd;
                let sp = target.span().clone();
                self.emit(auipc, Some((ImmUse::U, Expr::Reloc(RelocOp::PcrelHi, Box::new(target), sp.clone()))), span);
                let mut addi = Inst::new(Opcode::Addi);
                addi.rd = rd;
                addi.rs1 = rd;
                self.emit(addi, Some((ImmUse::I, Expr::Reloc(RelocOp::PcrelLo, Box::new(label), sp))), span);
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
                let sp = target.span().clone();
                let label = self.pcrel_label(span);
                let mut auipc = Inst::new(Opcode::Auipc);
                auipc.rd = tmp;
                self.emit(auipc, Some((ImmUse::U, Expr::Reloc(RelocOp::PcrelHi, Box::new(target), sp.clone()))), span);
                let mut ld = Inst::new(machrt_isa::opcode_by_mnemonic(mnemonic).expect("load rows exist"));
                ld.rd = rd;
                ld.rs1 = tmp;
                self.emit(ld, Some((ImmUse::I, Expr::Reloc(RelocOp::PcrelLo, Box::new(label), sp))), span);
            }
            "sb" | "sh" | "sw" | "fsw" if g.len() == 3 => {
                let src = self.reg(s, g[0], mnemonic == "fsw")?;
                no_register(g[1])?;
                let target = self.expr(s, g[1])?;
                let tmp = self.reg(s, g[2], false)?;
                let sp = target.span().clone();
                let label = self.pcrel_label(span);
                let mut auipc = Inst::new(Opcode::Auipc);
                auipc.rd = tmp;
                self.emit(auipc, Some((ImmUse::U, Expr::Reloc(RelocOp::PcrelHi, Box::new(target), sp.clone()))), span);
                let mut st = Inst::new(machrt_isa::opcode_by_mnemonic(mnemonic).expect("store rows exist"));
                st.rs2 = src;
                st.rs1 = tmp;
                self.emit(st, Some((ImmUse::S, Expr::Reloc(RelocOp::PcrelLo, Box::new(label), sp))), span);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }
}

impl Default for Parser {
    fn default() -> Self {
        Parser::new()
    }
}
