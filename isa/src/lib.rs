//! machrt-isa: the one instruction table of the machrt thread processors (RV32IMAF + Zicsr +
//! machine mode + the Xrt ray-tracing extension) and everything derived from it.

pub mod alias;
pub mod cheader;
pub mod csr;
pub mod doc;
pub mod encoding;
pub mod format;
pub mod fxhash;
pub mod intersect;
pub mod memmap;
pub mod reg;
pub mod table;
pub mod xrt;

pub use encoding::{EncodeError, ImmKind, Inst, decode, encode};
pub use format::{FormatOptions, Text, format};
pub use table::{Extension, Field, INSTRUCTIONS, InstrSpec, Opcode, Operand, TimingClass};

/// Looks up a row by its base mnemonic (without `.aq`/`.rl` suffixes).
pub fn opcode_by_mnemonic(mnemonic: &str) -> Option<Opcode> {
    INSTRUCTIONS.iter().find(|r| r.mnemonic == mnemonic).map(|r| r.opcode)
}

/// Cases each never-panic harness of the workspace runs: `default`, or `MACHRT_FUZZ_CASES`
/// for a long search (README, "How it is checked").
pub fn fuzz_cases(default: u32) -> u32 {
    std::env::var("MACHRT_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}
