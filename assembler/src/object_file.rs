//! The in-memory relocatable object shared by the assembler (which builds it), the linker
//! (which reads ours and clang's) and the ELF32 reader/writer for `.o` files.

use machrt_isa::memmap::EM_RISCV;
use object::elf;
use object::read::elf::{ElfFile32, FileHeader, SectionHeader, Sym as _};
use object::write::elf::{Rel, SectionHeader as WSectionHeader, Sym, Writer};
use object::{Endianness, Object, ObjectSection, ObjectSymbol, RelocationFlags, RelocationTarget};

/// An ELF file this toolchain cannot read, and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadElf(pub String);

impl From<String> for BadElf {
    fn from(s: String) -> Self {
        BadElf(s)
    }
}

impl From<&str> for BadElf {
    fn from(s: &str) -> Self {
        BadElf(s.to_string())
    }
}

/// Symbol binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bind {
    Local,
    Global,
    Weak,
}

/// Symbol type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    NoType,
    Func,
    Object,
    Section,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SymSection {
    Undefined,
    Absolute,
    Section(usize),
    /// A common symbol: the linker allocates it in `.bss` with this alignment.
    Common {
        align: u64,
    },
    /// Defined in a section the linker drops (debug info and the like).
    Discarded,
}

#[derive(Clone, Debug)]
pub struct ObjSymbol {
    pub name: String,
    pub section: SymSection,
    pub value: u64,
    pub size: u64,
    pub bind: Bind,
    pub kind: Kind,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjReloc {
    pub offset: u64,
    pub rtype: u32,
    /// Index into `symbols`; `None` for a relocation against absolute zero.
    pub symbol: Option<usize>,
    pub addend: i64,
}

#[derive(Clone, Debug)]
pub struct ObjSection {
    pub name: String,
    pub alloc: bool,
    pub write: bool,
    pub exec: bool,
    pub nobits: bool,
    pub align: u64,
    pub data: Vec<u8>,
    /// Size in memory (`data.len()` unless `nobits`).
    pub size: u64,
    pub relocs: Vec<ObjReloc>,
}

#[derive(Clone, Debug, Default)]
pub struct ObjectFile {
    pub sections: Vec<ObjSection>,
    pub symbols: Vec<ObjSymbol>,
    pub flags: u32,
}

fn bind_of(b: Bind) -> elf::SymbolBind {
    match b {
        Bind::Local => elf::STB_LOCAL,
        Bind::Global => elf::STB_GLOBAL,
        Bind::Weak => elf::STB_WEAK,
    }
}

fn kind_of(k: Kind) -> elf::SymbolType {
    match k {
        Kind::NoType => elf::STT_NOTYPE,
        Kind::Func => elf::STT_FUNC,
        Kind::Object => elf::STT_OBJECT,
        Kind::Section => elf::STT_SECTION,
    }
}

/// Whether a section holds DWARF (`.debug_*`), which the linker keeps without loading it.
pub fn is_debug_section(name: &str) -> bool {
    name.starts_with(".debug_")
}

/// Section header flags of a section.
pub fn section_flags(s: &ObjSection) -> u64 {
    let mut f = 0;
    if s.alloc {
        f |= elf::SHF_ALLOC.0;
    }
    if s.write {
        f |= elf::SHF_WRITE.0;
    }
    if s.exec {
        f |= elf::SHF_EXECINSTR.0;
    }
    f
}

impl ObjectFile {
    /// Writes the object as an ELF32 relocatable file.
    pub fn to_elf(&self) -> Vec<u8> {
        let rela_strings: Vec<Vec<u8>> =
            self.sections.iter().map(|s| format!(".rela{}", s.name).into_bytes()).collect();
        let mut buf = Vec::new();
        let mut w = Writer::new(Endianness::Little, false, &mut buf);
        w.reserve_file_header();
        // Locals first, as ELF requires.
        let mut order: Vec<usize> = (0..self.symbols.len()).collect();
        order.sort_by_key(|&i| self.symbols[i].bind != Bind::Local);
        let mut new_index = vec![0u32; self.symbols.len()];

        let names: Vec<_> = self.sections.iter().map(|s| w.add_section_name(s.name.as_bytes())).collect();
        let rela_names: Vec<_> = self
            .sections
            .iter()
            .zip(&rela_strings)
            .map(|(s, name)| (!s.relocs.is_empty()).then(|| w.add_section_name(name)))
            .collect();
        w.reserve_null_section_index();
        let indices: Vec<_> = self.sections.iter().map(|_| w.reserve_section_index()).collect();
        // The relocation sections' indices follow the sections they apply to.
        for n in &rela_names {
            if n.is_some() {
                w.reserve_section_index();
            }
        }
        let symtab_index = w.reserve_symtab_section_index();
        w.reserve_strtab_section_index();
        w.reserve_shstrtab_section_index();

        let sym_names: Vec<_> = order.iter().map(|&i| w.add_string(self.symbols[i].name.as_bytes())).collect();
        w.reserve_null_symbol_index();
        for &i in &order {
            let sec = match self.symbols[i].section {
                SymSection::Section(s) => Some(indices[s]),
                _ => None,
            };
            new_index[i] = w.reserve_symbol_index(sec).0;
        }
        let num_local = 1 + order.iter().filter(|&&i| self.symbols[i].bind == Bind::Local).count() as u32;

        let offsets: Vec<u64> = self
            .sections
            .iter()
            .map(|s| if s.nobits { 0 } else { w.reserve(s.data.len() as u64, s.align.max(1)) })
            .collect();
        let rela_offsets: Vec<u64> = self
            .sections
            .iter()
            .map(|s| if s.relocs.is_empty() { 0 } else { w.reserve_relocations(s.relocs.len(), true) })
            .collect();
        w.reserve_symtab();
        w.reserve_strtab().expect("string table fits");
        w.reserve_shstrtab().expect("section names fit");
        w.reserve_section_headers();

        w.write_file_header(&object::write::elf::FileHeader {
            os_abi: elf::ELFOSABI_SYSV,
            abi_version: 0,
            e_type: elf::ET_REL,
            e_machine: elf::Machine(EM_RISCV),
            e_entry: 0,
            e_flags: elf::FileFlags(self.flags),
        })
        .expect("header fits");
        for (s, off) in self.sections.iter().zip(&offsets) {
            if !s.nobits {
                w.write_align(s.align.max(1));
                debug_assert_eq!(w.len(), *off);
                w.write(&s.data);
            }
        }
        for s in &self.sections {
            if s.relocs.is_empty() {
                continue;
            }
            w.write_align_relocation();
            for r in &s.relocs {
                w.write_relocation(
                    true,
                    &Rel {
                        r_offset: r.offset,
                        r_sym: r.symbol.map_or(0, |i| new_index[i]),
                        r_type: elf::RelocationType(r.rtype),
                        r_addend: r.addend,
                    },
                );
            }
        }
        w.write_null_symbol();
        for (k, &i) in order.iter().enumerate() {
            let s = &self.symbols[i];
            let (section, shndx) = match s.section {
                SymSection::Section(x) => (Some(indices[x].0), elf::SHN_UNDEF),
                SymSection::Absolute => (None, elf::SHN_ABS),
                SymSection::Common { .. } => (None, elf::SHN_COMMON),
                SymSection::Undefined | SymSection::Discarded => (None, elf::SHN_UNDEF),
            };
            let value = match s.section {
                SymSection::Common { align } => align,
                _ => s.value,
            };
            w.write_symbol(&Sym {
                section,
                st_name: w.string_offset(Some(sym_names[k])),
                st_info: elf::SymbolInfo::new(bind_of(s.bind), kind_of(s.kind)),
                st_other: elf::SymbolOther(0),
                st_shndx: shndx,
                st_value: value,
                st_size: s.size,
            });
        }
        w.write_strtab();
        w.write_shstrtab();
        w.write_null_section_header();
        for (i, s) in self.sections.iter().enumerate() {
            w.write_section_header(&WSectionHeader {
                sh_name: w.section_name_offset(Some(names[i])),
                sh_type: if s.nobits { elf::SHT_NOBITS } else { elf::SHT_PROGBITS },
                sh_flags: elf::SectionFlags(section_flags(s)),
                sh_addr: 0,
                sh_offset: if s.nobits { offsets.iter().copied().max().unwrap_or(0) } else { offsets[i] },
                sh_size: s.size,
                sh_link: 0,
                sh_info: 0,
                sh_addralign: s.align.max(1),
                sh_entsize: 0,
            });
        }
        for (i, s) in self.sections.iter().enumerate() {
            if let Some(n) = rela_names[i] {
                w.write_relocation_section_header(n, indices[i], symtab_index, rela_offsets[i], s.relocs.len(), true);
            }
        }
        w.write_symtab_section_header(num_local);
        w.write_strtab_section_header();
        w.write_shstrtab_section_header();
        buf
    }

    /// Reads an ELF32 little-endian RISC-V relocatable object (ours or a compiler's).
    pub fn from_elf(bytes: &[u8]) -> Result<ObjectFile, BadElf> {
        let file = ElfFile32::<Endianness>::parse(bytes).map_err(|e| format!("not a valid ELF32 file: {e}"))?;
        let endian = file.endian();
        let header = file.elf_header();
        if header.e_machine(endian) != elf::Machine(EM_RISCV) {
            return Err(format!("not a RISC-V object (e_machine {})", header.e_machine(endian).0).into());
        }
        if !matches!(endian, Endianness::Little) {
            return Err("big-endian objects are not supported".into());
        }
        if header.e_type(endian) != elf::ET_REL {
            return Err("not a relocatable object (ET_REL); link objects, not executables".into());
        }
        let flags = header.e_flags(endian).0;
        let mut map = vec![None; file.elf_section_table().len()];
        let mut sections = Vec::new();
        for s in file.sections() {
            let sh = s.elf_section_header();
            let f = sh.sh_flags(endian).0;
            let ty = sh.sh_type(endian);
            let name = s.name().map_err(|e| format!("bad section name: {e}"))?.to_string();
            // DWARF is kept (the linker carries it into the executable for debuggers and
            // source-level profiles); other sections that are not loaded are dropped.
            let debug = f & elf::SHF_ALLOC.0 == 0 && ty == elf::SHT_PROGBITS && is_debug_section(&name);
            if !debug
                && (f & elf::SHF_ALLOC.0 == 0
                    || !(ty == elf::SHT_PROGBITS
                        || ty == elf::SHT_NOBITS
                        || ty == elf::SHT_INIT_ARRAY
                        || ty == elf::SHT_FINI_ARRAY))
            {
                continue;
            }
            let nobits = ty == elf::SHT_NOBITS;
            let data = if nobits { Vec::new() } else { s.data().map_err(|e| format!("section {name}: {e}"))?.to_vec() };
            map[s.index().0] = Some(sections.len());
            sections.push(ObjSection {
                name,
                alloc: !debug,
                write: f & elf::SHF_WRITE.0 != 0,
                exec: f & elf::SHF_EXECINSTR.0 != 0,
                nobits,
                align: sh.sh_addralign(endian).into(),
                size: sh.sh_size(endian).into(),
                data,
                relocs: Vec::new(),
            });
        }
        let mut symbols = Vec::new();
        let mut sym_map = std::collections::HashMap::new();
        let table = file.elf_symbol_table();
        for sym in file.symbols() {
            let raw = table.symbol(sym.index()).map_err(|e| format!("bad symbol: {e}"))?;
            let name = sym.name().map_err(|e| format!("bad symbol name: {e}"))?.to_string();
            let shndx = raw.st_shndx(endian);
            let section = if shndx == elf::SHN_UNDEF {
                SymSection::Undefined
            } else if shndx == elf::SHN_ABS {
                SymSection::Absolute
            } else if shndx == elf::SHN_COMMON {
                SymSection::Common { align: u64::from(raw.st_value(endian)) }
            } else {
                match sym.section_index().and_then(|i| map.get(i.0).copied().flatten()) {
                    Some(i) => SymSection::Section(i),
                    None => SymSection::Discarded,
                }
            };
            let bind = match raw.st_bind() {
                elf::STB_GLOBAL => Bind::Global,
                elf::STB_WEAK => Bind::Weak,
                _ => Bind::Local,
            };
            let kind = match raw.st_type() {
                elf::STT_FUNC => Kind::Func,
                elf::STT_OBJECT => Kind::Object,
                elf::STT_SECTION => Kind::Section,
                _ => Kind::NoType,
            };
            sym_map.insert(sym.index().0, symbols.len());
            symbols.push(ObjSymbol {
                name,
                section,
                value: u64::from(raw.st_value(endian)),
                size: u64::from(raw.st_size(endian)),
                bind,
                kind,
            });
        }
        for s in file.sections() {
            let Some(idx) = map[s.index().0] else { continue };
            for (offset, r) in s.relocations() {
                let RelocationFlags::Elf { r_type } = r.flags() else {
                    return Err("unexpected relocation encoding".into());
                };
                let symbol = match r.target() {
                    RelocationTarget::Symbol(i) => {
                        Some(*sym_map.get(&i.0).ok_or_else(|| format!("relocation names a missing symbol {}", i.0))?)
                    }
                    RelocationTarget::Absolute => None,
                    _ => return Err("unsupported relocation target".into()),
                };
                if offset >= sections[idx].size {
                    return Err(
                        format!("relocation at 0x{offset:x} lies outside section {}", sections[idx].name).into()
                    );
                }
                sections[idx].relocs.push(ObjReloc { offset, rtype: r_type.0, symbol, addend: r.addend() });
            }
        }
        Ok(ObjectFile { sections, symbols, flags })
    }
}
