//! `machrt run`: loads a program, builds the board from flags or a config file, runs it and
//! reports how it ended.

use crate::say::Say;
use crate::status::{Failure, usage};
use machrt::config::BoardConfig;
use machrt::hart::ThreadId;
use machrt::load::load_program;
use machrt::machine::{Machine, Outcome};
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::ExitCode;

/// The options of `machrt run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// An ELF executable, or assembly sources.
    #[arg(required = true, value_name = "PROGRAM")]
    pub program: Vec<PathBuf>,
    /// Wait for GDB on HOST:PORT (`target remote HOST:PORT` in gdb-multiarch) and run under
    /// it: every thread processor a GDB thread, breakpoints, single step, registers, memory.
    /// Functional fidelity; the run computes what it computes without GDB.
    #[arg(long, value_name = "HOST:PORT")]
    pub gdb: Option<String>,
    /// Threads on the board (1-16: one TM; multiples of 16: TMs of 16; multiples of 512:
    /// chips of 32 TMs). Default: the configuration's board (8 x 32 x 16 = 4096).
    #[arg(long, value_name = "N", conflicts_with = "config")]
    pub threads: Option<u32>,
    /// Board configuration (TOML: [board], [run], [stream]); see `machrt run --print-config`.
    #[arg(long, value_name = "BOARD.toml")]
    pub config: Option<PathBuf>,
    /// Print a commit-log line for every instruction of these threads, e.g. 0,4-7.
    #[arg(long, value_name = "THREADS")]
    pub trace: Option<String>,
    /// Stop after this many instructions in all.
    #[arg(long, value_name = "N")]
    pub max_instructions: Option<u64>,
    /// Instructions per turn of each thread.
    #[arg(long, value_name = "N")]
    pub quantum: Option<u64>,
    /// Host worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub host_threads: Option<u32>,
    /// Folder searched by `.include` (repeatable), for assembly programs.
    #[arg(short = 'I', value_name = "DIR")]
    pub include: Vec<PathBuf>,
    /// Print run statistics (instructions, per-class counts, MIPS) to stderr at the end.
    #[arg(long)]
    pub stats: bool,
    /// Print the effective configuration (with every default) and exit.
    #[arg(long)]
    pub print_config: bool,
    /// `functional` (no timing), `latency` (fixed latencies, no contention) or `contention`
    /// (shared units, banks, MSHRs, DRAM scheduling). Default: the configuration's
    /// `run.fidelity` (functional).
    #[arg(long, value_name = "LEVEL")]
    pub fidelity: Option<String>,
    /// Timed runs: write the statistics (every registered path, and the summary) to this JSON
    /// file; `--stats` prints the summary.
    #[arg(long, value_name = "FILE.json")]
    pub stats_json: Option<PathBuf>,
}

/// Parses a thread list such as `0,4-7`.
pub fn parse_threads(s: &str, nthreads: u32) -> Result<BTreeSet<ThreadId>, String> {
    let mut out = BTreeSet::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let parse =
            |t: &str| t.parse::<u32>().map_err(|_| format!("error: --trace `{s}`: `{t}` is not a thread number"));
        let (a, b) = (parse(a)?, parse(b)?);
        if a > b || b >= nthreads {
            return Err(format!("error: --trace `{s}`: `{part}` is not a range of threads 0..{}", nthreads - 1));
        }
        out.extend((a..=b).map(ThreadId));
    }
    Ok(out)
}

fn build(args: &RunArgs) -> Result<BoardConfig, Failure> {
    let mut config = match &args.config {
        Some(p) => BoardConfig::load(p).map_err(|e| e.say())?,
        None => BoardConfig::default(),
    };
    if let Some(n) = args.threads {
        config = config.with_threads(n).map_err(|e| usage(format!("error: --threads {n}: {e}")))?;
    }
    if let Some(n) = args.max_instructions {
        config.run.max_instructions = n;
    }
    if let Some(q) = args.quantum {
        config.run.quantum = q;
    }
    if let Some(h) = args.host_threads {
        config.run.host_threads = h;
    }
    if let Some(f) = &args.fidelity {
        config.run.fidelity =
            machrt::timing::Fidelity::parse(f).map_err(|e| usage(format!("error: --fidelity {e}")))?;
    }
    config.validate().map_err(|e| format!("error: {e}"))?;
    Ok(config)
}

pub fn run(args: RunArgs) -> ExitCode {
    crate::status::finish(run_inner(&args))
}

fn run_inner(args: &RunArgs) -> Result<ExitCode, Failure> {
    let config = build(args)?;
    if args.print_config {
        print!("{}", machrt::config::annotated_toml(&config));
        return Ok(ExitCode::SUCCESS);
    }
    let program = load_program(&args.program, &args.include).map_err(|e| e.say())?;
    let trace = match &args.trace {
        Some(t) => parse_threads(t, config.threads()).map_err(usage)?,
        None => BTreeSet::new(),
    };
    if args.gdb.is_some() && config.run.fidelity != machrt::timing::Fidelity::Functional {
        return Err(usage("error: --gdb runs the program at functional fidelity; leave out --fidelity"));
    }
    let listener = args.gdb.as_deref().map(crate::gdb::listen).transpose()?;
    let mut machine = Machine::new(config, &program).map_err(|e| format!("error: {e}"))?;
    machine.trace = trace;
    let start = std::time::Instant::now();
    let outcome = match &listener {
        Some(l) => crate::gdb::serve(&mut machine, l)?,
        None => machine.run(&mut std::io::stdout().lock()),
    };
    let secs = start.elapsed().as_secs_f64();
    if args.stats {
        let s = machine.stats();
        eprintln!(
            "machrt: {} instructions on {} threads in {secs:.3} s ({:.1} MIPS), {} pages of memory touched",
            s.instructions,
            machine.config.threads(),
            s.instructions as f64 / secs.max(1e-9) / 1e6,
            s.pages
        );
        let classes: Vec<String> =
            s.by_class().iter().filter(|(_, n)| *n > 0).map(|(c, n)| format!("{} {n}", c.name())).collect();
        eprintln!("machrt: by class: {}", classes.join(", "));
        for (r, n) in &s.regions {
            eprintln!("machrt: stats region {r}: {n} instructions");
        }
    }
    if let Some(t) = machrt::summary::summarize(&mut machine) {
        if args.stats {
            eprint!("{}", machrt::summary::text(&t.summary));
        }
        if let Some(path) = &args.stats_json {
            let j = serde_json::json!({ "summary": t.summary, "stats": t.stats.json() });
            let text = serde_json::to_string_pretty(&j).map_err(|e| format!("error: {e}"))?;
            std::fs::write(path, text).map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))?;
        }
    } else if args.stats_json.is_some() {
        return Err(usage("error: --stats-json needs a timed run (--fidelity latency or contention)"));
    }
    let status = outcome.exit_status();
    match outcome {
        Outcome::Exited(_) | Outcome::Tohost(_) => {
            Ok(ExitCode::from(if status != 0 && status & 0xff == 0 { 1 } else { status as u8 }))
        }
        _ => Err(Failure::Program(format!("error: {}{}", outcome.error_text(), machine.limit_detail(&outcome)))),
    }
}
