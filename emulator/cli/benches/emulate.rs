//! Criterion benchmarks of functional emulation: the integer/FP loop and the BVH-traversal
//! microkernel of `machrt bench`, on 512 threads (one chip) with one host worker. Throughput is
//! reported in simulated instructions per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use machrt::config::BoardConfig;
use machrt::load::program_from_source;
use machrt::machine::{Machine, Outcome};
use machrt_isa::memmap::{LAUNCH_BLOCK, SCENE_BASE};

fn emulate(c: &mut Criterion) {
    let prepared = machrt_kernels::prepare(machrt_kernels::scene::Scene::default_scene()).unwrap();
    let cases = [
        ("int_fp_loop", include_str!("../bench/loop.s"), false),
        ("bvh_traversal", include_str!("../bench/traverse.s"), true),
    ];
    let mut g = c.benchmark_group("emulate_512_threads");
    g.sample_size(10);
    for (name, src, scene) in cases {
        let program = program_from_source(name, src).unwrap();
        let make = || {
            let mut config = BoardConfig::default().with_threads(512).unwrap();
            config.run.host_threads = 1;
            let m = Machine::new(config, &program).unwrap();
            if scene {
                m.mem.write_bytes(SCENE_BASE, &prepared.image.scene);
                m.mem.write_bytes(LAUNCH_BLOCK, &prepared.image.launch);
            }
            m
        };
        let mut probe = make();
        assert_eq!(probe.run(&mut std::io::sink()), Outcome::Exited(0));
        g.throughput(Throughput::Elements(probe.stats().instructions));
        g.bench_function(name, |b| {
            b.iter_batched(make, |mut m| m.run(&mut std::io::sink()), criterion::BatchSize::LargeInput)
        });
    }
    g.finish();
}

criterion_group!(benches, emulate);
criterion_main!(benches);
