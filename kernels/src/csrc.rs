//! What C kernels (kept in `kernels/c/`) are built with: the headers they include,
//! `machrt.h` (the ISA's, from `machrt_isa::cheader`) and `machrt_layout.h` (the layout's,
//! from [`crate::asm::c_header`]); `machrt` writes these beside a `.c` file it compiles, so a
//! kernel builds from any folder. The committed `kernels/include/` copies of the first two are
//! for users' own builds; tests keep them equal.

/// Every header a C kernel may include from `machrt`'s own set: (file name, text).
pub fn headers() -> Vec<(&'static str, String)> {
    vec![
        ("machrt.h", machrt_isa::cheader::c_header()),
        ("machrt_layout.h", crate::asm::c_header()),
        ("path.h", include_str!("../c/path.h").to_string()),
    ]
}

/// The flags `machrt` compiles a C kernel with (clang-19), besides `-I` and `-c`/`-o`: the
/// machine (RV32IMAF, Zicsr, hard-float ABI), no fused multiply-add (bit-exact images), no
/// `errno` from math (sqrt is one instruction), no hosted library, no linker relaxation (the
/// linker does not relax), and DWARF for source-level profiles.
pub const CLANG_FLAGS: &[&str] = &[
    "--target=riscv32-unknown-elf",
    "-march=rv32imaf_zicsr",
    "-mabi=ilp32f",
    "-O2",
    "-ffp-contract=off",
    "-fno-math-errno",
    "-ffreestanding",
    "-mno-relax",
    "-g",
];
