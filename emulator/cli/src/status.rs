//! The exit-status contract every subcommand keeps (README, "Exit statuses"): 0 success, 1 bad
//! input (a file, a configuration, a scene, a program's text), 2 a bad command line (clap's own
//! errors and values that no file could fix), 125 the simulated program failed (a trap, a
//! deadlock, the instruction limit, an image that differs from the reference). `machrt run`
//! otherwise exits with the program's own status.

use std::process::ExitCode;

pub const INPUT: u8 = 1;
pub const USAGE: u8 = 2;
pub const PROGRAM_FAILED: u8 = 125;

/// Why a subcommand failed, with the message to print (already worded, `error: ...`).
#[derive(Debug)]
pub enum Failure {
    Input(String),
    Usage(String),
    Program(String),
}

impl Failure {
    pub fn status(&self) -> u8 {
        match self {
            Failure::Input(_) => INPUT,
            Failure::Usage(_) => USAGE,
            Failure::Program(_) => PROGRAM_FAILED,
        }
    }

    /// Prints the message and gives the status.
    pub fn exit(self) -> ExitCode {
        let status = self.status();
        let (Failure::Input(m) | Failure::Usage(m) | Failure::Program(m)) = self;
        eprintln!("{m}");
        ExitCode::from(status)
    }
}

/// Most failures are the input's: a file that cannot be read or does not parse.
impl From<String> for Failure {
    fn from(m: String) -> Failure {
        Failure::Input(m)
    }
}

/// A bad command-line value.
pub fn usage(m: impl Into<String>) -> Failure {
    Failure::Usage(m.into())
}

/// A frame's failure: the kernel's run is the simulated program failing; a board that cannot
/// run or a scene that does not fit is the input's.
pub fn frame_failure(e: machrt::frame::FrameError) -> Failure {
    use crate::say::Say;
    match e {
        machrt::frame::FrameError::Run { .. }
        | machrt::frame::FrameError::Kernel(_)
        | machrt::frame::FrameError::Differs { .. } => Failure::Program(e.say()),
        _ => Failure::Input(e.say()),
    }
}

/// Exit status for a whole subcommand's result.
pub fn finish(r: Result<ExitCode, Failure>) -> ExitCode {
    r.unwrap_or_else(Failure::exit)
}
