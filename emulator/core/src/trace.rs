//! What a thread is doing, in words: the text of an instruction in memory, and the commit log
//! (`--trace`) of a thread run one instruction at a time.

use crate::exec::{self, Env, Stop};
use crate::hart::Hart;
use crate::memory::Memory;
use machrt_isa::format::{FormatOptions, format};
use std::io::Write;

/// The text of the instruction at `pc`, for reports.
pub fn instruction_text(mem: &Memory, pc: u32) -> String {
    let w = mem.peek_word(pc);
    match machrt_isa::decode(w) {
        Some(i) => format!("{:#010x}: {}", w, format(&i, FormatOptions { aliases: true, pc: Some(pc) })),
        None => format!("{w:#010x}: not an instruction"),
    }
}

/// Runs one instruction at a time, writing a commit-log line for each (close to Spike's
/// `--log-commits`): thread, pc, raw word, instruction text, then the register and memory
/// writes it made.
pub fn run_traced(h: &mut Hart, env: &mut Env, budget: u64) -> (u64, Option<Stop>) {
    let mut n = 0;
    while n < budget {
        let pc = h.pc;
        let (x0, f0, fflags0) = (h.x, h.f, h.fflags);
        h.last_store = None;
        let text = instruction_text(env.mem, pc);
        let (ran, stop) = exec::run(h, env, 1);
        n += ran;
        if ran == 0 && stop == Some(Stop::Blocked) {
            return (n, stop);
        }
        let mut line = format!("core {:>4}: 0x{pc:08x} ({text})", h.ids.tid);
        for (r, (now, was)) in h.x.iter().zip(&x0).enumerate().skip(1) {
            if now != was {
                line += &format!(" x{r:<2} 0x{now:08x}");
            }
        }
        for (r, (now, was)) in h.f.iter().zip(&f0).enumerate() {
            if now != was {
                line += &format!(" f{r:<2} 0x{now:08x}");
            }
        }
        if h.fflags != fflags0 {
            line += &format!(" fflags 0x{:02x}", h.fflags);
        }
        if let Some((a, size, v)) = h.last_store {
            let width = 2 * size as usize;
            line += &format!(" mem 0x{a:08x} 0x{v:0width$x}");
        }
        if h.pc != pc.wrapping_add(4) && stop.is_none() && h.csr.mepc == pc && h.pc == h.csr.mtvec & !3 {
            line += &format!(" trap mcause {}", h.csr.mcause);
        }
        let _ = writeln!(env.out, "{line}");
        if stop.is_some() {
            return (n, stop);
        }
    }
    (n, None)
}
