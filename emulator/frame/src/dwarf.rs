//! Source lines from an executable's DWARF (what clang's `-g` leaves, carried through our
//! linker): for every instruction of the program's code, its file and line and the innermost
//! (inlined) function it belongs to, through the addr2line crate.

use addr2line::gimli;
use machrt_core::elf::SourceLine;
use object::{Object, ObjectSection};
use std::borrow::Cow;

/// Every instruction address of `.text` that the DWARF of `elf` places, in address order;
/// empty when the file has no DWARF. A DWARF that cannot be read is an error in words.
pub fn source_lines(elf: &[u8]) -> Result<Vec<SourceLine>, String> {
    let file = object::File::parse(elf).map_err(|e| format!("not an ELF file: {e}"))?;
    if file.section_by_name(".debug_info").is_none() {
        return Ok(Vec::new());
    }
    let load = |id: gimli::SectionId| -> Result<Cow<'_, [u8]>, gimli::Error> {
        Ok(file.section_by_name(id.name()).and_then(|s| s.uncompressed_data().ok()).unwrap_or(Cow::Borrowed(&[])))
    };
    let owned = gimli::DwarfSections::load(load).map_err(|e| format!("reading DWARF: {e}"))?;
    let dwarf = owned.borrow(|s| gimli::EndianSlice::new(s, gimli::LittleEndian));
    let ctx = addr2line::Context::from_dwarf(dwarf).map_err(|e| format!("reading DWARF: {e}"))?;
    let mut out = Vec::new();
    let Some(text) = file.section_by_name(".text") else { return Ok(out) };
    let (start, end) = (text.address(), text.address() + text.size());
    for addr in (start..end).step_by(4) {
        let mut frames = ctx.find_frames(addr).skip_all_loads().map_err(|e| format!("reading DWARF: {e}"))?;
        // The first frame is the innermost: the inlined function whose code this is.
        let Some(frame) = frames.next().map_err(|e| format!("reading DWARF: {e}"))? else { continue };
        let function = frame.function.as_ref().and_then(|f| f.raw_name().ok().map(|n| n.to_string()));
        // Line 0: code the compiler made for no one line (kept, with its file and function).
        let (file, line) = match frame.location.as_ref() {
            Some(loc) => (loc.file.unwrap_or("?"), loc.line.unwrap_or(0)),
            None if function.is_some() => ("?", 0),
            None => continue,
        };
        out.push(SourceLine { addr: addr as u32, file: file.to_string(), line, function });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use machrt_asm::link::LinkInput;
    use machrt_asm::{LinkOptions, assemble_with, link};
    use proptest::prelude::*;

    /// The conventional kernel linked, with its DWARF.
    fn kernel_elf() -> Vec<u8> {
        let text = machrt_kernels::asm::source("conventional.s").unwrap();
        let a = assemble_with("conventional.s", &text, &crate::KernelSources, &Default::default()).unwrap();
        let inputs = [LinkInput { name: "conventional.s".into(), object: a.object }];
        link(&inputs, &LinkOptions { entry: Some("_start".into()) }).unwrap().elf
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(64)))]

        /// An executable whose DWARF has been corrupted (bytes overwritten anywhere in the
        /// debug sections, or the file cut short) gives its lines or an error: never a panic.
        #[test]
        fn corrupt_dwarf_is_an_error_not_a_panic(at in any::<prop::sample::Index>(), bytes in prop::collection::vec(any::<u8>(), 1..16), cut in any::<bool>()) {
            static ELF: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
            let mut elf = ELF.get_or_init(kernel_elf).clone();
            // Somewhere in the debug sections' bytes.
            let file = object::File::parse(&*elf).unwrap();
            let ranges: Vec<(u64, u64)> = file
                .sections()
                .filter(|s| s.name().is_ok_and(|n| n.starts_with(".debug_")))
                .filter_map(|s| s.file_range())
                .collect();
            let total: u64 = ranges.iter().map(|r| r.1).sum();
            let mut k = at.index(total as usize) as u64;
            let mut i = 0;
            for (start, len) in &ranges {
                if k < *len {
                    i = (start + k) as usize;
                    break;
                }
                k -= len;
            }
            if cut {
                elf.truncate(i);
            } else {
                for (k, b) in bytes.iter().enumerate() {
                    if let Some(x) = elf.get_mut(i + k) {
                        *x = *b;
                    }
                }
            }
            let _ = source_lines(&elf);
        }
    }

    /// Our assembler's DWARF, read back through the linker, names for every instruction of a
    /// kernel the line its own line table gives.
    #[test]
    fn our_assemblers_dwarf_names_the_lines_of_its_line_table() {
        for kernel in ["conventional.s", "stream.s"] {
            let text = machrt_kernels::asm::source(kernel).unwrap();
            let a = assemble_with(kernel, &text, &crate::KernelSources, &Default::default()).unwrap();
            let lines = a.lines.clone();
            let inputs = [LinkInput { name: kernel.into(), object: a.object }];
            let linked = link(&inputs, &LinkOptions { entry: Some("_start".into()) }).unwrap();
            let want = linked.line_map(&[&lines]);
            let have = source_lines(&linked.elf).unwrap();
            assert_eq!(have.len(), want.len(), "{kernel}: an entry per instruction");
            for (h, (addr, file, line)) in have.iter().zip(&want) {
                assert_eq!((h.addr, h.line), (*addr, *line), "{kernel}");
                assert!(h.file.ends_with(&**file), "{kernel}: {} is not {file}", h.file);
            }
        }
    }
}
