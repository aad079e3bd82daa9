//! Assembler throughput (criterion): `cargo bench -p machrt-asm`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use machrt_asm::{assemble_source, workload};

fn bench(c: &mut Criterion) {
    let src = workload::generate(100_000);
    let lines = src.lines().count() as u64;
    let mut g = c.benchmark_group("assemble");
    g.throughput(Throughput::Elements(lines));
    g.sample_size(10);
    g.bench_function("100k_lines", |b| b.iter(|| assemble_source("bench.s", &src).expect("assembles")));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
