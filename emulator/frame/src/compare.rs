//! The architecture comparison (the Mach-RT paper's Table 2 for any scene): one prepared scene
//! simulated on several architectures and chip counts at a timed fidelity, each image checked
//! bit for bit against the host reference, and each run's row of frame time, rays/s, energy
//! by component, bandwidth, cache lines, bytes per ray and issue rate, as JSON, CSV and
//! markdown.

use crate::{Arch, FrameError, FrameOptions, kernel_program, report, simulate_observed};
use machrt_board::config::BoardConfig;
use machrt_kernels::Prepared;
use machrt_timing::Fidelity;
use serde_json::{Value, json};

/// The table's columns: (header, which is also the key in a run's row, unit).
pub const COLUMNS: [(&str, &str); 16] = [
    ("arch", ""),
    ("chips", ""),
    ("frame_time_ms", "ms"),
    ("rays_per_second", "rays/s"),
    ("energy_compute_mj", "mJ"),
    ("energy_on_chip_memory_mj", "mJ"),
    ("energy_l3_mj", "mJ"),
    ("energy_dram_mj", "mJ"),
    ("energy_total_mj", "mJ"),
    ("avg_bandwidth_gbs", "GB/s"),
    ("lines_l1_l2", "lines"),
    ("lines_l2_l3", "lines"),
    ("lines_l3_dram", "lines"),
    ("dram_bytes_per_ray", "B/ray"),
    ("issue_rate", "instr/cycle/TP"),
    ("image_identical", ""),
];

/// What to compare.
#[derive(Clone, Debug)]
pub struct Plan {
    pub archs: Vec<Arch>,
    /// Chip counts for each architecture but Dual Streaming (one chip by definition); `None`:
    /// each architecture's preset.
    pub chips: Option<Vec<u32>>,
    /// `latency` or `contention`.
    pub fidelity: Fidelity,
    /// The board every run starts from; `None`: each architecture's preset.
    pub base: Option<BoardConfig>,
    pub host_threads: Option<u32>,
}

/// One simulated point of the comparison.
pub struct Point {
    pub arch: Arch,
    pub chips: u32,
    /// The run's whole report (as `machrt render` writes it).
    pub report: Value,
    /// Its row of the table.
    pub row: Value,
    pub identical: bool,
}

/// The comparison's results.
pub struct Comparison {
    pub scene: String,
    pub fidelity: Fidelity,
    pub points: Vec<Point>,
}

/// What the comparison is doing, for progress displays.
pub enum Progress {
    /// A run starts.
    Start { arch: Arch, chips: u32 },
    /// The current run has simulated this many instructions.
    Instructions(u64),
    /// The current run has ended.
    Done,
}

impl Plan {
    /// The boards to simulate, in order: each architecture with each chip count.
    pub fn boards(&self) -> Vec<(Arch, BoardConfig)> {
        let mut out = Vec::new();
        for &arch in &self.archs {
            let counts: Vec<Option<u32>> = match (&self.chips, arch) {
                (_, Arch::DualStreaming) | (None, _) => vec![None],
                (Some(c), _) => c.iter().map(|&n| Some(n)).collect(),
            };
            for n in counts {
                let mut board = match &self.base {
                    Some(b) => b.clone(),
                    None => BoardConfig::preset(arch.name()).expect("every architecture has a preset"),
                };
                board.run.fidelity = self.fidelity;
                if let Some(n) = n {
                    board.board.chips = n;
                }
                if let Some(h) = self.host_threads {
                    board.run.host_threads = h;
                }
                out.push((arch, board));
            }
        }
        out
    }
}

/// Simulates every point of `plan` on `prepared`, checking each image against `want` (the
/// reference renderer's image of the same frame).
pub fn compare(
    prepared: &Prepared,
    scene: &str,
    want: &[f32],
    plan: &Plan,
    progress: &mut dyn FnMut(Progress),
) -> Result<Comparison, FrameError> {
    let mut points = Vec::new();
    for (arch, board) in plan.boards() {
        board.validate()?;
        let chips = board.board.chips;
        progress(Progress::Start { arch, chips });
        let opts = FrameOptions { arch, board, hit_log: false, cache_trace: false };
        let run = simulate_observed(prepared, &kernel_program(arch.kernel())?, &opts, &mut |n| {
            progress(Progress::Instructions(n))
        });
        progress(Progress::Done);
        let run = run?;
        let identical = want.iter().zip(&run.frame.rgb).all(|(a, b)| a.to_bits() == b.to_bits());
        let report = report(&run, prepared, arch, scene);
        let row = row(arch, chips, &report, identical);
        points.push(Point { arch, chips, report, row, identical });
    }
    Ok(Comparison { scene: scene.to_string(), fidelity: plan.fidelity, points })
}

/// One run's row of the table, from its report.
fn row(arch: Arch, chips: u32, j: &Value, identical: bool) -> Value {
    let t = &j["timing"];
    let f = |v: &Value| v.as_f64().unwrap_or(0.0);
    let mj = |k: &str| f(&t["energy_nj"][k]) * 1e-6;
    json!({
        "arch": arch.name(),
        "chips": chips,
        "frame_time_ms": f(&t["seconds"]) * 1e3,
        "rays_per_second": f(&t["rays_per_second"]),
        "energy_compute_mj": mj("compute"),
        "energy_on_chip_memory_mj": mj("on_chip_memory"),
        "energy_l3_mj": mj("l3"),
        "energy_dram_mj": mj("dram"),
        "energy_total_mj": mj("total"),
        "avg_bandwidth_gbs": f(&t["dram"]["avg_bandwidth_gbs"]),
        "lines_l1_l2": t["lines"]["l1_l2"],
        "lines_l2_l3": t["lines"]["l2_l3"],
        "lines_l3_dram": t["lines"]["l3_dram"],
        "dram_bytes_per_ray": f(&t["dram"]["bytes_per_ray"]),
        "issue_rate": f(&t["issue_rate"]),
        "image_identical": identical,
    })
}

fn cell(v: &Value) -> String {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(0.0);
            if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) { format!("{x:.3e}") } else { format!("{x:.3}") }
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Comparison {
    /// Whether every run's image equals the reference.
    pub fn all_identical(&self) -> bool {
        self.points.iter().all(|p| p.identical)
    }

    /// The table as markdown.
    pub fn markdown(&self) -> String {
        let header: Vec<String> =
            COLUMNS.iter().map(|(h, u)| if u.is_empty() { h.to_string() } else { format!("{h} ({u})") }).collect();
        let mut md = format!(
            "# {} at {} fidelity\n\n| {} |\n|{}|\n",
            self.scene,
            self.fidelity.name(),
            header.join(" | "),
            vec!["---"; COLUMNS.len()].join("|")
        );
        for p in &self.points {
            let cells: Vec<String> = COLUMNS.iter().map(|(h, _)| cell(&p.row[*h])).collect();
            md += &format!("| {} |\n", cells.join(" | "));
        }
        md
    }

    /// The table as CSV, unrounded.
    pub fn csv(&self) -> String {
        let mut csv = format!("{}\n", COLUMNS.iter().map(|(h, _)| *h).collect::<Vec<_>>().join(","));
        for p in &self.points {
            let raw: Vec<String> = COLUMNS
                .iter()
                .map(|(h, _)| p.row[*h].as_str().map_or_else(|| p.row[*h].to_string(), str::to_string))
                .collect();
            csv += &format!("{}\n", raw.join(","));
        }
        csv
    }

    /// The table as JSON: the scene, the fidelity, the columns with units, the rows.
    pub fn json(&self) -> Value {
        let rows: Vec<&Value> = self.points.iter().map(|p| &p.row).collect();
        json!({
            "scene": self.scene,
            "fidelity": self.fidelity.name(),
            "columns": COLUMNS.map(|(h, u)| json!({"name": h, "unit": u})),
            "rows": rows,
        })
    }
}
