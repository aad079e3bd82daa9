//! Assemble a kernel from a string, link it, and disassemble it, through the library API.
//!
//!     cargo run -p machrt-examples --bin assemble

use machrt_asm::link::LinkInput;
use machrt_asm::objdump::{DumpOptions, disassemble};
use machrt_asm::{LinkOptions, assemble_source, link};

const KERNEL: &str = r#"
# Each thread squares its id and stores it at squares[tid].
    .text
    .globl _start
_start:
    csrr t0, rt.tid
    mul t1, t0, t0
    la t2, squares
    slli t3, t0, 2
    add t2, t2, t3
    sw t1, 0(t2)
    li a0, 0
    li a7, SYS_EXIT
    ecall
    .bss
squares:
    .zero 4 * 4096
"#;

fn main() {
    let assembled = match assemble_source("squares.s", KERNEL) {
        Ok(a) => a,
        Err(d) => {
            eprint!("{}", d.render());
            std::process::exit(1);
        }
    };
    println!("assembled {} instructions", assembled.lines.len());
    let linked = link(&[LinkInput { name: "squares.s".into(), object: assembled.object }], &LinkOptions::default())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    println!("entry 0x{:08x}, {} bytes of ELF", linked.entry, linked.elf.len());
    print!("{}", disassemble(&linked.elf, "squares", DumpOptions::default()).expect("our own ELF"));

    // The same table drives decoding: look at one word directly.
    let word = 0x0080_650b; // rt.getf fa0, RT_HIT_T
    let inst = machrt_isa::decode(word).expect("an Xrt instruction");
    println!("0x{word:08x} is `{inst}`, timing class {}", inst.op.class().name());
}
