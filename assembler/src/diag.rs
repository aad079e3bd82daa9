//! Diagnostics: source lines, spans, and errors rendered with file:line:col, the offending line
//! and a caret, as rustc does.

use std::fmt::Write;
use std::rc::Rc;

/// One logical source line, as the assembler saw it (after macro substitution).
#[derive(Debug)]
pub struct LineInfo {
    pub file: Rc<str>,
    pub line: u32,
    pub text: String,
    /// Where this line came from when it is not plain file text, e.g. a macro expansion.
    pub context: Option<String>,
}

/// A byte range within one line.
#[derive(Clone, Debug)]
pub struct Span {
    pub line: Rc<LineInfo>,
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(line: &Rc<LineInfo>, start: usize, end: usize) -> Span {
        Span { line: line.clone(), start, end }
    }
    /// Both spans must be on the same line; takes the hull.
    pub fn to(&self, other: &Span) -> Span {
        Span { line: self.line.clone(), start: self.start.min(other.start), end: self.end.max(other.end) }
    }
    pub fn text(&self) -> &str {
        &self.line.text[self.start..self.end]
    }
    /// 1-based column in characters.
    pub fn col(&self) -> usize {
        self.line.text[..self.start].chars().count() + 1
    }
}

/// One error (or warning) with where it happened.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub message: String,
    pub span: Option<Span>,
    pub help: Option<String>,
    /// A location-less context, e.g. the object a linker error is about.
    pub file: Option<String>,
}

impl Diagnostic {
    pub fn error(span: &Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic { message: message.into(), span: Some(span.clone()), help: None, file: None }
    }
    pub fn bare(message: impl Into<String>) -> Diagnostic {
        Diagnostic { message: message.into(), span: None, help: None, file: None }
    }
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    /// Renders the diagnostic as text (no trailing newline).
    pub fn render(&self) -> String {
        let mut out = format!("error: {}", self.message);
        if let Some(span) = &self.span {
            let l = &span.line;
            let num = l.line.to_string();
            let pad = " ".repeat(num.len());
            let _ = write!(out, "\n{pad}--> {}:{}:{}", l.file, l.line, span.col());
            let _ = write!(out, "\n{pad} |\n{num} | {}", l.text.trim_end());
            // Keep tabs under tabs so the caret lines up in any terminal.
            let lead: String = l.text[..span.start].chars().map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
            let width = l.text[span.start..span.end.max(span.start)].chars().count().max(1);
            let _ = write!(out, "\n{pad} | {lead}{}", "^".repeat(width));
            if let Some(ctx) = &l.context {
                let _ = write!(out, "\n{pad} = note: {ctx}");
            }
            if let Some(h) = &self.help {
                let _ = write!(out, "\n{pad} = help: {h}");
            }
        } else {
            if let Some(f) = &self.file {
                let _ = write!(out, "\n  --> {f}");
            }
            if let Some(h) = &self.help {
                let _ = write!(out, "\n  = help: {h}");
            }
        }
        out
    }
}

/// A failed run: every diagnostic it produced, in source order.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// The first [`MAX_SHOWN`] diagnostics and the count (a pathological file can have one
    /// per line; nobody reads past the first screens).
    pub fn render(&self) -> String {
        let mut s: String = self.0.iter().take(MAX_SHOWN).map(|d| d.render() + "\n\n").collect();
        let n = self.0.len();
        let shown = if n > MAX_SHOWN { format!(" (the first {MAX_SHOWN} shown)") } else { String::new() };
        let _ = writeln!(s, "error: {n} error{} found{shown}", if n == 1 { "" } else { "s" });
        s
    }
}

/// How many diagnostics [`Diagnostics::render`] shows.
pub const MAX_SHOWN: usize = 50;

impl std::fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render())
    }
}

impl std::error::Error for Diagnostics {}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
}

/// Edit distance with adjacent transpositions counted as one edit (optimal string
/// alignment), for "did you mean" suggestions: `.wrod` is one edit from `.word`.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[a.len()][b.len()]
}

/// The closest candidate within a small distance.
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.len() / 3).clamp(1, 3);
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, c)| (*d, c.len()))
        .map(|(_, c)| c)
}
