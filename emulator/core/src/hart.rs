//! One thread processor's architectural state: registers, PC, the machine-mode CSRs, the FP
//! control register, the Xrt ray state, and how traps are taken. Machine mode is the only
//! privilege level (MPP reads as M), which the riscv-tests 'p' environment accepts.

use crate::code::Code;
use machrt_isa::csr as c;
use machrt_isa::intersect::Ray;
use std::sync::Arc;

/// A thread's number on the board (`rt.tid`, `mhartid`): chip-major, then TM, then TP.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(transparent)]
pub struct ThreadId(pub u32);

impl std::fmt::Display for ThreadId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

/// Where a thread sits on the board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ThreadIds {
    pub tid: ThreadId,
    pub tp: u32,
    pub tm: u32,
    pub chip: u32,
    pub ntp: u32,
    pub ntm: u32,
    pub nchips: u32,
}

impl ThreadIds {
    pub fn nthreads(&self) -> u32 {
        self.ntp * self.ntm * self.nchips
    }
}

/// Why a thread is not running.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HartState {
    Running,
    /// Ended with `exit(code)`.
    Exited(i32),
    /// In a loop it can never leave (a taken branch or jump to itself): it costs nothing
    /// more and does not keep the run alive.
    Parked,
    /// Waiting on the stream hardware (`rt.fetch` with no ray yet, or `rt.sync`); it retries
    /// the same instruction when the chip's stream state changes.
    Blocked,
}

/// The Xrt per-thread ray state.
#[derive(Clone, Copy, Debug)]
pub struct RayState {
    pub ray: Ray,
    pub hit_t: f32,
    pub hit_u: f32,
    pub hit_v: f32,
    pub hit_prim: i32,
    pub box_t: [f32; 2],
    /// Index of the ray in the chip's ray storage, -1 when the ray was set by hand.
    pub ray_id: i32,
    pub treelet: i32,
    /// The wavefront (barrier generation) the ray was fetched in; a ray held across
    /// `rt.sync` belongs to no wavefront any more.
    pub wave: u64,
    pub tag: u32,
    pub kind: u32,
}

impl Default for RayState {
    fn default() -> Self {
        RayState {
            ray: Ray::new([0.0; 3], [0.0, 0.0, 1.0], 0.0, f32::INFINITY),
            hit_t: f32::INFINITY,
            hit_u: 0.0,
            hit_v: 0.0,
            hit_prim: -1,
            box_t: [f32::INFINITY; 2],
            ray_id: -1,
            treelet: -1,
            wave: u64::MAX,
            tag: 0,
            kind: 0,
        }
    }
}

/// Machine-mode CSRs that hold state.
#[derive(Clone, Copy, Debug, Default)]
pub struct MachineCsrs {
    pub mstatus: u32,
    pub mtvec: u32,
    pub mepc: u32,
    pub mcause: u32,
    pub mtval: u32,
    pub mscratch: u32,
    pub mie: u32,
}

const MSTATUS_MIE: u32 = 1 << 3;
const MSTATUS_MPIE: u32 = 1 << 7;
const MSTATUS_MPP: u32 = 3 << 11;
const MSTATUS_FS: u32 = 3 << 13;
const MSTATUS_SD: u32 = 1 << 31;
/// misa: MXL = 1 (32-bit), extensions A, F, I, M and X (non-standard: Xrt).
pub const MISA: u32 = 0x4000_0000 | 1 | (1 << 5) | (1 << 8) | (1 << 12) | (1 << 23);

/// A thread processor.
pub struct Hart {
    pub x: [u32; 32],
    pub f: [u32; 32],
    pub pc: u32,
    pub fflags: u8,
    pub frm: u8,
    pub instret: u64,
    pub state: HartState,
    pub csr: MachineCsrs,
    pub ids: ThreadIds,
    pub ray: RayState,
    /// Decoded code this thread fetches from; replaced by its own `fence.i`.
    pub code: Arc<Code>,
    /// The last store (address, size, value), for traces.
    pub last_store: Option<(u32, u32, u32)>,
    /// Open statistics regions: (region, instret at begin).
    pub regions: Vec<(u32, u64)>,
    /// The barrier generation this thread arrived in, while it waits in `rt.sync`.
    pub sync_gen: Option<u64>,
    /// The stream unit's version when this thread blocked; it retries once that changes.
    pub blocked_at: u64,
}

/// A trap cause (mcause value for exceptions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    InstructionMisaligned = 0,
    InstructionAccessFault = 1,
    IllegalInstruction = 2,
    Breakpoint = 3,
    LoadMisaligned = 4,
    LoadAccessFault = 5,
    StoreMisaligned = 6,
    StoreAccessFault = 7,
    EcallM = 11,
}

impl Cause {
    pub fn describe(self) -> &'static str {
        match self {
            Cause::InstructionMisaligned => "instruction address misaligned",
            Cause::InstructionAccessFault => "instruction access fault",
            Cause::IllegalInstruction => "illegal instruction",
            Cause::Breakpoint => "breakpoint",
            Cause::LoadMisaligned => "load address misaligned",
            Cause::LoadAccessFault => "load access fault",
            Cause::StoreMisaligned => "store/AMO address misaligned",
            Cause::StoreAccessFault => "store/AMO access fault",
            Cause::EcallM => "environment call from M-mode",
        }
    }
}

impl Hart {
    pub fn new(ids: ThreadIds, entry: u32, sp: u32, code: Arc<Code>) -> Hart {
        let mut x = [0; 32];
        x[2] = sp;
        Hart {
            x,
            f: [0; 32],
            pc: entry,
            fflags: 0,
            frm: 0,
            instret: 0,
            state: HartState::Running,
            // FP on (FS = dirty) from reset, so programs need not enable it.
            csr: MachineCsrs { mstatus: MSTATUS_FS | MSTATUS_MPP, ..Default::default() },
            ids,
            ray: RayState::default(),
            code,
            last_store: None,
            regions: Vec::new(),
            sync_gen: None,
            blocked_at: 0,
        }
    }

    /// Takes a trap to `mtvec`; `false` when the program has installed no handler
    /// (`mtvec` = 0, which is unmapped), so the run must stop.
    pub fn take_trap(&mut self, cause: Cause, tval: u32) -> bool {
        if self.csr.mtvec & !3 == 0 {
            return false;
        }
        self.csr.mepc = self.pc;
        self.csr.mcause = cause as u32;
        self.csr.mtval = tval;
        let s = self.csr.mstatus;
        let mpie = if s & MSTATUS_MIE != 0 { MSTATUS_MPIE } else { 0 };
        self.csr.mstatus = (s & !(MSTATUS_MIE | MSTATUS_MPIE)) | mpie | MSTATUS_MPP;
        self.pc = self.csr.mtvec & !3;
        true
    }

    /// `mret`: back to `mepc`, MIE restored from MPIE.
    pub fn mret(&mut self) {
        let s = self.csr.mstatus;
        let mie = if s & MSTATUS_MPIE != 0 { MSTATUS_MIE } else { 0 };
        self.csr.mstatus = (s & !MSTATUS_MIE) | mie | MSTATUS_MPIE | MSTATUS_MPP;
        self.pc = self.csr.mepc & !3;
    }

    /// Reads a CSR; `None` if it does not exist.
    pub fn read_csr(&self, n: u16) -> Option<u32> {
        Some(match n {
            c::FFLAGS => u32::from(self.fflags),
            c::FRM => u32::from(self.frm),
            c::FCSR => u32::from(self.frm) << 5 | u32::from(self.fflags),
            // Functional mode counts no time: cycle and time read as instructions retired.
            c::CYCLE | c::TIME | c::INSTRET | c::MCYCLE | c::MINSTRET => self.instret as u32,
            c::CYCLEH | c::TIMEH | c::INSTRETH | c::MCYCLEH | c::MINSTRETH => (self.instret >> 32) as u32,
            c::RT_TID | c::MHARTID => self.ids.tid.0,
            c::RT_TP => self.ids.tp,
            c::RT_TM => self.ids.tm,
            c::RT_CHIP => self.ids.chip,
            c::RT_NTP => self.ids.ntp,
            c::RT_NTM => self.ids.ntm,
            c::RT_NCHIPS => self.ids.nchips,
            c::RT_NTHREADS => self.ids.nthreads(),
            c::MSTATUS => {
                let s = self.csr.mstatus;
                if s & MSTATUS_FS == MSTATUS_FS { s | MSTATUS_SD } else { s }
            }
            c::MSTATUSH | c::MIP | c::PMPCFG0 | c::PMPADDR0 | c::MVENDORID | c::MARCHID | c::MIMPID => 0,
            c::MISA => MISA,
            c::MIE => self.csr.mie,
            c::MTVEC => self.csr.mtvec,
            c::MSCRATCH => self.csr.mscratch,
            c::MEPC => self.csr.mepc,
            c::MCAUSE => self.csr.mcause,
            c::MTVAL => self.csr.mtval,
            _ => return None,
        })
    }

    /// Writes a CSR; `false` if it does not exist or is read-only (an illegal instruction).
    pub fn write_csr(&mut self, n: u16, v: u32) -> bool {
        // CSRs 0xC00-0xFFF and the Xrt identity block are read-only by number.
        if n >> 10 == 3 {
            return false;
        }
        match n {
            c::FFLAGS => self.fflags = (v & 0x1f) as u8,
            c::FRM => self.frm = (v & 7) as u8,
            c::FCSR => {
                self.fflags = (v & 0x1f) as u8;
                self.frm = ((v >> 5) & 7) as u8;
            }
            c::MSTATUS => self.csr.mstatus = (v & (MSTATUS_MIE | MSTATUS_MPIE | MSTATUS_FS)) | MSTATUS_MPP,
            c::MISA | c::MSTATUSH | c::MIP | c::PMPCFG0 | c::PMPADDR0 => {}
            c::MIE => self.csr.mie = v & 0x888,
            c::MTVEC => self.csr.mtvec = v & !3,
            c::MSCRATCH => self.csr.mscratch = v,
            c::MEPC => self.csr.mepc = v & !3,
            c::MCAUSE => self.csr.mcause = v,
            c::MTVAL => self.csr.mtval = v,
            c::MCYCLE | c::MINSTRET => self.instret = (self.instret & !0xffff_ffff) | u64::from(v),
            c::MCYCLEH | c::MINSTRETH => self.instret = (self.instret & 0xffff_ffff) | (u64::from(v) << 32),
            _ => return false,
        }
        true
    }
}
