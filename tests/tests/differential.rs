//! Differential testing against QEMU: seeded random instruction sequences (see
//! machrt_tests::diffgen) run under qemu-system-riscv32 and under machrt; every register, fcsr
//! and the scratch memory must agree after every sequence.
//!
//! CI runs a subset (MACHRT_DIFF_SEQUENCES, default 2000 sequences of 40 instructions). The
//! long run: `MACHRT_DIFF_SEQUENCES=100000 cargo test --release -p machrt-tests --test differential`.

use machrt::config::BoardConfig;
use machrt::load::load_program;
use machrt::machine::{Machine, Outcome};
use machrt_asm::link::LinkInput;
use machrt_asm::{AsmOptions, LinkOptions, assemble_file, link};
use machrt_tests::{diffgen, repo_root, scratch, tools_required};
use std::path::Path;
use std::process::Command;

const QEMU: &str = "qemu-system-riscv32";

fn have_qemu() -> bool {
    let ok = Command::new(QEMU).arg("--version").output().is_ok_and(|o| o.status.success());
    if !ok {
        let msg = format!("differential: skipped, {QEMU} is missing (apt-get install -y qemu-system-misc)");
        assert!(!tools_required(), "{msg}; MACHRT_REQUIRE_TOOLS is set");
        eprintln!("{msg}");
    }
    ok
}

fn build(src: &Path, env: &str, conf: &Path) -> Vec<u8> {
    let opts = AsmOptions { include_dirs: vec![conf.to_path_buf()] };
    let inputs: Vec<LinkInput> = [src.to_path_buf(), conf.join(env)]
        .iter()
        .map(|f| LinkInput {
            name: f.display().to_string(),
            object: assemble_file(f, &opts).unwrap_or_else(|d| panic!("{}", d.render())).object,
        })
        .collect();
    link(&inputs, &LinkOptions { entry: Some("_start".into()) }).unwrap_or_else(|d| panic!("{}", d.render())).elf
}

#[test]
fn random_sequences_agree_with_qemu() {
    if !have_qemu() {
        return;
    }
    let total: usize = std::env::var("MACHRT_DIFF_SEQUENCES").ok().and_then(|v| v.parse().ok()).unwrap_or(2000);
    let per_program = 500.min(total.max(1));
    let conf = repo_root().join("tests/conformance");
    let dir = scratch("differential");
    let programs = total.div_ceil(per_program);
    let opcodes = diffgen::opcodes().len();
    for p in 0..programs {
        let seed = 0x5eed_0000 + p as u64;
        let src = dir.join(format!("seq{p}.s"));
        std::fs::write(&src, diffgen::program(seed, per_program, 40)).unwrap();
        let elf = build(&src, "env-qemu.s", &conf);
        let exe = dir.join(format!("seq{p}"));
        std::fs::write(&exe, elf).unwrap();
        // QEMU's console output has been seen cut short on a loaded machine: retry a short one.
        let mut qemu = String::new();
        let mut stderr = String::new();
        for _ in 0..3 {
            let q = Command::new("timeout")
                .args([
                    "120",
                    QEMU,
                    "-machine",
                    "virt",
                    "-cpu",
                    "rv32,c=false",
                    "-bios",
                    "none",
                    "-nographic",
                    "-kernel",
                ])
                .arg(&exe)
                .output()
                .expect("run qemu");
            qemu = String::from_utf8_lossy(&q.stdout).replace('\r', "");
            stderr = String::from_utf8_lossy(&q.stderr).into_owned();
            if qemu.lines().count() == per_program * diffgen::WORDS_PER_SEQUENCE {
                break;
            }
        }
        let program = load_program(&[src.clone(), conf.join("env-machrt.s")], std::slice::from_ref(&conf)).unwrap();
        let mut m = Machine::new(BoardConfig::default().with_threads(1).unwrap(), &program).unwrap();
        let mut out = Vec::new();
        assert_eq!(m.run(&mut out), Outcome::Exited(0), "seed {seed:#x}");
        let ours = String::from_utf8(out).unwrap();
        let words_per_seq = diffgen::WORDS_PER_SEQUENCE;
        assert_eq!(
            qemu.lines().count(),
            per_program * words_per_seq,
            "seed {seed:#x}: QEMU's output is incomplete: {stderr}"
        );
        for (i, (a, b)) in ours.lines().zip(qemu.lines()).enumerate() {
            assert_eq!(
                a,
                b,
                "seed {seed:#x}: sequence {} word {} differs (machrt {a}, QEMU {b}); source in {}",
                i / words_per_seq,
                i % words_per_seq,
                src.display()
            );
        }
        assert_eq!(ours.lines().count(), qemu.lines().count(), "seed {seed:#x}");
    }
    eprintln!(
        "differential: {} sequences x 40 instructions over {opcodes} opcodes agree with QEMU",
        programs * per_program
    );
}
