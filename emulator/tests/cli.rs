//! The `machrt` command line as a user drives it: asm, link, objdump, isa, exit statuses.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn machrt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_machrt")).args(args).current_dir(root()).output().expect("run machrt")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let d = root().join("target/test-scratch/cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn asm_then_objdump_shows_the_program() {
    let d = scratch("asm");
    let exe = d.join("gradient");
    let o = machrt(&["asm", "kernels/asm/gradient.s", "-o", exe.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let o = machrt(&["objdump", "-d", exe.to_str().unwrap()]);
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("80000000 <_start>:"), "{out}");
    assert!(out.contains("amoadd.w\ts3, t0, (s0)"), "{out}");
}

#[test]
fn objects_link_and_reassemble() {
    let d = scratch("link");
    let (a, b, exe) = (d.join("a.s"), d.join("b.s"), d.join("prog"));
    std::fs::write(&a, "\t.globl _start\n_start:\tcall f\n1:\tj 1b\n").unwrap();
    std::fs::write(&b, "\t.globl f\nf:\tli a0, 0x12345678\n\tret\n").unwrap();
    for (src, obj) in [(&a, "a.o"), (&b, "b.o")] {
        let o = machrt(&["asm", "-c", src.to_str().unwrap(), "-o", d.join(obj).to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = machrt(&[
        "link",
        d.join("a.o").to_str().unwrap(),
        d.join("b.o").to_str().unwrap(),
        "-o",
        exe.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = machrt(&["objdump", "-d", "-r", d.join("a.o").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("R_RISCV_CALL_PLT\tf"), "{}", text(&o));
    let o = machrt(&["objdump", "--reassemble", exe.to_str().unwrap()]);
    assert!(o.status.success());
    let re = d.join("re.s");
    std::fs::write(&re, &o.stdout).unwrap();
    let exe2 = d.join("prog2");
    let o = machrt(&["asm", re.to_str().unwrap(), "-o", exe2.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(std::fs::read(&exe).unwrap(), std::fs::read(&exe2).unwrap(), "the re-assembled executable is identical");
}

#[test]
fn errors_exit_non_zero_with_a_located_message() {
    let d = scratch("errors");
    let o = machrt(&["asm", "tests/bad/immediate_range.s", "-o", d.join("x").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("tests/bad/immediate_range.s:2:15") && e.contains("11 errors found"), "{e}");
    let o = machrt(&["objdump", "-d", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a valid ELF32 file"), "{}", text(&o));
    let o = machrt(&["link", "Cargo.toml", "-o", d.join("y").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let o = machrt(&["asm", "no/such/file.s", "-o", d.join("z").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read `no/such/file.s`"), "{}", text(&o));
    let o = machrt(&["asm", "-c", "a.s", "b.s", "-o", "x.o"]);
    assert_eq!(o.status.code(), Some(1));
    let o = machrt(&["objdump", "-d", "-M", "bogus", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["asm", "link", "objdump", "isa"] {
        let o = machrt(&[sub, "--help"]);
        assert!(o.status.success(), "{sub} --help");
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage: machrt"), "{sub}");
    }
    let o = machrt(&["isa"]);
    assert_eq!(String::from_utf8(o.stdout).unwrap(), std::fs::read_to_string(root().join("isa/ISA.md")).unwrap());
    assert_eq!(machrt(&["frobnicate"]).status.code(), Some(2), "clap's usage error status");
}

#[test]
fn scene_and_reference_on_the_embedded_scene() {
    let o = machrt(&["scene"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("triangles  36 (2 emitting), 8 materials") && out.contains("treelets"), "{out}");
    let d = scratch("reference");
    let png = d.join("c.png");
    let o = machrt(&["reference", "--res", "32x24", "--spp", "2", "-o", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("rays:"));
    let img = std::fs::read(&png).unwrap();
    assert_eq!(&img[1..4], b"PNG");
    for bad in [
        vec!["reference", "-o", "x.jpg"],
        vec!["reference", "--res", "12", "-o", "x.png"],
        vec!["scene", "no/such.toml"],
    ] {
        let o = machrt(&bad);
        assert_eq!(o.status.code(), Some(1), "{bad:?}: {}", text(&o));
    }
}
