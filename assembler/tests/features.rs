//! The assembler's features, each checked against an answer worked out by hand.

use machrt_asm::link::{LinkInput, Linked};
use machrt_asm::{AsmOptions, LinkOptions, SourceLoader, assemble_source, assemble_with, link};
use std::collections::HashMap;
use std::path::Path;

fn exe(src: &str) -> Linked {
    let a = assemble_source("t.s", src).unwrap_or_else(|d| panic!("{}", d.render()));
    link(&[LinkInput { name: "t.s".into(), object: a.object }], &LinkOptions::default())
        .unwrap_or_else(|d| panic!("{}", d.render()))
}

fn words(l: &Linked, section: &str) -> Vec<u32> {
    let s = l.sections.iter().find(|s| s.name == section).unwrap();
    s.data.chunks(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect()
}

fn sym(l: &Linked, name: &str) -> u32 {
    l.symbols.iter().find(|s| s.0 == name).unwrap_or_else(|| panic!("no symbol {name}")).1
}

fn err(src: &str) -> String {
    match assemble_source("t.s", src) {
        Ok(_) => panic!("expected an error from:\n{src}"),
        Err(d) => d.render(),
    }
}

const START: &str = "\t.globl _start\n_start:\n";

#[test]
fn li_expands_like_gnu_as() {
    let l = exe(&format!(
        "{START}\tli a0, 5\n\tli a0, 0x12345678\n\tli a0, 0x800\n\tli a0, -1\n\tli a0, 0x80000000\n\tli a0, 0xfffff000\n"
    ));
    assert_eq!(
        words(&l, ".text"),
        vec![
            0x00500513, // addi a0, zero, 5
            0x12345537, 0x67850513, // lui a0, 0x12345; addi a0, a0, 0x678
            0x00001537, 0x80050513, // lui a0, 1; addi a0, a0, -2048 (GNU as; llvm-mc picks li+slli)
            0xfff00513, // addi a0, zero, -1
            0x80000537, // lui a0, 0x80000
            0xfffff537, // lui a0, 0xfffff
        ]
    );
    assert!(err(&format!("{START}\tli a0, 0x100000000\n")).contains("out of range"));
}

#[test]
fn local_labels_expressions_and_dot() {
    let l = exe(&format!(
        "{START}1:\tj 1f\n\tj 1b\n1:\tbeq a0, a1, 2f\n2:\taddi a0, a0, (3 + 4) * 2 - 1 << 1\n\tj . + 8\n\tnop\n"
    ));
    let w = words(&l, ".text");
    assert_eq!(w[0], 0x0080006f); // j +8
    assert_eq!(w[1], 0xffdff06f); // j -4
    assert_eq!(w[2], 0x00b50263); // beq +4
    assert_eq!(w[3], 0x01a50513); // addi a0, a0, 26: C precedence, (13) << 1
    assert_eq!(w[4], 0x0080006f); // j . + 8
}

#[test]
fn hi_lo_and_pcrel_resolve_at_link_time() {
    let l = exe(&format!(
        "{START}\tlui a0, %hi(value)\n\tlw a1, %lo(value)(a0)\n1:\tauipc a2, %pcrel_hi(value)\n\taddi a2, a2, %pcrel_lo(1b)\n\tla a3, value\n\t.data\n\t.zero 0x7fc\nvalue:\t.word 42\n"
    ));
    let v = sym(&l, "value");
    assert_eq!(v, 0x8000_1000 + 0x7fc);
    let w = words(&l, ".text");
    let hi = (v + 0x800) & 0xffff_f000;
    let lo = v.wrapping_sub(hi) & 0xfff;
    assert_eq!(w[0], hi | 0x537);
    assert_eq!(w[1], (lo << 20) | 0x52583);
    let pc = 0x8000_0008u32;
    let off = v - pc;
    assert_eq!(w[2], ((off + 0x800) & 0xffff_f000) | 0x617);
    assert_eq!(w[3] >> 20, (off.wrapping_sub((off + 0x800) & 0xffff_f000)) & 0xfff);
}

#[test]
fn data_directives_and_alignment() {
    let l = exe(&format!(
        "{START}\tnop\n\t.p2align 4\n\tnop\n\t.data\n\t.byte 1, 2\n\t.half 0x304\n\t.word 0x08070605, sym\n\t.float 1.5\n\t.string \"a\\tb\"\n\t.balign 4\n\t.ascii \"x\"\n\t.zero 3, 0xee\n\t.equ K, 4 * 4\n\t.word K, fwd\n\t.equ fwd, K + 1\nsym:\n"
    ));
    // Code is padded with nops up to the alignment.
    assert_eq!(words(&l, ".text"), vec![0x13, 0x13, 0x13, 0x13, 0x13]);
    let d = &l.sections.iter().find(|s| s.name == ".data").unwrap().data;
    let addr_sym = sym(&l, "sym");
    let mut want = vec![1u8, 2, 4, 3, 5, 6, 7, 8];
    want.extend(addr_sym.to_le_bytes());
    want.extend(1.5f32.to_le_bytes());
    want.extend(b"a\tb\0");
    want.extend([b'x', 0xee, 0xee, 0xee]);
    want.extend(16u32.to_le_bytes());
    want.extend(17u32.to_le_bytes());
    assert_eq!(d, &want);
}

#[test]
fn set_keeps_the_value_of_its_point_of_use() {
    let l = exe(&format!("{START}\t.set n, 1\n\taddi a0, a0, n\n\t.set n, n + 1\n\taddi a0, a0, n\n"));
    assert_eq!(words(&l, ".text"), vec![0x00150513, 0x00250513]);
}

struct Files(HashMap<&'static str, &'static str>);
impl SourceLoader for Files {
    fn load(&self, p: &Path) -> std::io::Result<String> {
        let name = p.file_name().unwrap().to_str().unwrap();
        self.0.get(name).map(|s| s.to_string()).ok_or_else(|| std::io::ErrorKind::NotFound.into())
    }
}

#[test]
fn macros_with_defaults_counter_and_includes() {
    let files = Files(HashMap::from([(
        "m.s",
        ".macro addk rd, k=1\n\taddi \\rd, \\rd, \\k\n.endm\n.macro lbl\nl\\@:\tnop\n.endm\n",
    )]));
    let src =
        format!("\t.include \"m.s\"\n{START}\taddk a0\n\taddk a1, 7\n\tlbl\n\tlbl\n\t.rept 2\n\taddk a2, 2\n\t.endr\n");
    let a = assemble_with("t.s", &src, &files, &AsmOptions::default()).unwrap_or_else(|d| panic!("{}", d.render()));
    let t = &a.object.sections[0].data;
    let w: Vec<u32> = t.chunks(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    assert_eq!(w, vec![0x00150513, 0x00758593, 0x13, 0x13, 0x00260613, 0x00260613]);
    let e = match assemble_with("t.s", "\t.include \"m.s\"\n\taddk a0, 1, 2\n\taddk\n", &files, &AsmOptions::default())
    {
        Err(d) => d.render(),
        Ok(_) => panic!("arity errors expected"),
    };
    assert!(e.contains("macro `addk` takes 2 arguments, but 3 were given"), "{e}");
    assert!(e.contains("macro `addk` is missing argument `rd`"), "{e}");
    assert!(e.contains("2 errors found"), "{e}");
}

#[test]
fn several_errors_are_reported_in_one_run_with_locations() {
    let e = err(
        "\taddd a0, a1, a2\n\taddi a0, a1, 5000\n\tadd a0, a1, q9\n\tj nowhere_local\n\t.wrod 1\n\tbeq a0, a1, 1b\n",
    );
    for want in [
        "t.s:1:2",
        "unknown mnemonic `addd`",
        "did you mean `add`?",
        "t.s:2:15",
        "immediate 5000 is out of range: allowed -2048..=2047",
        "`q9` is not an integer register",
        "unknown directive `.wrod`",
        "did you mean `.word`?",
        "refers back to local label 1",
        "5 errors found",
    ] {
        assert!(e.contains(want), "missing `{want}` in:\n{e}");
    }
}

#[test]
fn sections_push_pop_previous_and_bss() {
    let l = exe(&format!(
        "{START}\tnop\n\t.pushsection .rodata\nro:\t.word 7\n\t.popsection\n\tnop\n\t.section .bss\nb:\t.zero 8\n\t.previous\n\tnop\n\t.comm c, 16, 8\n"
    ));
    assert_eq!(words(&l, ".text").len(), 3);
    assert_eq!(words(&l, ".rodata"), vec![7]);
    let bss = l.sections.iter().find(|s| s.name == ".bss").unwrap();
    assert_eq!(bss.size, 8 + 16);
    assert_eq!(sym(&l, "c") % 8, 0);
    assert!(err("\t.bss\n\t.word 1\n").contains("only zeros can go into `.bss`"));
    assert!(assemble_source("t.s", "\t.bss\n\t.word 0\n").is_ok(), "zeros are allowed, as compilers emit them");
}

#[test]
fn xrt_instructions_assemble() {
    let l = exe(&format!(
        "{START}\trt.box t0, a1\n\trt.getf fa0, RT_HIT_T\n\trt.tri a0, a1, a2\n\trt.fetch a0\n\trt.sync zero\n"
    ));
    let w = words(&l, ".text");
    assert_eq!(w[0], 0x0005b28b); // rt.box: funct3 011, rs1 a1, rd t0, custom-0
    assert_eq!(w[1], 0x0080650b); // rt.getf fa0, 8
    assert_eq!(w[3], 0x0000052b); // rt.fetch a0: custom-1
}

#[test]
fn a_huge_zero_fill_is_an_error_not_an_allocation() {
    let e = err("\t.data\n\t.zero 0x7fffffffffffffff\n");
    assert!(e.contains(":2:") && e.contains("at most 268435456 bytes"), "{e}");
    // Sections without contents may span the address space, not more.
    let e = err("\t.bss\n\t.zero 0x100000000\n\t.zero 1\n");
    assert!(e.contains(":3:") && e.contains("`.bss`"), "{e}");
}

#[test]
fn pathological_expressions_are_errors_not_stack_overflows() {
    // Each would recurse once per token in the parser, the folder or the tree's drop.
    let parens = format!("{START}\tli a0, {}1{}\n", "(".repeat(10_000), ")".repeat(10_000));
    assert!(err(&parens).contains("nested more than 64 deep"), "{}", err(&parens));
    let minus = format!("{START}\tli a0, {}1\n", "-".repeat(100_000));
    assert!(err(&minus).contains("nested more than 64 deep"));
    let chain = format!("{START}\tli a0, 1{}\n", "+1".repeat(100_000));
    assert!(err(&chain).contains("more than 256 operators"), "{}", err(&chain));
    let rept = format!("\t.rept {}1{}\n\tnop\n\t.endr\n", "(".repeat(10_000), ")".repeat(10_000));
    assert!(err(&rept).contains("nested more than 64 deep"));
}

#[test]
fn expressions_at_the_limits_assemble_on_a_small_stack() {
    // 1 + 256 ones, and 64 levels of parentheses, on a test thread's 2 MiB stack.
    let l = exe(&format!("{START}\t.word 1{}\n\t.word {}7{}\n", "+1".repeat(256), "(".repeat(63), ")".repeat(63)));
    assert_eq!(&words(&l, ".text")[..2], &[257, 7]);
}

#[test]
fn deep_definition_chains_and_error_floods_stay_readable() {
    let mut src = format!("{START}\t.set s0, later\n");
    for i in 1..=2000 {
        src += &format!("\t.set s{i}, s{}+1\n", i - 1);
    }
    src += "\tli a0, s2000\nlater:\tnop\n";
    let e = err(&src);
    assert!(e.contains("or nest more than 32 deep"), "{e}");
    assert!(e.ends_with("(the first 50 shown)\n"), "{}", &e[e.len() - 200..]);
    assert_eq!(e.matches("\nerror: ").count() + 1, 51, "fifty diagnostics and the count");
}
