//! The linker: symbol resolution across objects and its errors, with answers known by hand.

use machrt_asm::link::{LinkInput, Linked};
use machrt_asm::{Diagnostics, LinkOptions, ObjectFile, assemble_source, link};

fn obj(name: &str, src: &str) -> LinkInput {
    let a = assemble_source(name, src).unwrap_or_else(|d| panic!("{}", d.render()));
    // Through ELF bytes and back, as `machrt link` reads objects.
    let object = ObjectFile::from_elf(&a.object.to_elf()).expect("our own object reads back");
    LinkInput { name: name.into(), object }
}

fn try_link(inputs: &[LinkInput]) -> Result<Linked, Diagnostics> {
    link(inputs, &LinkOptions::default())
}

fn sym(l: &Linked, name: &str) -> u32 {
    l.symbols.iter().find(|s| s.0 == name).unwrap().1
}

#[test]
fn calls_across_objects_resolve() {
    let a = obj("a.o", "\t.globl _start\n_start:\tcall f\n\tj f\n");
    let b = obj("b.o", "\t.globl f\nf:\tret\n");
    let l = try_link(&[a, b]).unwrap();
    let f = sym(&l, "f");
    assert_eq!(f, 0x8000_000c);
    let t = &l.sections[0].data;
    let w = |i: usize| u32::from_le_bytes(t[i * 4..i * 4 + 4].try_into().unwrap());
    assert_eq!(w(0), 0x0000_0097); // auipc ra, 0
    assert_eq!(w(1), 0x00c0_80e7); // jalr ra, 12(ra)
    assert_eq!(w(2), 0x0040_006f); // j +4
    assert_eq!(l.entry, 0x8000_0000);
}

#[test]
fn duplicate_and_undefined_symbols_name_the_objects() {
    let a = obj("a.o", "\t.globl _start, f\n_start:\tcall g\nf:\tret\n");
    let b = obj("b.o", "\t.globl f\nf:\tret\n\tcall g\n");
    let e = try_link(&[a, b]).unwrap_err().render();
    assert!(e.contains("duplicate symbol `f`: defined in a.o and in b.o"), "{e}");
    assert!(e.contains("undefined symbol `g`, referenced by a.o, b.o"), "{e}");
}

#[test]
fn weak_definitions_yield_to_strong_ones_and_commons_merge() {
    let a = obj("a.o", "\t.globl _start\n\t.weak f\n_start:\tj f\nf:\tnop\n\t.comm buf, 8, 4\n");
    let b = obj("b.o", "\t.globl f\nf:\tret\n\t.comm buf, 64, 16\n");
    let l = try_link(&[a, b]).unwrap();
    assert_eq!(sym(&l, "f"), 0x8000_0008, "b.o's strong f wins over a.o's weak one");
    let bss = l.sections.iter().find(|s| s.name == ".bss").unwrap();
    assert_eq!(bss.size, 64, "the larger common wins");
    assert_eq!(sym(&l, "buf") % 16, 0);
    // An undefined weak reference resolves to zero.
    let c = obj("c.o", "\t.globl _start\n\t.weak maybe\n_start:\tla a0, maybe\n");
    assert!(try_link(&[c]).is_ok());
}

#[test]
fn branch_out_of_range_at_link_time() {
    let a = obj("a.o", "\t.globl _start\n_start:\tbeq a0, a1, far\n");
    let b = obj("b.o", "\t.zero 8192\n\t.globl far\nfar:\tret\n");
    let e = try_link(&[a, b]).unwrap_err().render();
    assert!(e.contains("R_RISCV_BRANCH at a.o:.text+0x0: target is 8196 bytes away"), "{e}");
}

#[test]
fn entry_option_and_missing_entry() {
    let a = obj("a.o", "\t.globl main\nmain:\tret\n");
    assert!(try_link(std::slice::from_ref(&a)).unwrap_err().render().contains("no entry point"));
    let l = link(&[a], &LinkOptions { entry: Some("main".into()) }).unwrap();
    assert_eq!(l.entry, 0x8000_0000);
}

#[test]
fn compressed_objects_are_refused() {
    let mut a = obj("a.o", "\t.globl _start\n_start:\tret\n");
    a.object.flags |= machrt_isa::memmap::EF_RISCV_RVC;
    let e = try_link(&[a]).unwrap_err().render();
    assert!(e.contains("compressed instructions") && e.contains("-march=rv32imaf"), "{e}");
}

#[test]
fn program_layout_follows_the_memory_map() {
    let a = obj(
        "a.o",
        "\t.globl _start\n_start:\tnop\n\t.rodata\nr:\t.word 1\n\t.data\nd:\t.word 2\n\t.bss\nb:\t.zero 4\n",
    );
    let l = try_link(&[a]).unwrap();
    let addrs: Vec<(&str, u32)> = l.sections.iter().filter(|s| s.size > 0).map(|s| (s.name, s.addr)).collect();
    assert_eq!(
        addrs,
        vec![(".text", 0x8000_0000), (".rodata", 0x8000_1000), (".data", 0x8000_2000), (".bss", 0x8000_2004)]
    );
}
