//! Run a kernel on a simulated board through the library API: assemble and link it from a
//! string, build a board of 2 chips x 2 TMs x 16 TPs, run it, then read its results out of the
//! board's memory and print what the run cost.
//!
//!     cargo run --release -p machrt-examples --bin run_threads

use machrt::config::BoardConfig;
use machrt::load::program_from_source;
use machrt::machine::{Machine, Outcome};

const KERNEL: &str = r#"
# Each thread sums 1..=tid with a loop, stores the sum at sums[tid], and adds 1 to a shared
# counter with an atomic add. Thread 0 prints a greeting through the host service.
    .text
    .globl _start
_start:
    csrr s0, rt.tid
    bnez s0, 1f
    la a0, hello
    li a7, SYS_PRINT_STRING
    ecall
1:  li t0, 0                 # sum
    mv t1, s0                # i = tid
2:  beqz t1, 3f
    add t0, t0, t1
    addi t1, t1, -1
    j 2b
3:  la t2, sums
    slli t3, s0, 2
    add t2, t2, t3
    sw t0, 0(t2)
    la t4, counter
    li t5, 1
    amoadd.w zero, t5, (t4)
    li a0, 0
    li a7, SYS_EXIT
    ecall
    .data
hello:
    .asciz "hello from thread 0\n"
    .p2align 2                # atomics need an aligned word
counter:
    .word 0
    .bss
sums:
    .zero 4 * 64
"#;

fn main() {
    let program = match program_from_source("sums.s", KERNEL) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let symbol = |name: &str| program.symbols.iter().find(|(n, _)| n == name).map(|s| s.1).expect("symbol");
    let mut config = BoardConfig::default();
    config.board.chips = 2;
    config.board.tms_per_chip = 2;
    config.board.tps_per_tm = 16;
    let mut machine = Machine::new(config, &program).expect("a valid board");
    let mut out = Vec::new();
    let outcome = machine.run(&mut out);
    print!("{}", String::from_utf8_lossy(&out));
    if outcome != Outcome::Exited(0) {
        eprintln!("the run ended otherwise: {outcome:?}");
        std::process::exit(1);
    }
    let sums = symbol("sums");
    for tid in [0u32, 1, 10, 63] {
        let got = machine.mem.peek_word(sums + 4 * tid);
        println!("sums[{tid}] = {got} (expected {})", tid * (tid + 1) / 2);
    }
    println!("counter = {}", machine.mem.peek_word(symbol("counter")));
    let stats = machine.stats();
    let (min, max) = (stats.per_thread.iter().min().unwrap(), stats.per_thread.iter().max().unwrap());
    println!(
        "{} instructions on {} threads (per thread {min}..{max}), {} pages touched",
        stats.instructions,
        machine.config.threads(),
        stats.pages
    );
}
