//! A full path-traced frame on simulated hardware through the library API: prepare a scene
//! (BVH, treelets, memory image), simulate the Mach-RT stream kernel on a small board, compare
//! the image with the host reference renderer, and read numbers out of the report.
//!
//!     cargo run --release -p machrt-examples --bin render_frame

use machrt::config::BoardConfig;
use machrt::frame::{Arch, FrameOptions, report, simulate};
use machrt_kernels::render::{RayCounts, render};
use machrt_kernels::scene::Scene;

fn main() {
    let mut scene = Scene::default_scene();
    scene.image.width = 64;
    scene.image.height = 64;
    let prepared = machrt_kernels::prepare(scene).expect("the embedded scene lays out");
    let mut board = BoardConfig::default();
    board.board.chips = 4;
    board.board.tms_per_chip = 4;
    board.board.tps_per_tm = 16;
    let opts = FrameOptions { arch: Arch::MachRt, board, hit_log: false, cache_trace: false };
    let run = simulate(&prepared, &opts).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let reference = render(&prepared.image, 1, 1, &RayCounts::default(), None);
    let same = run.frame.rgb.iter().zip(&reference.rgb).all(|(a, b)| a.to_bits() == b.to_bits());
    let r = report(&run, &prepared, Arch::MachRt, "cornell-box");
    println!(
        "{} rays, {} instructions, {:.2} treelet visits per ray; image identical to the reference: {same}",
        r["rays"]["total"], r["instructions"]["total"], r["stream"]["treelet_visits_per_ray"]
    );
    if let Err(e) = run.frame.save(std::path::Path::new("cornell-simulated.png")) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    println!("wrote cornell-simulated.png");
    if !same {
        std::process::exit(1);
    }
}
