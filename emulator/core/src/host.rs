//! Host services: what `ecall` does when the program has installed no trap handler (print,
//! exit, statistics regions; the numbers are `machrt_isa::xrt::HostService`). The interpreter
//! calls in with what a service may touch and turns the answer into its own control flow.

use crate::hart::Hart;
use crate::memory::Memory;
use machrt_isa::xrt::HostService;
use std::collections::BTreeMap;
use std::io::Write;

/// What a service did.
#[derive(Clone, Debug, PartialEq)]
pub enum Served {
    /// Done; the thread goes on past the `ecall`.
    Next,
    /// The thread ends with this status.
    Exit(i32),
    /// The run must end: a bad argument or an unknown service.
    Fault(String),
}

/// Performs the service named in a7 with the thread's registers, the shared memory (strings),
/// the chip's output buffer and its statistics regions, and steps past the `ecall`.
pub fn host_service(h: &mut Hart, mem: &Memory, out: &mut Vec<u8>, regions: &mut BTreeMap<u32, u64>) -> Served {
    let (a0, a7) = (h.x[10], h.x[17]);
    let Some(service) = HostService::from_number(i64::from(a7 as i32)) else {
        return Served::Fault(format!(
            "ecall: unknown host service {a7} in a7 (see `machrt isa`: SYS_*), and no trap handler is installed"
        ));
    };
    match service {
        HostService::PrintInt => {
            let _ = writeln!(out, "{}", a0 as i32);
        }
        HostService::PrintFloat => {
            let _ = writeln!(out, "{:?}", f32::from_bits(h.f[10]));
        }
        HostService::PrintString => {
            if let Err(fault) = print_string(mem, a0, out) {
                return fault;
            }
        }
        HostService::PrintChar => out.push(a0 as u8),
        HostService::Exit => return Served::Exit(a0 as i32),
        HostService::StatsBegin => {
            h.regions.retain(|&(r, _)| r != a0);
            h.regions.push((a0, h.instret));
        }
        HostService::StatsEnd => {
            if let Some(i) = h.regions.iter().position(|&(r, _)| r == a0) {
                let (_, start) = h.regions.swap_remove(i);
                *regions.entry(a0).or_default() += h.instret - start;
            }
        }
    }
    h.pc = h.pc.wrapping_add(4);
    Served::Next
}

/// Copies the NUL-terminated string at `a0` to `out` (at most 1 MiB).
fn print_string(mem: &Memory, a0: u32, out: &mut Vec<u8>) -> Result<(), Served> {
    let mut a = a0;
    loop {
        match mem.load(a, 1) {
            Ok(0) => return Ok(()),
            Ok(b) => out.push(b as u8),
            Err(_) => {
                return Err(Served::Fault(format!(
                    "host service print_string: the string at {a0:#010x} runs into unmapped memory at {a:#010x}"
                )));
            }
        }
        a = a.wrapping_add(1);
        if a.wrapping_sub(a0) > 1 << 20 {
            return Err(Served::Fault(format!("host service print_string: no NUL within 1 MiB of {a0:#010x}")));
        }
    }
}
