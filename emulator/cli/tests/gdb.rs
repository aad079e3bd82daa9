//! `machrt run --gdb`: Debian's gdb-multiarch drives the stub in batch mode: a breakpoint at a
//! label, the thread list with each thread's chip, TM and TP, a single step, registers and
//! memory, a continue to the end; the program prints what it prints without a debugger.
//! Skips without gdb-multiarch unless MACHRT_REQUIRE_TOOLS is set (as `.ci/run` does).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("the workspace")
}

/// Eight threads each count to 5 and print their sum with their thread id (host service 1).
const PROGRAM: &str = "
	.globl _start
_start:
	li a0, 0
	li a1, 5
	csrr a2, mhartid
	li a4, 0
loop:
	addi a0, a0, 1
	add a4, a4, a0
	blt a0, a1, loop
done:
	add a0, a4, a2
	li a7, 1
	ecall
	li a7, 93
	li a0, 0
	ecall
	.data
marker:	.word 0x1234abcd
";

#[test]
fn gdb_multiarch_breaks_steps_reads_and_continues() {
    if !Command::new("gdb-multiarch").arg("--version").output().is_ok_and(|o| o.status.success()) {
        assert!(std::env::var_os("MACHRT_REQUIRE_TOOLS").is_none(), "no gdb-multiarch; MACHRT_REQUIRE_TOOLS is set");
        eprintln!("gdb: skipped, no gdb-multiarch (apt-get install -y gdb-multiarch)");
        return;
    }
    let d = root().join("target/test-scratch/gdb");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let (src, prog) = (d.join("p.s"), d.join("p"));
    std::fs::write(&src, PROGRAM).unwrap();
    let machrt = env!("CARGO_BIN_EXE_machrt");
    let o = Command::new(machrt).args(["asm", src.to_str().unwrap(), "-o", prog.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success());
    let plain = Command::new(machrt).args(["run", prog.to_str().unwrap(), "--threads", "8"]).output().unwrap();
    assert!(plain.status.success());
    // Port 0: the stub says which port it took.
    let mut stub = Command::new(machrt)
        .args(["run", prog.to_str().unwrap(), "--threads", "8", "--quantum", "3", "--gdb", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(stub.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let addr = line.split("waiting for GDB on ").nth(1).and_then(|r| r.split_whitespace().next()).unwrap().to_string();
    let gdb = Command::new("gdb-multiarch")
        .args(["-batch", "-nx", "-ex", "set architecture riscv:rv32", "-ex", &format!("target remote {addr}")])
        .args(["-ex", "break loop", "-ex", "continue", "-ex", "info threads", "-ex", "stepi", "-ex", "p/x $pc"])
        .args(["-ex", "p $a0", "-ex", "p $a2", "-ex", "x/1wx &marker", "-ex", "thread 5", "-ex", "p $a2"])
        .args(["-ex", "delete", "-ex", "continue"])
        .arg(&prog)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&gdb.stdout).to_string() + &String::from_utf8_lossy(&gdb.stderr);
    let status = stub.wait().unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let stub_out = std::io::read_to_string(stub.stdout.take().unwrap()).unwrap();
    assert!(status.success(), "machrt: {line}{rest}\ngdb:\n{out}");
    for want in [
        "hit Breakpoint 1, loop () at",
        "p.s:9",
        "(chip 0 TM 0 TP 0)",
        "(chip 0 TM 0 TP 7)",
        "0x1234abcd",
        "exited normally",
    ] {
        assert!(out.contains(want), "gdb's output lacks `{want}`:\n{out}");
    }
    // After one step from `loop`, the PC is the next instruction and a0 counts one; thread 5
    // (thread id 4) holds its id in a2.
    let loop_pc = out.split("Breakpoint 1 at ").nth(1).and_then(|r| r.split(':').next()).unwrap();
    let loop_pc = u32::from_str_radix(loop_pc.trim_start_matches("0x"), 16).unwrap();
    assert!(out.contains(&format!("= {:#x}", loop_pc + 4)), "{out}");
    assert!(out.contains("$2 = 1\n") && out.contains("$4 = 4\n"), "{out}");
    assert_eq!(stub_out, String::from_utf8_lossy(&plain.stdout), "the debugged run prints what the plain one does");
}
