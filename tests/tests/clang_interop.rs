//! clang-19 objects through our linker: the executable must disassemble, in our objdump,
//! exactly as llvm-objdump disassembles it, and its sections must equal, byte for byte, what
//! ld.lld --no-relax makes of the same objects with the same memory map.

use machrt_asm::link::LinkInput;
use machrt_asm::objdump::{DumpOptions, disassemble};
use machrt_asm::{LinkOptions, ObjectFile, assemble_file, link};
use machrt_tests::{need_tools, repo_root, run_ok, scratch};
use object::{Object, ObjectSection};
use std::process::Command;

/// The documented way to compile a freestanding kernel for machrt.
fn clang_flags(model: &str) -> Vec<String> {
    [
        "--target=riscv32-unknown-elf",
        "-march=rv32imaf",
        "-mabi=ilp32f",
        "-ffp-contract=off",
        "-fno-math-errno",
        "-ffreestanding",
        "-O2",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("-mcmodel={model}")])
    .collect()
}

fn sections(bytes: &[u8]) -> Vec<(String, u64, Vec<u8>)> {
    let f = object::File::parse(bytes).expect("ELF");
    f.sections()
        .filter(|s| matches!(s.name(), Ok(".text" | ".rodata" | ".data" | ".bss")))
        .map(|s| (s.name().unwrap().to_string(), s.address(), s.data().unwrap_or(&[]).to_vec()))
        .collect()
}

#[test]
fn clang_objects_link_and_disassemble_like_llvm() {
    if !need_tools("clang_interop", &["clang-19", "llvm-objdump-19", "ld.lld-19"]) {
        return;
    }
    let dir = repo_root().join("tests/clang");
    for model in ["medlow", "medany"] {
        let work = scratch(&format!("clang-{model}"));
        let obj = work.join("kernel.o");
        run_ok(
            Command::new("clang-19").args(clang_flags(model)).arg("-c").arg(dir.join("kernel.c")).arg("-o").arg(&obj),
        );
        let start =
            assemble_file(&dir.join("start.s"), &Default::default()).unwrap_or_else(|d| panic!("{}", d.render()));
        let start_o = work.join("start.o");
        std::fs::write(&start_o, start.object.to_elf()).unwrap();
        let clang_obj = ObjectFile::from_elf(&std::fs::read(&obj).unwrap()).expect("read clang object");
        let inputs = vec![
            LinkInput { name: "start.o".into(), object: start.object },
            LinkInput { name: "kernel.o".into(), object: clang_obj },
        ];
        let linked = link(&inputs, &LinkOptions::default()).unwrap_or_else(|d| panic!("{}", d.render()));
        let exe = work.join("prog");
        std::fs::write(&exe, &linked.elf).unwrap();

        // Disassembly: ours against llvm-objdump's, line for line.
        let theirs = run_ok(Command::new("llvm-objdump-19").args(["-d", "--mattr=+m,+a,+f"]).arg(&exe));
        let theirs = String::from_utf8(theirs.stdout).unwrap();
        let ours = disassemble(&linked.elf, &exe.display().to_string(), DumpOptions::default()).unwrap();
        let (t, o): (Vec<&str>, Vec<&str>) = (theirs.lines().collect(), ours.lines().collect());
        let diffs: Vec<String> =
            t.iter().zip(&o).filter(|(a, b)| a != b).map(|(a, b)| format!("llvm:   {a}\nmachrt: {b}")).collect();
        assert!(
            diffs.is_empty() && t.len() == o.len(),
            "{model}: disassembly differs ({} vs {} lines):\n{}",
            t.len(),
            o.len(),
            diffs.join("\n")
        );
        assert!(o.len() > 100, "the kernel should disassemble to a real listing");

        // Linking: ours against ld.lld with the equivalent script.
        let lld_exe = work.join("prog.lld");
        run_ok(
            Command::new("ld.lld-19")
                .arg("--no-relax")
                .arg("-T")
                .arg(dir.join("lld-equivalent.ld"))
                .arg(&start_o)
                .arg(&obj)
                .arg("-o")
                .arg(&lld_exe),
        );
        let a = sections(&linked.elf);
        let b = sections(&std::fs::read(&lld_exe).unwrap());
        assert_eq!(a.len(), 4, "text, rodata, data and bss");
        for ((na, aa, da), (nb, ab, db)) in a.iter().zip(&b) {
            assert_eq!((na, aa), (nb, ab), "{model}: section placement differs from ld.lld");
            assert!(da == db, "{model}: {na} contents differ from ld.lld's");
        }
        println!("{model}: {} instructions disassemble as llvm-objdump's; sections equal ld.lld's", o.len());
    }
}

/// clang's own assembly output (`-S`) through our assembler gives the program clang's
/// integrated assembler gives: both linked by our linker, the sections are identical.
#[test]
fn clang_assembly_output_assembles_like_clang() {
    if !need_tools("clang_interop", &["clang-19"]) {
        return;
    }
    let dir = repo_root().join("tests/clang");
    let start = assemble_file(&dir.join("start.s"), &Default::default()).unwrap_or_else(|d| panic!("{}", d.render()));
    for model in ["medlow", "medany"] {
        let work = scratch(&format!("clang-s-{model}"));
        let mut flags = clang_flags(model);
        flags.push("-mno-relax".into());
        let (s, o) = (work.join("kernel.s"), work.join("kernel.o"));
        run_ok(Command::new("clang-19").args(&flags).arg("-S").arg(dir.join("kernel.c")).arg("-o").arg(&s));
        run_ok(Command::new("clang-19").args(&flags).arg("-c").arg(dir.join("kernel.c")).arg("-o").arg(&o));
        let ours =
            assemble_file(&s, &Default::default()).unwrap_or_else(|d| panic!("clang's -S output:\n{}", d.render()));
        let theirs = ObjectFile::from_elf(&std::fs::read(&o).unwrap()).unwrap();
        let exe = |obj: ObjectFile| {
            let inputs = vec![
                LinkInput { name: "start.o".into(), object: start.object.clone() },
                LinkInput { name: "kernel".into(), object: obj },
            ];
            link(&inputs, &LinkOptions::default()).unwrap_or_else(|d| panic!("{}", d.render()))
        };
        let (a, b) = (exe(ours.object), exe(theirs));
        for (x, y) in a.sections.iter().zip(&b.sections) {
            assert_eq!((x.name, x.addr, x.size), (y.name, y.addr, y.size), "{model}: layout");
            assert!(x.data == y.data, "{model}: {} differs between our assembly of clang -S and clang -c", x.name);
        }
    }
}

/// clang's DWARF (`-g`) through our linker: for both C kernels, the executable's line tables
/// and debug info, as llvm-dwarfdump reads them, equal those of ld.lld's link of the same
/// object (only the string table's order may differ: ld.lld merges strings), and
/// llvm-dwarfdump --verify finds no error.
#[test]
fn clang_debug_info_links_like_lld() {
    if !need_tools("clang_interop", &["clang-19", "ld.lld-19", "llvm-dwarfdump-19"]) {
        return;
    }
    let root = repo_root();
    for kernel in ["conventional", "stream"] {
        let work = scratch(&format!("clang-dwarf-{kernel}"));
        let obj = work.join("k.o");
        run_ok(
            Command::new("clang-19")
                .args(machrt_kernels::csrc::CLANG_FLAGS)
                .arg("-I")
                .arg(root.join("kernels/include"))
                .arg("-c")
                .arg(root.join(format!("kernels/c/{kernel}.c")))
                .arg("-o")
                .arg(&obj),
        );
        let object = ObjectFile::from_elf(&std::fs::read(&obj).unwrap()).unwrap();
        let linked = link(&[LinkInput { name: "k.o".into(), object }], &LinkOptions::default())
            .unwrap_or_else(|d| panic!("{}", d.render()));
        let ours = work.join("ours");
        std::fs::write(&ours, &linked.elf).unwrap();
        let theirs = work.join("lld");
        run_ok(
            Command::new("ld.lld-19")
                .arg("--no-relax")
                .arg("-T")
                .arg(root.join("tests/clang/lld-equivalent.ld"))
                .arg(&obj)
                .arg("-o")
                .arg(&theirs),
        );
        let dump = |what: &str, exe: &std::path::Path| {
            let o = run_ok(Command::new("llvm-dwarfdump-19").arg(what).arg(exe));
            String::from_utf8(o.stdout)
                .unwrap()
                .lines()
                .filter(|l| !l.contains("file format"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        for what in ["--debug-line", "--debug-info"] {
            let (a, b) = (dump(what, &ours), dump(what, &theirs));
            assert!(a.lines().count() > 100, "{kernel}: {what} is nearly empty");
            assert!(a == b, "{kernel}: {what} differs from ld.lld's");
        }
        let v = run_ok(Command::new("llvm-dwarfdump-19").arg("--verify").arg(&ours));
        assert!(String::from_utf8_lossy(&v.stdout).contains("No errors."), "{kernel}: llvm-dwarfdump --verify");
    }
}

/// Our assembler's DWARF: llvm-dwarfdump --verify accepts an object and an executable of the
/// stream kernel, and llvm-objdump -l puts each instruction under its `.s` file and line.
#[test]
fn llvm_tools_read_our_assemblers_line_tables() {
    if !need_tools("clang_interop", &["llvm-dwarfdump-19", "llvm-objdump-19"]) {
        return;
    }
    let root = repo_root();
    let work = scratch("asm-dwarf");
    let src = root.join("kernels/asm/conventional.s");
    let opts = machrt_asm::AsmOptions { include_dirs: vec![root.join("kernels/asm")] };
    let a = assemble_file(&src, &opts).unwrap_or_else(|d| panic!("{}", d.render()));
    let obj = work.join("conventional.o");
    std::fs::write(&obj, a.object.to_elf()).unwrap();
    let linked = link(&[LinkInput { name: "conventional.o".into(), object: a.object }], &LinkOptions::default())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    let exe = work.join("conventional");
    std::fs::write(&exe, &linked.elf).unwrap();
    for f in [&obj, &exe] {
        let v = run_ok(Command::new("llvm-dwarfdump-19").arg("--verify").arg(f));
        assert!(String::from_utf8_lossy(&v.stdout).contains("No errors."), "{}", f.display());
    }
    let o = run_ok(Command::new("llvm-objdump-19").args(["-dl", "--mattr=+m,+a,+f"]).arg(&exe));
    let listing = String::from_utf8(o.stdout).unwrap();
    // The first instruction conventional.s writes itself, after THREAD_SETUP (whose lines are
    // the macro's, in path.s).
    let start_line =
        std::fs::read_to_string(&src).unwrap().lines().position(|l| l.starts_with("\taddi sp, sp, -16")).unwrap() + 1;
    assert!(
        listing.contains(&format!("conventional.s:{start_line}\n")),
        "no line {start_line} of conventional.s in:\n{listing}"
    );
    assert!(listing.contains("walk.s:") && listing.contains("path.s:"), "the included files' lines");
}

/// The C kernels' `.insn` lines (machrt.h) in clang's `-S` output assemble with ours into the
/// bytes clang's integrated assembler gives: every loaded section of the two links is equal.
#[test]
fn clang_assembly_of_the_c_kernels_assembles_like_clang() {
    if !need_tools("clang_interop", &["clang-19"]) {
        return;
    }
    let root = repo_root();
    for kernel in ["conventional", "stream"] {
        let work = scratch(&format!("clang-s-{kernel}"));
        let (s, o) = (work.join("k.s"), work.join("k.o"));
        let cc = |out: &str, path: &std::path::Path| {
            run_ok(
                Command::new("clang-19")
                    .args(machrt_kernels::csrc::CLANG_FLAGS.iter().filter(|f| **f != "-g"))
                    .arg("-I")
                    .arg(root.join("kernels/include"))
                    .arg(out)
                    .arg(root.join(format!("kernels/c/{kernel}.c")))
                    .arg("-o")
                    .arg(path),
            );
        };
        cc("-S", &s);
        cc("-c", &o);
        let text = std::fs::read_to_string(&s).unwrap();
        assert!(text.matches(".insn").count() > 5, "{kernel}: the Xrt instructions are .insn lines");
        let ours = assemble_file(&s, &Default::default()).unwrap_or_else(|d| panic!("{kernel} -S:\n{}", d.render()));
        let theirs = ObjectFile::from_elf(&std::fs::read(&o).unwrap()).unwrap();
        let exe = |obj: ObjectFile| {
            link(&[LinkInput { name: "k".into(), object: obj }], &LinkOptions::default())
                .unwrap_or_else(|d| panic!("{}", d.render()))
        };
        let (a, b) = (exe(ours.object), exe(theirs));
        assert_eq!(a.sections.len(), b.sections.len());
        for (x, y) in a.sections.iter().zip(&b.sections) {
            assert_eq!((x.name, x.addr, x.size), (y.name, y.addr, y.size), "{kernel}: layout");
            assert!(x.data == y.data, "{kernel}: {} differs between our assembly of clang -S and clang -c", x.name);
        }
    }
}
