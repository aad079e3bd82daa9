//! Property tests: disassembly re-assembles to the same word for every encoding; the lexer,
//! parser and assembler never panic on any input; the ELF readers never panic on any bytes.

use machrt_asm::objdump::{DumpOptions, disassemble, reassemble};
use machrt_asm::{AsmOptions, ObjectFile, SourceLoader, assemble_source, assemble_with};
use machrt_isa::{FormatOptions, decode, format};
use proptest::prelude::*;
use std::path::Path;

/// Includes resolve to nothing, so arbitrary `.include` lines cannot touch the disk.
struct NoFiles;
impl SourceLoader for NoFiles {
    fn load(&self, _: &Path) -> std::io::Result<String> {
        Err(std::io::Error::new(std::io::ErrorKind::NotFound, "no files in this test"))
    }
}

fn assemble_word(line: &str) -> Result<u32, String> {
    let a = assemble_source("prop.s", &format!("\t{line}\n")).map_err(|d| d.render())?;
    let t = &a.object.sections[0];
    if t.data.len() != 4 || !t.relocs.is_empty() {
        return Err(format!("`{line}` assembled to {} bytes", t.data.len()));
    }
    Ok(u32::from_le_bytes(t.data[..4].try_into().unwrap()))
}

fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "addi",
            "li",
            "la",
            "call",
            "lw",
            "sw",
            "beq",
            "j",
            "fadd.s",
            "amoadd.w.aq",
            "csrr",
            "rt.box",
            ".text",
            ".data",
            ".word",
            ".byte",
            ".zero",
            ".align",
            ".macro",
            ".endm",
            ".rept",
            ".endr",
            ".equ",
            ".set",
            ".include",
            ".section",
            ".string",
            ".float",
            ".globl",
            "m",
            "a0",
            "sp",
            "fa0",
            "zero",
            "x31",
            "f32",
            "%hi",
            "%lo",
            "%pcrel_hi",
            "%pcrel_lo",
            "%bad",
            "1f",
            "1b",
            "1:",
            "foo:",
            "foo",
            ".",
            ",",
            "(",
            ")",
            "+",
            "-",
            "*",
            "/",
            "%",
            "<<",
            ">>",
            "~",
            "!",
            "=",
            "\\x",
            "\\@",
            ";",
            "#",
            "\"s\"",
            "'c'",
            "0x7ff",
            "-2048",
            "4096",
            "0b101",
            "077",
            "99999999999999999999",
            "1.5",
            "inf",
            "rtz",
            "iorw",
            "mstatus",
            "rt.tid",
            ".insn",
            "r4",
            "i",
            "u",
            "CUSTOM_0",
            "LOAD_FP",
            "0x0b",
        ])
        .prop_map(str::to_string),
        any::<i32>().prop_map(|v| v.to_string()),
        "[ -~]{0,6}",
    ]
}

fn soup() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::collection::vec(token(), 0..8).prop_map(|t| t.join(" ")), 0..12)
        .prop_map(|l| l.join("\n"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(3000)))]

    #[test]
    fn disassembly_reassembles_to_the_same_word(word in any::<u32>()) {
        if let Some(inst) = decode(word) {
            for aliases in [true, false] {
                let text = format(&inst, FormatOptions { aliases, pc: None }).to_string();
                prop_assert_eq!(assemble_word(&text), Ok(word), "{}", text);
            }
        }
    }

    /// `.insn WORD` is that word, for every 32-bit instruction word.
    #[test]
    fn insn_of_a_word_is_the_word(word in any::<u32>()) {
        let word = word | 3;
        prop_assert_eq!(assemble_word(&format!(".insn {word:#x}")), Ok(word));
        prop_assert_eq!(assemble_word(&format!(".insn 4, {word}")), Ok(word));
    }

    /// `.insn` with a format and any operands assembles or says why: never a panic.
    #[test]
    fn insn_lines_never_panic(format in prop::sample::select(vec!["r", "r4", "i", "s", "b", "sb", "u", "j", "uj", "ca", "q", ""]), ops in prop::collection::vec(token(), 0..9)) {
        let _ = assemble_source("insn.s", &format!("\t.insn {format} {}\n", ops.join(", ")));
    }

    #[test]
    fn assembler_never_panics_on_token_soup(src in soup()) {
        let _ = assemble_with("soup.s", &src, &NoFiles, &AsmOptions::default());
    }

    #[test]
    fn assembler_never_panics_on_arbitrary_text(src in "\\PC{0,200}") {
        let _ = assemble_with("text.s", &src, &NoFiles, &AsmOptions::default());
    }

    #[test]
    fn elf_readers_never_panic_on_damaged_files(flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8), cut in any::<prop::sample::Index>()) {
        let a = assemble_source("k.s", "\t.text\n\t.globl _start\n_start: call f\n\tla a0, d\nf:\tret\n\t.data\nd:\t.word f\n").unwrap();
        let mut bytes = a.object.to_elf();
        for (i, b) in flips {
            let k = i.index(bytes.len());
            bytes[k] ^= b;
        }
        let keep = cut.index(bytes.len() + 1);
        for b in [&bytes[..], &bytes[..keep]] {
            if let Ok(o) = ObjectFile::from_elf(b) {
                let _ = machrt_asm::link(&[machrt_asm::link::LinkInput { name: "x.o".into(), object: o }], &Default::default());
            }
            let _ = disassemble(b, "x", DumpOptions { aliases: true, relocs: true });
            let _ = reassemble(b, "x");
        }
    }
}

/// Words that decode to every row at least once, so the round trip above covers the table
/// even where random words are sparse (Xrt, system instructions).
#[test]
fn every_row_round_trips_through_text() {
    for row in machrt_isa::INSTRUCTIONS {
        let e = row.opcode.encoding();
        let word = e.bits; // every field zero
        let inst = decode(word).unwrap_or_else(|| panic!("{} with zero fields does not decode", row.mnemonic));
        for aliases in [true, false] {
            let text = format(&inst, FormatOptions { aliases, pc: None }).to_string();
            assert_eq!(assemble_word(&text), Ok(word), "{}: `{text}`", row.mnemonic);
        }
    }
}
