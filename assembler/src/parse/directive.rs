//! Directives: sections, symbols, data, alignment, constants and the metadata directives
//! accepted for compatibility with compiler output.

use super::*;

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
    ".insn",
];

impl Parser {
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

    pub(super) fn directive(&mut self, s: &RawStmt, d: &str) -> R<()> {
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
            ".insn" => self.insn(s)?,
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
}
