//! The preprocessor: splits files into statements, follows `.include`, records and expands
//! `.macro`/`.endm` (with named, defaulted arguments and `\@`) and `.rept`/`.endr`.

use crate::diag::{Diagnostic, LineInfo, Span};
use crate::lexer::{Tok, Token, lex_line, strip_block_comments};
use machrt_isa::fxhash::FxHashMap as HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// One statement: the tokens of a line between `;` separators (labels come out alone).
#[derive(Clone, Debug)]
pub struct RawStmt {
    pub line: Rc<LineInfo>,
    pub toks: Vec<Token>,
}

impl RawStmt {
    pub fn span(&self, i: usize) -> Span {
        let t = self.toks[i];
        Span::new(&self.line, t.start, t.end)
    }
    pub fn text(&self, i: usize) -> &str {
        let t = self.toks[i];
        &self.line.text[t.start..t.end]
    }
}

/// Reads included files; tests substitute an in-memory map.
pub trait SourceLoader {
    fn load(&self, path: &Path) -> std::io::Result<String>;
}

/// Reads from the file system.
pub struct FsLoader;

impl SourceLoader for FsLoader {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

struct Macro {
    params: Vec<(String, Option<String>)>,
    body: Vec<Rc<LineInfo>>,
}

enum Collect {
    None,
    Macro { name: String, span: Span, m: Macro, depth: u32 },
    Rept { count: i64, span: Span, body: Vec<Rc<LineInfo>>, depth: u32 },
}

/// Preprocessor state for one assembly run.
pub struct Preprocessor<'l> {
    loader: &'l dyn SourceLoader,
    include_dirs: Vec<PathBuf>,
    macros: HashMap<String, Macro>,
    expansions: u64,
    depth: u32,
    /// Receives each statement as soon as it is complete, so no list of them is kept.
    sink: &'l mut dyn FnMut(&RawStmt),
    statements: usize,
    pub errors: Vec<Diagnostic>,
    overflowed: bool,
}

const MAX_DEPTH: u32 = 64;
/// A bound on expanded statements, so a runaway `.rept` is an error rather than a hang.
const MAX_STATEMENTS: usize = 4_000_000;

impl<'l> Preprocessor<'l> {
    pub fn new(loader: &'l dyn SourceLoader, include_dirs: Vec<PathBuf>, sink: &'l mut dyn FnMut(&RawStmt)) -> Self {
        Preprocessor {
            loader,
            include_dirs,
            macros: HashMap::default(),
            expansions: 0,
            depth: 0,
            sink,
            statements: 0,
            errors: Vec::new(),
            overflowed: false,
        }
    }

    /// Processes a whole file given its name (as shown in diagnostics) and text.
    pub fn file(&mut self, name: &str, text: &str) {
        let text = strip_block_comments(text);
        let file: Rc<str> = Rc::from(name);
        let lines: Vec<Rc<LineInfo>> = text
            .lines()
            .enumerate()
            .map(|(i, l)| {
                Rc::new(LineInfo { file: file.clone(), line: i as u32 + 1, text: l.to_string(), context: None })
            })
            .collect();
        self.lines(&lines);
    }

    fn lines(&mut self, lines: &[Rc<LineInfo>]) {
        let mut collect = Collect::None;
        for info in lines {
            let raw = &info.text;
            let toks = match lex_line(raw) {
                Ok(t) => t,
                Err((s, e)) => {
                    if matches!(collect, Collect::None) {
                        let bad = &raw[s..e.min(raw.len())];
                        let msg = if bad.starts_with('\\') {
                            format!("unexpected `{bad}` outside a macro body")
                        } else {
                            format!("unexpected character `{bad}`")
                        };
                        self.errors.push(Diagnostic::error(&Span::new(info, s, e.min(raw.len())), msg));
                        continue;
                    }
                    Vec::new()
                }
            };
            let first = toks.first().map(|t| &raw[t.start..t.end]);
            match &mut collect {
                Collect::Macro { depth, m, .. } => {
                    match first {
                        Some(".macro") => *depth += 1,
                        Some(".endm") if *depth == 0 => {
                            if let Collect::Macro { name, m, .. } = std::mem::replace(&mut collect, Collect::None) {
                                self.macros.insert(name, m);
                            }
                            continue;
                        }
                        Some(".endm") => *depth -= 1,
                        _ => {}
                    }
                    m.body.push(info.clone());
                    continue;
                }
                Collect::Rept { depth, body, .. } => {
                    match first {
                        Some(".rept") | Some(".irp") => *depth += 1,
                        Some(".endr") if *depth == 0 => {
                            if let Collect::Rept { count, body, .. } = std::mem::replace(&mut collect, Collect::None) {
                                for _ in 0..count {
                                    self.nested(&body);
                                }
                            }
                            continue;
                        }
                        Some(".endr") => *depth -= 1,
                        _ => {}
                    }
                    body.push(info.clone());
                    continue;
                }
                Collect::None => {}
            }
            for stmt in split_statements(info, toks) {
                if let Some(c) = self.statement(stmt) {
                    collect = c;
                }
            }
        }
        match collect {
            Collect::None => {}
            Collect::Macro { name, span, .. } => {
                self.errors.push(Diagnostic::error(&span, format!("macro `{name}` has no `.endm`")));
            }
            Collect::Rept { span, .. } => self.errors.push(Diagnostic::error(&span, "`.rept` has no `.endr`")),
        }
    }

    fn nested(&mut self, lines: &[Rc<LineInfo>]) {
        if self.statements > MAX_STATEMENTS {
            if !self.overflowed {
                self.overflowed = true;
                if let Some(info) = lines.first() {
                    let span = Span::new(info, 0, info.text.len());
                    self.errors.push(Diagnostic::error(
                        &span,
                        format!("macro and .rept expansion produce more than {MAX_STATEMENTS} statements"),
                    ));
                }
            }
            return;
        }
        if self.depth >= MAX_DEPTH {
            if let Some(info) = lines.first() {
                let span = Span::new(info, 0, info.text.len());
                self.errors
                    .push(Diagnostic::error(&span, format!("macro or .rept expansion nested deeper than {MAX_DEPTH}")));
            }
            return;
        }
        self.depth += 1;
        self.lines(lines);
        self.depth -= 1;
    }

    /// Handles one statement; returns a new collection state when it opens `.macro`/`.rept`.
    fn statement(&mut self, s: RawStmt) -> Option<Collect> {
        let head = s.text(0).to_string();
        match head.as_str() {
            ".macro" => return self.macro_def(&s),
            ".rept" => {
                let span = s.span(0);
                let count = match s.toks.get(1..) {
                    Some(rest) if !rest.is_empty() => {
                        let e = crate::expr::parse_const(&s, 1);
                        match e {
                            Ok(v) if (0..=1_000_000).contains(&v) => v,
                            Ok(v) => {
                                self.errors.push(Diagnostic::error(
                                    &s.span(1),
                                    format!(".rept count {v} is not in 0..=1000000"),
                                ));
                                0
                            }
                            Err(d) => {
                                self.errors.push(d);
                                0
                            }
                        }
                    }
                    _ => {
                        self.errors.push(Diagnostic::error(&span, "`.rept` needs a count"));
                        0
                    }
                };
                return Some(Collect::Rept { count, span, body: Vec::new(), depth: 0 });
            }
            ".endm" | ".endr" => {
                self.errors
                    .push(Diagnostic::error(&s.span(0), format!("`{head}` without a matching opening directive")));
                return None;
            }
            ".include" => {
                self.include(&s);
                return None;
            }
            _ => {}
        }
        if s.toks[0].kind == Tok::Ident
            && self.macros.contains_key(&head)
            && !(s.toks.len() == 2 && s.toks[1].kind == Tok::Colon)
        {
            self.expand(&s);
            return None;
        }
        self.statements += 1;
        (self.sink)(&s);
        None
    }

    fn macro_def(&mut self, s: &RawStmt) -> Option<Collect> {
        let span = s.span(0);
        if s.toks.len() < 2 || s.toks[1].kind != Tok::Ident {
            self.errors.push(Diagnostic::error(&span, "`.macro` needs a name"));
            return Some(Collect::Macro {
                name: String::new(),
                span,
                m: Macro { params: vec![], body: vec![] },
                depth: 0,
            });
        }
        let name = s.text(1).to_string();
        let mut params = Vec::new();
        let mut i = 2;
        while i < s.toks.len() {
            match s.toks[i].kind {
                Tok::Comma => i += 1,
                Tok::Ident => {
                    let p = s.text(i).to_string();
                    i += 1;
                    let mut default = None;
                    if i < s.toks.len() && s.toks[i].kind == Tok::Assign {
                        let start = i + 1;
                        let mut j = start;
                        while j < s.toks.len() && s.toks[j].kind != Tok::Comma {
                            j += 1;
                        }
                        if j > start {
                            default = Some(s.line.text[s.toks[start].start..s.toks[j - 1].end].to_string());
                        } else {
                            default = Some(String::new());
                        }
                        i = j;
                    }
                    if params.iter().any(|(n, _): &(String, Option<String>)| *n == p) {
                        self.errors.push(Diagnostic::error(&s.span(i - 1), format!("macro parameter `{p}` repeated")));
                    }
                    params.push((p, default));
                }
                _ => {
                    self.errors.push(Diagnostic::error(&s.span(i), "expected a macro parameter name"));
                    break;
                }
            }
        }
        if self.macros.contains_key(&name) {
            self.errors.push(Diagnostic::error(&s.span(1), format!("macro `{name}` is already defined")));
        }
        Some(Collect::Macro { name, span, m: Macro { params, body: Vec::new() }, depth: 0 })
    }

    fn expand(&mut self, s: &RawStmt) {
        let name = s.text(0).to_string();
        let m = &self.macros[&name];
        // Arguments: split at top-level commas, or at spaces when there are no commas.
        let rest = &s.toks[1..];
        let mut args: Vec<(String, Span)> = Vec::new();
        if !rest.is_empty() {
            let has_comma = rest.iter().any(|t| t.kind == Tok::Comma);
            let mut group: Vec<Token> = Vec::new();
            let mut depth = 0i32;
            let flush = |group: &mut Vec<Token>, args: &mut Vec<(String, Span)>, at: usize| {
                if group.is_empty() {
                    args.push((String::new(), Span::new(&s.line, at, at)));
                } else {
                    let (a, b) = (group[0].start, group[group.len() - 1].end);
                    args.push((s.line.text[a..b].to_string(), Span::new(&s.line, a, b)));
                }
                group.clear();
            };
            for (k, t) in rest.iter().enumerate() {
                match t.kind {
                    Tok::LParen => depth += 1,
                    Tok::RParen => depth -= 1,
                    _ => {}
                }
                let split = if has_comma {
                    t.kind == Tok::Comma && depth == 0
                } else {
                    k > 0
                        && depth == 0
                        && t.start > rest[k - 1].end
                        && !group.is_empty()
                        && !is_operator(rest[k - 1].kind)
                        && !is_operator(t.kind)
                };
                if split {
                    flush(&mut group, &mut args, t.start);
                    if !has_comma {
                        group.push(*t);
                    }
                } else {
                    group.push(*t);
                }
            }
            flush(&mut group, &mut args, s.line.text.len());
        }
        if args.len() > m.params.len() {
            let extra = &args[m.params.len()].1;
            self.errors.push(
                Diagnostic::error(
                    &extra.to(&args[args.len() - 1].1),
                    format!(
                        "macro `{name}` takes {} argument{}, but {} were given",
                        m.params.len(),
                        if m.params.len() == 1 { "" } else { "s" },
                        args.len()
                    ),
                )
                .with_help(format!("the parameters are: {}", param_list(&m.params))),
            );
            return;
        }
        let mut values = Vec::new();
        for (i, (p, default)) in m.params.iter().enumerate() {
            match (args.get(i), default) {
                (Some((v, _)), _) if !v.is_empty() => values.push((p.clone(), v.clone())),
                (_, Some(d)) => values.push((p.clone(), d.clone())),
                _ => {
                    self.errors.push(
                        Diagnostic::error(&s.span(0), format!("macro `{name}` is missing argument `{p}`"))
                            .with_help(format!("the parameters are: {}", param_list(&m.params))),
                    );
                    return;
                }
            }
        }
        self.expansions += 1;
        let counter = self.expansions.to_string();
        let ctx =
            format!("in expansion of macro `{name}` invoked at {}:{}:{}", s.line.file, s.line.line, s.span(0).col());
        // Longest parameter names first, so `\ab` is not read as `\a` followed by `b`.
        values.sort_by_key(|(p, _)| std::cmp::Reverse(p.len()));
        let body: Vec<Rc<LineInfo>> = m
            .body
            .iter()
            .map(|info| {
                let text = substitute(&info.text, &values, &counter);
                let context = Some(match &info.context {
                    Some(c) => format!("{ctx}; {c}"),
                    None => ctx.clone(),
                });
                Rc::new(LineInfo { file: info.file.clone(), line: info.line, text, context })
            })
            .collect();
        self.nested(&body);
    }

    fn include(&mut self, s: &RawStmt) {
        if s.toks.len() != 2 || s.toks[1].kind != Tok::Str {
            self.errors.push(Diagnostic::error(&s.span(0), "`.include` needs one quoted file name"));
            return;
        }
        let raw = s.text(1);
        let name = crate::parse::unescape(&raw[1..raw.len() - 1])
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .unwrap_or_default();
        let here = Path::new(&*s.line.file).parent().map(Path::to_path_buf).unwrap_or_default();
        let mut candidates = vec![here.join(&name)];
        candidates.extend(self.include_dirs.iter().map(|d| d.join(&name)));
        for c in &candidates {
            if let Ok(text) = self.loader.load(c) {
                if self.depth >= MAX_DEPTH {
                    self.errors
                        .push(Diagnostic::error(&s.span(1), format!("`.include` nested deeper than {MAX_DEPTH}")));
                    return;
                }
                self.depth += 1;
                self.file(&c.to_string_lossy(), &text);
                self.depth -= 1;
                return;
            }
        }
        let tried: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
        self.errors.push(
            Diagnostic::error(&s.span(1), format!("cannot read included file `{name}`"))
                .with_help(format!("looked for {}", tried.join(", "))),
        );
    }
}

fn is_operator(t: Tok) -> bool {
    matches!(
        t,
        Tok::Plus
            | Tok::Minus
            | Tok::Star
            | Tok::Slash
            | Tok::Shl
            | Tok::Shr
            | Tok::Amp
            | Tok::Pipe
            | Tok::Caret
            | Tok::Percent
    )
}

fn param_list(params: &[(String, Option<String>)]) -> String {
    if params.is_empty() {
        return "(none)".into();
    }
    params
        .iter()
        .map(|(p, d)| match d {
            Some(d) => format!("`{p}={d}`"),
            None => format!("`{p}`"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn substitute(raw: &str, values: &[(String, String)], counter: &str) -> String {
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(i) = rest.find('\\') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        if let Some(a) = after.strip_prefix('@') {
            out.push_str(counter);
            rest = a;
        } else if let Some(a) = after.strip_prefix("()") {
            rest = a;
        } else if let Some((p, v)) = values.iter().find(|(p, _)| after.starts_with(p.as_str())) {
            out.push_str(v);
            rest = &after[p.len()..];
        } else {
            out.push('\\');
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

/// Splits a lexed line into statements at `;`, with each leading label as its own statement.
fn split_statements(info: &Rc<LineInfo>, toks: Vec<Token>) -> Vec<RawStmt> {
    let simple = !toks.iter().any(|t| matches!(t.kind, Tok::Semi | Tok::Colon));
    if simple {
        // The common case: one statement, no label; hand the tokens over without copying.
        return if toks.is_empty() { Vec::new() } else { vec![RawStmt { line: info.clone(), toks }] };
    }
    let mut out = Vec::new();
    for part in toks.split(|t| t.kind == Tok::Semi) {
        let mut part = part;
        while part.len() >= 2 && matches!(part[0].kind, Tok::Ident | Tok::Dec) && part[1].kind == Tok::Colon {
            out.push(RawStmt { line: info.clone(), toks: part[..2].to_vec() });
            part = &part[2..];
        }
        if !part.is_empty() {
            out.push(RawStmt { line: info.clone(), toks: part.to_vec() });
        }
    }
    out
}
