//! asm -> ELF -> `objdump --reassemble` -> asm gives identical bytes, for every .s file in the
//! repository that assembles (the wrong programs of tests/bad are the exception by design).

use machrt_asm::link::{LinkInput, Linked};
use machrt_asm::objdump::reassemble;
use machrt_asm::object_file::SymSection;
use machrt_asm::{LinkOptions, assemble_file, assemble_source, link};
use machrt_tests::{asm_files, repo_root};

fn link_with_stubs(name: &str, obj: machrt_asm::ObjectFile) -> Linked {
    // Give every undefined symbol (and `_start`, when missing) a definition, so that files
    // which are libraries or reference external code still make an executable.
    let mut stub = String::from("\t.data\n");
    let defined = |n: &str| obj.symbols.iter().any(|s| s.name == n && !matches!(s.section, SymSection::Undefined));
    for s in &obj.symbols {
        if matches!(s.section, SymSection::Undefined) && !machrt_asm::link::is_linker_symbol(&s.name) {
            stub.push_str(&format!("\t.globl {0}\n{0}:\t.word 0\n", s.name));
        }
    }
    if !defined("_start") {
        stub.push_str("\t.text\n\t.globl _start\n_start:\tnop\n");
    }
    let stub = assemble_source("stub.s", &stub).unwrap_or_else(|d| panic!("{}", d.render()));
    let inputs =
        vec![LinkInput { name: name.into(), object: obj }, LinkInput { name: "stub.s".into(), object: stub.object }];
    link(&inputs, &LinkOptions::default()).unwrap_or_else(|d| panic!("{name}: {}", d.render()))
}

#[test]
fn every_repository_source_round_trips_through_the_disassembler() {
    let root = repo_root();
    let mut checked = 0;
    for path in asm_files(&root) {
        let rel = path.strip_prefix(&root).unwrap().display().to_string();
        if rel.starts_with("tests/bad/") {
            continue;
        }
        let first = assemble_file(&path, &Default::default())
            .unwrap_or_else(|d| panic!("{rel} does not assemble:\n{}", d.render()));
        let exe = link_with_stubs(&rel, first.object);
        let source = reassemble(&exe.elf, &rel).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let again = assemble_source(&format!("{rel} (reassembled)"), &source)
            .unwrap_or_else(|d| panic!("{rel}: the reassembled source does not assemble:\n{}\n{source}", d.render()));
        let inputs = vec![LinkInput { name: "reassembled".into(), object: again.object }];
        let exe2 = link(&inputs, &LinkOptions::default()).unwrap_or_else(|d| panic!("{rel}: {}", d.render()));
        assert_eq!(exe.sections.len(), exe2.sections.len());
        for (a, b) in exe.sections.iter().zip(&exe2.sections) {
            assert_eq!((a.name, a.addr, a.size), (b.name, b.addr, b.size), "{rel}: section layout changed");
            if let Some(i) = a.data.iter().zip(&b.data).position(|(x, y)| x != y) {
                panic!("{rel}: {} differs at 0x{:x}\n{source}", a.name, a.addr as usize + i);
            }
        }
        assert_eq!(exe.entry, exe2.entry, "{rel}: entry moved");
        checked += 1;
    }
    assert!(checked >= 3, "expected the repository's kernels, examples and golden files; found {checked}");
    println!("{checked} files round-trip");
}
