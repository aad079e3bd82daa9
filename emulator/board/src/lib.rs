//! machrt's board: the chips (threads, stream units and timing models), the deterministic
//! scheduler that runs them in rounds on host workers, the shared L3 and DRAM that the chips
//! meet once a timed round, the board configuration, and what a run reports (summaries,
//! per-instruction profiles).

pub mod config;
pub mod crew;
pub mod machine;
pub mod profile;
pub mod report;
pub mod series;
pub mod shared;
pub mod summary;

pub use config::BoardConfig;
pub use machine::{Machine, Outcome, RunStats};
