//! A synthetic assembly workload for throughput benchmarks: a large, realistic mix of kernel
//! code (ALU, memory, FP, branches to labels, calls, `li`/`la`, data) that both machrt and
//! llvm-mc accept, so the two can be timed on the same file.

use std::fmt::Write;

/// About `lines` lines of assembly source.
pub fn generate(lines: usize) -> String {
    let mut s = String::with_capacity(lines * 28);
    s.push_str("\t.text\n\t.globl _start\n_start:\n");
    let regs = ["a0", "a1", "a2", "a3", "a4", "a5", "t0", "t1", "t2", "s0", "s1", "s2"];
    let fregs = ["fa0", "fa1", "fa2", "fa3", "ft0", "ft1", "fs0", "fs1"];
    let mut n = 0usize;
    let mut block = 0usize;
    while n < lines {
        let _ = writeln!(s, "blk{block}:");
        for i in 0..40 {
            let (r1, r2, r3) = (regs[i % 12], regs[(i * 5 + 1) % 12], regs[(i * 7 + 3) % 12]);
            let (f1, f2, f3) = (fregs[i % 8], fregs[(i * 3 + 1) % 8], fregs[(i * 5 + 2) % 8]);
            let _ = match i % 20 {
                0 => writeln!(s, "\taddi {r1}, {r2}, {}", (i * 37) % 2000),
                1 => writeln!(s, "\tadd {r1}, {r2}, {r3}    # accumulate"),
                2 => writeln!(s, "\tlw {r1}, {}({r2})", (i * 4) % 512),
                3 => writeln!(s, "\tsw {r1}, {}(sp)", (i * 8) % 256),
                4 => writeln!(s, "\tfadd.s {f1}, {f2}, {f3}"),
                5 => writeln!(s, "\tfmul.s {f1}, {f2}, {f3}"),
                6 => writeln!(s, "\tflw {f1}, {}({r2})", (i * 4) % 256),
                7 => writeln!(s, "\tbeq {r1}, {r2}, 1f"),
                8 => writeln!(s, "\tslli {r1}, {r2}, {}", i % 31),
                9 => writeln!(s, "\tli {r1}, {}", 0x1234_5678u32.wrapping_mul(i as u32 + 1) >> 1),
                10 => writeln!(s, "1:\tmul {r1}, {r2}, {r3}"),
                11 => writeln!(s, "\tbnez {r1}, blk{block}"),
                12 => writeln!(s, "\tla {r1}, table"),
                13 => writeln!(s, "\tcall blk{}", block / 2),
                14 => writeln!(s, "\tfsw {f1}, {}(sp)", (i * 4) % 256),
                15 => writeln!(s, "\tandi {r1}, {r2}, 0xff"),
                16 => writeln!(s, "\tamoadd.w {r1}, {r2}, ({r3})"),
                17 => writeln!(s, "\tfcvt.w.s {r1}, {f1}, rtz"),
                18 => writeln!(s, "\tblt {r1}, {r2}, blk{block}"),
                _ => writeln!(s, "\tmv {r1}, {r2}"),
            };
        }
        n += 41;
        block += 1;
    }
    s.push_str("\tret\n\t.data\ntable:\n");
    for i in 0..64 {
        let _ = writeln!(s, "\t.word {}", i * 3);
    }
    s
}
