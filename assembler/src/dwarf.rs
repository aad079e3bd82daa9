//! DWARF 4 for assembled objects, as GNU as writes it with `-g`: a line table (`.debug_line`)
//! mapping every instruction to its `.s` file and line, and the compile unit that points at it
//! (`.debug_info`, `.debug_abbrev`, `.debug_ranges`), with the relocations the linker resolves,
//! so that llvm-objdump -l, llvm-symbolizer and debuggers see the source of our programs.

use crate::asm::LineEntry;
use crate::object_file::{Bind, Kind, ObjReloc, ObjSection, ObjSymbol, ObjectFile, SymSection};
use crate::reloc::R_RISCV_32;

const DW_TAG_COMPILE_UNIT: u8 = 0x11;
const DW_AT_NAME: u8 = 0x03;
const DW_AT_STMT_LIST: u8 = 0x10;
const DW_AT_LOW_PC: u8 = 0x11;
const DW_AT_LANGUAGE: u8 = 0x13;
const DW_AT_COMP_DIR: u8 = 0x1b;
const DW_AT_PRODUCER: u8 = 0x25;
const DW_AT_RANGES: u8 = 0x55;
const DW_FORM_ADDR: u8 = 0x01;
const DW_FORM_DATA2: u8 = 0x05;
const DW_FORM_STRING: u8 = 0x08;
const DW_FORM_SEC_OFFSET: u8 = 0x17;
const DW_LANG_MIPS_ASSEMBLER: u16 = 0x8001;
const DW_LNS_COPY: u8 = 1;
const DW_LNS_ADVANCE_PC: u8 = 2;
const DW_LNS_ADVANCE_LINE: u8 = 3;
const DW_LNS_SET_FILE: u8 = 4;
const DW_LNE_END_SEQUENCE: u8 = 1;
const DW_LNE_SET_ADDRESS: u8 = 2;
const OPCODE_BASE: u8 = 13;

fn uleb(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let b = (v & 0x7f) as u8;
        v >>= 7;
        out.push(if v == 0 { b } else { b | 0x80 });
        if v == 0 {
            break;
        }
    }
}

fn sleb(out: &mut Vec<u8>, mut v: i64) {
    loop {
        let b = (v & 0x7f) as u8;
        v >>= 7;
        let done = (v == 0 && b & 0x40 == 0) || (v == -1 && b & 0x40 != 0);
        out.push(if done { b } else { b | 0x80 });
        if done {
            break;
        }
    }
}

fn cstr(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(s.as_bytes());
    out.push(0);
}

/// A section symbol for section `section`, made if the object has none.
fn section_symbol(obj: &mut ObjectFile, section: usize) -> usize {
    if let Some(i) =
        obj.symbols.iter().position(|s| s.kind == Kind::Section && s.section == SymSection::Section(section))
    {
        return i;
    }
    obj.symbols.push(ObjSymbol {
        name: String::new(),
        section: SymSection::Section(section),
        value: 0,
        size: 0,
        bind: Bind::Local,
        kind: Kind::Section,
    });
    obj.symbols.len() - 1
}

fn debug_section(name: &str, data: Vec<u8>) -> ObjSection {
    ObjSection {
        name: name.into(),
        alloc: false,
        write: false,
        exec: false,
        nobits: false,
        align: 1,
        size: data.len() as u64,
        data,
        relocs: Vec::new(),
    }
}

/// Adds the DWARF of `lines` (the object's line table) to `obj`; `name` is the unit's main
/// file, `comp_dir` the folder relative file names are relative to. Nothing is added without
/// lines.
pub fn add_line_info(obj: &mut ObjectFile, lines: &[LineEntry], name: &str, comp_dir: &str) {
    if lines.is_empty() {
        return;
    }
    // Each code section's rows in address order, one sequence per section.
    let mut sections: Vec<usize> = lines.iter().map(|l| l.section).collect();
    sections.sort_unstable();
    sections.dedup();
    let mut files: Vec<&str> = Vec::new();
    for l in lines {
        if !files.contains(&&*l.file) {
            files.push(&l.file);
        }
    }
    let (base_line, base_abbrev, base_ranges) = (obj.sections.len(), obj.sections.len() + 1, obj.sections.len() + 3);
    let code_syms: Vec<usize> = sections.iter().map(|&s| section_symbol(obj, s)).collect();

    // .debug_line: the header, then the program.
    let mut header = vec![1, 1, 1, (-5i8) as u8, 14, OPCODE_BASE];
    header.extend_from_slice(&[0, 1, 1, 1, 1, 0, 0, 0, 1, 0, 0, 1]);
    header.push(0); // no include directories: file names are as written (relative to comp_dir)
    for f in &files {
        cstr(&mut header, f);
        header.extend_from_slice(&[0, 0, 0]); // directory 0, no time, no length
    }
    header.push(0);
    let mut line = Vec::new();
    line.extend_from_slice(&[0; 4]); // unit length, below
    line.extend_from_slice(&4u16.to_le_bytes());
    line.extend_from_slice(&(header.len() as u32).to_le_bytes());
    line.extend_from_slice(&header);
    let mut line_relocs = Vec::new();
    for (k, &sec) in sections.iter().enumerate() {
        let mut rows: Vec<&LineEntry> = lines.iter().filter(|l| l.section == sec).collect();
        rows.sort_by_key(|l| l.offset);
        line.extend_from_slice(&[0, 5, DW_LNE_SET_ADDRESS]);
        line_relocs.push(ObjReloc {
            offset: line.len() as u64,
            rtype: R_RISCV_32,
            symbol: Some(code_syms[k]),
            addend: 0,
        });
        line.extend_from_slice(&[0; 4]);
        let (mut addr, mut file, mut at_line) = (0u64, 1usize, 1i64);
        let mut last: Option<(usize, u32)> = None;
        for r in &rows {
            let f = files.iter().position(|x| *x == &*r.file).expect("every file is listed") + 1;
            if last == Some((f, r.line)) {
                continue;
            }
            if f != file {
                line.push(DW_LNS_SET_FILE);
                uleb(&mut line, f as u64);
                file = f;
            }
            if i64::from(r.line) != at_line {
                line.push(DW_LNS_ADVANCE_LINE);
                sleb(&mut line, i64::from(r.line) - at_line);
                at_line = i64::from(r.line);
            }
            if r.offset != addr {
                line.push(DW_LNS_ADVANCE_PC);
                uleb(&mut line, r.offset - addr);
                addr = r.offset;
            }
            line.push(DW_LNS_COPY);
            last = Some((f, r.line));
        }
        let end = obj.sections[sec].size;
        line.push(DW_LNS_ADVANCE_PC);
        uleb(&mut line, end.saturating_sub(addr));
        line.extend_from_slice(&[0, 1, DW_LNE_END_SEQUENCE]);
    }
    let n = (line.len() - 4) as u32;
    line[..4].copy_from_slice(&n.to_le_bytes());

    // .debug_abbrev: one compile unit without children.
    let mut abbrev = vec![1, DW_TAG_COMPILE_UNIT, 0];
    for (at, form) in [
        (DW_AT_STMT_LIST, DW_FORM_SEC_OFFSET),
        (DW_AT_LOW_PC, DW_FORM_ADDR),
        (DW_AT_RANGES, DW_FORM_SEC_OFFSET),
        (DW_AT_NAME, DW_FORM_STRING),
        (DW_AT_COMP_DIR, DW_FORM_STRING),
        (DW_AT_PRODUCER, DW_FORM_STRING),
        (DW_AT_LANGUAGE, DW_FORM_DATA2),
    ] {
        abbrev.extend_from_slice(&[at, form]);
    }
    abbrev.extend_from_slice(&[0, 0, 0]);

    // .debug_ranges: each code section's extent, then the end of the list.
    let mut ranges = Vec::new();
    let mut ranges_relocs = Vec::new();
    for (k, &sec) in sections.iter().enumerate() {
        for addend in [0, obj.sections[sec].size as i64] {
            ranges_relocs.push(ObjReloc {
                offset: ranges.len() as u64,
                rtype: R_RISCV_32,
                symbol: Some(code_syms[k]),
                addend,
            });
            ranges.extend_from_slice(&[0; 4]);
        }
    }
    ranges.extend_from_slice(&[0; 8]);

    // .debug_info: the unit header and its one entry.
    let mut info = vec![0; 4];
    info.extend_from_slice(&4u16.to_le_bytes());
    let mut info_relocs = vec![ObjReloc { offset: 6, rtype: R_RISCV_32, symbol: None, addend: 0 }];
    info.extend_from_slice(&[0; 4]); // abbreviations offset
    info.push(4); // address size
    uleb(&mut info, 1);
    info_relocs.push(ObjReloc { offset: info.len() as u64, rtype: R_RISCV_32, symbol: None, addend: 0 });
    info.extend_from_slice(&[0; 4]); // stmt_list
    info.extend_from_slice(&[0; 4]); // low_pc: 0, the ranges are absolute
    info_relocs.push(ObjReloc { offset: info.len() as u64, rtype: R_RISCV_32, symbol: None, addend: 0 });
    info.extend_from_slice(&[0; 4]); // ranges
    cstr(&mut info, name);
    cstr(&mut info, comp_dir);
    cstr(&mut info, concat!("machrt asm ", env!("CARGO_PKG_VERSION")));
    info.extend_from_slice(&DW_LANG_MIPS_ASSEMBLER.to_le_bytes());
    let n = (info.len() - 4) as u32;
    info[..4].copy_from_slice(&n.to_le_bytes());

    obj.sections.push(debug_section(".debug_line", line));
    obj.sections.push(debug_section(".debug_abbrev", abbrev));
    obj.sections.push(debug_section(".debug_info", info));
    obj.sections.push(debug_section(".debug_ranges", ranges));
    let (line_sym, abbrev_sym, ranges_sym) =
        (section_symbol(obj, base_line), section_symbol(obj, base_abbrev), section_symbol(obj, base_ranges));
    // The unit's references into the other debug sections, in the order written above.
    for (r, sym) in info_relocs.iter_mut().zip([abbrev_sym, line_sym, ranges_sym]) {
        r.symbol = Some(sym);
    }
    obj.sections[base_line].relocs = line_relocs;
    obj.sections[base_abbrev + 1].relocs = info_relocs;
    obj.sections[base_ranges].relocs = ranges_relocs;
}
