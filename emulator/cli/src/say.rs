//! How the command line words a library's error: an error that carries its own location and
//! `error:` mark (rendered assembly diagnostics, `file:line:col: error: ...`) as it is, any
//! other after `error: `. The libraries return types; only this layer turns them into text.

use machrt::config::{BoardConfigError, UnknownPreset};
use machrt::frame::{FrameError, LoadError, UnknownArch};
use machrt::timing::config::{ConfigError, UnknownFidelity};

pub trait Say {
    fn say(&self) -> String;
}

fn plain(e: &dyn std::fmt::Display) -> String {
    format!("error: {e}")
}

impl Say for LoadError {
    fn say(&self) -> String {
        if self.is_rendered() { self.to_string() } else { plain(self) }
    }
}

impl Say for FrameError {
    fn say(&self) -> String {
        match self {
            FrameError::Kernel(e) => e.say(),
            other => plain(other),
        }
    }
}

impl Say for BoardConfigError {
    fn say(&self) -> String {
        self.to_string()
    }
}

macro_rules! plain_say {
    ($($t:ty),*) => {
        $(impl Say for $t {
            fn say(&self) -> String {
                plain(self)
            }
        })*
    };
}

plain_say!(ConfigError, UnknownPreset, UnknownArch, UnknownFidelity, machrt_kernels::layout::LayoutError);
