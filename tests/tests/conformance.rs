//! Conformance against QEMU: each program in tests/conformance runs under machrt and must print
//! exactly the signature qemu-system-riscv32 printed for it (committed as `NAME.sig`, made by
//! tests/conformance/regen-qemu.sh).

use machrt::config::BoardConfig;
use machrt::load::load_program;
use machrt::machine::{Machine, Outcome};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("conformance")
}

fn run(name: &str) -> String {
    let d = dir();
    let program = load_program(&[d.join(format!("{name}.s")), d.join("env-machrt.s")], std::slice::from_ref(&d))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let config = BoardConfig::default().with_threads(1).unwrap();
    let mut m = Machine::new(config, &program).unwrap();
    let mut out = Vec::new();
    let outcome = m.run(&mut out);
    assert_eq!(outcome, Outcome::Exited(0), "{name}");
    String::from_utf8(out).unwrap()
}

fn expected(name: &str) -> String {
    let text = std::fs::read_to_string(dir().join(format!("{name}.sig"))).unwrap();
    text.lines().filter(|l| !l.starts_with('#')).map(|l| format!("{l}\n")).collect()
}

fn check(name: &str) {
    let (ours, qemu) = (run(name), expected(name));
    assert!(!qemu.is_empty(), "{name}.sig is empty: regenerate it");
    for (i, (a, b)) in ours.lines().zip(qemu.lines()).enumerate() {
        assert_eq!(a, b, "{name}: signature word {i} differs (machrt {a}, QEMU {b})");
    }
    assert_eq!(ours.lines().count(), qemu.lines().count(), "{name}: signature lengths differ");
}

#[test]
fn integer_alu_multiply_divide_loads_and_stores() {
    check("int");
}

#[test]
fn atomics() {
    check("atomic");
}

#[test]
fn floating_point_in_every_rounding_mode_with_flags() {
    check("fp");
}

#[test]
fn traps_and_csrs() {
    check("trap");
}

#[test]
fn every_program_has_a_signature() {
    for e in std::fs::read_dir(dir()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_str().unwrap().to_string();
        if p.extension().is_some_and(|x| x == "s") && name != "common" && !name.starts_with("env-") {
            assert!(dir().join(format!("{name}.sig")).exists(), "{name}.s has no .sig: run regen-qemu.sh");
        }
    }
}
