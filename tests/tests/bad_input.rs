//! Wrong programs and the exact diagnostics they must produce: each tests/bad/NAME.s has a
//! golden tests/bad/NAME.err. Refresh the golden files with `MACHRT_BLESS=1 cargo test`
//! after checking the new text by eye.

use machrt_asm::link::LinkInput;
use machrt_asm::{LinkOptions, assemble_file, link};
use machrt_tests::repo_root;
use std::path::Path;

/// What `machrt asm FILE -o OUT` reports (assembler errors, else linker errors).
fn diagnostics(rel: &Path) -> String {
    match assemble_file(rel, &Default::default()) {
        Err(d) => d.render(),
        Ok(a) => {
            match link(&[LinkInput { name: rel.display().to_string(), object: a.object }], &LinkOptions::default()) {
                Err(d) => d.render(),
                Ok(_) => "(no errors)\n".into(),
            }
        }
    }
}

#[test]
fn wrong_programs_give_the_golden_diagnostics() {
    let root = repo_root();
    std::env::set_current_dir(&root).unwrap();
    let bless = std::env::var_os("MACHRT_BLESS").is_some();
    let mut files: Vec<_> = std::fs::read_dir("tests/bad")
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "s"))
        .collect();
    files.sort();
    assert!(files.len() >= 8);
    let mut failures = Vec::new();
    for s in &files {
        let got = diagnostics(s);
        assert!(!got.contains("(no errors)"), "{} assembled and linked cleanly", s.display());
        let golden = s.with_extension("err");
        if bless {
            std::fs::write(&golden, &got).unwrap();
        }
        let want = std::fs::read_to_string(&golden).unwrap_or_default();
        if got != want {
            failures.push(format!("{}:\n--- expected ({})\n{want}\n--- got\n{got}", s.display(), golden.display()));
        }
    }
    assert!(failures.is_empty(), "{}\nrefresh with MACHRT_BLESS=1 after checking the text", failures.join("\n"));
}
