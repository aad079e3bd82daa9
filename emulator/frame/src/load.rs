//! Programs from the command line: an ELF executable, or assembly sources, C sources (through
//! clang-19) and relocatable objects linked on the fly (with the same toolchain as `machrt
//! asm` and `machrt link`).

use crate::error::LoadError;
use machrt_asm::link::LinkInput;
use machrt_asm::{AsmOptions, LineEntry, LinkOptions, assemble_file, assemble_source, link};
use machrt_core::elf::{self, Program, SourceLine};
use std::path::PathBuf;

/// Loads an executable: one ELF executable, or sources and objects linked into one (`.s`
/// assembled here, `.c` compiled by clang-19, relocatable `.o` files as they are).
pub fn load_program(files: &[PathBuf], include_dirs: &[PathBuf]) -> Result<Program, LoadError> {
    if files.is_empty() {
        return Err(LoadError::NoProgram);
    }
    let mut sources = Vec::new();
    let mut inputs = Vec::new();
    let mut tables: Vec<Vec<LineEntry>> = Vec::new();
    for path in files {
        if path.extension().is_some_and(|e| e == "c") {
            let object = crate::cc::compile(path, include_dirs)?;
            inputs.push(LinkInput { name: path.display().to_string(), object });
            tables.push(Vec::new());
            continue;
        }
        let bytes = std::fs::read(path).map_err(|source| LoadError::Read { path: path.clone(), source })?;
        if !elf::looks_like_elf(&bytes) {
            sources.push(path.clone());
            continue;
        }
        if elf::is_relocatable(&bytes) {
            let object = machrt_asm::ObjectFile::from_elf(&bytes)
                .map_err(|e| LoadError::Object { path: path.clone(), why: e.to_string() })?;
            inputs.push(LinkInput { name: path.display().to_string(), object });
            tables.push(Vec::new());
        } else if files.len() == 1 {
            let mut p = elf::parse(&bytes).map_err(|source| LoadError::Elf { path: path.clone(), source })?;
            p.lines =
                crate::dwarf::source_lines(&bytes).map_err(|why| LoadError::Object { path: path.clone(), why })?;
            return Ok(p);
        } else {
            return Err(LoadError::Object {
                path: path.clone(),
                why: "an executable cannot be linked with other files (give its objects, or it alone)".into(),
            });
        }
    }
    let (asm_inputs, asm_tables) = assemble_files(&sources, include_dirs)?;
    inputs.extend(asm_inputs);
    tables.extend(asm_tables);
    finish(&inputs, &tables)
}

/// Assembles each source into an object with its line table; every file's errors are
/// reported, not only the first's.
pub fn assemble_files(
    files: &[PathBuf],
    include_dirs: &[PathBuf],
) -> Result<(Vec<LinkInput>, Vec<Vec<LineEntry>>), LoadError> {
    let opts = AsmOptions { include_dirs: include_dirs.to_vec() };
    let mut inputs = Vec::new();
    let mut tables = Vec::new();
    let mut errors = Vec::new();
    for f in files {
        match assemble_file(f, &opts) {
            Ok(a) => {
                inputs.push(LinkInput { name: f.display().to_string(), object: a.object });
                tables.push(a.lines);
            }
            Err(d) => errors.push(d),
        }
    }
    if !errors.is_empty() {
        return Err(LoadError::Assembly(errors));
    }
    Ok((inputs, tables))
}

/// Links assembled inputs into a program that keeps their line tables.
pub fn finish(inputs: &[LinkInput], tables: &[Vec<LineEntry>]) -> Result<Program, LoadError> {
    let linked = link(inputs, &LinkOptions { entry: Some("_start".into()) })?;
    let mut p = elf::parse(&linked.elf).map_err(LoadError::Linked)?;
    let refs: Vec<&[LineEntry]> = tables.iter().map(Vec::as_slice).collect();
    let mut lines: Vec<SourceLine> = linked
        .line_map(&refs)
        .into_iter()
        .map(|(addr, f, line)| SourceLine { addr, file: f.to_string(), line, function: None })
        .collect();
    label_functions(&mut lines, &p);
    // Objects assembled elsewhere (C) bring their lines as DWARF; the assembler's own tables
    // cover the rest (its DWARF says the same).
    if tables.iter().any(Vec::is_empty) {
        let dwarf = crate::dwarf::source_lines(&linked.elf)
            .map_err(|why| LoadError::Object { path: "the linked program".into(), why })?;
        let ours: std::collections::HashSet<u32> = lines.iter().map(|l| l.addr).collect();
        lines.extend(dwarf.into_iter().filter(|l| !ours.contains(&l.addr)));
        lines.sort_by_key(|l| l.addr);
    }
    p.lines = lines;
    Ok(p)
}

/// An assembly line's function: the last label of the code at or before it.
fn label_functions(lines: &mut [SourceLine], p: &Program) {
    let in_code = |a: u32| p.segments.iter().any(|s| s.exec && a >= s.vaddr && a - s.vaddr < s.data.len() as u32);
    let mut labels: Vec<(u32, &str)> =
        p.symbols.iter().filter(|(_, a)| in_code(*a)).map(|(n, a)| (*a, n.as_str())).collect();
    labels.sort();
    for l in lines.iter_mut() {
        let i = labels.partition_point(|(a, _)| *a <= l.addr);
        l.function = i.checked_sub(1).map(|i| labels[i].1.to_string());
    }
}

/// Assembles and links one in-memory source (tests, examples).
pub fn program_from_source(name: &str, text: &str) -> Result<Program, LoadError> {
    let a = assemble_source(name, text)?;
    let inputs = vec![LinkInput { name: name.to_string(), object: a.object }];
    finish(&inputs, &[a.lines])
}
