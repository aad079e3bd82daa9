//! `machrt compare`: one scene on several architectures and chip counts, timed, and the table
//! of the Mach-RT paper's Table 2 rows for each run (frame time, rays/s, energy by component,
//! bandwidth, cache lines, bytes per ray, issue rate), printed and written as JSON, CSV and
//! markdown. Every run's image is checked bit for bit against the host reference.

use crate::progress::Spinner;
use machrt::config::BoardConfig;
use machrt::frame::{Arch, FrameOptions, kernel_program, report, simulate_observed};
use machrt::timing::Fidelity;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// Scene file (TOML); the embedded Cornell box when omitted.
    pub scene: Option<PathBuf>,
    /// Architectures, comma-separated: mach-rt, dual-streaming, conventional.
    #[arg(long, value_name = "A,B,..", default_value = "mach-rt,dual-streaming,conventional")]
    pub archs: String,
    /// Chip counts, comma-separated (each architecture's preset when omitted). Dual Streaming
    /// is one chip by definition and runs once whatever this says.
    #[arg(long, value_name = "N,N,..")]
    pub chips: Option<String>,
    /// Image size, overriding the scene file's, e.g. 512x512.
    #[arg(long, value_name = "WxH")]
    pub res: Option<String>,
    /// Samples per pixel, overriding the scene file's.
    #[arg(long, value_name = "N")]
    pub spp: Option<u32>,
    /// `latency` or `contention` (a comparison needs timing).
    #[arg(long, value_name = "LEVEL", default_value = "contention")]
    pub fidelity: String,
    /// Board configuration applied to every run (TOML, as `machrt run --config`); without it
    /// each architecture starts from its preset. Its chips are overridden by --chips.
    #[arg(long, value_name = "BOARD.toml")]
    pub config: Option<PathBuf>,
    /// Host worker threads (0: one per core).
    #[arg(long, value_name = "N")]
    pub host_threads: Option<u32>,
    /// Output folder: compare.json, compare.csv, compare.md, and one report per run.
    #[arg(short, value_name = "OUTDIR")]
    pub o: PathBuf,
}

/// The table's columns: (header, which is also the key in a run's row, unit).
const COLUMNS: [(&str, &str); 16] = [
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

fn parse_list<T: std::str::FromStr>(what: &str, s: &str) -> Result<Vec<T>, String> {
    s.split(',')
        .map(|x| x.trim().parse::<T>().map_err(|_| format!("error: --{what}: `{}` is not valid", x.trim())))
        .collect()
}

pub fn compare(args: CompareArgs) -> ExitCode {
    match compare_inner(&args) {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::from(1)
        }
    }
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

fn compare_inner(args: &CompareArgs) -> Result<ExitCode, String> {
    let archs: Vec<Arch> = args
        .archs
        .split(',')
        .map(|a| Arch::parse(a.trim()).map_err(|e| format!("error: --archs: {e}")))
        .collect::<Result<_, _>>()?;
    let chips: Option<Vec<u32>> = args.chips.as_deref().map(|c| parse_list("chips", c)).transpose()?;
    if let Some(c) = chips.as_ref().and_then(|c| c.iter().find(|&&n| !(1..=16).contains(&n))) {
        return Err(format!("error: --chips {c}: the board holds 1 to 16 chips"));
    }
    let fidelity = Fidelity::parse(&args.fidelity).map_err(|e| format!("error: {e}"))?;
    if fidelity == Fidelity::Functional {
        return Err("error: --fidelity functional: a comparison needs timing (latency or contention)".into());
    }
    let base = args.config.as_ref().map(|p| BoardConfig::load(p)).transpose()?;
    let scene = crate::load_scene(args.scene.clone(), args.res.clone(), args.spp)?;
    let scene_name = scene.name.clone();
    let prepared = machrt_kernels::prepare(scene).map_err(|e| format!("error: {e}"))?;
    std::fs::create_dir_all(&args.o).map_err(|e| format!("error: cannot create `{}`: {e}", args.o.display()))?;
    // The reference image, once: every run must match it bit for bit.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let counts = machrt_kernels::render::RayCounts::default();
    let want = machrt_kernels::render::render(&prepared.image, prepared.scene.image.spp, threads, &counts, None);
    let mut rows = Vec::new();
    let mut all_identical = true;
    for &arch in &archs {
        let counts: Vec<Option<u32>> = match (&chips, arch) {
            (_, Arch::DualStreaming) | (None, _) => vec![None],
            (Some(c), _) => c.iter().map(|&n| Some(n)).collect(),
        };
        for n in counts {
            let mut board = match &base {
                Some(b) => b.clone(),
                None => BoardConfig::preset(arch.name())?,
            };
            board.run.fidelity = fidelity;
            if let Some(n) = n {
                board.board.chips = n;
            }
            if let Some(h) = args.host_threads {
                board.run.host_threads = h;
            }
            board.validate().map_err(|e| format!("error: {e}"))?;
            let nchips = board.board.chips;
            eprintln!("compare: {} on {} chip(s) at {} fidelity", arch.name(), nchips, fidelity.name());
            let opts = FrameOptions { arch, board, hit_log: false, cache_trace: false };
            let spinner = Spinner::new(true);
            let run =
                simulate_observed(&prepared, &kernel_program(arch.kernel())?, &opts, &mut |n| spinner.observe(n))?;
            drop(spinner);
            let identical = want.rgb.iter().zip(&run.frame.rgb).all(|(a, b)| a.to_bits() == b.to_bits());
            all_identical &= identical;
            let j = report(&run, &prepared, arch, &scene_name);
            let dir = args.o.join(format!("{}-{}chips", arch.name(), nchips));
            std::fs::create_dir_all(&dir).map_err(|e| format!("error: cannot create `{}`: {e}", dir.display()))?;
            let p = dir.join("report.json");
            std::fs::write(&p, format!("{j:#}\n"))
                .map_err(|e| format!("error: cannot write `{}`: {e}", p.display()))?;
            rows.push(row(arch, nchips, &j, identical));
        }
    }
    let header: Vec<String> =
        COLUMNS.iter().map(|(h, u)| if u.is_empty() { h.to_string() } else { format!("{h} ({u})") }).collect();
    let mut md = format!(
        "# {} at {} fidelity\n\n| {} |\n|{}|\n",
        scene_name,
        fidelity.name(),
        header.join(" | "),
        vec!["---"; COLUMNS.len()].join("|")
    );
    let mut csv = format!("{}\n", COLUMNS.iter().map(|(h, _)| *h).collect::<Vec<_>>().join(","));
    for r in &rows {
        let cells: Vec<String> = COLUMNS.iter().map(|(h, _)| cell(&r[*h])).collect();
        md += &format!("| {} |\n", cells.join(" | "));
        let raw: Vec<String> =
            COLUMNS.iter().map(|(h, _)| r[*h].as_str().map_or_else(|| r[*h].to_string(), str::to_string)).collect();
        csv += &format!("{}\n", raw.join(","));
    }
    let doc = json!({ "scene": scene_name, "fidelity": fidelity.name(), "columns": COLUMNS.map(|(h, u)| json!({"name": h, "unit": u})), "rows": rows });
    let write = |name: &str, text: &str| {
        let p = args.o.join(name);
        std::fs::write(&p, text).map_err(|e| format!("error: cannot write `{}`: {e}", p.display()))
    };
    write("compare.json", &format!("{doc:#}\n"))?;
    write("compare.csv", &csv)?;
    write("compare.md", &md)?;
    print!("{md}");
    println!("wrote {}/{{compare.json, compare.csv, compare.md}} and a report per run", args.o.display());
    if !all_identical {
        eprintln!("error: a simulated image differs from the reference image (see image_identical)");
        return Ok(ExitCode::from(crate::RUN_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}
