//! The linker: places the allocated sections of several relocatable objects (ours or
//! clang's) in the fixed memory map, resolves symbols across them, applies the standard RISC-V
//! relocations and writes an ELF32 executable.

use crate::diag::{Diagnostic, Diagnostics};
use crate::object_file::{Bind, Kind, ObjectFile, SymSection};
use crate::reloc::*;
use machrt_isa::encoding::{ImmKind, place_imm};
use machrt_isa::memmap::*;
use std::collections::HashMap;

mod debug;
mod elf_out;

pub use debug::DebugSection;

/// One input object and the name it is reported by.
pub struct LinkInput {
    pub name: String,
    pub object: ObjectFile,
}

#[derive(Clone, Debug, Default)]
pub struct LinkOptions {
    /// Entry symbol; `_start` when not given.
    pub entry: Option<String>,
}

/// One output section of the executable.
#[derive(Clone, Debug)]
pub struct OutSection {
    pub name: &'static str,
    pub addr: u32,
    pub data: Vec<u8>,
    pub size: u32,
    pub align: u32,
    pub write: bool,
    pub exec: bool,
    pub nobits: bool,
}

/// A linked executable.
#[derive(Clone, Debug)]
pub struct Linked {
    pub elf: Vec<u8>,
    pub entry: u32,
    pub sections: Vec<OutSection>,
    pub symbols: Vec<(String, u32, bool)>,
    /// The inputs' DWARF, linked (not loaded).
    pub debug: Vec<DebugSection>,
    /// Where each input's sections went: `[input][section]`, `None` for sections not placed.
    /// With an input's line table this maps source lines to addresses.
    pub section_addrs: Vec<Vec<Option<u32>>>,
}

impl Linked {
    /// Source line of every instruction address: (address, file, line), from the inputs' line
    /// tables, in the inputs' order.
    pub fn line_map(&self, tables: &[&[crate::asm::LineEntry]]) -> Vec<(u32, std::rc::Rc<str>, u32)> {
        let mut out = Vec::new();
        for (ii, table) in tables.iter().enumerate() {
            for e in *table {
                if let Some(Some(base)) = self.section_addrs.get(ii).and_then(|s| s.get(e.section)) {
                    out.push((base.wrapping_add(e.offset as u32), e.file.clone(), e.line));
                }
            }
        }
        out.sort_by_key(|x| x.0);
        out
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Out {
    Text,
    Rodata,
    Data,
    Bss,
}

const OUT_NAMES: [&str; 4] = [".text", ".rodata", ".data", ".bss"];

/// The output section an input section goes to (`None`: not loaded, such as DWARF).
fn out_of(s: &crate::object_file::ObjSection) -> Option<Out> {
    if !s.alloc {
        return None;
    }
    Some(classify(s.exec, s.write, s.nobits))
}

fn classify(exec: bool, write: bool, nobits: bool) -> Out {
    if exec {
        Out::Text
    } else if nobits {
        Out::Bss
    } else if write {
        Out::Data
    } else {
        Out::Rodata
    }
}

#[derive(Clone, Copy)]
struct GlobalDef {
    input: usize,
    sym: usize,
    strength: u8, // 3 strong, 2 weak, 1 common
}

/// Symbols the linker defines when a program refers to them and does not define them.
const LINKER_SYMBOLS: &[&str] = &[
    "__global_pointer$",
    "_etext",
    "etext",
    "__data_start",
    "_edata",
    "edata",
    "__bss_start",
    "_end",
    "end",
    "__launch_block",
];

pub fn is_linker_symbol(name: &str) -> bool {
    LINKER_SYMBOLS.contains(&name)
}

fn rd32(d: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([d[o], d[o + 1], d[o + 2], d[o + 3]])
}

fn wr32(d: &mut [u8], o: usize, v: u32) {
    d[o..o + 4].copy_from_slice(&v.to_le_bytes());
}

fn upd(d: &mut [u8], o: usize, f: impl FnOnce(u32) -> u32) {
    let w = rd32(d, o);
    wr32(d, o, f(w));
}

/// `(v + 0x800) >> 12`: the upper part that, with the sign-extended low 12 bits, rebuilds v.
fn hi20(v: u32) -> i32 {
    (v.wrapping_add(0x800) & 0xffff_f000) as i32
}

fn lo12(v: u32) -> i32 {
    ((v as i32) << 20) >> 20
}

pub fn link(inputs: &[LinkInput], opts: &LinkOptions) -> Result<Linked, Diagnostics> {
    if inputs.is_empty() {
        return Err(Diagnostic::bare("nothing to link: no input objects").into());
    }
    let mut errors: Vec<Diagnostic> = Vec::new();
    let flags = merge_flags(inputs, &mut errors);
    let mut layout = lay_out(inputs, &mut errors)?;
    let (resolved, entry) = resolve(inputs, &layout, opts, &mut errors);
    if !errors.is_empty() {
        return Err(Diagnostics(errors));
    }
    // The sections' bytes change while symbols are looked up in the rest of the layout.
    let mut outs = std::mem::take(&mut layout.outs);
    relocate(inputs, &layout, &mut outs, &resolved, &mut errors);
    if !errors.is_empty() {
        return Err(Diagnostics(errors));
    }
    let debug = debug::link_debug(inputs, &layout.addr, &layout.common_addr, &resolved, &mut errors);
    if !errors.is_empty() {
        return Err(Diagnostics(errors));
    }
    let symbols = symbol_table(inputs, &layout, &resolved);
    let elf = elf_out::write_executable(&outs, &debug, &symbols, entry, flags);
    Ok(Linked { elf, entry, sections: outs, debug, symbols, section_addrs: layout.addr })
}

/// A diagnostic about an input (or the link as a whole when `file` is `None`).
pub(super) fn located(message: String, file: Option<&str>) -> Diagnostic {
    Diagnostic { message, span: None, help: None, file: file.map(str::to_string) }
}

/// The inputs' ELF flags, merged; objects with compressed code or another float ABI are errors.
fn merge_flags(inputs: &[LinkInput], errors: &mut Vec<Diagnostic>) -> u32 {
    let err = located;
    let abi = inputs[0].object.flags & EF_RISCV_FLOAT_ABI_MASK;
    let mut flags = 0;
    for i in inputs {
        let f = i.object.flags;
        if f & EF_RISCV_RVC != 0 {
            errors.push(
                err("object uses compressed instructions, which machrt does not support".into(), Some(&i.name))
                    .with_help("compile with -march=rv32imaf (without c)"),
            );
        }
        if f & EF_RISCV_FLOAT_ABI_MASK != abi {
            errors.push(
                err(format!("float ABI differs from {}'s", inputs[0].name), Some(&i.name))
                    .with_help("compile every object with -mabi=ilp32f"),
            );
        }
        flags |= f;
    }

    flags
}

/// Where every input section and common symbol goes: the output sections in the fixed memory
/// map, and each input section's address.
struct Layout {
    /// Per input, per section: its address (None: not placed).
    addr: Vec<Vec<Option<u32>>>,
    outs: Vec<OutSection>,
    common_addr: HashMap<String, u32>,
}

impl Layout {
    /// The address of input `ii`'s symbol `si`, if it has one.
    fn symbol_address(&self, inputs: &[LinkInput], ii: usize, si: usize) -> Option<u32> {
        let s = &inputs[ii].object.symbols[si];
        match s.section {
            SymSection::Section(x) => self.addr[ii][x].map(|a| a.wrapping_add(s.value as u32)),
            SymSection::Absolute => Some(s.value as u32),
            SymSection::Common { .. } => self.common_addr.get(&s.name).copied(),
            SymSection::Undefined | SymSection::Discarded => None,
        }
    }

    /// The value of a symbol the linker defines (`_end`, `__global_pointer$`, ...), if `name` is one.
    fn linker_value(&self, name: &str) -> Option<u32> {
        let o = &self.outs;
        let (text_end, data_start) = (o[0].addr + o[0].size, o[2].addr);
        let (data_end, bss_start, bss_end) = (o[2].addr + o[2].size, o[3].addr, o[3].addr + o[3].size);
        Some(match name {
            "__global_pointer$" => data_start.wrapping_add(0x800),
            "_etext" | "etext" => text_end,
            "__data_start" => data_start,
            "_edata" | "edata" => data_end,
            "__bss_start" => bss_start,
            "_end" | "end" => bss_end,
            "__launch_block" => LAUNCH_BLOCK,
            _ => return None,
        })
    }
}

/// Lays the inputs' sections and the common symbols out in the program region.
fn lay_out(inputs: &[LinkInput], errors: &mut Vec<Diagnostic>) -> Result<Layout, Diagnostics> {
    let err = located;
    // (input, section) -> address; sections in input order within each output section.
    let mut addr: Vec<Vec<Option<u32>>> = inputs.iter().map(|i| vec![None; i.object.sections.len()]).collect();
    let mut outs: Vec<OutSection> = OUT_NAMES
        .iter()
        .enumerate()
        .map(|(k, n)| OutSection {
            name: n,
            addr: 0,
            data: Vec::new(),
            size: 0,
            align: 4,
            write: k >= 2,
            exec: k == 0,
            nobits: k == 3,
        })
        .collect();
    let mut cursor: u64 = u64::from(PROGRAM_BASE);
    let mut common_addr: HashMap<String, u32> = HashMap::new();
    // Commons: the largest size and alignment any input gives each name.
    let mut commons: Vec<(String, u64, u64)> = Vec::new();
    for i in inputs {
        for s in &i.object.symbols {
            if let SymSection::Common { align } = s.section {
                match commons.iter_mut().find(|c| c.0 == s.name) {
                    Some(c) => {
                        c.1 = c.1.max(s.size);
                        c.2 = c.2.max(align);
                    }
                    None => commons.push((s.name.clone(), s.size, align.max(1))),
                }
            }
        }
    }
    for (k, kind) in [Out::Text, Out::Rodata, Out::Data, Out::Bss].into_iter().enumerate() {
        // An output section starts aligned to its most aligned input, as ld.lld places it.
        let mut max_align = inputs
            .iter()
            .flat_map(|i| &i.object.sections)
            .filter(|s| out_of(s) == Some(kind))
            .map(|s| s.align.max(1))
            .max()
            .unwrap_or(1);
        if kind == Out::Bss {
            max_align = commons.iter().map(|c| c.2).fold(max_align, u64::max);
        } else {
            max_align = max_align.max(u64::from(PAGE_SIZE));
        }
        if max_align.is_power_of_two() && max_align <= u64::from(PAGE_SIZE) {
            cursor = cursor.next_multiple_of(max_align);
        }
        let start = cursor;
        outs[k].addr = start as u32;
        for (ii, inp) in inputs.iter().enumerate() {
            for (si, s) in inp.object.sections.iter().enumerate() {
                if out_of(s) != Some(kind) {
                    continue;
                }
                let al = s.align.max(1);
                if al > u64::from(PAGE_SIZE) || !al.is_power_of_two() {
                    errors.push(err(
                        format!(
                            "section {} asks for alignment {al}; at most {PAGE_SIZE} (a power of two) is supported",
                            s.name
                        ),
                        Some(&inp.name),
                    ));
                    continue;
                }
                outs[k].align = outs[k].align.max(al as u32);
                cursor = cursor.next_multiple_of(al);
                addr[ii][si] = Some(cursor as u32);
                if kind != Out::Bss {
                    let off = (cursor - start) as usize;
                    outs[k].data.resize(off, 0);
                    outs[k].data.extend_from_slice(&s.data);
                }
                cursor += s.size;
            }
        }
        if kind == Out::Bss {
            for (name, size, al) in &commons {
                cursor = cursor.next_multiple_of(*al);
                outs[k].align = outs[k].align.max(*al as u32);
                common_addr.insert(name.clone(), cursor as u32);
                cursor += size;
            }
        }
        outs[k].size = (cursor - start) as u32;
        if kind != Out::Bss {
            let n = outs[k].size as usize;
            outs[k].data.resize(n, 0);
        }
    }
    if cursor > u64::from(PROGRAM_END) {
        errors.push(Diagnostic::bare(format!(
            "the program needs {} bytes, more than the {} bytes of the program region (0x{PROGRAM_BASE:08x}..0x{PROGRAM_END:08x})",
            cursor - u64::from(PROGRAM_BASE),
            PROGRAM_END - PROGRAM_BASE
        )));
        return Err(Diagnostics(std::mem::take(errors)));
    }
    Ok(Layout { addr, outs, common_addr })
}

/// Resolves every global symbol (strong over weak over common; duplicates and undefined
/// references are errors) and the entry point.
fn resolve(
    inputs: &[LinkInput],
    layout: &Layout,
    opts: &LinkOptions,
    errors: &mut Vec<Diagnostic>,
) -> (HashMap<String, u32>, u32) {
    let err = located;
    let mut globals: HashMap<String, GlobalDef> = HashMap::new();
    let mut refs: HashMap<String, (Vec<String>, bool)> = HashMap::new(); // referencing inputs, all weak
    let mut dup_reported: HashMap<String, bool> = HashMap::new();
    for (ii, inp) in inputs.iter().enumerate() {
        for (si, s) in inp.object.symbols.iter().enumerate() {
            if s.bind == Bind::Local {
                continue;
            }
            let strength = match s.section {
                SymSection::Undefined => {
                    let e = refs.entry(s.name.clone()).or_insert((Vec::new(), true));
                    if !e.0.contains(&inp.name) {
                        e.0.push(inp.name.clone());
                    }
                    e.1 &= s.bind == Bind::Weak;
                    continue;
                }
                SymSection::Discarded => continue,
                SymSection::Common { .. } => 1,
                _ if s.bind == Bind::Weak => 2,
                _ => 3,
            };
            match globals.get(&s.name) {
                Some(prev) if prev.strength == 3 && strength == 3 => {
                    if !dup_reported.contains_key(&s.name) {
                        dup_reported.insert(s.name.clone(), true);
                        errors.push(err(
                            format!(
                                "duplicate symbol `{}`: defined in {} and in {}",
                                s.name, inputs[prev.input].name, inp.name
                            ),
                            None,
                        ));
                    }
                }
                Some(prev) if prev.strength >= strength => {}
                _ => {
                    globals.insert(s.name.clone(), GlobalDef { input: ii, sym: si, strength });
                }
            }
        }
    }
    let mut resolved: HashMap<String, u32> = HashMap::new();
    for (name, g) in &globals {
        if let Some(a) = layout.symbol_address(inputs, g.input, g.sym) {
            resolved.insert(name.clone(), a);
        }
    }
    let mut undefined: Vec<(String, Vec<String>)> = Vec::new();
    for (name, (who, all_weak)) in &refs {
        if resolved.contains_key(name) {
            continue;
        }
        if let Some(v) = layout.linker_value(name) {
            resolved.insert(name.clone(), v);
        } else if *all_weak {
            resolved.insert(name.clone(), 0);
        } else {
            undefined.push((name.clone(), who.clone()));
        }
    }
    undefined.sort();
    for (name, who) in undefined {
        errors.push(err(format!("undefined symbol `{name}`, referenced by {}", who.join(", ")), None));
    }
    let entry_name = opts.entry.clone().unwrap_or_else(|| "_start".into());
    let entry = match resolved.get(&entry_name) {
        Some(a) => *a,
        None => {
            errors.push(
                err(format!("no entry point: `{entry_name}` is not defined by any object"), None)
                    .with_help("define a global `_start` label or pass --entry SYMBOL"),
            );
            0
        }
    };
    (resolved, entry)
}

/// Applies every relocation to the output sections' bytes (`outs`, taken out of `layout`).
fn relocate(
    inputs: &[LinkInput],
    layout: &Layout,
    outs: &mut [OutSection],
    resolved: &HashMap<String, u32>,
    errors: &mut Vec<Diagnostic>,
) {
    let err = located;
    for (ii, inp) in inputs.iter().enumerate() {
        for (si, s) in inp.object.sections.iter().enumerate() {
            let Some(base) = layout.addr[ii][si] else { continue };
            if s.relocs.is_empty() {
                continue;
            }
            let k = classify(s.exec, s.write, s.nobits) as usize;
            let out_off = (base - outs[k].addr) as usize;
            // PCREL_HI20 sites of this section, by address, for the PCREL_LO12 that follow them.
            let mut hi_sites: HashMap<u32, u32> = HashMap::new();
            let value = |r: &crate::object_file::ObjReloc| -> Result<u32, String> {
                let Some(sym) = r.symbol else { return Ok(r.addend as u32) };
                let so = &inp.object.symbols[sym];
                let a = if so.bind == Bind::Local {
                    layout.symbol_address(inputs, ii, sym)
                } else {
                    resolved.get(&so.name).copied()
                };
                let a = match (a, so.kind) {
                    (Some(a), _) => a,
                    (None, Kind::Section) => {
                        return Err(format!("relocation against a discarded section symbol `{}`", so.name));
                    }
                    (None, _) => return Err(format!("relocation against `{}`, which is not defined", so.name)),
                };
                Ok(a.wrapping_add(r.addend as u32))
            };
            let mut order: Vec<usize> = (0..s.relocs.len()).collect();
            // HI20 before LO12 even when an object lists them out of order.
            order.sort_by_key(|&i| (s.relocs[i].rtype != R_RISCV_PCREL_HI20, s.relocs[i].offset));
            for i in order {
                let r = &s.relocs[i];
                let p = base.wrapping_add(r.offset as u32);
                let here = format!("{}:{}+0x{:x}", inp.name, s.name, r.offset);
                if s.nobits {
                    errors.push(err(format!("relocation in a section without contents at {here}"), None));
                    continue;
                }
                let width = match r.rtype {
                    R_RISCV_RELAX | R_RISCV_ALIGN | R_RISCV_NONE => 0,
                    R_RISCV_CALL | R_RISCV_CALL_PLT => 8,
                    _ => 4,
                };
                if r.offset as usize + width > s.data.len() {
                    errors.push(err(format!("relocation at {here} runs past the end of the section"), None));
                    continue;
                }
                let o = out_off + r.offset as usize;
                let result = apply(r, &mut outs[k].data, o, p, &here, &value, &mut hi_sites);
                if let Err(m) = result {
                    errors.push(err(m, None));
                }
            }
        }
    }
}

/// Applies relocation `r` to the bytes at `o` of `d` (the place `p` in memory, `here` in
/// words); `value` is the symbol's address plus the addend, `hi_sites` the section's
/// PCREL_HI20 places and offsets so far.
fn apply(
    r: &crate::object_file::ObjReloc,
    d: &mut [u8],
    o: usize,
    p: u32,
    here: &str,
    value: &dyn Fn(&crate::object_file::ObjReloc) -> Result<u32, String>,
    hi_sites: &mut HashMap<u32, u32>,
) -> Result<(), String> {
    match r.rtype {
        R_RISCV_NONE | R_RISCV_RELAX | R_RISCV_ALIGN => {}
        R_RISCV_32 => wr32(d, o, value(r)?),
        R_RISCV_ADD32 => {
            let v = value(r)?;
            upd(d, o, |w| w.wrapping_add(v));
        }
        R_RISCV_SUB32 => {
            let v = value(r)?;
            upd(d, o, |w| w.wrapping_sub(v));
        }
        R_RISCV_BRANCH | R_RISCV_JAL => {
            let off = value(r)?.wrapping_sub(p) as i32;
            let (lim, kind) = if r.rtype == R_RISCV_BRANCH { (4096, ImmKind::B) } else { (1 << 20, ImmKind::J) };
            if off < -lim || off >= lim || off % 2 != 0 {
                return Err(format!(
                    "{} at {here}: target is {off} bytes away, beyond the +-{lim} bytes this instruction reaches",
                    reloc_name(r.rtype)
                ));
            }
            upd(d, o, |w| place_imm(kind, w, off));
        }
        R_RISCV_CALL | R_RISCV_CALL_PLT => {
            let off = value(r)?.wrapping_sub(p);
            upd(d, o, |w| place_imm(ImmKind::U, w, hi20(off)));
            upd(d, o + 4, |w| place_imm(ImmKind::I, w, lo12(off)));
        }
        R_RISCV_PCREL_HI20 => {
            let off = value(r)?.wrapping_sub(p);
            hi_sites.insert(p, off);
            upd(d, o, |w| place_imm(ImmKind::U, w, hi20(off)));
        }
        R_RISCV_PCREL_LO12_I | R_RISCV_PCREL_LO12_S => {
            let label = value(r)?;
            let off = *hi_sites.get(&label).ok_or_else(|| {
                format!("{} at {here} names an address with no R_RISCV_PCREL_HI20", reloc_name(r.rtype))
            })?;
            let kind = if r.rtype == R_RISCV_PCREL_LO12_I { ImmKind::I } else { ImmKind::S };
            upd(d, o, |w| place_imm(kind, w, lo12(off)));
        }
        R_RISCV_HI20 => {
            let v = value(r)?;
            upd(d, o, |w| place_imm(ImmKind::U, w, hi20(v)));
        }
        R_RISCV_LO12_I | R_RISCV_LO12_S => {
            let v = value(r)?;
            let kind = if r.rtype == R_RISCV_LO12_I { ImmKind::I } else { ImmKind::S };
            upd(d, o, |w| place_imm(kind, w, lo12(v)));
        }
        t => return Err(format!("unsupported relocation {} at {here}", reloc_name(t))),
    }
    Ok(())
}

/// The executable's symbol table: the inputs' named local symbols, then the resolved globals
/// in name order.
fn symbol_table(inputs: &[LinkInput], layout: &Layout, resolved: &HashMap<String, u32>) -> Vec<(String, u32, bool)> {
    let mut symbols: Vec<(String, u32, bool)> = Vec::new();
    for (ii, inp) in inputs.iter().enumerate() {
        for (si, s) in inp.object.symbols.iter().enumerate() {
            if s.bind != Bind::Local || s.name.is_empty() || s.name.starts_with(".L") || s.kind == Kind::Section {
                continue;
            }
            if !matches!(s.section, SymSection::Section(_)) {
                continue;
            }
            if let Some(a) = layout.symbol_address(inputs, ii, si) {
                symbols.push((s.name.clone(), a, false));
            }
        }
    }
    let mut gl: Vec<(&String, &u32)> = resolved.iter().collect();
    gl.sort();
    for (n, a) in gl {
        symbols.push((n.clone(), *a, true));
    }
    symbols
}
