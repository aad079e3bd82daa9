//! The thread processor as GDB sees it: a target description (the integer registers and PC,
//! the FP registers with fflags, frm and fcsr, the other CSRs (machine mode, counters, the Xrt
//! thread ids), and the Xrt ray state as a feature of its own, one register per `rt.getf` /
//! `rt.geti` selector) and the register block in its order.

use gdbstub::arch::{Arch, RegId, Registers};
use machrt_core::exec::{getf, geti};
use machrt_core::hart::Hart;
use machrt_isa::csr::{CSRS, CsrSpec, FCSR, FFLAGS, FRM};
use machrt_isa::reg::{F_ABI, X_ABI};
use machrt_isa::xrt::{GetfSelector, GetiSelector};
use std::fmt::Write;
use std::num::NonZeroUsize;
use std::sync::LazyLock;

/// RV32IMAF with Xrt.
pub enum Machrt {}

/// GDB's name for a ray-state register: `rt_hit_t` for `RT_HIT_T`.
fn ray_name(constant: &str) -> String {
    constant.to_ascii_lowercase()
}

/// The CSRs besides the FP ones (which the FP feature holds), in the table's order.
fn other_csrs() -> impl Iterator<Item = &'static CsrSpec> {
    CSRS.iter().filter(|c| ![FFLAGS, FRM, FCSR].contains(&c.number))
}

/// GDB's name for a CSR: `rt_tid` for `rt.tid`.
fn csr_name(c: &CsrSpec) -> String {
    c.name.replace('.', "_")
}

static XML: LazyLock<String> = LazyLock::new(|| {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<!DOCTYPE target SYSTEM \"gdb-target.dtd\">\n<target version=\"1.0\">\n\
         <architecture>riscv:rv32</architecture>\n<feature name=\"org.gnu.gdb.riscv.cpu\">\n",
    );
    for (i, n) in X_ABI.iter().enumerate() {
        let ty = match i {
            1 => "code_ptr",
            2 | 8 => "data_ptr",
            _ => "int",
        };
        let _ = writeln!(s, "<reg name=\"{n}\" bitsize=\"32\" type=\"{ty}\"/>");
    }
    s.push_str(
        "<reg name=\"pc\" bitsize=\"32\" type=\"code_ptr\"/>\n</feature>\n<feature name=\"org.gnu.gdb.riscv.fpu\">\n",
    );
    for n in F_ABI {
        let _ = writeln!(s, "<reg name=\"{n}\" bitsize=\"32\" type=\"ieee_single\"/>");
    }
    for n in ["fflags", "frm", "fcsr"] {
        let _ = writeln!(s, "<reg name=\"{n}\" bitsize=\"32\" type=\"int\" group=\"float\"/>");
    }
    s.push_str("</feature>\n<feature name=\"org.gnu.gdb.riscv.csr\">\n");
    for c in other_csrs() {
        let _ = writeln!(s, "<reg name=\"{}\" bitsize=\"32\" type=\"int\" group=\"csr\"/>", csr_name(c));
    }
    s.push_str("</feature>\n<feature name=\"org.machrt.xrt\">\n");
    for sel in GetfSelector::ALL {
        let _ = writeln!(
            s,
            "<reg name=\"{}\" bitsize=\"32\" type=\"ieee_single\" group=\"xrt\"/>",
            ray_name(sel.constant())
        );
    }
    for sel in GetiSelector::ALL {
        let _ = writeln!(s, "<reg name=\"{}\" bitsize=\"32\" type=\"int32\" group=\"xrt\"/>", ray_name(sel.constant()));
    }
    s.push_str("</feature>\n</target>\n");
    s
});

impl Arch for Machrt {
    type Usize = u32;
    type Registers = Regs;
    type BreakpointKind = usize;
    type RegId = Reg;

    fn target_description_xml() -> Option<&'static str> {
        Some(XML.as_str())
    }
}

/// A register by GDB's number (all 32 bits wide).
#[derive(Debug)]
pub struct Reg(pub usize);

impl RegId for Reg {
    fn from_raw_id(id: usize) -> Option<(Self, Option<NonZeroUsize>)> {
        (id < *WORDS).then(|| (Reg(id), NonZeroUsize::new(4)))
    }

    fn to_raw_id(&self) -> Option<usize> {
        Some(self.0)
    }
}

/// Registers in the description's order: x0-x31, pc, f0-f31, fflags, frm, fcsr, the other
/// CSRs, then the ray state (floats, then integers).
static WORDS: LazyLock<usize> =
    LazyLock::new(|| 32 + 1 + 32 + 3 + other_csrs().count() + GetfSelector::ALL.len() + GetiSelector::ALL.len());

#[derive(Clone, Debug, PartialEq)]
pub struct Regs(pub Vec<u32>);

impl Default for Regs {
    fn default() -> Regs {
        Regs(vec![0; *WORDS])
    }
}

impl Regs {
    /// A thread's registers.
    pub fn of(h: &Hart) -> Regs {
        let mut w = Vec::with_capacity(*WORDS);
        w.extend_from_slice(&h.x);
        w.push(h.pc);
        w.extend_from_slice(&h.f);
        let (fflags, frm) = (u32::from(h.fflags), u32::from(h.frm));
        w.extend([fflags, frm, frm << 5 | fflags]);
        w.extend(other_csrs().map(|c| h.read_csr(c.number).unwrap_or(0)));
        w.extend(GetfSelector::ALL.iter().map(|s| getf(&h.ray, *s).to_bits()));
        w.extend(GetiSelector::ALL.iter().map(|s| geti(&h.ray, *s)));
        Regs(w)
    }

    /// Writes the integer, PC and FP registers back into a thread (fcsr over fflags and frm
    /// when it changed); the other CSRs and the ray state are read-only here.
    pub fn store(&self, h: &mut Hart) {
        let w = &self.0;
        h.x.copy_from_slice(&w[..32]);
        h.x[0] = 0;
        h.pc = w[32];
        h.f.copy_from_slice(&w[33..65]);
        let (fflags, frm, fcsr) = (w[65], w[66], w[67]);
        let old_fcsr = u32::from(h.frm) << 5 | u32::from(h.fflags);
        let (fflags, frm) = if fcsr != old_fcsr { (fcsr & 0x1f, (fcsr >> 5) & 7) } else { (fflags & 0x1f, frm & 7) };
        h.fflags = fflags as u8;
        h.frm = frm as u8;
    }
}

impl Registers for Regs {
    type ProgramCounter = u32;

    fn pc(&self) -> u32 {
        self.0[32]
    }

    fn gdb_serialize(&self, mut write_byte: impl FnMut(Option<u8>)) {
        for w in &self.0 {
            for b in w.to_le_bytes() {
                write_byte(Some(b));
            }
        }
    }

    fn gdb_deserialize(&mut self, bytes: &[u8]) -> Result<(), ()> {
        if !bytes.len().is_multiple_of(4) || bytes.len() > *WORDS * 4 {
            return Err(());
        }
        for (k, c) in bytes.chunks(4).enumerate() {
            self.0[k] = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The description names one register per word of the block, in the block's order.
    #[test]
    fn the_description_and_the_register_block_agree() {
        let xml = Machrt::target_description_xml().unwrap();
        let names: Vec<&str> = xml.split("<reg name=\"").skip(1).map(|r| r.split('"').next().unwrap()).collect();
        assert_eq!(names.len(), *WORDS);
        assert_eq!((names[0], names[32], names[33], names[65], names[67]), ("zero", "pc", "ft0", "fflags", "fcsr"));
        assert!(names.contains(&"mstatus") && names.contains(&"rt_tid") && names.contains(&"instret"));
        assert_eq!(names[68 + other_csrs().count()], "rt_origin_x");
        assert!(names.contains(&"rt_hit_prim") && names.contains(&"rt_tag"));
        assert_eq!(xml.matches("<feature").count(), xml.matches("</feature>").count());
    }

    #[test]
    fn registers_go_back_into_the_thread_as_they_came() {
        let ids = machrt_core::hart::ThreadIds {
            tid: machrt_core::hart::ThreadId(0),
            tp: 0,
            tm: 0,
            chip: 0,
            ntp: 1,
            ntm: 1,
            nchips: 1,
        };
        let code = std::sync::Arc::new(machrt_core::code::Code::decode_from(&machrt_core::memory::Memory::new(), 0, 4));
        let mut h = Hart::new(ids, 0x8000_0000, 0xe000_0000, code);
        h.x[5] = 7;
        h.f[3] = 1.5f32.to_bits();
        h.frm = 2;
        h.fflags = 1;
        let mut r = Regs::of(&h);
        assert_eq!((r.0[5], r.0[32], r.0[36], r.0[67]), (7, 0x8000_0000, 1.5f32.to_bits(), 2 << 5 | 1));
        let mut bytes = Vec::new();
        r.gdb_serialize(|b| bytes.push(b.unwrap()));
        let mut back = Regs::default();
        back.gdb_deserialize(&bytes).unwrap();
        assert_eq!(back, r);
        // A write of fcsr sets both of its fields; x0 stays zero.
        r.0[67] = 4 << 5 | 0x10;
        r.0[0] = 9;
        r.store(&mut h);
        assert_eq!((h.frm, h.fflags, h.x[0]), (4, 0x10, 0));
        assert!(back.gdb_deserialize(&[0; 3]).is_err());
    }
}
