//! Sweep files: strict TOML naming a base frame and the axes to vary, and the points they
//! make (a grid: every combination; a list: the axes' values taken together).

use machrt_board::config::BoardConfig;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// What is wrong with a sweep file, and where (`file:line:col` when the TOML says).
#[derive(Debug, thiserror::Error)]
#[error("{location}: error: {message}")]
pub struct SweepError {
    pub location: String,
    pub message: String,
}

fn err(location: impl Into<String>, message: impl Into<String>) -> SweepError {
    SweepError { location: location.into(), message: message.into() }
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct SweepToml {
    base: Base,
    #[serde(default)]
    mode: Mode,
    #[serde(rename = "axis", default)]
    axes: Vec<AxisToml>,
    figures: Option<Vec<String>>,
}

/// The frame every point starts from.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct Base {
    /// A scene file, relative to the sweep file (the embedded Cornell box when absent).
    pub scene: Option<String>,
    #[serde(default = "default_arch")]
    pub arch: String,
    /// `WxH`, overriding the scene's.
    pub res: Option<String>,
    pub spp: Option<u32>,
    #[serde(default = "default_fidelity")]
    pub fidelity: String,
    /// A board configuration file, relative to the sweep file (the architecture's preset when
    /// absent).
    pub config: Option<String>,
    pub chips: Option<u32>,
}

fn default_arch() -> String {
    "mach-rt".into()
}

fn default_fidelity() -> String {
    "contention".into()
}

#[derive(Deserialize, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Every combination of the axes' values.
    #[default]
    Grid,
    /// The axes' values taken together, one point per position (the axes equally long).
    List,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct AxisToml {
    key: String,
    values: Vec<toml::Value>,
}

/// One axis: a frame key (`scene`, `arch`, `chips`, `res`, `spp`, `fidelity`) or any board
/// configuration key (`l3.size_bytes`), and its values.
#[derive(Debug, Clone)]
pub struct Axis {
    pub key: String,
    pub values: Vec<toml::Value>,
}

/// The frame keys an axis may name besides the board configuration's.
pub const FRAME_KEYS: [&str; 6] = ["scene", "arch", "chips", "res", "spp", "fidelity"];

/// The figures a sweep tabulates and draws when the file names none.
pub const DEFAULT_FIGURES: [&str; 3] = ["frame_time_ms", "energy_total_mj", "dram_bytes_per_ray"];

/// A parsed sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file's folder: relative paths in it start here.
    pub dir: PathBuf,
    pub base: Base,
    pub mode: Mode,
    pub axes: Vec<Axis>,
    pub figures: Vec<String>,
    /// The file's text, kept beside the results so a folder knows its sweep.
    pub text: String,
}

/// One point: its number and the value of every axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub index: usize,
    pub params: Vec<(String, toml::Value)>,
}

/// The largest number of points a sweep may have.
pub const MAX_POINTS: usize = 100_000;

fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Whether `key` names a field of the board configuration.
fn config_key(key: &str) -> bool {
    let Ok(v) = toml::Value::try_from(BoardConfig::default()) else { return false };
    key.split('.').try_fold(&v, |v, k| v.get(k)).is_some_and(|v| !v.is_table())
}

impl Sweep {
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| err(&name, format!("cannot read the sweep file: {e}")))?;
        Sweep::parse(&name, &text, path.parent().unwrap_or(Path::new("")))
    }

    pub fn parse(name: &str, text: &str, dir: &Path) -> Result<Sweep, SweepError> {
        let file: SweepToml = toml::from_str(text).map_err(|e| {
            let (l, c) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            err(format!("{name}:{l}:{c}"), e.message().trim_end())
        })?;
        let axes: Vec<Axis> = file.axes.into_iter().map(|a| Axis { key: a.key, values: a.values }).collect();
        for (i, a) in axes.iter().enumerate() {
            let here = format!("{name} (axis {}, `{}`)", i + 1, a.key);
            if !FRAME_KEYS.contains(&a.key.as_str()) && !config_key(&a.key) {
                return Err(err(
                    here,
                    format!(
                        "no such key: an axis is one of {} or a board configuration key (`machrt config` lists them)",
                        FRAME_KEYS.join(", ")
                    ),
                ));
            }
            if a.values.is_empty() {
                return Err(err(here, "an axis needs at least one value"));
            }
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(err(here, "the key has an axis already"));
            }
        }
        if file.mode == Mode::List
            && let Some(a) = axes.iter().find(|a| a.values.len() != axes[0].values.len())
        {
            return Err(err(
                name,
                format!(
                    "mode = \"list\" takes axes of one length; `{}` has {} values, `{}` {}",
                    a.key,
                    a.values.len(),
                    axes[0].key,
                    axes[0].values.len()
                ),
            ));
        }
        let count = match file.mode {
            Mode::Grid => axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.values.len())),
            Mode::List => Some(axes.first().map_or(1, |a| a.values.len())),
        };
        if count.is_none_or(|n| n > MAX_POINTS) {
            return Err(err(name, format!("the sweep has more than {MAX_POINTS} points")));
        }
        let figures = file.figures.unwrap_or_else(|| DEFAULT_FIGURES.map(String::from).to_vec());
        let known: Vec<&str> = machrt_frame::compare::COLUMNS.iter().map(|c| c.name).collect();
        if let Some(f) = figures.iter().find(|f| !known.contains(&f.as_str())) {
            return Err(err(name, format!("`figures`: no figure `{f}`; the figures are {}", known.join(", "))));
        }
        Ok(Sweep { dir: dir.to_path_buf(), base: file.base, mode: file.mode, axes, figures, text: text.to_string() })
    }

    /// The points in order: a grid varies the last axis fastest.
    pub fn points(&self) -> Vec<Point> {
        let n = match self.mode {
            Mode::Grid => self.axes.iter().map(|a| a.values.len()).product(),
            Mode::List => self.axes.first().map_or(1, |a| a.values.len()),
        };
        (0..n)
            .map(|index| {
                let mut rest = index;
                let mut params = vec![(String::new(), toml::Value::Boolean(false)); self.axes.len()];
                for (k, a) in self.axes.iter().enumerate().rev() {
                    let i = match self.mode {
                        Mode::Grid => {
                            let i = rest % a.values.len();
                            rest /= a.values.len();
                            i
                        }
                        Mode::List => index,
                    };
                    params[k] = (a.key.clone(), a.values[i].clone());
                }
                Point { index, params }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Sweep, SweepError> {
        Sweep::parse("s.toml", text, Path::new(""))
    }

    #[test]
    fn a_grid_varies_the_last_axis_fastest_and_a_list_zips() {
        let s = parse("[base]\n[[axis]]\nkey = \"chips\"\nvalues = [1, 2]\n[[axis]]\nkey = \"l3.size_bytes\"\nvalues = [0, 1048576, 4194304]\n").unwrap();
        let p = s.points();
        assert_eq!(p.len(), 6);
        assert_eq!(p[1].params[1].1, toml::Value::Integer(1048576));
        assert_eq!(p[3].params[0].1, toml::Value::Integer(2));
        let s = parse("mode = \"list\"\n[base]\n[[axis]]\nkey = \"chips\"\nvalues = [1, 2]\n[[axis]]\nkey = \"res\"\nvalues = [\"8x8\", \"16x16\"]\n").unwrap();
        let p = s.points();
        assert_eq!(p.len(), 2);
        assert_eq!(
            p[1].params,
            vec![("chips".into(), toml::Value::Integer(2)), ("res".into(), toml::Value::String("16x16".into()))]
        );
        assert_eq!(parse("[base]\n").unwrap().points().len(), 1, "no axis: the base alone");
    }

    #[test]
    fn bad_sweeps_say_where_and_what() {
        let e = parse("[base]\narch = 3\n").unwrap_err().to_string();
        assert!(e.starts_with("s.toml:2:8: error:"), "{e}");
        let e = parse("[base]\n[[axis]]\nkey = \"l3.sise\"\nvalues = [1]\n").unwrap_err().to_string();
        assert!(e.contains("axis 1, `l3.sise`") && e.contains("no such key"), "{e}");
        let e = parse("[base]\n[[axis]]\nkey = \"chips\"\nvalues = []\n").unwrap_err().to_string();
        assert!(e.contains("at least one value"), "{e}");
        let e = parse("mode = \"list\"\n[base]\n[[axis]]\nkey = \"chips\"\nvalues = [1]\n[[axis]]\nkey = \"spp\"\nvalues = [1, 2]\n").unwrap_err().to_string();
        assert!(e.contains("axes of one length"), "{e}");
        let e = parse("figures = [\"speed\"]\n[base]\n").unwrap_err().to_string();
        assert!(e.contains("no figure `speed`"), "{e}");
        let e = parse("[base]\nbogus = 1\n").unwrap_err().to_string();
        assert!(e.contains("bogus"), "{e}");
    }
}
