//! The end of assembly: undefined local labels, symbol sizes, and the object's symbol table
//! and relocations.

use super::*;

pub(super) fn finish(mut a: Asm, lines: Vec<LineEntry>) -> Result<Assembled, Vec<Diagnostic>> {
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
    // DWARF for debuggers and other tools; machrt's own profiles read `lines` directly.
    if let Some(first) = lines.first() {
        let dir = std::env::current_dir().map(|d| d.display().to_string()).unwrap_or_default();
        crate::dwarf::add_line_info(&mut obj, &lines, &first.file, &dir);
    }
    Ok(Assembled { object: obj, lines })
}
