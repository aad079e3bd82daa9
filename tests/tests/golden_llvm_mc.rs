//! Our assembler against llvm-mc: every base instruction and pseudo-instruction form of
//! tests/golden/base.s must give the bytes (and relocation kinds) llvm-19 gave, recorded in
//! tests/golden/base.expected by tests/golden/regen-llvm-mc.sh.

use machrt_asm::assemble_file;
use machrt_asm::reloc::reloc_name;
use machrt_tests::repo_root;

#[test]
fn base_instructions_match_llvm_mc_byte_for_byte() {
    let dir = repo_root().join("tests/golden");
    let asm = assemble_file(&dir.join("base.s"), &Default::default()).unwrap_or_else(|d| panic!("{}", d.render()));
    let text = asm.object.sections.iter().find(|s| s.name == ".text").expect(".text");
    let expected = std::fs::read_to_string(dir.join("base.expected")).expect("base.expected");
    let mut checked = 0;
    let mut failures = Vec::new();
    for line in expected.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (off, rest) = line.split_once(": ").expect("offset: bytes");
        let off = usize::from_str_radix(off, 16).unwrap();
        let mut parts = rest.split_whitespace();
        let want: Vec<u8> = parts.by_ref().take(4).map(|b| u8::from_str_radix(b, 16).unwrap()).collect();
        let want_reloc = parts.next();
        let have = text.data.get(off..off + 4).unwrap_or(&[]);
        let have_reloc = text.relocs.iter().find(|r| r.offset as usize == off).map(|r| reloc_name(r.rtype));
        let src = asm
            .lines
            .iter()
            .find(|l| l.offset as usize == off)
            .map(|l| format!("{}:{}", l.file, l.line))
            .unwrap_or_default();
        if have != want.as_slice() || have_reloc.as_deref() != want_reloc {
            failures.push(format!(
                "{src} (offset 0x{off:x}): llvm-mc {want:02x?} {want_reloc:?}, machrt {have:02x?} {have_reloc:?}"
            ));
        }
        checked += 1;
    }
    assert_eq!(text.data.len(), checked * 4, "machrt emitted a different number of words");
    assert!(failures.is_empty(), "{} of {checked} words differ:\n{}", failures.len(), failures.join("\n"));
    println!("{checked} words identical to llvm-mc");
}

/// The golden file keeps up with the table: every base row and every alias is in it.
#[test]
fn golden_source_covers_every_base_instruction_and_alias() {
    let src = std::fs::read_to_string(repo_root().join("tests/golden/base.s")).unwrap();
    let used: std::collections::HashSet<&str> =
        src.lines().filter_map(|l| l.split('#').next()).filter_map(|l| l.split_whitespace().next()).collect();
    let mut missing: Vec<&str> = machrt_isa::INSTRUCTIONS
        .iter()
        .filter(|r| r.ext != machrt_isa::Extension::Xrt)
        .map(|r| r.mnemonic)
        .chain(machrt_isa::alias::ALIASES.iter().map(|a| a.mnemonic))
        .filter(|m| !used.contains(m))
        .collect();
    missing.dedup();
    assert!(missing.is_empty(), "tests/golden/base.s lacks {missing:?}; add them and run regen-llvm-mc.sh");
}
