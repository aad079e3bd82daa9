//! The speed of one frame at every fidelity (`machrt bench --fidelity all`): the host
//! reference renderer's time, then the frame simulated functionally, at latency and at
//! contention fidelity, each with one host worker and with every one, and the ratios users
//! ask about (emulation overhead against the reference, contention against functional,
//! latency against contention, the workers' speed-up). Each run's image must equal the
//! reference's bit for bit. Repeated, the runs go round in the same order each time, so that
//! a host whose speed drifts slows every run alike, and each keeps its least time: the ratios
//! then compare the runs the host disturbed least.

use crate::{Arch, FrameError, FrameOptions, kernel_program, simulate_observed};
use machrt_board::config::BoardConfig;
use machrt_kernels::Prepared;
use machrt_kernels::render::{RayCounts, render};
use machrt_timing::Fidelity;

/// One simulated run of the frame.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRun {
    pub fidelity: &'static str,
    pub workers: u32,
    pub instructions: u64,
    /// The least of `all_seconds`.
    pub seconds: f64,
    /// Simulation time of each repetition, in the order they ran.
    pub all_seconds: Vec<f64>,
    /// Simulated instructions per host second, in millions (at `seconds`).
    pub mips: f64,
    /// Simulated cycles (timed runs).
    pub cycles: Option<u64>,
    /// Simulated cycles per host second (timed runs).
    pub cycles_per_second: Option<f64>,
}

/// A fidelity sweep's runs and ratios.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub scene: String,
    pub arch: &'static str,
    pub chips: u32,
    pub width: u32,
    pub height: u32,
    /// Host cores available (and so the most workers used).
    pub cores: u32,
    /// The host CPU the figures come from ([`crate::hostcpu::name`]).
    pub host_cpu: String,
    /// The reference renderer's time (binary walk, every core): the least of its repetitions.
    pub reference_seconds: f64,
    /// How many times each run was repeated.
    pub repeats: u32,
    pub runs: Vec<BenchRun>,
    /// Functional time (all workers) over the reference's.
    pub emulation_overhead: f64,
    /// Contention time over functional time (all workers).
    pub contention_over_functional: f64,
    /// Contention time over latency time (all workers): how much faster latency is.
    pub latency_speedup_over_contention: f64,
    /// Per fidelity: one worker's time over all workers'.
    pub worker_speedup: Vec<(&'static str, f64)>,
}

/// What the sweep is doing, for progress displays.
pub enum Step<'a> {
    Reference,
    /// A run starts; the frame traces `rays` rays in all (the reference's count).
    Run {
        fidelity: Fidelity,
        workers: u32,
        rays: u64,
    },
    /// How far the current run has come.
    Running(&'a crate::SoFar<'a>),
}

/// Renders the reference and simulates `prepared` at every fidelity on `board` (its fidelity
/// and host workers are set per run), checking every image against the reference; the whole
/// round `repeats` times (at least once), each run keeping its least time.
pub fn fidelity_sweep(
    prepared: &Prepared,
    scene: &str,
    arch: Arch,
    board: &BoardConfig,
    repeats: u32,
    progress: &mut dyn FnMut(Step),
) -> Result<BenchReport, FrameError> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
    let repeats = repeats.max(1);
    let program = kernel_program(arch.kernel())?;
    let mut runs: Vec<BenchRun> = Vec::new();
    let mut reference_seconds = f64::INFINITY;
    let fidelities = [Fidelity::Functional, Fidelity::Latency, Fidelity::Contention];
    let workers: Vec<u32> = if cores > 1 { vec![1, cores] } else { vec![1] };
    for _ in 0..repeats {
        progress(Step::Reference);
        let t = std::time::Instant::now();
        let counts = RayCounts::default();
        let want = render(&prepared.image, prepared.scene.image.spp, cores as usize, &counts, None);
        reference_seconds = reference_seconds.min(t.elapsed().as_secs_f64());
        let rays = counts.total();
        let mut k = 0;
        for fidelity in fidelities {
            for &w in &workers {
                progress(Step::Run { fidelity, workers: w, rays });
                let mut b = board.clone();
                b.run.fidelity = fidelity;
                b.run.host_threads = w;
                let opts = FrameOptions { arch, board: b, hit_log: false, cache_trace: false };
                let run = simulate_observed(prepared, &program, &opts, &mut |p| progress(Step::Running(p)))?;
                if want.rgb.iter().zip(&run.frame.rgb).any(|(a, b)| a.to_bits() != b.to_bits()) {
                    return Err(FrameError::Differs { fidelity: fidelity.name(), workers: w });
                }
                let cycles = run.timing.as_ref().map(|t| t.cycles);
                match runs.get_mut(k) {
                    Some(r) => r.all_seconds.push(run.wall_seconds),
                    None => runs.push(BenchRun {
                        fidelity: fidelity.name(),
                        workers: w,
                        instructions: run.stats.instructions,
                        seconds: run.wall_seconds,
                        all_seconds: vec![run.wall_seconds],
                        mips: 0.0,
                        cycles,
                        cycles_per_second: None,
                    }),
                }
                k += 1;
            }
        }
    }
    for r in &mut runs {
        r.seconds = r.all_seconds.iter().copied().fold(f64::INFINITY, f64::min);
        let secs = r.seconds.max(1e-9);
        r.mips = r.instructions as f64 / secs / 1e6;
        r.cycles_per_second = r.cycles.map(|c| c as f64 / secs);
    }
    let time = |f: Fidelity, w: u32| {
        runs.iter().find(|r| r.fidelity == f.name() && r.workers == w).map_or(f64::NAN, |r| r.seconds)
    };
    let all = *workers.last().unwrap_or(&1);
    let worker_speedup = fidelities.iter().map(|&f| (f.name(), time(f, 1) / time(f, all))).collect();
    Ok(BenchReport {
        scene: scene.to_string(),
        arch: arch.name(),
        chips: board.board.chips,
        width: prepared.scene.image.width,
        height: prepared.scene.image.height,
        cores,
        host_cpu: crate::hostcpu::name(),
        reference_seconds,
        repeats,
        emulation_overhead: time(Fidelity::Functional, all) / reference_seconds.max(1e-9),
        contention_over_functional: time(Fidelity::Contention, all) / time(Fidelity::Functional, all),
        latency_speedup_over_contention: time(Fidelity::Contention, all) / time(Fidelity::Latency, all),
        worker_speedup,
        runs,
    })
}
