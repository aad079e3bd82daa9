//! C kernels: a `.c` file compiled by the stock clang-19 (`MACHRT_CLANG` names another) into
//! a relocatable object our linker takes, with machrt's headers (`machrt.h`,
//! `machrt_layout.h`, `path.h`) written beside it in a scratch folder so that it builds from
//! anywhere, and DWARF kept for source-level profiles.

use crate::error::LoadError;
use machrt_asm::ObjectFile;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};

/// The compiler `machrt` runs: `$MACHRT_CLANG`, else `clang-19`.
pub fn compiler() -> String {
    std::env::var("MACHRT_CLANG").ok().filter(|c| !c.is_empty()).unwrap_or_else(|| "clang-19".into())
}

/// A scratch folder that is removed when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch() -> Result<Scratch, LoadError> {
    static N: AtomicU64 = AtomicU64::new(0);
    let dir =
        std::env::temp_dir().join(format!("machrt-cc-{}-{}", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
    std::fs::create_dir_all(&dir).map_err(|source| LoadError::Read { path: dir.clone(), source })?;
    Ok(Scratch(dir))
}

/// Compiles one C file into an object (its own folder and `include_dirs` on the include path,
/// after machrt's headers).
pub fn compile(path: &Path, include_dirs: &[PathBuf]) -> Result<ObjectFile, LoadError> {
    std::fs::File::open(path).map_err(|source| LoadError::Read { path: path.to_path_buf(), source })?;
    let cc = compiler();
    let dir = scratch()?;
    for (name, text) in machrt_kernels::csrc::headers() {
        let p = dir.0.join(name);
        std::fs::write(&p, text).map_err(|source| LoadError::Read { path: p, source })?;
    }
    let obj = dir.0.join("kernel.o");
    let mut cmd = Command::new(&cc);
    // Lines in machrt's own headers name them as `/[machrt]/machrt.h`, not the scratch folder.
    let mut map = std::ffi::OsString::from("-fdebug-prefix-map=");
    map.push(&dir.0);
    map.push("=/[machrt]");
    cmd.args(machrt_kernels::csrc::CLANG_FLAGS).arg(map).arg("-I").arg(&dir.0);
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        cmd.arg("-I").arg(parent);
    }
    for d in include_dirs {
        cmd.arg("-I").arg(d);
    }
    cmd.arg("-c").arg(path).arg("-o").arg(&obj);
    let out = cmd.output().map_err(|e| LoadError::NoCompiler {
        path: path.to_path_buf(),
        compiler: cc.clone(),
        why: e.to_string(),
    })?;
    if !out.status.success() {
        return Err(LoadError::Compile {
            path: path.to_path_buf(),
            compiler: cc,
            output: String::from_utf8_lossy(&out.stderr).trim_end().to_string(),
        });
    }
    let bytes = std::fs::read(&obj).map_err(|source| LoadError::Read { path: obj.clone(), source })?;
    ObjectFile::from_elf(&bytes).map_err(|e| LoadError::Object { path: path.to_path_buf(), why: e.to_string() })
}
