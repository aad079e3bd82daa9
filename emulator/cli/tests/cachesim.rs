//! The caches against pycachesim: the conventional kernel's line accesses at TM 0's L1 and at
//! the L2 (Cornell box, small caches so that they miss and evict) give the hit, miss and
//! eviction counts that pycachesim computes for the same trace, geometry and policy. The
//! expected counts are data (`cachesim/expected.json`) made by `cachesim/expected.py`;
//! `cachesim/regen.sh` records the traces and refreshes them.

use machrt::config::BoardConfig;
use machrt::frame::{Arch, FrameOptions, simulate};
use machrt::timing::Fidelity;
use machrt::timing::cache::{Cache, CacheCounts};
use machrt::timing::config::{CacheConfig, WritePolicy};
use machrt::timing::memsys::LineAccess;
use machrt_kernels::scene::Scene;

fn small(size: u32, ways: u32, policy: WritePolicy) -> CacheConfig {
    CacheConfig { size_bytes: size, line_bytes: 64, ways, banks: 4, hit_cycles: 1, mshrs: 8, write_policy: policy }
}

fn fnv1a64(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

fn text(trace: &[LineAccess]) -> String {
    trace.iter().map(|a| format!("{} {:#x}\n", if a.store { "S" } else { "L" }, u64::from(a.line) * 64)).collect()
}

fn replay(cfg: &CacheConfig, trace: &[LineAccess]) -> CacheCounts {
    let mut c = Cache::new(cfg);
    for a in trace {
        c.access(a.line, a.store, machrt::timing::time::Ready::ZERO);
    }
    c.counts
}

/// Our counts under pycachesim's names: HIT counts load hits; MISS counts load misses and
/// (write-allocate) store misses; LOAD counts loads and the loads a store miss allocates;
/// EVICT counts dirty victims written back. (For a write-through cache over main memory
/// pycachesim reports EVICT 0; every store goes on, which STORE already counts.)
fn as_pycachesim(c: &CacheCounts, policy: WritePolicy, accesses: usize) -> serde_json::Value {
    let stores = c.store_hits + c.store_misses;
    let (load, miss, evict) = match policy {
        WritePolicy::WriteThrough => (c.load_hits + c.load_misses, c.load_misses, 0),
        WritePolicy::WriteBack => {
            (c.load_hits + c.load_misses + c.store_misses, c.load_misses + c.store_misses, c.writebacks)
        }
    };
    serde_json::json!({ "accesses": accesses, "LOAD": load, "STORE": stores, "HIT": c.load_hits, "MISS": miss, "EVICT": evict })
}

#[test]
fn cache_counts_equal_pycachesim_on_kernel_traces() {
    let l1 = small(1024, 2, WritePolicy::WriteThrough);
    let l2 = small(8192, 4, WritePolicy::WriteBack);
    let mut board = BoardConfig::default();
    board.board.chips = 1;
    board.board.tms_per_chip = 2;
    board.run.fidelity = Fidelity::Contention;
    board.l1 = l1.clone();
    board.l2 = l2.clone();
    let mut s = Scene::default_scene();
    (s.image.width, s.image.height, s.image.spp) = (16, 16, 1);
    let p = machrt_kernels::prepare(s).unwrap();
    let opts = FrameOptions { arch: Arch::Conventional, board, hit_log: false, cache_trace: true };
    let run = simulate(&p, &opts).unwrap();
    let (t1, t2) = run.cache_trace.clone().expect("recorded");
    assert!(t1.len() > 10_000 && t2.len() > 1_000, "traces of {} and {} accesses", t1.len(), t2.len());

    // The simulation's own counts equal a replay of its trace: tags do not depend on time.
    let stats = &run.timing.as_ref().unwrap().stats;
    let ours1 = replay(&l1, &t1);
    let ours2 = replay(&l2, &t2);
    let stat = |p: &str| stats.get(p).unwrap_or_else(|| panic!("no stat {p}")) as u64;
    assert_eq!(ours1.load_hits, stat("chip0.tm0.l1.load_hits"));
    assert_eq!(ours1.load_misses, stat("chip0.tm0.l1.load_misses"));
    assert_eq!(ours1.store_hits, stat("chip0.tm0.l1.store_hits"));
    assert_eq!(ours2.load_misses, stat("chip0.l2.load_misses"));
    assert_eq!(ours2.store_misses, stat("chip0.l2.store_misses"));
    assert_eq!(ours2.writebacks, stat("chip0.l2.writebacks"));
    assert!(ours1.load_misses > 100 && ours2.writebacks > 10, "the test caches must miss and evict");

    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/test-scratch/cachesim");
    std::fs::create_dir_all(&dir).unwrap();
    let (x1, x2) = (text(&t1), text(&t2));
    std::fs::write(dir.join("l1.trace"), &x1).unwrap();
    std::fs::write(dir.join("l2.trace"), &x2).unwrap();
    let geometry = |c: &CacheConfig| serde_json::json!({ "sets": c.size_bytes / c.line_bytes / c.ways, "ways": c.ways, "line_bytes": c.line_bytes });
    let g = serde_json::json!({ "l1": geometry(&l1), "l2": geometry(&l2) });
    std::fs::write(dir.join("geometry.json"), serde_json::to_string_pretty(&g).unwrap()).unwrap();
    if std::env::var_os("MACHRT_CACHESIM_RECORD").is_some() {
        eprintln!("cachesim: traces written to {}; now run expected.py", dir.display());
        return;
    }

    let expected: serde_json::Value =
        serde_json::from_str(include_str!("cachesim/expected.json")).expect("expected.json parses");
    assert_eq!(expected["geometry"], g, "geometry changed: run emulator/cli/tests/cachesim/regen.sh");
    for (level, trace, counts, policy, n) in
        [("l1", &x1, &ours1, l1.write_policy, t1.len()), ("l2", &x2, &ours2, l2.write_policy, t2.len())]
    {
        let e = &expected[level];
        assert_eq!(
            e["trace_fnv1a64"].as_str(),
            Some(format!("{:016x}", fnv1a64(trace.as_bytes())).as_str()),
            "the kernel's {level} trace changed: run emulator/cli/tests/cachesim/regen.sh (needs pycachesim)"
        );
        let mut want = e.clone();
        want.as_object_mut().unwrap().remove("trace_fnv1a64");
        assert_eq!(as_pycachesim(counts, policy, n), want, "{level}: ours (left) vs pycachesim (right)");
    }
}
