//! Full-frame simulation against the host reference renderer: the emulated image must equal
//! the reference image bit for bit, for every architecture and chip count.

use machrt::config::BoardConfig;
use machrt::frame::{Arch, FrameOptions, simulate};
use machrt_kernels::render::{RayCounts, render};
use machrt_kernels::scene::Scene;

fn board(chips: u32, tms: u32, tps: u32) -> BoardConfig {
    let mut b = BoardConfig::default();
    b.board.chips = chips;
    b.board.tms_per_chip = tms;
    b.board.tps_per_tm = tps;
    b
}

fn cornell(w: u32, h: u32, spp: u32) -> machrt_kernels::Prepared {
    let mut s = Scene::default_scene();
    s.image.width = w;
    s.image.height = h;
    s.image.spp = spp;
    machrt_kernels::prepare(s).unwrap()
}

fn first_difference(a: &[f32], b: &[f32]) -> Option<(usize, f32, f32)> {
    a.iter().zip(b).enumerate().find(|(_, (x, y))| x.to_bits() != y.to_bits()).map(|(i, (x, y))| (i, *x, *y))
}

#[test]
fn smoke() {
    let p = cornell(16, 16, 1);
    let want = render(&p.image, 1, 1, &RayCounts::default(), None);
    for arch in [Arch::Conventional, Arch::MachRt] {
        let run = simulate(&p, &FrameOptions { arch, board: board(1, 2, 4), hit_log: false, progress: false })
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(first_difference(&run.frame.rgb, &want.rgb), None, "{arch:?}");
    }
}

fn bunny(w: u32, h: u32, spp: u32) -> machrt_kernels::Prepared {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../kernels/scenes/bunny.toml");
    let mut s = Scene::load(std::path::Path::new(path)).unwrap();
    s.image.width = w;
    s.image.height = h;
    s.image.spp = spp;
    machrt_kernels::prepare(s).unwrap()
}

#[test]
fn matrix_probe() {
    for (name, p) in [("cornell", cornell(32, 32, 2)), ("bunny", bunny(24, 24, 1))] {
        let want = render(&p.image, p.scene.image.spp, 2, &RayCounts::default(), None);
        for arch in [Arch::Conventional, Arch::MachRt, Arch::DualStreaming] {
            for chips in [1, 2, 8, 16] {
                let t = std::time::Instant::now();
                let run =
                    simulate(&p, &FrameOptions { arch, board: board(chips, 32, 16), hit_log: false, progress: false })
                        .unwrap_or_else(|e| panic!("{e}"));
                eprintln!(
                    "{name} {arch:?} {chips}: {:.2}s {} instr",
                    t.elapsed().as_secs_f64(),
                    run.stats.instructions
                );
                assert_eq!(first_difference(&run.frame.rgb, &want.rgb), None, "{name} {arch:?} {chips}");
            }
        }
    }
}
