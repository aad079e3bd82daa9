//! machrt-asm: the assembler (GNU-compatible RISC-V syntax plus Xrt), the linker for the
//! fixed machrt memory map, and the objdump-style disassembler, all driven by the one
//! instruction table in `machrt-isa`.

pub mod asm;
pub mod diag;
pub mod dwarf;
pub mod expr;
pub mod lexer;
pub mod link;
pub mod objdump;
pub mod object_file;
pub mod parse;
pub mod preprocess;
pub mod reloc;
pub mod workload;

pub use asm::{Assembled, LineEntry};
pub use diag::{Diagnostic, Diagnostics};
pub use link::{LinkOptions, Linked, link};
pub use object_file::ObjectFile;
pub use preprocess::{FsLoader, SourceLoader};

use std::path::{Path, PathBuf};

/// Options for assembling.
#[derive(Clone, Debug, Default)]
pub struct AsmOptions {
    /// Extra folders searched by `.include` after the including file's own folder.
    pub include_dirs: Vec<PathBuf>,
}

/// Assembles one source text (its `name` appears in diagnostics and resolves `.include`s).
pub fn assemble_with(
    name: &str,
    text: &str,
    loader: &dyn SourceLoader,
    opts: &AsmOptions,
) -> Result<Assembled, Diagnostics> {
    let mut parser = parse::Parser::new();
    let mut sink = |s: &preprocess::RawStmt| parser.statement(s);
    let mut pp = preprocess::Preprocessor::new(loader, opts.include_dirs.clone(), &mut sink);
    pp.file(name, text);
    let mut errors = pp.errors;
    errors.extend(parser.errors);
    // Lay out and encode what parsed, even after errors, so one run reports them all.
    let result = asm::assemble_stmts(&parser.out, &parser.names.borrow().names);
    if let Err(more) = &result {
        errors.extend(more.iter().cloned());
    }
    if !errors.is_empty() {
        errors.sort_by_key(|d| d.span.as_ref().map(|s| (s.line.file.to_string(), s.line.line, s.start)));
        return Err(Diagnostics(errors));
    }
    result.map_err(Diagnostics)
}

/// Assembles source text, reading `.include`d files from disk.
pub fn assemble_source(name: &str, text: &str) -> Result<Assembled, Diagnostics> {
    assemble_with(name, text, &FsLoader, &AsmOptions::default())
}

/// Assembles a file from disk.
pub fn assemble_file(path: &Path, opts: &AsmOptions) -> Result<Assembled, Diagnostics> {
    let name = path.display().to_string();
    let text = std::fs::read(path).map_err(|e| Diagnostic::bare(format!("cannot read `{name}`: {e}")))?;
    let text = String::from_utf8(text)
        .map_err(|e| Diagnostic::bare(format!("`{name}` is not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))?;
    assemble_with(&name, &text, &FsLoader, opts)
}
