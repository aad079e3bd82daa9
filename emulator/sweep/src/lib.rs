//! machrt-sweep: design-space sweeps. A sweep file names a base frame and axes over any
//! configuration key, scene, architecture, chip count or resolution (`file`); its points run
//! locally on a pool of workers, resumably, each result in a file of its own (`run`), and are
//! collected into SQLite, CSV and charts (`collect`).

pub mod collect;
pub mod file;
pub mod run;

pub use collect::{Collected, collect};
pub use file::{Point, Sweep, SweepError};
pub use run::{PointResult, run_local, run_point};
