//! machrt as one library: the layers under the `machrt` command line, re-exported under the
//! names users and the examples know (`machrt::frame::simulate`, `machrt::machine::Machine`,
//! `machrt::timing::Fidelity`). Each layer is its own crate (ARCHITECTURE.md).

pub use machrt_board::{BoardConfig, Machine, Outcome, RunStats};
pub use machrt_board::{config, crew, machine, profile, shared, summary};
pub use machrt_core::{code, elf, exec, fpu, hart, host, memory, stream, trace};
pub use machrt_frame as frame;
pub use machrt_frame::load;
pub use machrt_timing as timing;
