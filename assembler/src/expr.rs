//! Expressions: parsing (C precedence, `%hi`/`%lo`/`%pcrel_hi`/`%pcrel_lo`, numeric local
//! labels, `.`) and the value model the assembler evaluates them to.

use crate::diag::{Diagnostic, Span};
use crate::lexer::Tok;
use crate::preprocess::RawStmt;
use machrt_isa::fxhash::FxHashMap;
use std::cell::RefCell;
use std::collections::HashMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelocOp {
    Hi,
    Lo,
    PcrelHi,
    PcrelLo,
}

impl RelocOp {
    pub fn name(self) -> &'static str {
        match self {
            RelocOp::Hi => "%hi",
            RelocOp::Lo => "%lo",
            RelocOp::PcrelHi => "%pcrel_hi",
            RelocOp::PcrelLo => "%pcrel_lo",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Shl,
    Shr,
    And,
    Or,
    Xor,
    Eq,
    Ne,
    Lt,
    Gt,
    Le,
    Ge,
    LogAnd,
    LogOr,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    Neg,
    Not,
    LogNot,
}

#[derive(Clone, Debug)]
pub enum Expr {
    Num(i64, Span),
    /// A symbol, by its index in the run's [`Interner`].
    Sym(u32, Span),
    Dot(Span),
    Unary(UnOp, Box<Expr>, Span),
    Binary(BinOp, Box<Expr>, Box<Expr>, Span),
    Reloc(RelocOp, Box<Expr>, Span),
}

impl Expr {
    pub fn span(&self) -> &Span {
        match self {
            Expr::Num(_, s)
            | Expr::Sym(_, s)
            | Expr::Dot(s)
            | Expr::Unary(_, _, s)
            | Expr::Binary(_, _, _, s)
            | Expr::Reloc(_, _, s) => s,
        }
    }
    /// The outermost relocation operator, if the expression is one.
    pub fn reloc_op(&self) -> Option<RelocOp> {
        match self {
            Expr::Reloc(op, _, _) => Some(*op),
            _ => None,
        }
    }
}

/// Symbol names of one assembly run, each stored once and referred to by index.
#[derive(Debug)]
pub struct Interner {
    map: FxHashMap<String, u32>,
    pub names: Vec<String>,
}

impl Default for Interner {
    fn default() -> Self {
        let mut map = FxHashMap::default();
        map.reserve(4096);
        Interner { map, names: Vec::with_capacity(4096) }
    }
}

impl Interner {
    pub fn intern(&mut self, name: &str) -> u32 {
        if let Some(&i) = self.map.get(name) {
            return i;
        }
        let i = self.names.len() as u32;
        self.map.insert(name.to_string(), i);
        self.names.push(name.to_string());
        i
    }
    pub fn get(&self, name: &str) -> Option<u32> {
        self.map.get(name).copied()
    }
}

/// Numeric local labels (`1:`, referenced as `1b`/`1f`): each definition gets a unique name.
#[derive(Default)]
pub struct LocalLabels {
    defined: HashMap<u64, u32>,
}

impl LocalLabels {
    fn name(n: u64, k: u32) -> String {
        format!(".L{n}\u{2}{k}")
    }
    /// Defines the next instance of `n` and returns its name.
    pub fn define(&mut self, n: u64) -> String {
        let k = self.defined.entry(n).or_insert(0);
        *k += 1;
        Self::name(n, *k)
    }
    /// The name `Nb` or `Nf` refers to here; `None` for `Nb` before any definition.
    pub fn reference(&self, n: u64, forward: bool) -> Option<String> {
        let k = self.defined.get(&n).copied().unwrap_or(0);
        if forward { Some(Self::name(n, k + 1)) } else { (k > 0).then(|| Self::name(n, k)) }
    }
    /// The name as users wrote it, for diagnostics.
    pub fn display(name: &str) -> String {
        match name.strip_prefix(".L").and_then(|r| r.split_once('\u{2}')) {
            Some((n, _)) => format!("{n} (numeric local label)"),
            None => name.to_string(),
        }
    }
}

/// Parses integer literal text: decimal, `0x`, `0b`, leading-`0` octal, or a char literal.
pub fn parse_int(kind: Tok, text: &str) -> Option<i64> {
    let v = match kind {
        Tok::Hex => u64::from_str_radix(&text[2..], 16).ok()?,
        Tok::Bin => u64::from_str_radix(&text[2..], 2).ok()?,
        Tok::Dec if text.len() > 1 && text.starts_with('0') => u64::from_str_radix(&text[1..], 8).ok()?,
        Tok::Dec => text.parse::<u64>().ok()?,
        Tok::Char => {
            let b = crate::parse::unescape(&text[1..text.len() - 1]).ok()?;
            if b.len() != 1 {
                return None;
            }
            u64::from(b[0])
        }
        _ => return None,
    };
    // Literals above i64::MAX would not fit any 32-bit field anyway; keep the bits.
    Some(v as i64)
}

/// How deep an expression may nest (parentheses, unary and relocation operators) and how many
/// binary operators it may hold. Parsing, folding and dropping an expression recurse on its
/// tree, so without bounds a pathological line would overflow the host's stack instead of
/// getting an error; real programs stay far below both.
pub const MAX_EXPR_DEPTH: u32 = 64;
pub const MAX_EXPR_OPERATORS: u32 = 256;

/// A recursive-descent parser over `stmt.toks[pos..end]`.
pub struct ExprParser<'a> {
    pub stmt: &'a RawStmt,
    pub pos: usize,
    pub end: usize,
    pub locals: Option<&'a LocalLabels>,
    /// Where symbol names go; `None` where only numbers are allowed.
    pub names: Option<&'a RefCell<Interner>>,
    depth: u32,
    operators: u32,
}

fn binop(t: Tok) -> Option<(BinOp, u8)> {
    Some(match t {
        Tok::OrOr => (BinOp::LogOr, 1),
        Tok::AndAnd => (BinOp::LogAnd, 2),
        Tok::Pipe => (BinOp::Or, 3),
        Tok::Caret => (BinOp::Xor, 4),
        Tok::Amp => (BinOp::And, 5),
        Tok::EqEq => (BinOp::Eq, 6),
        Tok::NotEq => (BinOp::Ne, 6),
        Tok::Lt => (BinOp::Lt, 7),
        Tok::Gt => (BinOp::Gt, 7),
        Tok::Le => (BinOp::Le, 7),
        Tok::Ge => (BinOp::Ge, 7),
        Tok::Shl => (BinOp::Shl, 8),
        Tok::Shr => (BinOp::Shr, 8),
        Tok::Plus => (BinOp::Add, 9),
        Tok::Minus => (BinOp::Sub, 9),
        Tok::Star => (BinOp::Mul, 10),
        Tok::Slash => (BinOp::Div, 10),
        Tok::Percent => (BinOp::Rem, 10),
        _ => return None,
    })
}

impl<'a> ExprParser<'a> {
    pub fn new(
        stmt: &'a RawStmt,
        (pos, end): (usize, usize),
        locals: Option<&'a LocalLabels>,
        names: Option<&'a RefCell<Interner>>,
    ) -> Self {
        ExprParser { stmt, pos, end, locals, names, depth: 0, operators: 0 }
    }

    /// One level deeper (a parenthesis, a unary or relocation operator), or an error past
    /// [`MAX_EXPR_DEPTH`].
    fn descend(&mut self, span: &Span) -> Result<(), Diagnostic> {
        self.depth += 1;
        if self.depth > MAX_EXPR_DEPTH {
            return Err(Diagnostic::error(span, format!("expression nested more than {MAX_EXPR_DEPTH} deep")));
        }
        Ok(())
    }

    fn span_here(&self) -> Span {
        if self.pos < self.end {
            self.stmt.span(self.pos)
        } else if self.end > 0 {
            let t = self.stmt.toks[self.end - 1];
            Span::new(&self.stmt.line, t.end, t.end)
        } else {
            Span::new(&self.stmt.line, 0, 0)
        }
    }

    /// Parses a whole expression; the caller checks that it consumed what it should.
    pub fn expr(&mut self) -> Result<Expr, Diagnostic> {
        self.binary(1)
    }

    fn binary(&mut self, min_prec: u8) -> Result<Expr, Diagnostic> {
        let mut lhs = self.unary()?;
        while self.pos < self.end {
            let Some((op, prec)) = binop(self.stmt.toks[self.pos].kind) else { break };
            if prec < min_prec {
                break;
            }
            self.operators += 1;
            if self.operators > MAX_EXPR_OPERATORS {
                let span = self.stmt.span(self.pos);
                return Err(Diagnostic::error(
                    &span,
                    format!("expression has more than {MAX_EXPR_OPERATORS} operators"),
                ));
            }
            self.pos += 1;
            let rhs = self.binary(prec + 1)?;
            let span = lhs.span().to(rhs.span());
            lhs = Expr::Binary(op, Box::new(lhs), Box::new(rhs), span);
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Expr, Diagnostic> {
        if self.pos >= self.end {
            return Err(Diagnostic::error(&self.span_here(), "expected an expression"));
        }
        let t = self.stmt.toks[self.pos];
        let span = self.stmt.span(self.pos);
        let op = match t.kind {
            Tok::Minus => Some(UnOp::Neg),
            Tok::Tilde => Some(UnOp::Not),
            Tok::Bang => Some(UnOp::LogNot),
            Tok::Plus => {
                self.pos += 1;
                self.descend(&span)?;
                let e = self.unary();
                self.depth -= 1;
                return e;
            }
            _ => None,
        };
        if let Some(op) = op {
            self.pos += 1;
            self.descend(&span)?;
            let inner = self.unary()?;
            self.depth -= 1;
            let s = span.to(inner.span());
            return Ok(Expr::Unary(op, Box::new(inner), s));
        }
        self.primary()
    }

    fn primary(&mut self) -> Result<Expr, Diagnostic> {
        let t = self.stmt.toks[self.pos];
        let span = self.stmt.span(self.pos);
        let text = self.stmt.text(self.pos);
        self.pos += 1;
        match t.kind {
            Tok::Hex | Tok::Bin | Tok::Dec | Tok::Char => match parse_int(t.kind, text) {
                Some(v) => Ok(Expr::Num(v, span)),
                None => Err(Diagnostic::error(&span, format!("bad number `{text}`"))),
            },
            Tok::Ident if text == "." => Ok(Expr::Dot(span)),
            Tok::Ident => match self.names {
                Some(n) => Ok(Expr::Sym(n.borrow_mut().intern(text), span)),
                None => Err(Diagnostic::error(&span, "expected a constant made of numbers")),
            },
            Tok::LocalRef => {
                let (digits, dir) = text.split_at(text.len() - 1);
                let n: u64 =
                    digits.parse().map_err(|_| Diagnostic::error(&span, format!("bad local label `{text}`")))?;
                let locals =
                    self.locals.ok_or_else(|| Diagnostic::error(&span, "local labels are not allowed here"))?;
                match locals.reference(n, dir == "f") {
                    Some(name) => match self.names {
                        Some(n) => Ok(Expr::Sym(n.borrow_mut().intern(&name), span)),
                        None => Err(Diagnostic::error(&span, "local labels are not allowed here")),
                    },
                    None => Err(Diagnostic::error(
                        &span,
                        format!("`{text}` refers back to local label {n}, but none is defined before it"),
                    )),
                }
            }
            Tok::LParen => {
                self.descend(&span)?;
                let e = self.expr()?;
                self.depth -= 1;
                self.close_paren(&span)?;
                Ok(e)
            }
            Tok::RelocOp => {
                let op = match text {
                    "%hi" => RelocOp::Hi,
                    "%lo" => RelocOp::Lo,
                    "%pcrel_hi" => RelocOp::PcrelHi,
                    "%pcrel_lo" => RelocOp::PcrelLo,
                    _ => {
                        return Err(Diagnostic::error(&span, format!("unknown relocation operator `{text}`"))
                            .with_help("machrt knows %hi, %lo, %pcrel_hi and %pcrel_lo"));
                    }
                };
                if self.pos >= self.end || self.stmt.toks[self.pos].kind != Tok::LParen {
                    return Err(Diagnostic::error(&span, format!("`{text}` needs a parenthesised expression")));
                }
                let open = self.stmt.span(self.pos);
                self.pos += 1;
                self.descend(&open)?;
                let e = self.expr()?;
                self.depth -= 1;
                let close = self.close_paren(&open)?;
                Ok(Expr::Reloc(op, Box::new(e), span.to(&close)))
            }
            _ => Err(Diagnostic::error(&span, format!("expected an expression, found `{text}`"))),
        }
    }

    fn close_paren(&mut self, open: &Span) -> Result<Span, Diagnostic> {
        if self.pos < self.end && self.stmt.toks[self.pos].kind == Tok::RParen {
            self.pos += 1;
            Ok(self.stmt.span(self.pos - 1))
        } else {
            Err(Diagnostic::error(open, "unclosed `(`"))
        }
    }
}

/// Parses `stmt.toks[start..]` as one expression over numbers only (for `.rept`).
pub fn parse_const(stmt: &RawStmt, start: usize) -> Result<i64, Diagnostic> {
    let mut p = ExprParser::new(stmt, (start, stmt.toks.len()), None, None);
    let e = p.expr()?;
    if p.pos != p.end {
        return Err(Diagnostic::error(&stmt.span(p.pos), "unexpected text after the expression"));
    }
    fold_const(&e)
}

fn fold_const(e: &Expr) -> Result<i64, Diagnostic> {
    match e {
        Expr::Num(v, _) => Ok(*v),
        Expr::Unary(op, a, _) => Ok(unop(*op, fold_const(a)?)),
        Expr::Binary(op, a, b, s) => binop_value(*op, fold_const(a)?, fold_const(b)?, s),
        _ => Err(Diagnostic::error(e.span(), "expected a constant made of numbers")),
    }
}

pub fn unop(op: UnOp, v: i64) -> i64 {
    match op {
        UnOp::Neg => v.wrapping_neg(),
        UnOp::Not => !v,
        UnOp::LogNot => i64::from(v == 0),
    }
}

pub fn binop_value(op: BinOp, a: i64, b: i64, span: &Span) -> Result<i64, Diagnostic> {
    Ok(match op {
        BinOp::Add => a.wrapping_add(b),
        BinOp::Sub => a.wrapping_sub(b),
        BinOp::Mul => a.wrapping_mul(b),
        BinOp::Div | BinOp::Rem if b == 0 => return Err(Diagnostic::error(span, "division by zero")),
        BinOp::Div => a.wrapping_div(b),
        BinOp::Rem => a.wrapping_rem(b),
        BinOp::Shl => a.wrapping_shl(b as u32 & 63),
        BinOp::Shr => a.wrapping_shr(b as u32 & 63),
        BinOp::And => a & b,
        BinOp::Or => a | b,
        BinOp::Xor => a ^ b,
        BinOp::Eq => i64::from(a == b),
        BinOp::Ne => i64::from(a != b),
        BinOp::Lt => i64::from(a < b),
        BinOp::Gt => i64::from(a > b),
        BinOp::Le => i64::from(a <= b),
        BinOp::Ge => i64::from(a >= b),
        BinOp::LogAnd => i64::from(a != 0 && b != 0),
        BinOp::LogOr => i64::from(a != 0 || b != 0),
    })
}
