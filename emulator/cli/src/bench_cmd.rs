//! `machrt bench`: functional emulation speed in simulated instructions per host second, for
//! an integer/FP loop and a BVH-traversal microkernel, on 1 and on 4096 threads, with one host
//! worker and with all of them (whose results must be identical).

use crate::say::Say;
use machrt::config::BoardConfig;
use machrt::elf::Program;
use machrt::load::program_from_source;
use machrt::machine::{Machine, Outcome};
use machrt_isa::memmap::{LAUNCH_BLOCK, SCENE_BASE};
use std::path::PathBuf;

const LOOP: &str = include_str!("../bench/loop.s");
const TRAVERSE: &str = include_str!("../bench/traverse.s");

struct Case {
    name: &'static str,
    program: Program,
    scene: bool,
}

fn symbol(p: &Program, name: &str) -> u32 {
    p.symbols.iter().find(|(n, _)| n == name).map_or(0, |s| s.1)
}

pub fn bench(scene: Option<PathBuf>, max_threads: u32) -> Result<(), String> {
    let scene = match scene {
        Some(p) => machrt_kernels::scene::Scene::load(&p).map_err(|e| e.to_string())?,
        None => machrt_kernels::scene::Scene::default_scene(),
    };
    let prepared = machrt_kernels::prepare(scene).map_err(|e| format!("error: {e}"))?;
    let cases = [
        Case { name: "int/fp loop", program: program_from_source("loop.s", LOOP).map_err(|e| e.say())?, scene: false },
        Case {
            name: "bvh traversal",
            program: program_from_source("traverse.s", TRAVERSE).map_err(|e| e.say())?,
            scene: true,
        },
    ];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
    println!("machrt bench: functional emulation, {cores} host cores available, {}", machrt::frame::hostcpu::name());
    println!(
        "{:<14} {:>7} {:>6} {:>14} {:>9} {:>9} {:>12}",
        "kernel", "threads", "hosts", "instructions", "seconds", "MIPS", "bytes/thread"
    );
    for case in &cases {
        for threads in [1, max_threads] {
            let mut reference: Option<Vec<u32>> = None;
            let mut hosts_list = vec![1];
            if cores > 1 && threads > 512 {
                hosts_list.push(cores);
            }
            for hosts in hosts_list {
                // A one-thread run is short: repeat it (fresh boards) so the time means something.
                let reps = if threads == 1 { 200 } else { 1 };
                let (mut secs, mut instructions, mut pages) = (0.0, 0, 0);
                let mut values = Vec::new();
                for _ in 0..reps {
                    let mut config = BoardConfig::default().with_threads(threads).map_err(|e| format!("error: {e}"))?;
                    config.run.host_threads = hosts;
                    let mut m = Machine::new(config, &case.program).map_err(|e| e.say())?;
                    if case.scene {
                        m.mem.write_bytes(SCENE_BASE, &prepared.image.scene);
                        m.mem.write_bytes(LAUNCH_BLOCK, &prepared.image.launch);
                    }
                    let t = std::time::Instant::now();
                    let outcome = m.run(&mut std::io::sink());
                    secs += t.elapsed().as_secs_f64();
                    if outcome != Outcome::Exited(0) {
                        return Err(format!("error: {} on {threads} threads: {outcome:?}", case.name));
                    }
                    let s = m.stats();
                    instructions += s.instructions;
                    pages = s.pages;
                    let results = symbol(&case.program, "results");
                    values = (0..threads).map(|i| m.mem.peek_word(results + 4 * i)).collect();
                }
                match &reference {
                    None => reference = Some(values),
                    Some(r) if *r != values => {
                        return Err(format!("error: {}: results differ between 1 and {hosts} host threads", case.name));
                    }
                    Some(_) => {}
                }
                let per_thread = std::mem::size_of::<machrt::hart::Hart>() + pages * 4096 / threads as usize;
                println!(
                    "{:<14} {threads:>7} {hosts:>6} {instructions:>14} {secs:>9.3} {:>9.1} {per_thread:>12}",
                    case.name,
                    instructions as f64 / secs / 1e6
                );
            }
        }
    }
    println!("(1-thread rows: 200 runs summed; results checked identical across host worker counts;");
    println!(" bytes/thread: thread state + touched pages (program, scene, stacks) / threads)");
    Ok(())
}

/// `machrt bench --fidelity all`: one frame at every fidelity (`machrt_frame::bench`).
pub fn sweep(
    scene: Option<PathBuf>,
    arch: &str,
    chips: u32,
    res: String,
    repeats: u32,
    o: Option<PathBuf>,
) -> Result<(), crate::status::Failure> {
    use crate::status::usage;
    use machrt::frame::bench::{Step, fidelity_sweep};
    let arch = machrt::frame::Arch::parse(arch).map_err(|e| usage(format!("error: --arch: {e}")))?;
    if repeats == 0 {
        return Err(usage("error: --repeat 0: a run needs at least one repetition (1..)".to_string()));
    }
    let path = scene.unwrap_or_else(|| {
        let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../kernels/scenes/bunny.toml"));
        p.canonicalize().unwrap_or(p)
    });
    let scene = crate::load_scene(Some(path), Some(res), None)?;
    let name = scene.name.clone();
    let prepared = machrt_kernels::prepare(scene).map_err(|e| e.say())?;
    let mut board = BoardConfig::preset(arch.name()).map_err(|e| e.say())?;
    board.board.chips = crate::render_cmd::chips_arg(chips)?;
    board.validate().map_err(|e| format!("error: {e}"))?;
    let mut spinner: Option<crate::progress::Spinner> = None;
    let report = fidelity_sweep(&prepared, &name, arch, &board, repeats, &mut |s| match s {
        Step::Reference => eprintln!("bench: the host reference renderer on {name}"),
        Step::Run { fidelity, workers, rays } => {
            spinner = None;
            let header = format!("bench: {} at {} fidelity on {workers} host worker(s)", arch.name(), fidelity.name());
            spinner = Some(crate::progress::Spinner::new(&header, false, || Some(rays)));
        }
        Step::Running(p) => spinner.iter().for_each(|s| s.observe(p.instructions, &|| p.rays())),
    })
    .map_err(crate::status::frame_failure)?;
    drop(spinner);
    println!(
        "machrt bench --fidelity all: {} on {} ({} chips), {}x{}, {} host cores; reference renderer {:.2} s",
        report.scene, report.arch, report.chips, report.width, report.height, report.cores, report.reference_seconds
    );
    println!("host CPU: {}", report.host_cpu);
    if report.repeats > 1 {
        println!("each run's least time of {} (its slowest beside it)", report.repeats);
    }
    // The seconds column holds the slowest repetition too when there are several.
    let sw = if report.repeats > 1 { 16 } else { 9 };
    println!(
        "{:<11} {:>7} {:>14} {:>sw$} {:>9} {:>12} {:>14}",
        "fidelity", "workers", "instructions", "seconds", "MIPS", "cycles", "cycles/s"
    );
    for r in &report.runs {
        let cycles = r.cycles.map_or("-".to_string(), |c| c.to_string());
        let rate = r.cycles_per_second.map_or("-".to_string(), |c| format!("{c:.0}"));
        let slowest = r.all_seconds.iter().copied().fold(0.0, f64::max);
        let seconds =
            if report.repeats > 1 { format!("{:.2} ({slowest:.2})", r.seconds) } else { format!("{:.2}", r.seconds) };
        println!(
            "{:<11} {:>7} {:>14} {:>sw$} {:>9.1} {:>12} {:>14}",
            r.fidelity, r.workers, r.instructions, seconds, r.mips, cycles, rate
        );
    }
    println!("emulation overhead against the reference (functional, all workers): {:.2}x", report.emulation_overhead);
    println!("contention time over functional time: {:.2}x", report.contention_over_functional);
    println!("latency faster than contention: {:.2}x", report.latency_speedup_over_contention);
    let speedups: Vec<String> = report.worker_speedup.iter().map(|(f, x)| format!("{f} {x:.2}x")).collect();
    println!("all workers against one: {}", speedups.join(", "));
    if let Some(path) = o {
        let text = serde_json::to_string_pretty(&report).map_err(|e| format!("error: {e}"))?;
        std::fs::write(&path, text).map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))?;
    }
    Ok(())
}
