//! `machrt sweep`: a design-space sweep from a sweep file, run locally on a pool of workers
//! (resumable: a point with a result file is never run again) and collected into SQLite, CSV
//! and charts (`machrt_sweep` does the work); `--point N` runs one point (a cluster task),
//! `--slurm` submits the points as a Slurm job array with a dependent merge, `--collect DIR`
//! merges whatever has finished.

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
    /// Submit the points to Slurm as one job array (each task runs points with
    /// --point and writes their result files) and a dependent job that merges them, print the
    /// job ids and return; nothing runs here.
    #[arg(long, conflicts_with_all = ["point", "collect"])]
    pub slurm: bool,
    /// The Slurm partition (the cluster's default when absent).
    #[arg(long, value_name = "P", requires = "slurm")]
    pub partition: Option<String>,
    /// No progress on standard error.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Slurm's default `MaxArraySize` allows task ids 0..=1000: a larger sweep gives each task
/// every `tasks`-th point.
const MAX_ARRAY_TASKS: usize = 1000;

/// Writes the job scripts into `out/slurm` and submits them; returns what to tell the user.
fn submit_to_slurm(
    file: &std::path::Path,
    out: &std::path::Path,
    points: usize,
    partition: Option<&str>,
) -> Result<String, Failure> {
    let io = |what: &str, e: std::io::Error| Failure::Input(format!("error: {what}: {e}"));
    let exe = std::env::current_exe().map_err(|e| io("cannot find the machrt binary", e))?;
    let file = std::fs::canonicalize(file).map_err(|e| io(&format!("`{}`", file.display()), e))?;
    let out = std::fs::canonicalize(out).map_err(|e| io(&format!("`{}`", out.display()), e))?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(|e| io(&format!("cannot create `{}`", dir.display()), e))?;
    let q = |p: &std::path::Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
    let tasks = points.clamp(1, MAX_ARRAY_TASKS);
    let array = format!(
        "#!/bin/bash\n#SBATCH --job-name=machrt-sweep\n#SBATCH --array=0-{last}\n#SBATCH --cpus-per-task=1\n\
         #SBATCH --output={log}\n# Task k runs points k, k + {tasks}, ... (a point done already is skipped).\n\
         set -e\nfor i in $(seq \"$SLURM_ARRAY_TASK_ID\" {tasks} {end}); do\n  {exe} sweep {file} -o {out} --point \"$i\" -q\ndone\n",
        last = tasks - 1,
        log = q(&dir.join("point-%a.out")),
        end = points.saturating_sub(1),
        exe = q(&exe),
        file = q(&file),
        out = q(&out),
    );
    let merge = format!(
        "#!/bin/bash\n#SBATCH --job-name=machrt-sweep-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --output={log}\n\
         exec {exe} sweep --collect {out}\n",
        log = q(&dir.join("merge.out")),
        exe = q(&exe),
        out = q(&out),
    );
    let (array_sh, merge_sh) = (dir.join("points.sh"), dir.join("merge.sh"));
    std::fs::write(&array_sh, array).map_err(|e| io(&format!("cannot write `{}`", array_sh.display()), e))?;
    std::fs::write(&merge_sh, merge).map_err(|e| io(&format!("cannot write `{}`", merge_sh.display()), e))?;
    let sbatch = |extra: &[String], script: &std::path::Path| -> Result<String, Failure> {
        let mut c = std::process::Command::new("sbatch");
        c.arg("--parsable").args(extra);
        if let Some(p) = partition {
            c.arg(format!("--partition={p}"));
        }
        let o = c.arg(script).output().map_err(|e| io("cannot run sbatch (is Slurm installed?)", e))?;
        if !o.status.success() {
            return Err(Failure::Input(format!(
                "error: sbatch {}: {}",
                script.display(),
                String::from_utf8_lossy(&o.stderr).trim()
            )));
        }
        // `--parsable` prints `id` or `id;cluster`.
        Ok(String::from_utf8_lossy(&o.stdout).trim().split(';').next().unwrap_or("").to_string())
    };
    let job = sbatch(&[], &array_sh)?;
    let merge_job = sbatch(&[format!("--dependency=afterany:{job}")], &merge_sh)?;
    Ok(format!(
        "submitted job array {job} ({tasks} task(s) for {points} point(s)) and job {merge_job}, which merges them when the array ends\n\
         follow it with `squeue -j {job},{merge_job}`; task logs in {dir}; `machrt sweep --collect {out}` merges whatever has finished",
        dir = dir.display(),
        out = out.display()
    ))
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
    if args.slurm {
        machrt_sweep::run::prepare_dir(&sweep, out).map_err(|e| Failure::Input(format!("error: {e}")))?;
        println!("{}", submit_to_slurm(file, out, points.len(), args.partition.as_deref())?);
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(n) = args.point {
        let Some(p) = points.get(n) else {
            return Err(usage(format!("error: --point {n}: the sweep has points 0..{}", points.len())));
        };
        machrt_sweep::run::prepare_dir(&sweep, out).map_err(|e| Failure::Input(format!("error: {e}")))?;
        if machrt_sweep::run::point_file(out, n).is_file() {
            println!("point {n}: done already");
            return Ok(ExitCode::SUCCESS);
        }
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
