//! Draws the growth charts of BENCHMARKS.md from the table `tests/results/growth.sh` prints:
//! host seconds against the scene's triangles and against the resolution, for each fidelity
//! (the simulation alone, and the whole run with loading and the BVH build).
//!
//!     tests/results/growth.sh target/release/machrt > growth.md
//!     cargo run --release -p machrt-examples --bin growth_plot -- growth.md examples/pictures

use std::collections::BTreeMap;
use std::process::ExitCode;

/// One row: (what, resolution, fidelity, simulation s, whole run s).
type Row = (String, String, String, f64, f64);

fn rows(text: &str) -> Result<Vec<Row>, String> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() != 7 || cells[0] == "scene" || cells[0].starts_with("---") {
            continue;
        }
        let num = |i: usize| cells[i].parse::<f64>().map_err(|e| format!("line {}: `{}`: {e}", n + 1, cells[i]));
        out.push((cells[0].to_string(), cells[1].to_string(), cells[2].to_string(), num(4)?, num(5)?));
    }
    if out.is_empty() {
        return Err("no table rows (the output of tests/results/growth.sh)".into());
    }
    Ok(out)
}

/// A chart of seconds against the x label `key` picks from each row, over the rows `keep` takes.
fn chart(
    rows: &[Row],
    name: &str,
    title: &str,
    x_desc: &str,
    keep: impl Fn(&Row) -> bool,
    key: impl Fn(&Row) -> String,
) -> Result<machrt_plots::Plot, String> {
    let mut xs: Vec<String> = Vec::new();
    let mut series: BTreeMap<String, Vec<(String, f64)>> = BTreeMap::new();
    for r in rows.iter().filter(|r| keep(r)) {
        let x = key(r);
        if !xs.contains(&x) {
            xs.push(x.clone());
        }
        series.entry(format!("{} (simulation)", r.2)).or_default().push((x.clone(), r.3));
        series.entry(format!("{} (whole run)", r.2)).or_default().push((x, r.4));
    }
    let series: Vec<_> = series.into_iter().collect();
    machrt_plots::lines(name, title, x_desc, "host seconds", &xs, &series)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [table, dir] = args.as_slice() else {
        eprintln!("usage: growth_plot GROWTH_TABLE.md OUTDIR");
        return ExitCode::from(2);
    };
    let run = || -> Result<Vec<String>, String> {
        let text = std::fs::read_to_string(table).map_err(|e| format!("{table}: {e}"))?;
        let rows = rows(&text).map_err(|e| format!("{table}: {e}"))?;
        let triangles = |r: &Row| r.0.split(", ").nth(1).unwrap_or(&r.0).replace(" triangles", "");
        let plots = [
            chart(
                &rows,
                "growth-scene.svg",
                "Host time against the scene (Mach-RT, 8 chips, 256x256)",
                "triangles",
                |r| r.0.starts_with("spheres"),
                triangles,
            )?,
            chart(
                &rows,
                "growth-resolution.svg",
                "Host time against the resolution (Mach-RT, 8 chips, the bunny)",
                "resolution",
                |r| r.0.starts_with("bunny"),
                |r| r.1.clone(),
            )?,
        ];
        machrt_plots::write_all(std::path::Path::new(dir), &plots)
    };
    match run() {
        Ok(files) => {
            println!("wrote {}", files.join(", "));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("growth_plot: {e}");
            ExitCode::from(1)
        }
    }
}
