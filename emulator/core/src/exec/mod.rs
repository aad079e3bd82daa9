//! The interpreter: executes one decoded instruction on a thread's state. One exhaustive match
//! on the table's opcode enum, so a new row cannot be added without its semantics here.

use crate::code::{Code, OpCounts};
use crate::fpu::{self, Compare, Round};
use crate::hart::{Cause, Hart};
use crate::memory::{Addr, AmoOp, Memory};
use crate::stream::{FETCH_DONE, FETCH_SHADE, Fetch, StreamUnit};
use machrt_isa::encoding::{Inst, decode};
use machrt_isa::table::Mem;
use machrt_isa::table::Opcode as O;
use machrt_isa::xrt::{GetfSelector, GetiSelector};
use std::sync::{Arc, Mutex};

/// What the thread's environment provides: memory, its chip's stream unit, host services.
pub struct Env<'a> {
    pub mem: &'a Memory,
    pub stream: &'a mut StreamUnit,
    /// This thread's index within its chip.
    pub local: usize,
    /// Threads of the chip still running (they must all reach `rt.sync`).
    pub live: usize,
    /// Address of `tohost`, 0 when the program has none.
    pub tohost: u32,
    /// Host-service output, flushed by the machine in a fixed order.
    pub out: &'a mut Vec<u8>,
    /// Executions per opcode.
    pub counts: &'a mut OpCounts,
    /// The program's code range and the latest decoded copy, for `fence.i`.
    pub code_range: (u32, u32),
    pub latest_code: &'a Mutex<Arc<Code>>,
    /// Statistics regions: instructions per region.
    pub regions: &'a mut std::collections::BTreeMap<u32, u64>,
}

/// Why a thread stopped running its quantum.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    Exit(i32),
    Parked,
    Blocked,
    Tohost(u32),
    /// The run must end: an unhandled trap or a misused stream instruction. (Boxed, so that
    /// an instruction's [`Flow`] comes back in two registers.)
    Fault(Box<String>),
    /// A debugger paused the thread before the instruction at its PC ([`run_watched`]).
    Paused,
}

/// The outcome of one instruction.
pub enum Flow {
    Next,
    /// A conditional branch was taken or a trap was: the PC is elsewhere than the next
    /// instruction, so a straight-line run ends here (jumps end theirs anyway).
    Left,
    Stop(Stop),
    /// A trap to take (its cause and mtval). Only [`step_raw`] gives it, for its caller to
    /// take ([`step`] and the handlers do), so that an instruction's own code makes no call
    /// on the way to its trap and its common path saves no registers.
    Trap(Cause, u32),
    /// The handlers' fast way met what only the full way does (a misaligned or faulting
    /// access, a page not yet allocated, a reservation to break, a store to tohost, a float
    /// operation off round-to-nearest-even or on special operands): nothing has changed, and
    /// the handler runs the instruction again the full way. Only `step_raw::<true>` gives it.
    Slow,
}

macro_rules! x {
    ($h:expr, $r:expr) => {
        $h.x[($r & 31) as usize]
    };
}
macro_rules! f {
    ($h:expr, $r:expr) => {
        $h.f[($r & 31) as usize]
    };
}

/// Takes a trap, or ends the run when the program has no handler.
#[cold]
#[inline(never)]
fn trap(h: &mut Hart, mem: &Memory, cause: Cause, tval: u32) -> Flow {
    mem.clear_reservation(h.ids.tid);
    if h.take_trap(cause, tval) {
        Flow::Left
    } else {
        Flow::Stop(Stop::Fault(Box::new(format!("unhandled trap: {} (mtval {tval:#010x})", cause.describe()))))
    }
}

#[inline(always)]
fn round_mode(h: &Hart, rm: u8) -> Option<Round> {
    Round::from_bits(if rm == 7 { h.frm } else { rm })
}

/// Fetches and decodes outside the predecoded range (code in data pages, for example).
#[cold]
pub fn fetch_slow(mem: &Memory, pc: u32) -> Result<Option<Inst>, crate::memory::AccessFault> {
    mem.load(pc, 4).map(decode)
}

/// An Xrt record of `N` words; `FAST`: its common way only (see [`step_raw`]), else
/// [`Flow::Slow`].
#[inline(always)]
fn read_f32s<const N: usize, const FAST: bool>(mem: &Memory, addr: u32) -> Result<[f32; N], Flow> {
    if FAST {
        return match mem.load_words_fast::<N>(addr) {
            Some(w) => Ok(w.map(f32::from_bits)),
            None => Err(Flow::Slow),
        };
    }
    if addr & 3 != 0 {
        return Err(Flow::Trap(Cause::LoadMisaligned, addr));
    }
    match mem.load_words::<N>(addr) {
        Ok(w) => Ok(w.map(f32::from_bits)),
        Err(fault) => Err(Flow::Trap(Cause::LoadAccessFault, fault.0)),
    }
}

/// How a memory access uses memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AccessKind {
    Load,
    Store,
    /// Read-modify-write (LR, SC and the AMOs).
    Atomic,
}

/// The memory access an instruction is about to make: what the timing models are handed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access {
    pub addr: Addr,
    pub bytes: u32,
    pub kind: AccessKind,
}

/// The address a load or store of `inst` uses: x[rs1] + imm12 (the interpreter's and the
/// timing models' one definition).
#[inline(always)]
pub fn effective_address(h: &Hart, inst: &Inst) -> u32 {
    h.x[(inst.rs1 & 31) as usize].wrapping_add(inst.imm as u32)
}

/// The access `inst` makes from the thread's current registers, by its memory effect (the
/// table's `effects.mem`, or its predecoded copy): loads and stores at [`effective_address`],
/// atomics and records at x[rs1].
#[inline(always)]
pub fn access(effect: Mem, h: &Hart, inst: &Inst) -> Option<Access> {
    let base = h.x[(inst.rs1 & 31) as usize];
    let (addr, bytes, kind) = match effect {
        Mem::Nothing => return None,
        Mem::Load(b) => (effective_address(h, inst), u32::from(b), AccessKind::Load),
        Mem::Store(b) => (effective_address(h, inst), u32::from(b), AccessKind::Store),
        Mem::Atomic => (base, 4, AccessKind::Atomic),
        Mem::Record(b) => (base, u32::from(b), AccessKind::Load),
    };
    Some(Access { addr: Addr(addr), bytes, kind })
}

fn stream_fault(e: crate::stream::StreamError) -> Flow {
    Flow::Stop(Stop::Fault(Box::new(e.0)))
}

/// Executes `inst` (at `h.pc`), advancing the PC or taking a trap. The caller counts it
/// ([`OpCounts`]).
#[inline(always)]
pub fn step(h: &mut Hart, env: &mut Env, inst: Inst) -> Flow {
    match step_raw::<false>(h, env, inst) {
        Flow::Trap(cause, tval) => trap(h, env.mem, cause, tval),
        flow => flow,
    }
}

/// [`step`], but a trap is left to the caller to take ([`Flow::Trap`]). `FAST`: memory
/// accesses and float operations take only their common way and answer [`Flow::Slow`] for
/// the rest, so that a handler makes no call on its common path (a call there makes it save
/// and restore up to six registers on every instruction).
#[inline(always)]
fn step_raw<const FAST: bool>(h: &mut Hart, env: &mut Env, inst: Inst) -> Flow {
    let pc = h.pc;
    let next = pc.wrapping_add(4);
    let (rd, rs1, rs2) = (inst.rd, inst.rs1, inst.rs2);
    let imm = inst.imm;
    let mem = env.mem;
    macro_rules! wx {
        ($v:expr) => {{
            let v = $v;
            x!(h, rd) = v;
            h.x[0] = 0;
        }};
    }
    macro_rules! branch {
        ($cond:expr) => {{
            if $cond {
                if imm == 0 {
                    return Flow::Stop(Stop::Parked);
                }
                let t = pc.wrapping_add(imm as u32);
                if t & 3 != 0 {
                    return Flow::Trap(Cause::InstructionMisaligned, t);
                }
                h.pc = t;
                return Flow::Left;
            }
            h.pc = next;
            return Flow::Next;
        }};
    }
    // The value a load reads, or its fast way's Flow::Slow or the full way's trap.
    macro_rules! loaded {
        ($size:expr) => {{
            let a = effective_address(h, &inst);
            if FAST {
                match mem.load_fast(a, $size) {
                    Some(v) => v,
                    None => return Flow::Slow,
                }
            } else {
                match mem.load(a, $size) {
                    Ok(v) => v,
                    Err(_) => return Flow::Trap(Cause::LoadAccessFault, a),
                }
            }
        }};
    }
    macro_rules! load {
        ($size:expr, $ext:expr) => {{
            let v = loaded!($size);
            wx!($ext(v))
        }};
    }
    macro_rules! store {
        ($size:expr, $v:expr) => {{
            let a = effective_address(h, &inst);
            let v = $v;
            if FAST {
                // A store to tohost stops the thread: the full way's.
                if a & !3 == env.tohost || !mem.store_fast(a, $size, v) {
                    return Flow::Slow;
                }
            } else if mem.store(a, $size, v, h.ids.tid).is_err() {
                return Flow::Trap(Cause::StoreAccessFault, a);
            }
            h.last_store = Some((a, $size, v));
            if !FAST && a & !3 == env.tohost && env.tohost != 0 {
                h.pc = next;
                return Flow::Stop(Stop::Tohost(mem.peek_word(a & !3)));
            }
        }};
    }
    macro_rules! amo {
        ($op:expr) => {{
            let a = x!(h, rs1);
            if a & 3 != 0 {
                return Flow::Trap(Cause::StoreMisaligned, a);
            }
            match mem.amo(a, $op, x!(h, rs2), h.ids.tid) {
                Ok(old) => wx!(old),
                Err(_) => return Flow::Trap(Cause::StoreAccessFault, a),
            }
        }};
    }
    macro_rules! rm {
        () => {
            match round_mode(h, inst.rm) {
                Some(r) => r,
                None => return Flow::Trap(Cause::IllegalInstruction, mem.peek_word(pc)),
            }
        };
    }
    // The fast way of an operation that has one (`fpu::*_fast`), else [`Flow::Slow`]; the
    // full way the whole operation.
    macro_rules! fast_or {
        ($fast:expr, $full:expr) => {
            if FAST {
                match $fast {
                    Some(r) => r,
                    None => return Flow::Slow,
                }
            } else {
                $full
            }
        };
    }
    macro_rules! fop {
        ($e:expr) => {{
            let (r, fl) = $e;
            f!(h, rd) = r;
            h.fflags |= fl;
        }};
    }
    macro_rules! fcmp {
        ($e:expr) => {{
            let (r, fl) = $e;
            wx!(r);
            h.fflags |= fl;
        }};
    }
    macro_rules! csr {
        ($src:expr, $write:expr, $kind:expr) => {{
            let n = (imm & 0xfff) as u16;
            let src: u32 = $src;
            let old = if $kind == 0 && rd == 0 { Some(0) } else { h.read_csr(n) };
            let Some(old) = old else { return Flow::Trap(Cause::IllegalInstruction, mem.peek_word(pc)) };
            if $write {
                let new = match $kind {
                    0 => src,
                    1 => old | src,
                    _ => old & !src,
                };
                if !h.write_csr(n, new) {
                    return Flow::Trap(Cause::IllegalInstruction, mem.peek_word(pc));
                }
            }
            wx!(old);
        }};
    }
    macro_rules! ray_changed {
        () => {{
            let r = &h.ray.ray;
            h.ray.ray = machrt_isa::intersect::Ray::new(r.origin, r.dir, r.tmin, r.tmax);
        }};
    }
    let f1 = f!(h, rs1);
    let f2 = f!(h, rs2);
    match inst.op {
        O::Lui => wx!(imm as u32),
        O::Auipc => wx!(pc.wrapping_add(imm as u32)),
        O::Jal => {
            if imm == 0 {
                wx!(next);
                return Flow::Stop(Stop::Parked);
            }
            let t = pc.wrapping_add(imm as u32);
            if t & 3 != 0 {
                return Flow::Trap(Cause::InstructionMisaligned, t);
            }
            wx!(next);
            h.pc = t;
            return Flow::Next;
        }
        O::Jalr => {
            let t = x!(h, rs1).wrapping_add(imm as u32) & !1;
            if t & 3 != 0 {
                return Flow::Trap(Cause::InstructionMisaligned, t);
            }
            wx!(next);
            h.pc = t;
            return Flow::Next;
        }
        O::Beq => branch!(x!(h, rs1) == x!(h, rs2)),
        O::Bne => branch!(x!(h, rs1) != x!(h, rs2)),
        O::Blt => branch!((x!(h, rs1) as i32) < (x!(h, rs2) as i32)),
        O::Bge => branch!((x!(h, rs1) as i32) >= (x!(h, rs2) as i32)),
        O::Bltu => branch!(x!(h, rs1) < x!(h, rs2)),
        O::Bgeu => branch!(x!(h, rs1) >= x!(h, rs2)),
        O::Lb => load!(1, |v: u32| v as u8 as i8 as i32 as u32),
        O::Lh => load!(2, |v: u32| v as u16 as i16 as i32 as u32),
        O::Lw => load!(4, |v: u32| v),
        O::Lbu => load!(1, |v: u32| v),
        O::Lhu => load!(2, |v: u32| v),
        O::Sb => store!(1, x!(h, rs2) & 0xff),
        O::Sh => store!(2, x!(h, rs2) & 0xffff),
        O::Sw => store!(4, x!(h, rs2)),
        O::Addi => wx!(x!(h, rs1).wrapping_add(imm as u32)),
        O::Slti => wx!(u32::from((x!(h, rs1) as i32) < imm)),
        O::Sltiu => wx!(u32::from(x!(h, rs1) < imm as u32)),
        O::Xori => wx!(x!(h, rs1) ^ imm as u32),
        O::Ori => wx!(x!(h, rs1) | imm as u32),
        O::Andi => wx!(x!(h, rs1) & imm as u32),
        O::Slli => wx!(x!(h, rs1) << (imm & 31)),
        O::Srli => wx!(x!(h, rs1) >> (imm & 31)),
        O::Srai => wx!(((x!(h, rs1) as i32) >> (imm & 31)) as u32),
        O::Add => wx!(x!(h, rs1).wrapping_add(x!(h, rs2))),
        O::Sub => wx!(x!(h, rs1).wrapping_sub(x!(h, rs2))),
        O::Sll => wx!(x!(h, rs1) << (x!(h, rs2) & 31)),
        O::Slt => wx!(u32::from((x!(h, rs1) as i32) < (x!(h, rs2) as i32))),
        O::Sltu => wx!(u32::from(x!(h, rs1) < x!(h, rs2))),
        O::Xor => wx!(x!(h, rs1) ^ x!(h, rs2)),
        O::Srl => wx!(x!(h, rs1) >> (x!(h, rs2) & 31)),
        O::Sra => wx!(((x!(h, rs1) as i32) >> (x!(h, rs2) & 31)) as u32),
        O::Or => wx!(x!(h, rs1) | x!(h, rs2)),
        O::And => wx!(x!(h, rs1) & x!(h, rs2)),
        O::Fence | O::FenceTso | O::Wfi => {}
        O::FenceI => {
            let (base, len) = env.code_range;
            let fresh = Arc::new(Code::decode_from(mem, base, len));
            *env.latest_code.lock().unwrap_or_else(|e| e.into_inner()) = Arc::clone(&fresh);
            h.code = fresh;
        }
        O::Ecall => {
            if h.csr.mtvec != 0 {
                return Flow::Trap(Cause::EcallM, 0);
            }
            return match crate::host::host_service(h, mem, env.out, env.regions) {
                crate::host::Served::Next => Flow::Next,
                crate::host::Served::Exit(code) => Flow::Stop(Stop::Exit(code)),
                crate::host::Served::Fault(message) => Flow::Stop(Stop::Fault(Box::new(message))),
            };
        }
        O::Ebreak => return Flow::Trap(Cause::Breakpoint, pc),
        O::Mret => {
            mem.clear_reservation(h.ids.tid);
            h.mret();
            return Flow::Next;
        }
        O::Csrrw => csr!(x!(h, rs1), true, 0),
        O::Csrrs => csr!(x!(h, rs1), rs1 != 0, 1),
        O::Csrrc => csr!(x!(h, rs1), rs1 != 0, 2),
        O::Csrrwi => csr!(u32::from(rs1), true, 0),
        O::Csrrsi => csr!(u32::from(rs1), rs1 != 0, 1),
        O::Csrrci => csr!(u32::from(rs1), rs1 != 0, 2),
        O::Mul => wx!(x!(h, rs1).wrapping_mul(x!(h, rs2))),
        O::Mulh => wx!(((i64::from(x!(h, rs1) as i32) * i64::from(x!(h, rs2) as i32)) >> 32) as u32),
        O::Mulhsu => wx!(((i64::from(x!(h, rs1) as i32) * i64::from(x!(h, rs2))) >> 32) as u32),
        O::Mulhu => wx!(((u64::from(x!(h, rs1)) * u64::from(x!(h, rs2))) >> 32) as u32),
        O::Div => {
            let (a, b) = (x!(h, rs1) as i32, x!(h, rs2) as i32);
            wx!(if b == 0 { u32::MAX } else { a.wrapping_div(b) as u32 })
        }
        O::Divu => {
            let (a, b) = (x!(h, rs1), x!(h, rs2));
            wx!(a.checked_div(b).unwrap_or(u32::MAX))
        }
        O::Rem => {
            let (a, b) = (x!(h, rs1) as i32, x!(h, rs2) as i32);
            wx!(if b == 0 { a as u32 } else { a.wrapping_rem(b) as u32 })
        }
        O::Remu => {
            let (a, b) = (x!(h, rs1), x!(h, rs2));
            wx!(if b == 0 { a } else { a % b })
        }
        O::LrW => {
            let a = x!(h, rs1);
            if a & 3 != 0 {
                return Flow::Trap(Cause::LoadMisaligned, a);
            }
            match mem.load_reserved(a, h.ids.tid) {
                Ok(v) => wx!(v),
                Err(_) => return Flow::Trap(Cause::LoadAccessFault, a),
            }
        }
        O::ScW => {
            let a = x!(h, rs1);
            if a & 3 != 0 {
                return Flow::Trap(Cause::StoreMisaligned, a);
            }
            match mem.store_conditional(a, x!(h, rs2), h.ids.tid) {
                Ok(ok) => wx!(u32::from(!ok)),
                Err(_) => return Flow::Trap(Cause::StoreAccessFault, a),
            }
        }
        O::AmoswapW => amo!(AmoOp::Swap),
        O::AmoaddW => amo!(AmoOp::Add),
        O::AmoxorW => amo!(AmoOp::Xor),
        O::AmoandW => amo!(AmoOp::And),
        O::AmoorW => amo!(AmoOp::Or),
        O::AmominW => amo!(AmoOp::Min),
        O::AmomaxW => amo!(AmoOp::Max),
        O::AmominuW => amo!(AmoOp::MinU),
        O::AmomaxuW => amo!(AmoOp::MaxU),
        O::Flw => f!(h, rd) = loaded!(4),
        O::Fsw => store!(4, f2),
        O::FmaddS => fop!(fpu::fma(f1, f2, f!(h, inst.rs3), false, false, rm!())),
        O::FmsubS => fop!(fpu::fma(f1, f2, f!(h, inst.rs3), false, true, rm!())),
        O::FnmsubS => fop!(fpu::fma(f1, f2, f!(h, inst.rs3), true, false, rm!())),
        O::FnmaddS => fop!(fpu::fma(f1, f2, f!(h, inst.rs3), true, true, rm!())),
        O::FaddS => fop!(fast_or!(fpu::add_fast(f1, f2, rm!()), fpu::add(f1, f2, rm!()))),
        O::FsubS => fop!(fast_or!(fpu::sub_fast(f1, f2, rm!()), fpu::sub(f1, f2, rm!()))),
        O::FmulS => fop!(fast_or!(fpu::mul_fast(f1, f2, rm!()), fpu::mul(f1, f2, rm!()))),
        O::FdivS => fop!(fast_or!(fpu::div_fast(f1, f2, rm!()), fpu::div(f1, f2, rm!()))),
        O::FsqrtS => fop!(fast_or!(fpu::sqrt_fast(f1, rm!()), fpu::sqrt(f1, rm!()))),
        O::FsgnjS => f!(h, rd) = (f1 & 0x7fff_ffff) | (f2 & 0x8000_0000),
        O::FsgnjnS => f!(h, rd) = (f1 & 0x7fff_ffff) | (!f2 & 0x8000_0000),
        O::FsgnjxS => f!(h, rd) = f1 ^ (f2 & 0x8000_0000),
        O::FminS => fop!(fpu::min_max(f1, f2, false)),
        O::FmaxS => fop!(fpu::min_max(f1, f2, true)),
        O::FcvtWS => fcmp!(fpu::to_int(f1, true, rm!())),
        O::FcvtWuS => fcmp!(fpu::to_int(f1, false, rm!())),
        O::FmvXW => wx!(f1),
        O::FeqS => fcmp!(fpu::compare(f1, f2, Compare::Eq)),
        O::FltS => fcmp!(fpu::compare(f1, f2, Compare::Lt)),
        O::FleS => fcmp!(fpu::compare(f1, f2, Compare::Le)),
        O::FclassS => wx!(fpu::classify(f1)),
        O::FcvtSW => {
            fop!(fast_or!(fpu::from_int_fast(x!(h, rs1), true, rm!()), fpu::from_int(x!(h, rs1), true, rm!())))
        }
        O::FcvtSWu => {
            fop!(fast_or!(fpu::from_int_fast(x!(h, rs1), false, rm!()), fpu::from_int(x!(h, rs1), false, rm!())))
        }
        O::FmvWX => f!(h, rd) = x!(h, rs1),
        // ---- Xrt ----
        O::RtOrig => {
            h.ray.ray.origin = [f32::from_bits(f1), f32::from_bits(f2), f32::from_bits(f!(h, inst.rs3))];
            ray_changed!();
        }
        O::RtDir => {
            h.ray.ray.dir = [f32::from_bits(f1), f32::from_bits(f2), f32::from_bits(f!(h, inst.rs3))];
            ray_changed!();
        }
        O::RtTlim => {
            h.ray.ray.tmin = f32::from_bits(f1);
            h.ray.ray.tmax = f32::from_bits(f2);
            h.ray.hit_prim = -1;
            h.ray.hit_t = h.ray.ray.tmax;
            h.ray.hit_u = 0.0;
            h.ray.hit_v = 0.0;
            ray_changed!();
        }
        O::RtBox => match xrt::ray_box::<FAST>(h, mem, x!(h, rs1)) {
            Ok(mask) => wx!(mask),
            Err(flow) => return flow,
        },
        O::RtTri => match xrt::ray_tri::<FAST>(h, mem, x!(h, rs1), x!(h, rs2)) {
            Ok(kept) => wx!(u32::from(kept)),
            Err(flow) => return flow,
        },
        O::RtTria => match xrt::ray_tri_any::<FAST>(h, mem, x!(h, rs1)) {
            Ok(hit) => wx!(u32::from(hit)),
            Err(flow) => return flow,
        },
        O::RtGetf => match GetfSelector::from_number(i64::from(imm)) {
            Some(sel) => f!(h, rd) = xrt::getf(&h.ray, sel).to_bits(),
            None => return Flow::Trap(Cause::IllegalInstruction, mem.peek_word(pc)),
        },
        O::RtGeti => match GetiSelector::from_number(i64::from(imm)) {
            Some(sel) => wx!(xrt::geti(&h.ray, sel)),
            None => return Flow::Trap(Cause::IllegalInstruction, mem.peek_word(pc)),
        },
        O::RtFetch => match env.stream.fetch_by(&mut h.ray, mem, h.ids.tm as usize) {
            Fetch::Ray(t) => wx!(t),
            Fetch::Shade => wx!(FETCH_SHADE as u32),
            Fetch::Done => wx!(FETCH_DONE as u32),
            Fetch::Wait => {
                h.blocked_at = env.stream.version;
                return Flow::Stop(Stop::Blocked);
            }
        },
        O::RtEnq => {
            if let Err(e) = env.stream.enqueue(&h.ray, x!(h, rs1), mem) {
                return stream_fault(e);
            }
        }
        O::RtCommit => match env.stream.commit(&h.ray) {
            Ok(kept) => wx!(u32::from(kept)),
            Err(e) => return stream_fault(e),
        },
        O::RtLdhit => match env.stream.load_hit(&mut h.ray) {
            Ok(p) => wx!(p as u32),
            Err(e) => return stream_fault(e),
        },
        O::RtEmit => {
            if let Err(e) = env.stream.emit(&h.ray, x!(h, rs1), x!(h, rs2)) {
                return stream_fault(e);
            }
        }
        O::RtAccum => {
            let rgb = [f32::from_bits(f1), f32::from_bits(f2), f32::from_bits(f!(h, inst.rs3))];
            if let Err(e) = env.stream.accumulate(&h.ray, rgb, mem) {
                return stream_fault(e);
            }
        }
        O::RtSync => match xrt::sync(h, env) {
            Some(n) => wx!(n),
            None => {
                h.blocked_at = env.stream.version;
                return Flow::Stop(Stop::Blocked);
            }
        },
    }
    h.pc = next;
    Flow::Next
}

/// Watches a run instruction by instruction (the timing engine): `before` may stop the run
/// ahead of an instruction, which then is not executed; `after` sees each one that ran and may
/// stop the run after it. Monomorphised into [`run_with`], so the functional loop pays nothing.
pub trait Observer {
    /// `idx` is the instruction's index in `h.code`.
    fn before(&mut self, h: &Hart, idx: usize, inst: &Inst) -> bool;
    fn after(&mut self, h: &Hart, env: &Env, pc: u32) -> bool;
    /// The run stopped at a word outside the predecoded code or not an instruction.
    fn undecoded(&mut self);
}

/// [`run`] with an observer, which hears of each instruction before and after it runs: the
/// same straight-line runs of handlers, counted once a run. Stops at words that are not
/// predecoded instructions (the observer hears of it) so that the caller can take them one at
/// a time.
#[inline(always)]
pub fn run_with<W: Observer>(h: &mut Hart, env: &mut Env, budget: u64, obs: &mut W) -> (u64, Option<Stop>) {
    let code = Arc::clone(&h.code);
    run_with_code(h, env, &code, budget, obs)
}

/// [`run_with`] for a caller that holds the thread's code (`h.code`) already: no handle is
/// taken per call (two atomic operations that cost the timed engine about 2% of its time,
/// once per slice).
#[inline(always)]
pub fn run_with_code<W: Observer>(
    h: &mut Hart,
    env: &mut Env,
    code: &Code,
    budget: u64,
    obs: &mut W,
) -> (u64, Option<Stop>) {
    debug_assert!(std::ptr::eq(code, &*h.code), "run_with_code runs the thread's own code");
    let by_runs = env.counts.counts_runs_of(&h.code);
    let mut n = 0;
    let mut stop = None;
    while n < budget {
        let idx = (h.pc.wrapping_sub(code.base) >> 2) as usize;
        let whole = code.runs.get(idx).copied().unwrap_or(0) as usize;
        if whole == 0 {
            obs.undecoded();
            return (n, None);
        }
        let len = whole.min(usize::try_from(budget - n).unwrap_or(usize::MAX));
        let run = &code.flat[idx..idx + len];
        let (mut done, mut go_on, mut pc) = (0, true, h.pc);
        while done < len {
            let inst = &run[done].inst;
            pc = h.pc;
            if !obs.before(h, idx + done, inst) {
                go_on = false;
                break;
            }
            let ran = run[done].run_alone(h, env, &mut stop);
            done += 1;
            if ran == Ran::Stopped {
                break;
            }
            if !obs.after(h, env, pc) {
                go_on = false;
                break;
            }
            if ran == Ran::Left {
                break;
            }
        }
        // A stopped run is counted by opcode, as the functional loop counts it (the machine
        // takes back the count of an instruction that waits).
        if by_runs && done > 0 && stop.is_none() {
            env.counts.add_run(idx, done);
        } else {
            for op in &run[..done] {
                env.counts.add(op.inst.op);
            }
        }
        if let Some(s) = stop.take() {
            // A waiting instruction is counted (the machine takes the count back when it
            // retries it) but does not retire.
            let retired = (done - usize::from(s == Stop::Blocked)) as u64;
            n += retired;
            h.instret += retired;
            if s != Stop::Blocked {
                obs.after(h, env, pc);
            }
            return (n, Some(s));
        }
        n += done as u64;
        h.instret += done as u64;
        if !go_on || run[done - 1].inst.op == O::FenceI {
            return (n, None);
        }
    }
    (n, None)
}

/// Runs the one instruction `inst` (already fetched from `h.pc`; `None` for a word that is not
/// an instruction or lies outside the decoded code), for the timed engine: no per-call setup.
#[inline]
pub fn run_one(h: &mut Hart, env: &mut Env, inst: Option<Inst>) -> (u64, Option<Stop>) {
    let Some(inst) = inst else { return run_singly(h, env, 1) };
    env.counts.add(inst.op);
    let (retired, stop) = dispatch(h, env, &inst);
    h.instret += u64::from(retired);
    (u64::from(retired), stop)
}

/// [`run_watched`] without a watch, out of line: the functional loop's slow way (words outside
/// the decoded code, code replaced by `fence.i`) and the timed engine's undecoded words.
#[inline(never)]
fn run_singly(h: &mut Hart, env: &mut Env, budget: u64) -> (u64, Option<Stop>) {
    run_watched(h, env, budget, &mut NoWatch)
}

/// Decides, before each instruction of a slice, whether the thread pauses there (a debugger's
/// breakpoint or single step): the instruction at `h.pc` has not run, `n` have in the slice.
pub trait Watch {
    fn pause(&mut self, h: &Hart, n: u64) -> bool;
}

/// No pausing: what [`run`] uses (the check compiles away).
pub struct NoWatch;

impl Watch for NoWatch {
    #[inline(always)]
    fn pause(&mut self, _: &Hart, _: u64) -> bool {
        false
    }
}

/// [`run`] one instruction at a time, pausing where `watch` says: then it returns
/// [`Stop::Paused`] with the thread before the instruction at its PC, which runs first when
/// the thread is run again.
#[inline(always)]
pub fn run_watched<W: Watch>(h: &mut Hart, env: &mut Env, budget: u64, watch: &mut W) -> (u64, Option<Stop>) {
    let code = Arc::clone(&h.code);
    let mut n = 0;
    while n < budget {
        if watch.pause(h, n) {
            return (n, Some(Stop::Paused));
        }
        let pc = h.pc;
        let inst = match code.get(pc) {
            Some(Some(i)) => *i,
            Some(None) => {
                let w = env.mem.peek_word(pc);
                n += 1;
                h.instret += 1;
                if let Flow::Stop(s) = trap(h, env.mem, Cause::IllegalInstruction, w) {
                    return (n, Some(s));
                }
                continue;
            }
            None => match fetch_slow(env.mem, pc) {
                Ok(Some(i)) => i,
                Ok(None) => {
                    let w = env.mem.peek_word(pc);
                    n += 1;
                    h.instret += 1;
                    if let Flow::Stop(s) = trap(h, env.mem, Cause::IllegalInstruction, w) {
                        return (n, Some(s));
                    }
                    continue;
                }
                Err(_) => {
                    // Counted like an instruction (though none retires), so that a handler
                    // address with no code behind it ends at the instruction limit, not never.
                    n += 1;
                    if let Flow::Stop(s) = trap(h, env.mem, Cause::InstructionAccessFault, pc) {
                        return (n, Some(s));
                    }
                    continue;
                }
            },
        };
        env.counts.add(inst.op);
        // A stop retires its instruction (the machine updates the thread's state) but for a
        // wait. The full way (`step`, not the handlers): the slow paths are rare, and this
        // loop is the tests' reference for the handlers' fast ways.
        let stop = match step(h, env, inst) {
            Flow::Stop(s) => Some(s),
            _ => None,
        };
        if stop != Some(Stop::Blocked) {
            n += 1;
            h.instret += 1;
        }
        if stop.is_some() {
            return (n, stop);
        }
        if inst.op == O::FenceI {
            // fence.i replaced this thread's code: pick up the new copy.
            return (n, None);
        }
    }
    (n, None)
}

mod chain;
mod xrt;

pub(crate) use chain::Op;
pub use chain::run;
use chain::{Ran, dispatch};
pub use xrt::{getf, geti};

#[cfg(test)]
mod never_panic;
