//! The disassembler: an llvm-objdump-style listing of ELF files (ours, clang's, lld's) from the
//! instruction table, and a re-assemblable form whose assembly gives back the same bytes.

use crate::link::is_linker_symbol;
use crate::object_file::BadElf;
use crate::reloc::reloc_name;
use machrt_isa::{FormatOptions, Opcode, decode, format};
use object::elf;
use object::read::elf::{ElfFile32, FileHeader, SectionHeader};
use object::{Endianness, Object, ObjectSection, ObjectSymbol, RelocationFlags, RelocationTarget, SymbolKind};
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write;

#[derive(Clone, Copy, Debug)]
pub struct DumpOptions {
    /// Print aliases (`li`, `mv`, `ret`, ...), as objdump does by default.
    pub aliases: bool,
    /// Show relocations under the instructions they patch (relocatable objects).
    pub relocs: bool,
}

impl Default for DumpOptions {
    fn default() -> Self {
        DumpOptions { aliases: true, relocs: false }
    }
}

struct Section {
    name: String,
    addr: u64,
    data: Vec<u8>,
    size: u64,
    exec: bool,
    write: bool,
    nobits: bool,
    align: u64,
    relocs: Vec<(u64, String)>,
}

struct Loaded {
    sections: Vec<(usize, Section)>,
    /// (section index, address) -> names, in symbol-table order.
    symbols: BTreeMap<(usize, u64), Vec<(String, bool)>>,
    relocatable: bool,
}

fn load(bytes: &[u8]) -> Result<Loaded, BadElf> {
    let file = ElfFile32::<Endianness>::parse(bytes).map_err(|e| format!("not a valid ELF32 file: {e}"))?;
    let endian = file.endian();
    let h = file.elf_header();
    if h.e_machine(endian) != elf::Machine(machrt_isa::memmap::EM_RISCV) {
        return Err(format!("not a RISC-V file (e_machine {})", h.e_machine(endian).0).into());
    }
    let relocatable = h.e_type(endian) == elf::ET_REL;
    let mut sections = Vec::new();
    for s in file.sections() {
        let sh = s.elf_section_header();
        let f = sh.sh_flags(endian).0;
        if f & elf::SHF_ALLOC.0 == 0 {
            continue;
        }
        let nobits = sh.sh_type(endian) == elf::SHT_NOBITS;
        let name = s.name().map_err(|e| e.to_string())?.to_string();
        let data = if nobits { Vec::new() } else { s.data().map_err(|e| format!("section {name}: {e}"))?.to_vec() };
        let mut relocs = Vec::new();
        for (off, r) in s.relocations() {
            let RelocationFlags::Elf { r_type } = r.flags() else { continue };
            let target = match r.target() {
                RelocationTarget::Symbol(i) => {
                    file.symbol_by_index(i).ok().and_then(|s| s.name().ok().map(str::to_string)).unwrap_or_default()
                }
                _ => String::new(),
            };
            let add = r.addend();
            let t = if add != 0 {
                format!("{target}{}{}", if add < 0 { "-" } else { "+" }, format_args!("0x{:x}", add.unsigned_abs()))
            } else {
                target
            };
            relocs.push((off, format!("{}\t{}", reloc_name(r_type.0), t)));
        }
        sections.push((
            s.index().0,
            Section {
                name,
                addr: s.address(),
                size: s.size(),
                data,
                exec: f & elf::SHF_EXECINSTR.0 != 0,
                write: f & elf::SHF_WRITE.0 != 0,
                nobits,
                align: s.align(),
                relocs,
            },
        ));
    }
    let mut symbols: BTreeMap<(usize, u64), Vec<(String, bool)>> = BTreeMap::new();
    for sym in file.symbols() {
        if matches!(sym.kind(), SymbolKind::Section | SymbolKind::File) {
            continue;
        }
        let Some(si) = sym.section_index() else { continue };
        let name = sym.name().unwrap_or("").to_string();
        if name.is_empty() || name.starts_with("$x") || name.starts_with("$d") {
            continue;
        }
        symbols.entry((si.0, sym.address())).or_default().push((name, sym.is_global()));
    }
    Ok(Loaded { sections, symbols, relocatable })
}

/// The nearest symbol at or before `addr` in section `si`, as `<name+0xoff>`.
fn symbolize(l: &Loaded, si: usize, addr: u64) -> Option<String> {
    let ((_, a), names) = l.symbols.range((si, 0)..=(si, addr)).next_back()?;
    let name = &names.last()?.0;
    Some(if *a == addr { format!("<{name}>") } else { format!("<{name}+0x{:x}>", addr - a) })
}

/// An llvm-objdump-style `-d` listing.
pub fn disassemble(bytes: &[u8], file_name: &str, opts: DumpOptions) -> Result<String, BadElf> {
    let l = load(bytes)?;
    let mut out = format!("\n{file_name}:\tfile format elf32-littleriscv\n");
    for (si, s) in l.sections.iter().filter(|(_, s)| s.exec) {
        let _ = write!(out, "\nDisassembly of section {}:\n", s.name);
        let relocs: BTreeMap<u64, Vec<&String>> = s.relocs.iter().fold(BTreeMap::new(), |mut m, (o, t)| {
            m.entry(*o).or_default().push(t);
            m
        });
        // The value an `auipc` just left in a register, so `jalr` after it can name its target
        // as llvm-objdump does.
        let mut auipc: Option<(u8, u32)> = None;
        let mut off = 0u64;
        while off < s.data.len() as u64 {
            let addr = s.addr + off;
            if let Some(names) = l.symbols.get(&(*si, addr)) {
                let _ = write!(out, "\n{:08x} <{}>:\n", addr, names.last().map(|n| n.0.as_str()).unwrap_or(""));
            }
            let o = off as usize;
            if o + 4 > s.data.len() {
                let rest: Vec<String> = s.data[o..].iter().map(|b| format!("{b:02x}")).collect();
                let _ = writeln!(out, "{addr:>8x}: {:<13}\t<unknown>", rest.join(" "));
                break;
            }
            let word = u32::from_le_bytes([s.data[o], s.data[o + 1], s.data[o + 2], s.data[o + 3]]);
            match decode(word) {
                Some(inst) => {
                    let mut t = format(&inst, FormatOptions { aliases: opts.aliases, pc: Some(addr as u32) });
                    if inst.op == Opcode::Jalr
                        && let Some((reg, value)) = auipc
                        && reg == inst.rs1
                        && !l.relocatable
                    {
                        t.target = Some(value.wrapping_add(inst.imm as u32));
                    }
                    auipc = (inst.op == Opcode::Auipc && inst.rd != 0)
                        .then(|| (inst.rd, (addr as u32).wrapping_add(inst.imm as u32)));
                    let mut line = format!("{addr:>8x}: {word:08x}     \t{}", t.mnemonic);
                    if !t.operands.is_empty() {
                        let _ = write!(line, "\t{}", t.operands);
                    }
                    if let Some(target) = t.target
                        && let Some(sym) = symbolize(&l, *si, u64::from(target))
                    {
                        let _ = write!(line, " {sym}");
                    }
                    out.push_str(line.trim_end());
                    out.push('\n');
                }
                None => {
                    auipc = None;
                    let _ = writeln!(out, "{addr:>8x}: {word:08x}     \t<unknown>");
                }
            }
            if opts.relocs
                && let Some(rs) = relocs.get(&off)
            {
                for r in rs {
                    let _ = writeln!(out, "\t\t{addr:08x}:  {r}");
                }
            }
            off += 4;
        }
    }
    Ok(out)
}

/// Assembly source that re-assembles (and, for an executable, re-links) to the same bytes:
/// every allocated section with its flags and alignment, every symbol as a label, code as
/// instructions whose branch targets are written as offsets, and anything else as data.
pub fn reassemble(bytes: &[u8], file_name: &str) -> Result<String, BadElf> {
    let l = load(bytes)?;
    if l.sections.iter().any(|(_, s)| !s.relocs.is_empty()) {
        return Err(
            format!("{file_name} has relocations: re-assemble a linked executable, whose bytes are final").into()
        );
    }
    let mut out = format!("# Re-assembled from {file_name} by `machrt objdump --reassemble`.\n");
    let mut seen: HashSet<String> = HashSet::new();
    for (si, s) in &l.sections {
        let flags = format!("a{}{}", if s.write { "w" } else { "" }, if s.exec { "x" } else { "" });
        let _ =
            write!(out, "\n\t.section {}, \"{flags}\", @{}\n", s.name, if s.nobits { "nobits" } else { "progbits" });
        let _ = writeln!(out, "\t.p2align {}", s.align.max(1).trailing_zeros());
        let labels = |out: &mut String, seen: &mut HashSet<String>, off: u64| {
            if let Some(names) = l.symbols.get(&(*si, s.addr + off)) {
                for (n, global) in names {
                    if is_linker_symbol(n) || !seen.insert(n.clone()) {
                        continue;
                    }
                    if *global {
                        let _ = writeln!(out, "\t.globl {n}");
                    }
                    let _ = writeln!(out, "{n}:");
                }
            }
        };
        if s.nobits {
            // Labels inside .bss split the zero fill.
            let mut off = 0;
            let marks: Vec<u64> =
                l.symbols.range((*si, s.addr)..=(*si, s.addr + s.size)).map(|((_, a), _)| a - s.addr).collect();
            for m in marks {
                if m > off {
                    let _ = writeln!(out, "\t.zero {}", m - off);
                    off = m;
                }
                labels(&mut out, &mut seen, m);
            }
            if s.size > off {
                let _ = writeln!(out, "\t.zero {}", s.size - off);
            }
            continue;
        }
        let mut off = 0u64;
        let n = s.data.len() as u64;
        while off < n {
            labels(&mut out, &mut seen, off);
            let o = off as usize;
            // Words only at word-aligned offsets with no label inside them.
            let label_inside = (1..4).any(|k| l.symbols.contains_key(&(*si, s.addr + off + k)));
            if off.is_multiple_of(4) && o + 4 <= s.data.len() && !label_inside {
                let word = u32::from_le_bytes([s.data[o], s.data[o + 1], s.data[o + 2], s.data[o + 3]]);
                match decode(word).filter(|_| s.exec) {
                    Some(inst) => {
                        let _ = writeln!(out, "\t{}", format(&inst, FormatOptions { aliases: true, pc: None }));
                    }
                    None => {
                        let _ = writeln!(out, "\t.word 0x{word:08x}");
                    }
                }
                off += 4;
            } else {
                let _ = writeln!(out, "\t.byte 0x{:02x}", s.data[o]);
                off += 1;
            }
        }
        labels(&mut out, &mut seen, n);
    }
    Ok(out)
}
