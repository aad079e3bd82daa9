//! Board configuration for functional runs: how many chips, TMs and TPs, the interleaving
//! quantum, limits, and the stream scheduler. Strict TOML (unknown keys are errors); every
//! field has a unit and a default.

use crate::stream::Order;
use serde::{Deserialize, Serialize};

/// The whole configuration (`machrt run --config BOARD.toml`).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct BoardConfig {
    pub board: Board,
    pub run: RunLimits,
    pub stream: StreamConfig,
}

/// The thread hierarchy. Defaults: Mach-RT paper, Table 1 (8 chips x 32 TMs x 16 TPs).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Board {
    /// Chips on the board (count).
    pub chips: u32,
    /// Thread multiprocessors per chip (count).
    pub tms_per_chip: u32,
    /// Thread processors per TM (count); each runs one thread.
    pub tps_per_tm: u32,
}

/// How threads interleave and when a run stops.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RunLimits {
    /// Instructions a thread runs before the next thread's turn (instructions). Results of a
    /// race-free program do not depend on it.
    pub quantum: u64,
    /// Stop the run after this many instructions in all (instructions; 0 = no limit).
    pub max_instructions: u64,
    /// Host worker threads (0 = one per available core). Chips are dealt to workers; each
    /// chip's threads stay on one worker, so a program whose chips do not race gets identical
    /// results with any number.
    pub host_threads: u32,
    /// Stack bytes per thread, carved from the stack region top-down (bytes).
    pub stack_bytes: u32,
}

/// The stream scheduler (DESIGN.md 6.2).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct StreamConfig {
    /// Treelets resident in the scene buffer at once: scene buffer / treelet size
    /// (count; default 4 MB / 64 KB = 64, Mach-RT Table 1).
    pub working_set: u32,
    /// Order in which eligible treelets enter the working set.
    pub order: Order,
    /// Rays a wavefront may hold per chip (count).
    pub max_rays: u32,
}

impl Default for Board {
    fn default() -> Self {
        Board { chips: 8, tms_per_chip: 32, tps_per_tm: 16 }
    }
}

impl Default for RunLimits {
    fn default() -> Self {
        RunLimits { quantum: 1000, max_instructions: 0, host_threads: 0, stack_bytes: 64 * 1024 }
    }
}

impl Default for StreamConfig {
    fn default() -> Self {
        StreamConfig { working_set: 64, order: Order::BreadthFirst, max_rays: 1 << 22 }
    }
}

impl BoardConfig {
    /// Reads and parses a config file; errors name the file, then the line and the key.
    pub fn load(path: &std::path::Path) -> Result<BoardConfig, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
        BoardConfig::from_toml(&text).map_err(|e| format!("error: {}: {e}", path.display()))
    }

    /// Parses TOML; errors name the line and the key.
    pub fn from_toml(text: &str) -> Result<BoardConfig, String> {
        let c: BoardConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        c.validate()?;
        Ok(c)
    }

    /// Checks values that parse but cannot run.
    pub fn validate(&self) -> Result<(), String> {
        let b = &self.board;
        if b.chips == 0 || b.tms_per_chip == 0 || b.tps_per_tm == 0 {
            return Err("board: chips, tms_per_chip and tps_per_tm must all be at least 1".into());
        }
        let threads = u64::from(b.chips) * u64::from(b.tms_per_chip) * u64::from(b.tps_per_tm);
        let stack_room = u64::from(machrt_isa::memmap::STACK_END - machrt_isa::memmap::STACK_BASE);
        if self.run.stack_bytes < 256 || !self.run.stack_bytes.is_multiple_of(16) {
            return Err(format!("run.stack_bytes = {}: must be a multiple of 16, at least 256", self.run.stack_bytes));
        }
        if threads * u64::from(self.run.stack_bytes) > stack_room {
            return Err(format!(
                "{threads} threads x {} stack bytes exceed the {stack_room:#x}-byte stack region; lower run.stack_bytes",
                self.run.stack_bytes
            ));
        }
        if self.run.quantum == 0 {
            return Err("run.quantum must be at least 1".into());
        }
        if self.stream.working_set == 0 || self.stream.max_rays == 0 {
            return Err("stream.working_set and stream.max_rays must be at least 1".into());
        }
        Ok(())
    }

    /// Total threads on the board.
    pub fn threads(&self) -> u32 {
        self.board.chips * self.board.tms_per_chip * self.board.tps_per_tm
    }

    /// A board of `n` threads: one chip, one TM of `n` TPs up to 16, then TMs of 16, then
    /// chips of 32 TMs.
    pub fn with_threads(mut self, n: u32) -> Result<BoardConfig, String> {
        if n == 0 {
            return Err("--threads must be at least 1".into());
        }
        let per_chip = 32 * 16;
        let b = &mut self.board;
        if n <= 16 {
            *b = Board { chips: 1, tms_per_chip: 1, tps_per_tm: n };
        } else if n <= per_chip {
            if !n.is_multiple_of(16) {
                return Err(format!("--threads {n}: above 16, use a multiple of 16 (TMs of 16 threads)"));
            }
            *b = Board { chips: 1, tms_per_chip: n / 16, tps_per_tm: 16 };
        } else {
            if !n.is_multiple_of(per_chip) {
                return Err(format!(
                    "--threads {n}: above {per_chip}, use a multiple of {per_chip} (chips of 32 TMs x 16)"
                ));
            }
            *b = Board { chips: n / per_chip, tms_per_chip: 32, tps_per_tm: 16 };
        }
        self.validate()?;
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_unknown_keys_and_thread_shapes() {
        let c = BoardConfig::from_toml("").unwrap();
        assert_eq!(c.threads(), 4096);
        let e = BoardConfig::from_toml("[board]\nchip = 2\n").unwrap_err();
        assert!(e.contains("chip"), "{e}");
        let c = BoardConfig::from_toml("[board]\nchips = 2\n[stream]\norder = \"depth-first\"\n").unwrap();
        assert_eq!((c.threads(), c.stream.order), (1024, Order::DepthFirst));
        assert!(BoardConfig::from_toml("[board]\nchips = 0\n").is_err());
        assert_eq!(BoardConfig::default().with_threads(1).unwrap().threads(), 1);
        assert_eq!(BoardConfig::default().with_threads(64).unwrap().board.tms_per_chip, 4);
        assert_eq!(BoardConfig::default().with_threads(2048).unwrap().board.chips, 4);
        assert!(BoardConfig::default().with_threads(40).is_err());
    }
}
