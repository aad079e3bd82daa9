//! `--gdb`: Debian's gdb-multiarch drives the stub in batch mode. `machrt run`: a breakpoint at
//! a label, the thread list with each thread's chip, TM and TP, a single step, registers and
//! memory, a watchpoint, a continue to the end; the program prints what it prints without a
//! debugger. `machrt render`: a breakpoint in the kernel, the ray state, a step, the end with
//! the image rendered without a debugger. Skips without gdb-multiarch unless
//! MACHRT_REQUIRE_TOOLS is set (as `.ci/run` does).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("the workspace")
}

/// A fresh, empty scratch folder.
fn scratch(name: &str) -> PathBuf {
    let d = root().join("target/test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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
	la t0, marker
	sw a4, 0(t0)
	add a0, a4, a2
	li a7, 1
	ecall
	li a7, 93
	li a0, 0
	ecall
	.data
marker:	.word 0x1234abcd
";

fn have_gdb() -> bool {
    if Command::new("gdb-multiarch").arg("--version").output().is_ok_and(|o| o.status.success()) {
        return true;
    }
    assert!(std::env::var_os("MACHRT_REQUIRE_TOOLS").is_none(), "no gdb-multiarch; MACHRT_REQUIRE_TOOLS is set");
    eprintln!("gdb: skipped, no gdb-multiarch (apt-get install -y gdb-multiarch)");
    false
}

/// Starts `machrt ARGS --gdb 127.0.0.1:0`, runs gdb-multiarch with `commands` on `elf`
/// against it; returns GDB's output, the stub's success, its stdout and stderr.
fn session(args: &[&str], elf: &Path, commands: &[&str]) -> (String, bool, String, String) {
    let mut stub = Command::new(env!("CARGO_BIN_EXE_machrt"))
        .args(args)
        .args(["--gdb", "127.0.0.1:0"])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Port 0: the stub says which port it took.
    let mut err = BufReader::new(stub.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let addr = line.split("waiting for GDB on ").nth(1).and_then(|r| r.split_whitespace().next()).unwrap().to_string();
    let mut gdb = Command::new("gdb-multiarch");
    gdb.args(["-batch", "-nx", "-ex", "set architecture riscv:rv32", "-ex", &format!("target remote {addr}")]);
    for c in commands {
        gdb.args(["-ex", c]);
    }
    let gdb = gdb.arg(elf).output().unwrap();
    let out = String::from_utf8_lossy(&gdb.stdout).to_string() + &String::from_utf8_lossy(&gdb.stderr);
    let status = stub.wait().unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let stub_out = std::io::read_to_string(stub.stdout.take().unwrap()).unwrap();
    (out, status.success(), stub_out, line + &rest)
}

#[test]
fn gdb_multiarch_breaks_steps_reads_and_continues() {
    if !have_gdb() {
        return;
    }
    let d = scratch("gdb");
    let (src, prog) = (d.join("p.s"), d.join("p"));
    std::fs::write(&src, PROGRAM).unwrap();
    let machrt = env!("CARGO_BIN_EXE_machrt");
    let o = Command::new(machrt).args(["asm", src.to_str().unwrap(), "-o", prog.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success());
    let plain = Command::new(machrt).args(["run", prog.to_str().unwrap(), "--threads", "8"]).output().unwrap();
    assert!(plain.status.success());
    let commands = [
        "break loop",
        "continue",
        "info threads",
        "stepi",
        "p/x $pc",
        "p $a0",
        "p $a2",
        "x/1wx &marker",
        "thread 5",
        "p $a2",
        "p $rt_nthreads",
        "delete",
        "watch *(int *)&marker",
        "continue",
        "delete",
        "continue",
    ];
    let (out, ok, stub_out, stub_err) =
        session(&["run", prog.to_str().unwrap(), "--threads", "8", "--quantum", "3"], &prog, &commands);
    assert!(ok, "machrt: {stub_err}\ngdb:\n{out}");
    for want in [
        "hit Breakpoint 1, loop () at",
        "p.s:9",
        "(chip 0 TM 0 TP 0)",
        "(chip 0 TM 0 TP 7)",
        "0x1234abcd",
        "Hardware watchpoint 2: *(int *)&marker",
        "Old value = 305441741",
        "New value = 15",
        "exited normally",
    ] {
        assert!(out.contains(want), "gdb's output lacks `{want}`:\n{out}");
    }
    // After one step from `loop`, the PC is the next instruction and a0 counts one; thread 5
    // (thread id 4) holds its id in a2.
    let loop_pc = out.split("Breakpoint 1 at ").nth(1).and_then(|r| r.split(':').next()).unwrap();
    let loop_pc = u32::from_str_radix(loop_pc.trim_start_matches("0x"), 16).unwrap();
    assert!(out.contains(&format!("= {:#x}", loop_pc + 4)), "{out}");
    assert!(out.contains("$2 = 1\n") && out.contains("$4 = 4\n") && out.contains("$5 = 8\n"), "{out}");
    assert_eq!(stub_out, String::from_utf8_lossy(&plain.stdout), "the debugged run prints what the plain one does");
}

/// A frame under GDB: a breakpoint in the conventional kernel (built with our assembler's
/// DWARF), the ray state and the FP registers at it, a step, and the end: the image equals
/// the one rendered without a debugger.
#[test]
fn gdb_multiarch_debugs_a_frame() {
    if !have_gdb() {
        return;
    }
    let d = scratch("gdb-frame");
    let kernel = d.join("conventional");
    let machrt = env!("CARGO_BIN_EXE_machrt");
    let o = Command::new(machrt)
        .current_dir(root())
        .args(["asm", "-I", "kernels/asm", "kernels/asm/conventional.s", "-o", kernel.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (plain, debugged) = (d.join("plain"), d.join("debugged"));
    let render = |out: &Path| -> Vec<String> {
        ["render", "--arch", "conventional", "--res", "16x16", "-q", "-o", out.to_str().unwrap()]
            .map(String::from)
            .to_vec()
    };
    let o = Command::new(machrt).current_dir(root()).args(render(&plain)).output().unwrap();
    assert!(o.status.success());
    let mut args = render(&debugged);
    args.extend(["--kernel".to_string(), kernel.to_str().unwrap().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let commands =
        ["break surface", "continue", "p $rt_hit_t", "p $fa0", "p $rt_hit_prim >= 0", "stepi", "delete", "continue"];
    let (out, ok, _, stub_err) = session(&args, &kernel, &commands);
    assert!(ok, "machrt: {stub_err}\ngdb:\n{out}");
    for want in ["hit Breakpoint 1, surface () at", "path.s:", "$3 = 1", "exited normally"] {
        assert!(out.contains(want), "gdb's output lacks `{want}`:\n{out}");
    }
    // At `surface` the hit distance is in fa0 and in the ray state alike.
    let value = |k: usize| out.split(&format!("${k} = ")).nth(1).and_then(|r| r.lines().next()).unwrap().to_string();
    assert_eq!(value(1), value(2), "{out}");
    let image = |dir: &Path| std::fs::read(dir.join("image.exr")).unwrap();
    assert!(image(&plain) == image(&debugged), "the debugged frame's image differs");
}
