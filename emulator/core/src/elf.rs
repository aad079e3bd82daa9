//! Loading executables: validates an ELF32 RISC-V executable against the memory map and
//! returns its loadable segments, entry point and the symbols the run needs (`tohost`). Every
//! defect is an error that says what and where; nothing here panics on any input.

use machrt_isa::memmap::{
    EF_RISCV_FLOAT_ABI_DOUBLE, EF_RISCV_FLOAT_ABI_MASK, EF_RISCV_FLOAT_ABI_SINGLE, EF_RISCV_RVC, EF_RISCV_RVE,
    EM_RISCV, PROGRAM_BASE, PROGRAM_END,
};

/// A loadable segment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Segment {
    pub vaddr: u32,
    pub memsz: u32,
    pub data: Vec<u8>,
    pub exec: bool,
}

/// A validated executable.
#[derive(Clone, Debug)]
pub struct Program {
    pub entry: u32,
    pub flags: u32,
    pub segments: Vec<Segment>,
    /// The riscv-tests `tohost` word, if the program defines it.
    pub tohost: Option<u32>,
    /// Every defined symbol (name, value), for traces and reports.
    pub symbols: Vec<(String, u32)>,
    /// Source line of each instruction address, in address order: from the assembler's line
    /// tables for sources assembled here, from DWARF for objects that carry it (C compiled
    /// with -g); empty where neither says.
    pub lines: Vec<SourceLine>,
}

/// Where an instruction came from: its source file and line, and the function it belongs to
/// (for C, the innermost inlined one; for assembly, the label it follows).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceLine {
    pub addr: u32,
    pub file: String,
    pub line: u32,
    pub function: Option<String>,
}

impl Program {
    /// The source line of the instruction at `addr`, if known.
    pub fn source_of(lines: &[SourceLine], addr: u32) -> Option<&SourceLine> {
        lines.binary_search_by_key(&addr, |l| l.addr).ok().map(|i| &lines[i])
    }
}

/// Why a file is not a runnable executable.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ElfError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, ElfError> {
    Err(ElfError(msg.into()))
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u16(&self, at: usize, what: &str) -> Result<u16, ElfError> {
        match self.0.get(at..at + 2) {
            Some(b) => Ok(u16::from_le_bytes([b[0], b[1]])),
            None => err(format!("truncated file: {what} at byte {at:#x} lies past the end ({} bytes)", self.0.len())),
        }
    }
    fn u32(&self, at: usize, what: &str) -> Result<u32, ElfError> {
        match self.0.get(at..at + 4) {
            Some(b) => Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            None => err(format!("truncated file: {what} at byte {at:#x} lies past the end ({} bytes)", self.0.len())),
        }
    }
    fn bytes(&self, at: u32, len: u32, what: &str) -> Result<&[u8], ElfError> {
        let end = u64::from(at) + u64::from(len);
        if end > self.0.len() as u64 {
            return err(format!(
                "truncated file: {what} occupies bytes {at:#x}..{end:#x} but the file has {} bytes",
                self.0.len()
            ));
        }
        Ok(&self.0[at as usize..end as usize])
    }
}

const PT_LOAD: u32 = 1;
const PF_X: u32 = 1;
const SHT_SYMTAB: u32 = 2;
const ET_EXEC: u16 = 2;
const ET_REL: u16 = 1;

/// Whether `data` starts like an ELF file (so a command line can tell ELF from assembly).
pub fn looks_like_elf(data: &[u8]) -> bool {
    data.starts_with(b"\x7fELF")
}

/// Whether `data` is a little-endian ELF32 relocatable object (`ET_REL`), which must be
/// linked before it runs.
pub fn is_relocatable(data: &[u8]) -> bool {
    looks_like_elf(data)
        && data.len() >= 52
        && data[4] == 1
        && data[5] == 1
        && u16::from_le_bytes([data[16], data[17]]) == ET_REL
}

/// Parses and validates an executable.
pub fn parse(data: &[u8]) -> Result<Program, ElfError> {
    if !looks_like_elf(data) {
        return err("not an ELF file (no \\x7fELF magic)");
    }
    if data.len() < 52 {
        return err(format!("truncated file: an ELF32 header needs 52 bytes, the file has {}", data.len()));
    }
    match data[4] {
        1 => {}
        2 => return err("ELF64 file: machrt runs 32-bit RISC-V executables (ELFCLASS32)"),
        c => return err(format!("bad ELF class {c} (expected 1, ELFCLASS32)")),
    }
    if data[5] != 1 {
        return err("big-endian ELF file: RISC-V executables are little-endian");
    }
    let r = Reader(data);
    let e_type = r.u16(16, "e_type")?;
    let machine = r.u16(18, "e_machine")?;
    if machine != EM_RISCV {
        return err(format!("wrong machine: e_machine is {machine}, expected {EM_RISCV} (RISC-V)"));
    }
    match e_type {
        ET_EXEC => {}
        ET_REL => return err("relocatable object, not an executable: link it first (machrt link)"),
        t => return err(format!("unsupported ELF type {t} (expected 2, ET_EXEC)")),
    }
    let entry = r.u32(24, "e_entry")?;
    let phoff = r.u32(28, "e_phoff")?;
    let shoff = r.u32(32, "e_shoff")?;
    let flags = r.u32(36, "e_flags")?;
    if flags & EF_RISCV_RVC != 0 {
        return err("the executable uses the compressed (C) extension, which machrt does not implement");
    }
    match flags & EF_RISCV_FLOAT_ABI_MASK {
        0 | EF_RISCV_FLOAT_ABI_SINGLE => {}
        abi => {
            let name = if abi == EF_RISCV_FLOAT_ABI_DOUBLE { "double-float (ilp32d)" } else { "quad-float (ilp32q)" };
            return err(format!(
                "built for the {name} ABI; machrt implements RV32IMAF: compile with -mabi=ilp32f or -mabi=ilp32"
            ));
        }
    }
    if flags & EF_RISCV_RVE != 0 {
        return err(
            "built for RV32E (16 registers); machrt implements RV32I: compile with -mabi=ilp32f or -mabi=ilp32",
        );
    }
    let phentsize = r.u16(42, "e_phentsize")?;
    let phnum = r.u16(44, "e_phnum")?;
    let shentsize = r.u16(46, "e_shentsize")?;
    let shnum = r.u16(48, "e_shnum")?;
    if phnum == 0 {
        return err("no program headers: nothing to load");
    }
    if phentsize != 32 {
        return err(format!("bad e_phentsize {phentsize} (ELF32 program headers are 32 bytes)"));
    }
    let mut segments: Vec<Segment> = Vec::new();
    for i in 0..u32::from(phnum) {
        let at = u64::from(phoff) + u64::from(i) * 32;
        if at + 32 > data.len() as u64 {
            return err(format!("truncated file: program header {i} at byte {at:#x} lies past the end"));
        }
        let at = at as usize;
        let what = format!("program header {i}");
        if r.u32(at, &what)? != PT_LOAD {
            continue;
        }
        let offset = r.u32(at + 4, &what)?;
        let vaddr = r.u32(at + 8, &what)?;
        let filesz = r.u32(at + 16, &what)?;
        let memsz = r.u32(at + 20, &what)?;
        let pflags = r.u32(at + 24, &what)?;
        if filesz > memsz {
            return err(format!("segment {i}: file size {filesz:#x} exceeds memory size {memsz:#x}"));
        }
        if memsz == 0 {
            continue;
        }
        let end = u64::from(vaddr) + u64::from(memsz);
        if vaddr < PROGRAM_BASE || end > u64::from(PROGRAM_END) {
            return err(format!(
                "segment {i} at {vaddr:#010x}..{end:#010x} lies outside the program region of the memory map \
                 ({PROGRAM_BASE:#010x}..{PROGRAM_END:#010x}; the launch block, scene, stacks and stream \
                 hardware above it are the host's)"
            ));
        }
        let bytes = r.bytes(offset, filesz, &format!("segment {i}"))?.to_vec();
        for (j, s) in segments.iter().enumerate() {
            let s_end = u64::from(s.vaddr) + u64::from(s.memsz);
            if u64::from(vaddr) < s_end && u64::from(s.vaddr) < end {
                return err(format!(
                    "segments overlap: segment {i} ({vaddr:#010x}..{end:#010x}) and loaded segment {j} \
                     ({:#010x}..{s_end:#010x})",
                    s.vaddr
                ));
            }
        }
        segments.push(Segment { vaddr, memsz, data: bytes, exec: pflags & PF_X != 0 });
    }
    if segments.is_empty() {
        return err("no loadable (PT_LOAD) segment");
    }
    if entry & 3 != 0 {
        return err(format!("entry point {entry:#010x} is not 4-byte aligned"));
    }
    let in_code = segments
        .iter()
        .any(|s| s.exec && entry >= s.vaddr && u64::from(entry) + 4 <= u64::from(s.vaddr) + u64::from(s.memsz));
    if !in_code {
        return err(format!("entry point {entry:#010x} lies outside every executable segment"));
    }
    let symbols = if shnum > 0 && shoff != 0 { read_symbols(&r, shoff, shentsize, shnum)? } else { Vec::new() };
    let tohost = symbols.iter().find(|(n, _)| n == "tohost").map(|&(_, v)| v);
    Ok(Program { entry, flags, segments, tohost, symbols, lines: Vec::new() })
}

fn read_symbols(r: &Reader, shoff: u32, shentsize: u16, shnum: u16) -> Result<Vec<(String, u32)>, ElfError> {
    if shentsize != 40 {
        return err(format!("bad e_shentsize {shentsize} (ELF32 section headers are 40 bytes)"));
    }
    let sh = |i: u32, field: usize| -> Result<u32, ElfError> {
        let at = u64::from(shoff) + u64::from(i) * 40 + field as u64;
        if at + 4 > r.0.len() as u64 {
            return err(format!("truncated file: section header {i} lies past the end"));
        }
        r.u32(at as usize, "section header")
    };
    let mut out = Vec::new();
    for i in 0..u32::from(shnum) {
        if sh(i, 4)? != SHT_SYMTAB {
            continue;
        }
        let (off, size, link) = (sh(i, 16)?, sh(i, 20)?, sh(i, 24)?);
        if link >= u32::from(shnum) {
            return err(format!("symbol table (section {i}) links to missing string table {link}"));
        }
        let syms = r.bytes(off, size, "the symbol table")?;
        let strtab = r.bytes(sh(link, 16)?, sh(link, 20)?, "the string table")?;
        for s in syms.chunks_exact(16) {
            let name_off = u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as usize;
            let value = u32::from_le_bytes([s[4], s[5], s[6], s[7]]);
            let shndx = u16::from_le_bytes([s[14], s[15]]);
            if name_off == 0 || shndx == 0 {
                continue;
            }
            let Some(tail) = strtab.get(name_off..) else {
                return err(format!("symbol name offset {name_off:#x} lies past the string table"));
            };
            let name = tail.split(|&b| b == 0).next().unwrap_or_default();
            out.push((String::from_utf8_lossy(name).into_owned(), value));
        }
    }
    Ok(out)
}

/// The image of a minimal valid executable: one PT_LOAD segment at `PROGRAM_BASE` holding
/// `code`, entry at its first word (for tests).
pub fn minimal_executable(code: &[u32]) -> Vec<u8> {
    let mut f = vec![0u8; 52 + 32];
    f[..4].copy_from_slice(b"\x7fELF");
    f[4] = 1;
    f[5] = 1;
    f[6] = 1;
    f[16..18].copy_from_slice(&ET_EXEC.to_le_bytes());
    f[18..20].copy_from_slice(&EM_RISCV.to_le_bytes());
    f[20..24].copy_from_slice(&1u32.to_le_bytes());
    f[24..28].copy_from_slice(&PROGRAM_BASE.to_le_bytes());
    f[28..32].copy_from_slice(&52u32.to_le_bytes());
    f[40..42].copy_from_slice(&52u16.to_le_bytes());
    f[42..44].copy_from_slice(&32u16.to_le_bytes());
    f[44..46].copy_from_slice(&1u16.to_le_bytes());
    let len = (code.len() * 4) as u32;
    let ph = 52;
    f[ph..ph + 4].copy_from_slice(&PT_LOAD.to_le_bytes());
    f[ph + 4..ph + 8].copy_from_slice(&84u32.to_le_bytes());
    f[ph + 8..ph + 12].copy_from_slice(&PROGRAM_BASE.to_le_bytes());
    f[ph + 16..ph + 20].copy_from_slice(&len.to_le_bytes());
    f[ph + 20..ph + 24].copy_from_slice(&len.to_le_bytes());
    f[ph + 24..ph + 28].copy_from_slice(&5u32.to_le_bytes());
    for w in code {
        f.extend_from_slice(&w.to_le_bytes());
    }
    f
}

#[cfg(test)]
mod tests {
    use super::minimal_executable as tiny;
    use super::*;

    #[test]
    fn accepts_a_minimal_executable() {
        let p = parse(&tiny(&[0x0000_0013])).unwrap();
        assert_eq!(p.entry, PROGRAM_BASE);
        assert_eq!(p.segments.len(), 1);
        assert!(p.segments[0].exec);
    }

    #[test]
    fn rejects_bad_files_with_reasons() {
        let good = tiny(&[0x13, 0x13]);
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (b"hello".to_vec(), "not an ELF"),
            (good[..30].to_vec(), "truncated"),
            (good[..90].to_vec(), "truncated"),
            (
                {
                    let mut f = good.clone();
                    f[4] = 2;
                    f
                },
                "ELF64",
            ),
            (
                {
                    let mut f = good.clone();
                    f[5] = 2;
                    f
                },
                "big-endian",
            ),
            (
                {
                    let mut f = good.clone();
                    f[18] = 62;
                    f
                },
                "wrong machine",
            ),
            (
                {
                    let mut f = good.clone();
                    f[16] = 1;
                    f
                },
                "relocatable",
            ),
            (
                {
                    let mut f = good.clone();
                    f[24..28].copy_from_slice(&0x8000_1000u32.to_le_bytes());
                    f
                },
                "entry point",
            ),
            (
                {
                    let mut f = good.clone();
                    f[24] = 2;
                    f
                },
                "aligned",
            ),
            (
                {
                    let mut f = good.clone();
                    f[52 + 8..52 + 12].copy_from_slice(&0x1000u32.to_le_bytes());
                    f
                },
                "outside",
            ),
            (
                {
                    let mut f = good.clone();
                    f[52 + 16] = 0xff;
                    f
                },
                "exceeds memory size",
            ),
            (
                {
                    let mut f = good.clone();
                    f[36] = 1;
                    f
                },
                "compressed",
            ),
            (
                {
                    let mut f = good.clone();
                    f[44] = 0;
                    f
                },
                "no program headers",
            ),
        ];
        for (bytes, want) in cases {
            let e = parse(&bytes).unwrap_err();
            assert!(e.0.contains(want), "{want}: got {e}");
        }
        // Two segments at the same address overlap.
        let mut f = good.clone();
        f[44] = 2;
        let ph: Vec<u8> = f[52..84].to_vec();
        f.splice(84..84, ph);
        // Both headers now point at offset 84, which shifted; fix the offsets to the code.
        for h in [52usize, 84] {
            f[h + 4..h + 8].copy_from_slice(&116u32.to_le_bytes());
        }
        assert!(parse(&f).unwrap_err().0.contains("overlap"));
    }
}

#[cfg(test)]
mod never_panic {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(256)))]

        #[test]
        fn arbitrary_bytes_are_an_error_or_a_program(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = parse(&bytes);
        }

        #[test]
        fn damaged_executables_never_panic(at in 0usize..120, v in any::<u8>(), cut in 0usize..130) {
            let mut f = minimal_executable(&[0x13, 0x13, 0x13]);
            if at < f.len() {
                f[at] = v;
            }
            f.truncate(cut.max(1));
            let _ = parse(&f);
        }
    }
}
