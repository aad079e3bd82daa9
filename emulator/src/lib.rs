//! machrt's emulator: the functional SPMD core (thread state, sparse shared memory, the
//! interpreter, ELF loading), the chips' stream hardware, and the board that runs thousands of
//! thread processors deterministically. The `machrt` command line is built on it.

pub mod code;
pub mod config;
pub mod crew;
pub mod elf;
pub mod exec;
pub mod fpu;
pub mod frame;
pub mod hart;
pub mod host;
pub mod load;
pub mod machine;
pub mod memory;
pub mod stream;
pub mod timing;

pub use config::BoardConfig;
pub use machine::{Machine, Outcome, RunStats};
