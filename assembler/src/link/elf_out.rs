//! The executable's bytes: the loaded sections as PT_LOAD segments in the fixed map, the
//! DWARF sections unloaded after them, and the symbol table.

use super::OutSection;
use super::debug::DebugSection;
use machrt_isa::memmap::*;
use object::elf;
use object::write::elf::{FileHeader, ProgramHeader, SectionHeader, Sym, Writer};

/// Writes the executable: one PT_LOAD per non-empty output section, then the DWARF sections
/// (not loaded).
pub(super) fn write_executable(
    outs: &[OutSection],
    debug: &[DebugSection],
    symbols: &[(String, u32, bool)],
    entry: u32,
    flags: u32,
) -> Vec<u8> {
    let present: Vec<usize> = (0..outs.len()).filter(|&k| outs[k].size > 0).collect();
    let mut buf = Vec::new();
    let mut w = Writer::new(object::Endianness::Little, false, &mut buf);
    w.reserve_file_header();
    w.reserve_program_headers(present.len() as u32);
    let names: Vec<_> = present.iter().map(|&k| w.add_section_name(outs[k].name.as_bytes())).collect();
    let debug_names: Vec<_> = debug.iter().map(|d| w.add_section_name(d.name.as_bytes())).collect();
    let sym_names: Vec<_> = symbols.iter().map(|(n, _, _)| w.add_string(n.as_bytes())).collect();
    w.reserve_null_section_index();
    let indices: Vec<_> = present.iter().map(|_| w.reserve_section_index()).collect();
    for _ in debug {
        w.reserve_section_index();
    }
    w.reserve_symtab_section_index();
    w.reserve_strtab_section_index();
    w.reserve_shstrtab_section_index();
    w.reserve_null_symbol_index();
    let sym_sections: Vec<Option<usize>> =
        symbols.iter().map(|(_, a, _)| section_index_for(outs, &present, *a)).collect();
    for s in &sym_sections {
        w.reserve_symbol_index(s.map(|i| indices[i]));
    }
    let num_local = 1 + symbols.iter().filter(|s| !s.2).count() as u32;
    let offsets: Vec<u64> = present
        .iter()
        .map(|&k| if outs[k].nobits { 0 } else { w.reserve(outs[k].data.len() as u64, u64::from(PAGE_SIZE)) })
        .collect();
    let debug_offsets: Vec<u64> = debug.iter().map(|d| w.reserve(d.data.len() as u64, 1)).collect();
    w.reserve_symtab();
    w.reserve_strtab().expect("string table fits");
    w.reserve_shstrtab().expect("section names fit");
    w.reserve_section_headers();
    w.write_file_header(&FileHeader {
        os_abi: elf::ELFOSABI_SYSV,
        abi_version: 0,
        e_type: elf::ET_EXEC,
        e_machine: elf::Machine(EM_RISCV),
        e_entry: u64::from(entry),
        e_flags: elf::FileFlags(flags),
    })
    .expect("header fits");
    w.write_align_program_headers();
    for (j, &k) in present.iter().enumerate() {
        let s = &outs[k];
        let mut pf = elf::PF_R.0;
        if s.write {
            pf |= elf::PF_W.0;
        }
        if s.exec {
            pf |= elf::PF_X.0;
        }
        w.write_program_header(&ProgramHeader {
            p_type: elf::PT_LOAD,
            p_flags: elf::ProgramFlags(pf),
            p_offset: offsets[j],
            p_vaddr: u64::from(s.addr),
            p_paddr: u64::from(s.addr),
            p_filesz: if s.nobits { 0 } else { u64::from(s.size) },
            p_memsz: u64::from(s.size),
            p_align: u64::from(PAGE_SIZE),
        });
    }
    for (j, &k) in present.iter().enumerate() {
        if !outs[k].nobits {
            w.write_align(u64::from(PAGE_SIZE));
            debug_assert_eq!(w.len(), offsets[j]);
            w.write(&outs[k].data);
        }
    }
    for d in debug {
        w.write(&d.data);
    }
    w.write_null_symbol();
    for (i, (_, a, global)) in symbols.iter().enumerate() {
        let exec = sym_sections[i].is_some_and(|j| outs[present[j]].exec);
        w.write_symbol(&Sym {
            section: sym_sections[i].map(|j| indices[j].0),
            st_name: w.string_offset(Some(sym_names[i])),
            st_info: elf::SymbolInfo::new(
                if *global { elf::STB_GLOBAL } else { elf::STB_LOCAL },
                if exec { elf::STT_FUNC } else { elf::STT_NOTYPE },
            ),
            st_other: elf::SymbolOther(0),
            st_shndx: if sym_sections[i].is_some() { elf::SHN_UNDEF } else { elf::SHN_ABS },
            st_value: u64::from(*a),
            st_size: 0,
        });
    }
    w.write_strtab();
    w.write_shstrtab();
    w.write_null_section_header();
    for (j, &k) in present.iter().enumerate() {
        let s = &outs[k];
        let mut f = elf::SHF_ALLOC.0;
        if s.write {
            f |= elf::SHF_WRITE.0;
        }
        if s.exec {
            f |= elf::SHF_EXECINSTR.0;
        }
        w.write_section_header(&SectionHeader {
            sh_name: w.section_name_offset(Some(names[j])),
            sh_type: if s.nobits { elf::SHT_NOBITS } else { elf::SHT_PROGBITS },
            sh_flags: elf::SectionFlags(f),
            sh_addr: u64::from(s.addr),
            sh_offset: if s.nobits { offsets.iter().copied().max().unwrap_or(0) } else { offsets[j] },
            sh_size: u64::from(s.size),
            sh_link: 0,
            sh_info: 0,
            sh_addralign: u64::from(s.align),
            sh_entsize: 0,
        });
    }
    for (j, d) in debug.iter().enumerate() {
        // The string tables keep their merge-strings flags, as the objects had them.
        let strings = d.name == ".debug_str" || d.name == ".debug_line_str";
        w.write_section_header(&SectionHeader {
            sh_name: w.section_name_offset(Some(debug_names[j])),
            sh_type: elf::SHT_PROGBITS,
            sh_flags: elf::SectionFlags(if strings { elf::SHF_MERGE.0 | elf::SHF_STRINGS.0 } else { 0 }),
            sh_addr: 0,
            sh_offset: debug_offsets[j],
            sh_size: d.data.len() as u64,
            sh_link: 0,
            sh_info: 0,
            sh_addralign: 1,
            sh_entsize: u64::from(strings),
        });
    }
    w.write_symtab_section_header(num_local);
    w.write_strtab_section_header();
    w.write_shstrtab_section_header();
    buf
}

fn section_index_for(outs: &[OutSection], present: &[usize], a: u32) -> Option<usize> {
    present.iter().position(|&k| {
        let s = &outs[k];
        a >= s.addr && a <= s.addr + s.size
    })
}
