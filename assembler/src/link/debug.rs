//! DWARF through the link: each `.debug_*` section of the inputs concatenated into one of the
//! executable (in input order), with its relocations applied: the addresses where code and
//! data were placed, and offsets into the other debug sections where their pieces went. The
//! sections are not loaded; debuggers and `machrt profile` read them.

use super::{LinkInput, located};
use crate::diag::Diagnostic;
use crate::object_file::{Bind, ObjReloc, SymSection};
use crate::reloc::*;
use std::collections::HashMap;

/// One DWARF section of the executable.
#[derive(Clone, Debug)]
pub struct DebugSection {
    pub name: String,
    pub data: Vec<u8>,
}

/// The debug sections of the inputs, linked; `addr` is where each input section was placed
/// (`None` for debug sections), `resolved` the global symbols' addresses.
pub(super) fn link_debug(
    inputs: &[LinkInput],
    addr: &[Vec<Option<u32>>],
    common: &HashMap<String, u32>,
    resolved: &HashMap<String, u32>,
    errors: &mut Vec<Diagnostic>,
) -> Vec<DebugSection> {
    let mut names: Vec<&str> = Vec::new();
    for inp in inputs {
        for s in inp.object.sections.iter().filter(|s| !s.alloc) {
            if !names.contains(&s.name.as_str()) {
                names.push(&s.name);
            }
        }
    }
    // Where each input's debug section starts in its output section: [input][section].
    let mut base: Vec<Vec<Option<u64>>> = inputs.iter().map(|i| vec![None; i.object.sections.len()]).collect();
    let mut outs: Vec<DebugSection> = Vec::new();
    for name in &names {
        let mut data = Vec::new();
        for (ii, inp) in inputs.iter().enumerate() {
            for (si, s) in inp.object.sections.iter().enumerate() {
                if s.alloc || s.name != *name {
                    continue;
                }
                let at = (data.len() as u64).next_multiple_of(s.align.max(1));
                data.resize(at as usize, 0);
                base[ii][si] = Some(at);
                data.extend_from_slice(&s.data);
            }
        }
        outs.push(DebugSection { name: name.to_string(), data });
    }
    for (ii, inp) in inputs.iter().enumerate() {
        for (si, s) in inp.object.sections.iter().enumerate() {
            let Some(at) = base[ii][si] else { continue };
            let k = names.iter().position(|n| *n == s.name).expect("every debug section has its output");
            let mut i = 0;
            while i < s.relocs.len() {
                let r = &s.relocs[i];
                i += 1;
                let here = format!("{}:{}+0x{:x}", inp.name, s.name, r.offset);
                let value = |r: &ObjReloc| -> Result<u64, String> {
                    let Some(sym) = r.symbol else { return Ok(r.addend as u64) };
                    let so = &inp.object.symbols[sym];
                    let v = match so.section {
                        _ if so.bind != Bind::Local && !matches!(so.section, SymSection::Section(_)) => {
                            resolved.get(&so.name).map(|a| u64::from(*a))
                        }
                        SymSection::Section(x) => match (base[ii][x], addr[ii][x]) {
                            (Some(b), _) => Some(b + so.value),
                            (None, Some(a)) => Some(u64::from(a) + so.value),
                            (None, None) => None,
                        },
                        SymSection::Absolute => Some(so.value),
                        SymSection::Common { .. } => common.get(&so.name).map(|a| u64::from(*a)),
                        SymSection::Undefined | SymSection::Discarded => resolved.get(&so.name).map(|a| u64::from(*a)),
                    };
                    v.map(|v| v.wrapping_add(r.addend as u64))
                        .ok_or_else(|| format!("{here}: relocation against `{}`, which has no address", so.name))
                };
                let o = (at + r.offset) as usize;
                // A label difference in a ULEB128 comes as SET then SUB at one place: only the
                // difference must fit the field, so the pair is applied as one.
                let pair = s.relocs.get(i).filter(|n| {
                    r.rtype == R_RISCV_SET_ULEB128 && n.rtype == R_RISCV_SUB_ULEB128 && n.offset == r.offset
                });
                let result = match pair {
                    Some(sub) => {
                        i += 1;
                        value(r).and_then(|a| {
                            let b = value(sub)?;
                            if o >= outs[k].data.len() {
                                return Err("R_RISCV_SET_ULEB128 runs past the end of the section".into());
                            }
                            write_uleb(&mut outs[k].data, o, a.wrapping_sub(b))
                        })
                    }
                    None if r.rtype == R_RISCV_SUB_ULEB128 => {
                        Err("R_RISCV_SUB_ULEB128 without the R_RISCV_SET_ULEB128 before it".into())
                    }
                    None => apply(r, &mut outs[k].data, o, &value),
                };
                if let Err(m) = result {
                    errors.push(located(format!("{m} (in {here})"), None));
                }
            }
        }
    }
    outs
}

/// Applies one relocation of a debug section at byte `o` of `d`.
fn apply(r: &ObjReloc, d: &mut [u8], o: usize, value: &dyn Fn(&ObjReloc) -> Result<u64, String>) -> Result<(), String> {
    let need = match r.rtype {
        R_RISCV_NONE | R_RISCV_RELAX => 0,
        R_RISCV_ADD8 | R_RISCV_SUB8 | R_RISCV_SET8 | R_RISCV_SET6 | R_RISCV_SUB6 => 1,
        R_RISCV_ADD16 | R_RISCV_SUB16 | R_RISCV_SET16 => 2,
        R_RISCV_64 | R_RISCV_ADD64 | R_RISCV_SUB64 => 8,
        R_RISCV_SET_ULEB128 => 1,
        _ => 4,
    };
    if o + need > d.len() {
        return Err(format!("{} runs past the end of the section", reloc_name(r.rtype)));
    }
    let rd = |d: &[u8], n: usize| d[o..o + n].iter().rev().fold(0u64, |a, b| a << 8 | u64::from(*b));
    let wr = |d: &mut [u8], n: usize, v: u64| {
        for (i, b) in d[o..o + n].iter_mut().enumerate() {
            *b = (v >> (8 * i)) as u8;
        }
    };
    match r.rtype {
        R_RISCV_NONE | R_RISCV_RELAX => {}
        // Sizes and addresses: the value in `need` bytes; label differences: added to or
        // taken from what is there, in as many.
        R_RISCV_32 | R_RISCV_SET32 | R_RISCV_64 | R_RISCV_SET8 | R_RISCV_SET16 => wr(d, need, value(r)?),
        R_RISCV_SET6 => d[o] = (d[o] & 0xc0) | (value(r)? as u8 & 0x3f),
        R_RISCV_SUB6 => d[o] = (d[o] & 0xc0) | ((d[o] & 0x3f).wrapping_sub(value(r)? as u8) & 0x3f),
        R_RISCV_ADD8 | R_RISCV_ADD16 | R_RISCV_ADD32 | R_RISCV_ADD64 => {
            let v = rd(d, need).wrapping_add(value(r)?);
            wr(d, need, v);
        }
        R_RISCV_SUB8 | R_RISCV_SUB16 | R_RISCV_SUB32 | R_RISCV_SUB64 => {
            let v = rd(d, need).wrapping_sub(value(r)?);
            wr(d, need, v);
        }
        R_RISCV_SET_ULEB128 => write_uleb(d, o, value(r)?)?,
        t => return Err(format!("unsupported relocation {} in a debug section", reloc_name(t))),
    }
    Ok(())
}

/// The ULEB128 at `o` and its length.
fn read_uleb(d: &[u8], o: usize) -> Result<(u64, usize), String> {
    let (mut v, mut shift) = (0u64, 0);
    for (i, b) in d[o..].iter().enumerate().take(10) {
        v |= u64::from(b & 0x7f) << shift;
        if b & 0x80 == 0 {
            return Ok((v, i + 1));
        }
        shift += 7;
    }
    Err("a ULEB128 relocation's field does not end".into())
}

/// Rewrites the ULEB128 at `o` with `v`, keeping its length (padded with continuation bytes).
fn write_uleb(d: &mut [u8], o: usize, v: u64) -> Result<(), String> {
    let (_, len) = read_uleb(d, o)?;
    if len < 10 && v >> (7 * len) != 0 {
        return Err(format!("value {v} does not fit the {len}-byte ULEB128 field of the relocation"));
    }
    for i in 0..len {
        let more = if i + 1 < len { 0x80 } else { 0 };
        d[o + i] = ((v >> (7 * i)) & 0x7f) as u8 | more;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uleb128_fields_keep_their_length() {
        let mut d = vec![0x80, 0x80, 0x00, 0xff];
        write_uleb(&mut d, 0, 300).unwrap();
        assert_eq!(d, [0xac, 0x82, 0x00, 0xff]);
        assert_eq!(read_uleb(&d, 0).unwrap(), (300, 3));
        let mut one = vec![0x05];
        assert!(write_uleb(&mut one, 0, 200).is_err(), "200 needs two bytes");
        let r = ObjReloc { offset: 0, rtype: R_RISCV_SET_ULEB128, symbol: None, addend: 44 };
        apply(&r, &mut d, 0, &|r| Ok(r.addend as u64)).unwrap();
        assert_eq!(read_uleb(&d, 0).unwrap(), (44, 3));
    }

    #[test]
    fn label_differences_add_and_subtract_in_place() {
        let mut d = vec![0x10, 0x00, 0xc5];
        let rel = |rtype, addend| ObjReloc { offset: 0, rtype, symbol: None, addend };
        apply(&rel(R_RISCV_ADD16, 0x120), &mut d, 0, &|r| Ok(r.addend as u64)).unwrap();
        apply(&rel(R_RISCV_SUB16, 0x20), &mut d, 0, &|r| Ok(r.addend as u64)).unwrap();
        assert_eq!(&d[..2], &[0x10, 0x01]);
        apply(&rel(R_RISCV_SET6, 0x7f), &mut d, 2, &|r| Ok(r.addend as u64)).unwrap();
        assert_eq!(d[2], 0xff);
        assert!(apply(&rel(R_RISCV_ADD16, 1), &mut d, 2, &|r| Ok(r.addend as u64)).is_err(), "past the end");
    }
}
