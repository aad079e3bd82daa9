//! The board's timing summary after a timed run: every chip's statistics filled and merged,
//! and the figures users read first (cycles, time, issue rate, stalls, units, caches, DRAM,
//! energy, energy-delay product, issue-rate timelines), as JSON and as text.

use crate::machine::Machine;
use machrt_timing::engine::REASONS;
use machrt_timing::params::UNIT_NAMES;
use machrt_timing::stats::{ChipEnergy, Registry};
use serde_json::{Value, json};

/// A timed run's results.
pub struct BoardTiming {
    pub cycles: u64,
    pub seconds: f64,
    pub stats: Registry,
    pub summary: Value,
}

/// Bins a per-bucket series into at most `bins` bins (sums).
fn rebin(series: &[u16], buckets: usize, bins: usize) -> Vec<u32> {
    let bins = bins.min(buckets).max(1);
    let mut out = vec![0u32; bins];
    for (i, &v) in series.iter().enumerate() {
        out[i * bins / buckets.max(1)] += u32::from(v);
    }
    out
}

/// Fills and summarises the timing of a finished run (`None` for a functional run).
pub fn summarize(m: &mut Machine) -> Option<BoardTiming> {
    let cycles = m.chips.iter().filter_map(|c| c.timing.as_ref()).map(|t| t.finish_cycle().get()).max()?.max(1);
    let board = m.board.as_ref()?;
    let clock = m.config.timing.clock_ghz;
    let seconds = cycles as f64 / (clock * 1e9);
    let mut stats = Registry::default();
    let mut stalls = [0u64; 7];
    let mut issued = 0u64;
    let mut unit_ops = [0u64; 4];
    let mut unit_busy = [0u64; 4];
    let mut l1 = machrt_timing::cache::CacheCounts::default();
    let mut l2 = machrt_timing::cache::CacheCounts::default();
    let mut lines = (0u64, 0u64);
    let mut e = ChipEnergy::default();
    // Summed chip by chip, as each chip's own total is reported.
    let mut chips_total = 0.0;
    let mut tm_lines = Vec::new();
    let mut thread_lines = Vec::new();
    let bucket = m.config.timing.sample_cycles.max(1);
    let buckets = cycles.div_ceil(bucket) as usize;
    let tms_total: usize = m.config.board.tms_per_chip as usize * m.chips.len();
    for c in &mut m.chips {
        let Some(t) = c.timing.as_mut() else { continue };
        t.flush_timelines();
        let chip_energy = t.fill_stats(&c.op_counts);
        stats.extend(&t.stats);
        for (i, s, _) in t.thread_totals() {
            issued += i;
            for r in REASONS {
                stalls[r as usize] += s[r as usize];
            }
        }
        for tc in &t.tm_counts {
            for k in 0..4 {
                unit_ops[k] += tc.unit_ops[k];
                unit_busy[k] += tc.unit_busy[k];
            }
        }
        l1 += t.mem.l1_counts();
        l2 += t.mem.l2.counts;
        lines.0 += t.mem.counts.l1_l2_lines;
        lines.1 += t.mem.counts.l2_l3_lines;
        e += chip_energy;
        chips_total += chip_energy.total();
        for line in &t.tm_timeline {
            let per_tp = f64::from(m.config.board.tps_per_tm) * bucket as f64;
            tm_lines.push(line.iter().map(|&n| f64::from(n) / per_tp).collect::<Vec<_>>());
        }
        for line in &t.thread_timeline {
            let binned = rebin(line, buckets, 32);
            let width = (buckets as f64 / binned.len() as f64) * bucket as f64;
            thread_lines
                .push(binned.iter().map(|&n| (f64::from(n) / width * 1000.0).round() / 1000.0).collect::<Vec<_>>());
        }
    }
    let links: Vec<_> = m.chips.iter().filter_map(|c| c.timing.as_ref()).map(|t| &t.mem.link).collect();
    let be =
        crate::report::fill_board(&mut stats, board, &links, &m.config.energy, clock, m.config.l2.line_bytes, cycles);
    let dram = board.dram.counts;
    let l3 = board.l3.as_ref().map(|c| c.counts).unwrap_or_default();
    let threads = m.config.threads() as f64;
    let tp_cycles = cycles as f64 * threads;
    let line = f64::from(m.config.l2.line_bytes);
    let dram_bytes = (dram.reads + dram.writes) as f64 * line;
    let peak = stats.get("board.dram.peak_bandwidth").unwrap_or(0.0);
    let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let acc = machrt_timing::cache::CacheCounts::accesses;
    let mut stall_json = serde_json::Map::new();
    for r in REASONS {
        stall_json.insert(
            r.name().into(),
            json!({ "cycles": stalls[r as usize], "fraction": stalls[r as usize] as f64 / tp_cycles }),
        );
    }
    // TP cycles neither issuing nor stalled: before a thread's first issue or after it ended.
    let idle = (tp_cycles - issued as f64 - stalls.iter().sum::<u64>() as f64).max(0.0);
    stall_json.insert("idle".into(), json!({ "cycles": idle, "fraction": idle / tp_cycles }));
    let unit_counts = m.chips.iter().find_map(|c| c.timing.as_ref()).map_or([1; 4], |t| t.p.unit_counts);
    let mut units = serde_json::Map::new();
    for (k, name) in UNIT_NAMES.iter().enumerate() {
        let lanes = f64::from(unit_counts[k].max(1));
        units.insert(
            (*name).into(),
            json!({ "ops": unit_ops[k], "utilisation": unit_busy[k] as f64 / (cycles as f64 * lanes * tms_total as f64) }),
        );
    }
    let total = chips_total + be.total();
    let summary = json!({
        "fidelity": m.config.run.fidelity.name(),
        "clock_ghz": clock,
        "cycles": cycles,
        "seconds": seconds,
        "issue_rate": issued as f64 / tp_cycles,
        "issued": issued,
        "stalls": stall_json,
        "units": units,
        "l1": { "accesses": acc(&l1), "hit_rate": ratio(l1.load_hits + l1.store_hits, acc(&l1)), "load_hit_rate": ratio(l1.load_hits, l1.load_hits + l1.load_misses) },
        "l2": { "accesses": acc(&l2), "hit_rate": ratio(l2.load_hits + l2.store_hits, acc(&l2)), "load_hit_rate": ratio(l2.load_hits, l2.load_hits + l2.load_misses), "writebacks": l2.writebacks },
        "l3": { "accesses": acc(&l3), "hit_rate": ratio(l3.load_hits + l3.store_hits, acc(&l3)), "load_hit_rate": ratio(l3.load_hits, l3.load_hits + l3.load_misses), "writebacks": l3.writebacks },
        "dram": {
            "reads": dram.reads,
            "writes": dram.writes,
            "bytes": dram_bytes,
            "row_hit_rate": ratio(dram.row_hits, dram.row_hits + dram.row_misses + dram.row_conflicts),
            "avg_read_latency_cycles": ratio(dram.read_latency_sum, dram.reads),
            "avg_bandwidth_gbs": dram_bytes / seconds / 1e9,
            "peak_bandwidth_gbs": peak,
            "refreshes": dram.refreshes,
        },
        "lines": { "l1_l2": lines.0, "l2_l3": lines.1, "l3_dram": board.counts.l3_dram_lines },
        "energy_nj": {
            "compute": e.compute,
            "on_chip_memory": e.on_chip_memory(),
            "l3": be.l3,
            "dram": be.dram(),
            "total": total,
            "icache": e.icache, "l1": e.l1, "l2": e.l2, "stream_buffers": e.stream_buffers,
            "dram_background": be.dram_background, "dram_activate": be.dram_activate,
            "dram_read_write": be.dram_read_write, "dram_refresh": be.dram_refresh,
        },
        "edp_joule_seconds": total * 1e-9 * seconds,
        "timeline": {
            "bucket_cycles": bucket,
            "tm_issue_rate": tm_lines,
            "thread_issue_rate_bins": 32.min(buckets.max(1)),
            "thread_issue_rate": thread_lines,
        },
    });
    Some(BoardTiming { cycles, seconds, stats, summary })
}

/// The summary as a few lines of text.
pub fn text(s: &Value) -> String {
    let f = |v: &Value| v.as_f64().unwrap_or(0.0);
    let mut out = String::new();
    out += &format!(
        "timing ({}): {} cycles = {:.6} ms at {} GHz; issue rate {:.3} instr/cycle/TP\n",
        s["fidelity"].as_str().unwrap_or("?"),
        s["cycles"],
        f(&s["seconds"]) * 1e3,
        s["clock_ghz"],
        f(&s["issue_rate"])
    );
    let stalls: Vec<String> = REASONS
        .iter()
        .map(|r| r.name())
        .chain(["idle"])
        .map(|r| format!("{r} {:.1}%", 100.0 * f(&s["stalls"][r]["fraction"])))
        .collect();
    out += &format!("  TP cycles: issuing {:.1}%; stalled: {}\n", 100.0 * f(&s["issue_rate"]), stalls.join(", "));
    let units: Vec<String> =
        UNIT_NAMES.iter().map(|u| format!("{u} {:.1}%", 100.0 * f(&s["units"][*u]["utilisation"]))).collect();
    out += &format!("  unit utilisation: {}\n", units.join(", "));
    out += &format!(
        "  L1 hit rate {:.2}% of {} accesses; L2 {:.2}% of {}; L3 {:.2}% of {}\n",
        100.0 * f(&s["l1"]["hit_rate"]),
        s["l1"]["accesses"],
        100.0 * f(&s["l2"]["hit_rate"]),
        s["l2"]["accesses"],
        100.0 * f(&s["l3"]["hit_rate"]),
        s["l3"]["accesses"]
    );
    let d = &s["dram"];
    out += &format!(
        "  DRAM: {} reads, {} writes, row-hit rate {:.1}%, read latency {:.1} cycles, bandwidth {:.2} GB/s average, {:.2} peak\n",
        d["reads"],
        d["writes"],
        100.0 * f(&d["row_hit_rate"]),
        f(&d["avg_read_latency_cycles"]),
        f(&d["avg_bandwidth_gbs"]),
        f(&d["peak_bandwidth_gbs"])
    );
    let e = &s["energy_nj"];
    out += &format!(
        "  energy: {:.3} mJ (compute {:.3}, on-chip memory {:.3}, L3 {:.3}, DRAM {:.3}); EDP {:.3e} J s\n",
        f(&e["total"]) * 1e-6,
        f(&e["compute"]) * 1e-6,
        f(&e["on_chip_memory"]) * 1e-6,
        f(&e["l3"]) * 1e-6,
        f(&e["dram"]) * 1e-6,
        f(&s["edp_joule_seconds"])
    );
    out
}
