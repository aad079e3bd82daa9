//! `machrt profile`: a timed run (a frame, or a program as `machrt run` runs it) and its
//! per-instruction profile: an annotated listing with source lines, executions, issue rate and
//! stall cycles by reason, then the same summed by source line and by function, printed and
//! written as JSON.

use crate::progress::Spinner;
use crate::render_cmd::{FrameArgs, frame_job};
use crate::say::Say;
use machrt::frame::simulate_observed;
use machrt::load::load_program;
use machrt::machine::Machine;
use machrt::profile::Profile;
use machrt::timing::Fidelity;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::status::{Failure, frame_failure, usage};

#[derive(clap::Args)]
pub struct ProfileArgs {
    #[command(flatten)]
    pub frame: FrameArgs,
    /// Profile this program (an executable, or .s, .c and .o files linked on the fly; C is
    /// compiled by clang-19 with -g, so the profile names C lines and functions) instead of
    /// the architecture's kernel. With a
    /// SCENE it renders that scene (it must follow the kernels' launch-block layout); without
    /// one it runs like `machrt run` on --threads threads.
    #[arg(long, num_args = 1.., value_name = "PROGRAM")]
    pub program: Vec<PathBuf>,
    /// With --program and no SCENE: threads on the board (as `machrt run --threads`).
    #[arg(long, value_name = "N")]
    pub threads: Option<u32>,
    /// Folder searched by `.include` (repeatable), for assembly programs.
    #[arg(short = 'I', value_name = "DIR")]
    pub include: Vec<PathBuf>,
    /// List only the N instructions (and source lines, and functions) with the most stall
    /// cycles before them (0: every executed instruction, in address order, and every line
    /// and function).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub top: usize,
    /// Also write the profile (and the run's timing summary) as JSON.
    #[arg(short, value_name = "FILE.json")]
    pub o: Option<PathBuf>,
}

pub fn profile(args: ProfileArgs) -> ExitCode {
    crate::status::finish(profile_inner(args).map(|()| ExitCode::SUCCESS))
}

fn profile_inner(mut args: ProfileArgs) -> Result<(), Failure> {
    if args.frame.fidelity.is_none() {
        args.frame.fidelity = Some("contention".into());
    }
    if args.frame.fidelity.as_deref() == Some("functional") {
        return Err(usage("error: --fidelity functional has no timing to profile; use latency or contention"));
    }
    let (profile, summary) = if !args.program.is_empty() && args.frame.scene.scene.is_none() {
        let sc = &args.frame.scene;
        let frame_only =
            [("--res", sc.res.is_some()), ("--spp", sc.spp.is_some()), ("--chips", args.frame.chips.is_some())];
        if let Some((flag, _)) = frame_only.iter().find(|(_, given)| *given) {
            return Err(usage(format!(
                "error: {flag} applies to a frame; a --program run takes --threads or --config"
            )));
        }
        let mut config = match &args.frame.config {
            Some(p) => machrt::config::BoardConfig::load(p).map_err(|e| e.say())?,
            None => machrt::config::BoardConfig::preset(&args.frame.arch)
                .map_err(|e| usage(format!("error: --arch: {e}")))?,
        };
        if let Some(n) = args.threads {
            config = config.with_threads(n).map_err(|e| usage(format!("error: --threads {n}: {e}")))?;
        }
        let f = args.frame.fidelity.as_deref().unwrap_or("contention");
        config.run.fidelity = Fidelity::parse(f).map_err(|e| usage(format!("error: --fidelity {e}")))?;
        config.timing.profile = true;
        if let Some(h) = args.frame.host.host_threads {
            config.run.host_threads = h;
        }
        if let Some(n) = args.frame.max_instructions {
            config.run.max_instructions = n;
        }
        config.validate().map_err(|e| format!("error: {e}"))?;
        let program = load_program(&args.program, &args.include).map_err(|e| e.say())?;
        let mut m = Machine::new(config, &program).map_err(|e| format!("error: {e}"))?;
        let outcome = m.run(&mut std::io::stdout().lock());
        let err = outcome.error_text();
        if !err.is_empty() {
            return Err(Failure::Program(format!("error: {err}{}", m.limit_detail(&outcome))));
        }
        let t = machrt::summary::summarize(&mut m);
        (Profile::collect(&m), t.map(|t| t.summary))
    } else {
        if args.threads.is_some() {
            return Err(usage("error: --threads is for --program runs without a scene; use --chips or --config"));
        }
        let mut job = frame_job(&args.frame)?;
        job.opts.board.timing.profile = true;
        let program = if args.program.is_empty() {
            machrt::frame::kernel_program(job.arch.kernel()).map_err(|e| Failure::Program(e.say()))?
        } else {
            load_program(&args.program, &args.include).map_err(|e| e.say())?
        };
        // A program of the user's own traces whatever rays it likes: no yardstick then.
        let kernel = args.program.is_empty();
        let spinner = Spinner::new(&job.header(), args.frame.quiet, || kernel.then(|| job.expected_rays()));
        let run = simulate_observed(&job.prepared, &program, &job.opts, &mut |p| {
            spinner.observe(p.instructions, &|| p.rays())
        })
        .map_err(frame_failure)?;
        drop(spinner);
        (run.profile, run.timing.map(|t| t.summary))
    };
    let Some(mut profile) = profile else {
        return Err(Failure::Program("error: no timing recorded".to_string()));
    };
    if let Some(s) = &summary {
        eprint!("{}", machrt::summary::text(s));
    }
    let json = serde_json::json!({ "profile": profile.json(), "timing": summary });
    let groups =
        [machrt::profile::By::Line, machrt::profile::By::Function].map(|by| profile.group_listing(by, args.top));
    if args.top > 0 {
        profile.entries.sort_by_key(|e| std::cmp::Reverse(e.stall_cycles()));
        profile.entries.truncate(args.top);
    }
    print!("{}", profile.listing());
    for g in groups {
        print!("\n{g}");
    }
    if let Some(path) = &args.o {
        let text = serde_json::to_string_pretty(&json).map_err(|e| format!("error: {e}"))?;
        std::fs::write(path, text).map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
