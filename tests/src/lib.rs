//! Helpers shared by the end-to-end tests: paths into the repository, the `machrt` binary, and
//! optional external tools (llvm-mc, clang-19) that tests use when present.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ sits in the repository").to_path_buf()
}

/// Whether an external tool can be run; tests that need one skip with a message when not.
pub fn have_tool(name: &str) -> bool {
    Command::new(name).arg("--version").output().is_ok_and(|o| o.status.success())
}

/// Every `.s` file under `dir`, recursively, sorted.
pub fn asm_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else { return out };
    for e in rd.flatten() {
        let p = e.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name == "target" || name.starts_with('.') {
            continue;
        }
        if p.is_dir() {
            out.extend(asm_files(&p));
        } else if p.extension().is_some_and(|x| x == "s") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// A fresh scratch folder under the target directory.
pub fn scratch(name: &str) -> PathBuf {
    let d = repo_root().join("target").join("test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// Whether tests must fail rather than skip when an external tool is missing (set by .ci/run).
pub fn tools_required() -> bool {
    std::env::var_os("MACHRT_REQUIRE_TOOLS").is_some()
}

/// Checks for tools; `false` means the caller should skip (after a message), and a missing
/// tool under `MACHRT_REQUIRE_TOOLS` is a failure.
pub fn need_tools(test: &str, tools: &[&str]) -> bool {
    let missing: Vec<&str> = tools.iter().copied().filter(|t| !have_tool(t)).collect();
    if missing.is_empty() {
        return true;
    }
    let msg = format!("{test}: skipped, missing {} (apt-get install -y clang-19 lld-19 llvm-19)", missing.join(", "));
    assert!(!tools_required(), "{msg}; MACHRT_REQUIRE_TOOLS is set");
    eprintln!("{msg}");
    false
}

/// Runs a command, panicking with its output when it fails.
pub fn run_ok(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
pub mod diffgen;
