//! Programs from the command line: an ELF executable, or assembly sources that are assembled
//! and linked on the fly (with the same toolchain as `machrt asm`).

use machrt_asm::link::LinkInput;
use machrt_asm::{AsmOptions, LineEntry, LinkOptions, assemble_file, assemble_source, link};
use machrt_core::elf::{self, Program};
use std::path::PathBuf;

/// Loads an executable from one ELF file or from one or more `.s` files.
pub fn load_program(files: &[PathBuf], include_dirs: &[PathBuf]) -> Result<Program, String> {
    if files.is_empty() {
        return Err("error: no program given".into());
    }
    if files.len() == 1 {
        let bytes =
            std::fs::read(&files[0]).map_err(|e| format!("error: cannot read `{}`: {e}", files[0].display()))?;
        if elf::looks_like_elf(&bytes) {
            return elf::parse(&bytes).map_err(|e| format!("error: {}: {e}", files[0].display()));
        }
    }
    let opts = AsmOptions { include_dirs: include_dirs.to_vec() };
    let mut inputs = Vec::new();
    let mut tables = Vec::new();
    let mut errors = String::new();
    for f in files {
        match assemble_file(f, &opts) {
            Ok(a) => {
                inputs.push(LinkInput { name: f.display().to_string(), object: a.object });
                tables.push(a.lines);
            }
            Err(d) => errors.push_str(&d.render()),
        }
    }
    if !errors.is_empty() {
        return Err(errors.trim_end().to_string());
    }
    finish(&inputs, &tables)
}

/// Links assembled inputs into a program that keeps their line tables.
pub fn finish(inputs: &[LinkInput], tables: &[Vec<LineEntry>]) -> Result<Program, String> {
    let linked = link(inputs, &LinkOptions { entry: Some("_start".into()) }).map_err(|d| d.render())?;
    let mut p = elf::parse(&linked.elf).map_err(|e| format!("error: linked program: {e}"))?;
    let refs: Vec<&[LineEntry]> = tables.iter().map(Vec::as_slice).collect();
    p.lines = linked.line_map(&refs).into_iter().map(|(a, f, l)| (a, f.to_string(), l)).collect();
    Ok(p)
}

/// Assembles and links one in-memory source (tests, examples).
pub fn program_from_source(name: &str, text: &str) -> Result<Program, String> {
    let a = assemble_source(name, text).map_err(|d| d.render())?;
    let inputs = vec![LinkInput { name: name.to_string(), object: a.object }];
    finish(&inputs, &[a.lines])
}
