//! Host services: what `ecall` does when the program has installed no trap handler (print,
//! exit, statistics regions; the numbers are `machrt_isa::xrt::HOST_SERVICES`).

use crate::exec::{Env, Flow, Stop};
use crate::hart::Hart;

/// Performs the service named in a7 and steps past the `ecall`.
pub fn host_service(h: &mut Hart, env: &mut Env) -> Flow {
    use std::io::Write;
    let (a0, a7) = (h.x[10], h.x[17]);
    match a7 {
        1 => {
            let _ = writeln!(env.out, "{}", a0 as i32);
        }
        2 => {
            let _ = writeln!(env.out, "{:?}", f32::from_bits(h.f[10]));
        }
        4 => {
            let mut a = a0;
            loop {
                match env.mem.load(a, 1) {
                    Ok(0) => break,
                    Ok(b) => env.out.push(b as u8),
                    Err(_) => {
                        return Flow::Stop(Stop::Fault(format!(
                            "host service print_string: the string at {a0:#010x} runs into unmapped memory at {a:#010x}"
                        )));
                    }
                }
                a = a.wrapping_add(1);
                if a.wrapping_sub(a0) > 1 << 20 {
                    return Flow::Stop(Stop::Fault(format!(
                        "host service print_string: no NUL within 1 MiB of {a0:#010x}"
                    )));
                }
            }
        }
        11 => env.out.push(a0 as u8),
        93 => return Flow::Stop(Stop::Exit(a0 as i32)),
        1000 => {
            h.regions.retain(|&(r, _)| r != a0);
            h.regions.push((a0, h.instret));
        }
        1001 => {
            if let Some(i) = h.regions.iter().position(|&(r, _)| r == a0) {
                let (_, start) = h.regions.swap_remove(i);
                *env.regions.entry(a0).or_default() += h.instret - start;
            }
        }
        n => {
            return Flow::Stop(Stop::Fault(format!(
                "ecall: unknown host service {n} in a7 (see `machrt isa`: SYS_*), and no trap handler is installed"
            )));
        }
    }
    h.pc = h.pc.wrapping_add(4);
    Flow::Next
}
