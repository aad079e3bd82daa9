//! `.insn`: each format against the words worked out by hand, every Xrt row's `.insn` form
//! (the one `kernels/include/machrt.h` uses) against the row's mnemonic form, and bad input.

use machrt_asm::link::{LinkInput, Linked};
use machrt_asm::{LinkOptions, assemble_source, link};
use machrt_isa::cheader::insn_text;
use machrt_isa::{Extension, INSTRUCTIONS, Operand};

fn words(src: &str) -> Vec<u32> {
    let a = assemble_source("t.s", &format!("\t.globl _start\n_start:\n{src}"))
        .unwrap_or_else(|d| panic!("{}", d.render()));
    let l: Linked = link(&[LinkInput { name: "t.s".into(), object: a.object }], &LinkOptions::default())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    let s = l.sections.iter().find(|s| s.name == ".text").unwrap();
    s.data.chunks(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect()
}

fn err(src: &str) -> String {
    match assemble_source("t.s", src) {
        Ok(_) => panic!("expected an error from:\n{src}"),
        Err(d) => d.render(),
    }
}

#[test]
fn each_format_encodes_its_fields() {
    let w = words(
        "\t.insn r OP, 0, 0, a0, a1, a2\n\
         \t.insn r 0x33, 0, 32, a0, a1, a2\n\
         \t.insn r4 MADD, 7, 0, fa0, fa1, fa2, fa3\n\
         \t.insn r 0x43, 7, 0, fa0, fa1, fa2, fa3\n\
         \t.insn i OP_IMM, 0, a0, a1, -1\n\
         \t.insn i LOAD, 2, a0, 8(sp)\n\
         \t.insn i LOAD, 2, a0, (sp)\n\
         \t.insn s STORE, 2, a0, -4(sp)\n\
         \t.insn u LUI, a0, 0x12345\n\
         \t.insn 0x00000013\n\
         \t.insn 4, 0x00100073\n\
         1:\t.insn b BRANCH, 0, a0, a1, 1b\n\
         \t.insn j JAL, ra, 1b\n",
    );
    assert_eq!(
        w,
        vec![
            0x00c58533, // add a0, a1, a2
            0x40c58533, // sub a0, a1, a2
            0x68c5f543, // fmadd.s fa0, fa1, fa2, fa3 (rm 7: dyn)
            0x68c5f543, 0xfff58513, // addi a0, a1, -1
            0x00812503, // lw a0, 8(sp)
            0x00012503, // lw a0, 0(sp)
            0xfea12e23, // sw a0, -4(sp)
            0x12345537, // lui a0, 0x12345
            0x00000013, // nop
            0x00100073, // ebreak
            0x00b50063, // beq a0, a1, . (offset 0)
            0xffdff0ef, // jal ra, . - 4
        ]
    );
}

/// The `.insn` line of every Xrt row, with registers put in, is the row's own instruction.
#[test]
fn every_xrt_row_written_with_insn_is_its_mnemonic() {
    for r in INSTRUCTIONS.iter().filter(|r| r.ext == Extension::Xrt) {
        // Distinct registers per operand, of the operand's file; selectors get 3.
        let (mut insn, mut mnemonic_ops) = (insn_text(r), Vec::new());
        for (k, o) in r.operands.iter().enumerate() {
            let text = match o {
                Operand::Xd | Operand::Xs1 | Operand::Xs2 => format!("a{}", k + 1),
                Operand::Fd | Operand::Fs1 | Operand::Fs2 | Operand::Fs3 => format!("fa{}", k + 1),
                Operand::ImmI => "3".to_string(),
                other => panic!("{}: operand {other:?} has no .insn form", r.mnemonic),
            };
            insn = insn.replacen(&format!("%{k}"), &text, 1);
            mnemonic_ops.push(text);
        }
        let ours = words(&format!("\t.insn {insn}\n"));
        let theirs = words(&format!("\t{} {}\n", r.mnemonic, mnemonic_ops.join(", ")));
        assert_eq!(ours, theirs, "{}: `.insn {insn}`", r.mnemonic);
    }
}

#[test]
fn bad_insn_lines_say_what_and_where() {
    for (src, want) in [
        ("\t.insn\n", "needs a format"),
        ("\t.insn q 11, 0, 0, a0, a1, a2\n", "`q` is not an instruction format"),
        ("\t.insn ca 1, 0, a0, a1\n", "16-bit (compressed) format"),
        ("\t.insn r 11, 0, 0, a0, a1\n", "takes OPCODE, FUNCT3, FUNCT7, RD, RS1, RS2"),
        ("\t.insn r 0x0a, 0, 0, a0, a1, a2\n", "16-bit (compressed) opcode"),
        ("\t.insn r CUSTOM_9, 0, 0, a0, a1, a2\n", "`CUSTOM_9` is not a major opcode"),
        ("\t.insn r 11, 8, 0, a0, a1, a2\n", "funct3 8 is out of range: allowed 0..=7"),
        ("\t.insn r 11, 0, 128, a0, a1, a2\n", "funct7 128 is out of range"),
        ("\t.insn r 11, 0, 0, a0, q1, a2\n", "expected a register"),
        ("\t.insn r4 11, 0, 4, a0, a1, a2, a3\n", "funct2 4 is out of range"),
        ("\t.insn i 11, 0, a0, a1, 4096\n", "immediate 4096 is out of range"),
        ("\t.insn 2, 0x0001\n", "this machine's are 4 bytes long"),
        ("\t.insn 0x12\n", "not a 32-bit instruction"),
        ("\t.insn r 11, x, 0, a0, a1, a2\n", "funct3 must be a constant"),
    ] {
        let e = err(&format!("\t.globl _start\n_start:\n{src}"));
        assert!(e.contains(want), "{src:?}: want {want:?} in:\n{e}");
        assert!(e.contains("t.s:3:"), "{src:?}: the error names its line:\n{e}");
    }
}
