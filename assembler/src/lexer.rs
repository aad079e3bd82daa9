//! Tokens of the assembly language (GNU-compatible RISC-V syntax), lexed with logos.

use logos::Logos;

#[derive(Logos, Debug, Clone, Copy, PartialEq, Eq)]
#[logos(skip r"[ \t\r\x0c]+")]
pub enum Tok {
    #[regex(r"[A-Za-z_.$][A-Za-z0-9_.$]*")]
    Ident,
    #[regex(r"%[A-Za-z_][A-Za-z0-9_]*")]
    RelocOp,
    #[regex(r"0[xX][0-9A-Fa-f]+")]
    Hex,
    #[regex(r"0[bB][01]+")]
    Bin,
    #[regex(r"[0-9]+")]
    Dec,
    #[regex(r"[0-9]+[fb]")]
    LocalRef,
    #[regex(r"[0-9]+\.[0-9]*([eE][+-]?[0-9]+)?")]
    #[regex(r"[0-9]+[eE][+-]?[0-9]+")]
    Float,
    #[regex(r#""([^"\\\n]|\\.)*""#)]
    Str,
    #[regex(r"'([^'\\\n]|\\.)'")]
    Char,
    #[token(",")]
    Comma,
    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token(":")]
    Colon,
    #[token(";")]
    Semi,
    #[token("+")]
    Plus,
    #[token("-")]
    Minus,
    #[token("*")]
    Star,
    #[token("/")]
    Slash,
    #[token("%")]
    Percent,
    #[token("<<")]
    Shl,
    #[token(">>")]
    Shr,
    #[token("&")]
    Amp,
    #[token("|")]
    Pipe,
    #[token("^")]
    Caret,
    #[token("~")]
    Tilde,
    #[token("!")]
    Bang,
    #[token("=")]
    Assign,
    #[token("==")]
    EqEq,
    #[token("!=")]
    NotEq,
    #[token("<")]
    Lt,
    #[token(">")]
    Gt,
    #[token("<=")]
    Le,
    #[token(">=")]
    Ge,
    #[token("&&")]
    AndAnd,
    #[token("||")]
    OrOr,
    #[token("@")]
    At,
    #[regex(r"#[^\n]*", logos::skip, allow_greedy = true)]
    #[regex(r"//[^\n]*", logos::skip, allow_greedy = true)]
    Comment,
}

/// A token with its byte range in the line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Token {
    pub kind: Tok,
    pub start: usize,
    pub end: usize,
}

/// Lexes one line; `Err(byte range)` at the first character that starts no token.
pub fn lex_line(text: &str) -> Result<Vec<Token>, (usize, usize)> {
    let mut out = Vec::with_capacity(12);
    let mut lex = Tok::lexer(text);
    while let Some(t) = lex.next() {
        let r = lex.span();
        match t {
            Ok(kind) => out.push(Token { kind, start: r.start, end: r.end }),
            Err(()) => return Err((r.start, r.end.max(r.start + 1).min(text.len().max(r.start + 1)))),
        }
    }
    Ok(out)
}

/// Replaces `/* ... */` comments (which may span lines) by spaces, keeping line and column
/// numbers of everything else; string literals are left alone.
pub fn strip_block_comments(src: &str) -> std::borrow::Cow<'_, str> {
    if !src.contains("/*") {
        return std::borrow::Cow::Borrowed(src);
    }
    let b = src.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let (mut i, mut in_str, mut in_comment) = (0, false, false);
    while i < b.len() {
        let c = b[i];
        if in_comment {
            if c == b'*' && b.get(i + 1) == Some(&b'/') {
                out.extend_from_slice(b"  ");
                i += 2;
                in_comment = false;
                continue;
            }
            out.push(if c == b'\n' {
                b'\n'
            } else if c < 0x80 {
                b' '
            } else {
                c
            });
        } else if in_str {
            out.push(c);
            if c == b'\\' && i + 1 < b.len() {
                out.push(b[i + 1]);
                i += 1;
            } else if c == b'"' || c == b'\n' {
                in_str = false;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            in_comment = true;
            out.extend_from_slice(b"  ");
            i += 2;
            continue;
        } else if c == b'#' || (c == b'/' && b.get(i + 1) == Some(&b'/')) {
            // A line comment: copy to the end of the line untouched.
            while i < b.len() && b[i] != b'\n' {
                out.push(b[i]);
                i += 1;
            }
            continue;
        } else {
            if c == b'"' {
                in_str = true;
            }
            out.push(c);
        }
        i += 1;
    }
    // Only ASCII bytes were replaced, by ASCII, so the result is still UTF-8.
    std::borrow::Cow::Owned(
        String::from_utf8(out).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()),
    )
}
