//! `machrt sweep`: a design-space sweep from a sweep file, run locally on a pool of workers
//! (resumable: a point with a result file is never run again) and collected into SQLite, CSV
//! and charts (`machrt_sweep` does the work); `--point N` runs one point (a cluster task),
//! `--collect DIR` merges whatever has finished.

use crate::status::{Failure, usage};
use machrt_sweep::Sweep;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct SweepArgs {
    /// The sweep file (TOML: [base], [[axis]] key/values, mode = "grid" | "list", figures).
    #[arg(value_name = "SWEEP.toml", required_unless_present = "collect")]
    pub sweep: Option<PathBuf>,
    /// Output folder: points/NNNNNN.json per point, sweep.db, sweep.csv and the charts.
    #[arg(short, value_name = "DIR", required_unless_present = "collect")]
    pub o: Option<PathBuf>,
    /// Points run side by side (each on one host worker); 0 = one per available core.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Run only the point numbered N (from 0) and write its result file, nothing else (what a
    /// cluster task runs).
    #[arg(long, value_name = "N", conflicts_with = "collect")]
    pub point: Option<usize>,
    /// Merge the results a folder holds into sweep.db, sweep.csv and the charts, running
    /// nothing.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["sweep", "o"])]
    pub collect: Option<PathBuf>,
    /// No progress on standard error.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn sweep(args: SweepArgs) -> ExitCode {
    crate::status::finish(sweep_inner(&args))
}

fn say_collected(c: &machrt_sweep::Collected, dir: &std::path::Path) {
    println!(
        "{} points: {} done, {} failed, {} not run yet; wrote {}/{{sweep.db, sweep.csv}} and the charts",
        c.points,
        c.done,
        c.failed,
        c.missing,
        dir.display()
    );
}

fn sweep_inner(args: &SweepArgs) -> Result<ExitCode, Failure> {
    if let Some(dir) = &args.collect {
        let sweep = Sweep::load(&dir.join("sweep.toml")).map_err(|e| Failure::Input(format!("{e}")))?;
        let c = machrt_sweep::collect(&sweep, dir).map_err(|e| Failure::Input(format!("error: {e}")))?;
        say_collected(&c, dir);
        return Ok(ExitCode::SUCCESS);
    }
    let (Some(file), Some(out)) = (&args.sweep, &args.o) else {
        return Err(usage("error: give a sweep file and -o DIR, or --collect DIR".to_string()));
    };
    let sweep = Sweep::load(file).map_err(|e| Failure::Input(format!("{e}")))?;
    let points = sweep.points();
    if let Some(n) = args.point {
        let Some(p) = points.get(n) else {
            return Err(usage(format!("error: --point {n}: the sweep has points 0..{}", points.len())));
        };
        machrt_sweep::run::prepare_dir(&sweep, out).map_err(|e| Failure::Input(format!("error: {e}")))?;
        let r = machrt_sweep::run::run_and_record(&sweep, out, p).map_err(|e| Failure::Input(format!("error: {e}")))?;
        match &r.error {
            None => println!("point {n}: done in {:.1} s", r.seconds),
            Some(e) => println!("point {n}: failed: {e}"),
        }
        return Ok(ExitCode::SUCCESS);
    }
    let jobs = match args.jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    if !args.quiet {
        eprintln!("sweep: {} points of {} on {jobs} worker(s) into {}", points.len(), file.display(), out.display());
    }
    let start = Instant::now();
    let quiet = args.quiet;
    let ran = machrt_sweep::run_local(&sweep, out, jobs, &|r, done, total| {
        if quiet {
            return;
        }
        let secs = start.elapsed().as_secs_f64();
        let left = secs / done as f64 * (total - done) as f64;
        let params: Vec<String> =
            r.params.as_object().map(|m| m.iter().map(|(k, v)| format!("{k}={v}")).collect()).unwrap_or_default();
        let what = match &r.error {
            None => format!("done in {:.1} s", r.seconds),
            Some(e) => format!("failed: {e}"),
        };
        eprintln!("  [{done}/{total}] point {} ({}): {what}; about {left:.0} s left", r.index, params.join(" "));
    })
    .map_err(|e| Failure::Input(format!("error: {e}")))?;
    if ran < points.len() && !args.quiet {
        eprintln!("sweep: {} point(s) were done already and did not run again", points.len() - ran);
    }
    let c = machrt_sweep::collect(&sweep, out).map_err(|e| Failure::Input(format!("error: {e}")))?;
    say_collected(&c, out);
    Ok(ExitCode::SUCCESS)
}
