//! The timing parameters in the form the engine uses: per opcode, which registers it reads and
//! writes (from the instruction table's operands), its latency, shared unit and memory access.

use crate::config::{CacheConfig, ChipModels, Energy, Link, StreamHw};
use machrt_isa::encoding::Inst;
use machrt_isa::table::{InstrSpec, Mem, Operand, RayUse};
use machrt_isa::{INSTRUCTIONS, TimingClass};

/// The ray state, as one more register: written by rt.orig/dir/tlim, rt.box, rt.tri, rt.fetch,
/// rt.ldhit; read by every ray and stream instruction.
pub const RAY: usize = 64;
const NONE: u8 = 255;

/// The TM's shared unit an instruction issues into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    Box = 0,
    Tri = 1,
    DivSqrt = 2,
    MulDiv = 3,
    /// The TP's own units (never contended).
    Local = 4,
}

pub const UNIT_NAMES: [&str; 4] = ["ray_box", "ray_tri", "fp_div_sqrt", "int_mul_div"];

/// Register use of one opcode. Registers are numbered x0-31 = 0-31, f0-31 = 32-63, ray = 64.
#[derive(Clone, Copy, Debug)]
pub struct Uses {
    /// Source fields: 0 rs1, 1 rs2, 2 rs3 as x (0) or f (32) banks; `NONE` when unused.
    src_bank: [u8; 3],
    dst_bank: u8,
    reads_ray: bool,
    writes_ray: bool,
    pub unit: Unit,
    pub mem: Mem,
    pub class: TimingClass,
}

impl Uses {
    /// The registers read, x0 excluded.
    #[inline]
    pub fn srcs(&self, i: &Inst) -> impl Iterator<Item = usize> + use<> {
        let regs = [i.rs1, i.rs2, i.rs3];
        let banks = self.src_bank;
        let ray = self.reads_ray;
        (0..3)
            .filter_map(move |k| {
                let b = banks[k];
                let r = usize::from(regs[k] & 31);
                (b != NONE && !(b == 0 && r == 0)).then_some(usize::from(b) + r)
            })
            .chain(ray.then_some(RAY))
    }

    /// The registers written: rd (x0 excluded) and the ray state.
    #[inline]
    pub fn dsts(&self, i: &Inst) -> impl Iterator<Item = usize> + use<> {
        let r = usize::from(i.rd & 31);
        let rd = (self.dst_bank != NONE && !(self.dst_bank == 0 && r == 0)).then(|| usize::from(self.dst_bank) + r);
        rd.into_iter().chain(self.writes_ray.then_some(RAY))
    }
}

fn uses_of(spec: &InstrSpec) -> Uses {
    let mut src_bank = [NONE; 3];
    let mut dst_bank = NONE;
    for o in spec.operands {
        match o {
            Operand::Xd => dst_bank = 0,
            Operand::Fd => dst_bank = 32,
            Operand::Xs1 | Operand::MemI | Operand::MemS | Operand::Amo => src_bank[0] = 0,
            Operand::Xs2 => src_bank[1] = 0,
            Operand::Fs1 => src_bank[0] = 32,
            Operand::Fs2 => src_bank[1] = 32,
            Operand::Fs3 => src_bank[2] = 32,
            _ => {}
        }
    }
    let class = spec.class;
    let unit = match class {
        TimingClass::RayBox => Unit::Box,
        TimingClass::RayTri => Unit::Tri,
        TimingClass::FpDiv | TimingClass::FpSqrt => Unit::DivSqrt,
        TimingClass::IntMul | TimingClass::IntDiv => Unit::MulDiv,
        _ => Unit::Local,
    };
    let fx = spec.effects;
    let mem = fx.mem;
    let reads_ray = fx.ray != RayUse::Untouched;
    let writes_ray = fx.ray == RayUse::ReadWrite;
    Uses { src_bank, dst_bank, reads_ray, writes_ray, unit, mem, class }
}

/// Register-file slots of a TP's scoreboard: x0-31, f0-31, the ray state, a sink for
/// instructions without a destination, and a source that is always ready.
pub const SINK: usize = 65;
pub const ZERO: usize = 66;
pub const SLOTS: usize = 67;

/// One instruction's timing facts, resolved to scoreboard slots once (per code word).
#[derive(Clone, Copy, Debug)]
#[repr(align(16))]
pub struct Pre {
    /// Slots read (`ZERO` when unused).
    pub srcs: [u8; 4],
    /// Slots written (`SINK` when unused) and the same for the write-after-write check
    /// (`ZERO` when unused).
    pub dsts: [u8; 2],
    pub waw: [u8; 2],
    /// Result latency (cycles after issue; after the data for memory and record ops).
    pub lat: u16,
    pub unit: Unit,
    pub mem: Mem,
    /// rt.fetch / rt.sync: may wait for the stream hardware.
    pub waits: bool,
    /// A stream instruction: may change the chip's stream state.
    pub stream: bool,
    /// Touches no memory, no stream hardware and no shared unit: what it waits for is its
    /// operands and an instruction-cache bank (the engine's short way).
    pub plain: bool,
}

impl Pre {
    /// A word that is not an instruction (it traps): one issue slot, nothing else.
    pub const NONE: Pre = Pre {
        srcs: [ZERO as u8; 4],
        dsts: [SINK as u8; 2],
        waw: [ZERO as u8; 2],
        lat: 1,
        unit: Unit::Local,
        mem: Mem::Nothing,
        waits: false,
        stream: false,
        plain: false,
    };
}

/// Everything the engine reads, derived once per run.
#[derive(Clone, Debug)]
pub struct Params {
    pub uses: Vec<Uses>,
    /// Result latency per opcode (cycles); for memory and record ops, what follows the data.
    pub latency: Vec<u32>,
    pub unit_counts: [u32; 4],
    pub unit_interval: [u32; 5],
    pub icache_banks: usize,
    pub l1: CacheConfig,
    pub l2: CacheConfig,
    pub link: Link,
    pub stream_hw: StreamHw,
    pub energy: Energy,
    pub clock_ghz: f64,
    pub lookahead: u64,
    pub sample_cycles: u64,
    pub profile: bool,
    /// Stack region served by the TP's local store (None: through the caches), and its latency.
    pub local_store: Option<u64>,
}

impl Params {
    /// The timing facts of one decoded instruction.
    pub fn pre(&self, i: &Inst) -> Pre {
        let u = &self.uses[i.op as usize];
        let mut srcs = [ZERO as u8; 4];
        for (k, r) in u.srcs(i).enumerate() {
            srcs[k] = r as u8;
        }
        let mut dsts = [SINK as u8; 2];
        let mut waw = [ZERO as u8; 2];
        for (k, r) in u.dsts(i).enumerate() {
            dsts[k] = r as u8;
            waw[k] = r as u8;
        }
        let (waits, stream) = (i.op.spec().effects.waits, u.class == TimingClass::Stream);
        Pre {
            srcs,
            dsts,
            waw,
            lat: self.latency[i.op as usize].min(u32::from(u16::MAX)) as u16,
            unit: u.unit,
            mem: u.mem,
            waits,
            stream,
            plain: u.mem == Mem::Nothing && !waits && !stream && u.unit == Unit::Local,
        }
    }

    pub fn new(c: &ChipModels) -> Params {
        let l = &c.latency;
        let class_latency = |class: TimingClass| match class {
            TimingClass::IntAlu => l.int_alu,
            TimingClass::IntMul => l.int_mul,
            TimingClass::IntDiv => l.int_div,
            TimingClass::Branch => l.branch,
            TimingClass::Jump => l.jump,
            TimingClass::FpAdd => l.fp_add,
            TimingClass::FpMul => l.fp_mul,
            TimingClass::FpFma => l.fp_fma,
            TimingClass::FpDiv => l.fp_div,
            TimingClass::FpSqrt => l.fp_sqrt,
            TimingClass::FpMisc => l.fp_misc,
            TimingClass::Csr => l.csr,
            TimingClass::System => l.system,
            TimingClass::Fence => l.fence,
            TimingClass::RayState => l.ray_state,
            TimingClass::RayBox => l.ray_box,
            TimingClass::RayTri => l.ray_tri,
            TimingClass::Stream => l.stream,
            // Data time comes from the hierarchy.
            TimingClass::Load
            | TimingClass::Store
            | TimingClass::Atomic
            | TimingClass::FpLoad
            | TimingClass::FpStore => 0,
        };
        let u = &c.units;
        Params {
            uses: INSTRUCTIONS.iter().map(uses_of).collect(),
            latency: INSTRUCTIONS.iter().map(|r| class_latency(r.class)).collect(),
            unit_counts: [u.ray_box.count, u.ray_tri.count, u.fp_div_sqrt.count, u.int_mul_div.count],
            unit_interval: [
                u.ray_box.interval.max(1),
                u.ray_tri.interval.max(1),
                u.fp_div_sqrt.interval.max(1),
                u.int_mul_div.interval.max(1),
                1,
            ],
            icache_banks: c.icache.banks as usize,
            l1: c.l1.clone(),
            l2: c.l2.clone(),
            link: c.link.clone(),
            stream_hw: c.stream_hw.clone(),
            energy: c.energy.clone(),
            clock_ghz: c.timing.clock_ghz,
            lookahead: c.timing.lookahead_cycles,
            profile: c.timing.profile,
            sample_cycles: c.timing.sample_cycles.max(1),
            local_store: c.timing.stack_in_local_store.then_some(u64::from(c.timing.local_store_cycles)),
        }
    }
}

const _: () = assert!(std::mem::size_of::<Pre>() == 16, "one predecoded word per 16 bytes");

#[cfg(test)]
mod tests {
    use super::*;
    use machrt_isa::decode;

    fn uses(word: u32) -> (Vec<usize>, Vec<usize>) {
        let i = decode(word).unwrap();
        let p = Params::new(&ChipModels::default());
        let u = &p.uses[i.op as usize];
        (u.srcs(&i).collect(), u.dsts(&i).collect())
    }

    #[test]
    fn register_use_follows_the_operands() {
        // add a0, a1, a2
        assert_eq!(uses(0x00c5_8533), (vec![11, 12], vec![10]));
        // fadd.s fa0, fa1, fa2
        assert_eq!(uses(0x00c5_f553), (vec![32 + 11, 32 + 12], vec![32 + 10]));
        // sw a1, 0(a0): reads the base and the data, writes nothing
        assert_eq!(uses(0x00b5_2023), (vec![10, 11], vec![]));
        // addi x0, x0, 0 (nop): x0 is neither read nor written
        assert_eq!(uses(0x0000_0013), (vec![], vec![]));
    }
}
