//! The timing models (DESIGN.md 6.3, 7): configuration, reservation calendars, tag-only
//! caches, DRAM, the per-chip engine that times each thread's instructions, and the
//! statistics, energy and profile they report. Functional code never sees time: the engine
//! asks the core to execute and only decides when.

pub mod board;
pub mod cache;
pub mod calendar;
pub mod config;
pub mod dram;
pub mod engine;
pub mod memsys;
pub mod params;
pub mod profile;
pub mod report;
pub mod slice;
pub mod stats;
pub mod streamhw;
pub mod summary;

pub use config::Fidelity;
