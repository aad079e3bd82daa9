//! Assembler throughput side by side with llvm-mc on the same generated file.
//!
//!     cargo build --release -p machrt && cargo run --release -p machrt-examples --bin asm_bench -- [LINES]
//!
//! Times `machrt asm -c` and `llvm-mc-19 -filetype=obj` as processes on the same file (best of
//! five runs each, both writing an object), and prints lines per second and their ratio.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn best_of(n: usize, mut f: impl FnMut()) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn run(cmd: &mut Command) {
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(out.status.success(), "{cmd:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn main() {
    let lines: usize = std::env::args().nth(1).map(|a| a.parse().expect("LINES is a number")).unwrap_or(1_000_000);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let dir = root.join("target/asm-bench");
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("large.s");
    let text = machrt_asm::workload::generate(lines);
    let n = text.lines().count();
    std::fs::write(&src, &text).unwrap();
    let machrt: PathBuf = root.join("target/release/machrt");
    assert!(machrt.exists(), "build it first: cargo build --release -p machrt");
    let ours =
        best_of(5, || run(Command::new(&machrt).args(["asm", "-c"]).arg(&src).arg("-o").arg(dir.join("machrt.o"))));
    let in_process = best_of(5, || {
        machrt_asm::assemble_source("large.s", &text).expect("assembles");
    });
    println!("file: {} ({n} lines, {} bytes)", src.display(), text.len());
    println!("machrt asm -c      {ours:8.3} s  {:>12.0} lines/s", n as f64 / ours);
    println!("machrt (library)   {in_process:8.3} s  {:>12.0} lines/s", n as f64 / in_process);
    match Command::new("llvm-mc-19").arg("--version").output() {
        Ok(_) => {
            let theirs = best_of(5, || {
                run(Command::new("llvm-mc-19")
                    .args(["-triple=riscv32", "-mattr=+m,+a,+f", "-filetype=obj"])
                    .arg(&src)
                    .arg("-o")
                    .arg(dir.join("llvm.o")))
            });
            println!("llvm-mc-19         {theirs:8.3} s  {:>12.0} lines/s", n as f64 / theirs);
            println!("ratio (machrt asm -c speed / llvm-mc speed): {:.2}", theirs / ours);
        }
        Err(_) => println!("llvm-mc-19 not found: apt-get install -y llvm-19 for the comparison"),
    }
}
