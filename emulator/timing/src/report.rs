//! What a timed run reports: each chip's and the board's registered statistics filled from
//! their models, and the energy by component.

use crate::cache::CacheCounts;
use crate::engine::{ChipTiming, REASONS};
use crate::params::UNIT_NAMES;
use crate::stats::{
    CACHE_STATS, CHIP_STATS, ENERGY_STATS, Group, ICACHE_STATS, Registry, STREAM_HW_STATS, TP_STATS, UNIT_STATS,
};
use machrt_isa::{INSTRUCTIONS, TimingClass};

/// Handles of one chip's registered statistics.
#[derive(Clone, Debug)]
pub struct Groups {
    chip: Group,
    tms: Vec<(Group, [Group; 4], Group, Group)>,
    l2: Group,
    stream: Group,
    energy: Group,
}

/// Registers a chip's statistics (called when the chip's models are built).
pub fn register(reg: &mut Registry, chip: u32, tms: usize) -> Groups {
    let p = format!("chip{chip}");
    let chip_g = reg.group(&p, CHIP_STATS);
    let tms = (0..tms)
        .map(|tm| {
            let t = format!("{p}.tm{tm}");
            let tp = reg.group(&format!("{t}.tp"), TP_STATS);
            let units = UNIT_NAMES.map(|u| reg.group(&format!("{t}.{u}"), UNIT_STATS));
            let ic = reg.group(&format!("{t}.icache"), ICACHE_STATS);
            let l1 = reg.group(&format!("{t}.l1"), CACHE_STATS);
            (tp, units, ic, l1)
        })
        .collect();
    Groups {
        chip: chip_g,
        tms,
        l2: reg.group(&format!("{p}.l2"), CACHE_STATS),
        stream: reg.group(&format!("{p}.stream_hw"), STREAM_HW_STATS),
        energy: reg.group(&format!("{p}.energy"), ENERGY_STATS),
    }
}

/// Accesses of a cache: loads and stores, hits and misses.
pub fn accesses(c: &CacheCounts) -> u64 {
    c.load_hits + c.load_misses + c.store_hits + c.store_misses
}

/// A cache's values in `CACHE_STATS` order.
pub fn cache_values(c: &CacheCounts, bank_wait: u64, mshr_wait: u64) -> Vec<f64> {
    let a = accesses(c);
    let hits = c.load_hits + c.store_hits;
    vec![
        c.load_hits as f64,
        c.load_misses as f64,
        c.store_hits as f64,
        c.store_misses as f64,
        c.hits_in_flight as f64,
        c.evictions as f64,
        c.writebacks as f64,
        if a == 0 { 0.0 } else { hits as f64 / a as f64 },
        bank_wait as f64,
        mshr_wait as f64,
    ]
}

/// Energy of one chip by component (nJ), in `ENERGY_STATS` order.
pub fn energy(t: &ChipTiming, op_counts: &[u64]) -> [f64; 6] {
    let e = &t.p.energy;
    let mut compute = 0.0;
    let mut regs = 0u64;
    for (row, &n) in INSTRUCTIONS.iter().zip(op_counts) {
        let per = match row.class {
            TimingClass::IntAlu => e.int_alu,
            TimingClass::IntMul => e.int_mul,
            TimingClass::IntDiv => e.int_div,
            TimingClass::FpAdd => e.fp_add,
            TimingClass::FpMul => e.fp_mul,
            TimingClass::FpFma => e.fp_fma,
            TimingClass::FpDiv => e.fp_div,
            TimingClass::FpSqrt => e.fp_sqrt,
            TimingClass::RayBox => e.ray_box,
            TimingClass::RayTri => e.ray_tri,
            _ => e.other,
        };
        compute += per * n as f64;
        regs +=
            n * row.operands.iter().filter(|o| o.fields().first().is_some_and(|f| f.name().starts_with("r"))).count()
                as u64;
    }
    compute += regs as f64 * e.register_access;
    let fetches: u64 = t.thread_totals().iter().map(|x| x.0).sum();
    let l1 = accesses(&t.mem.l1_counts()) as f64 * e.l1_access;
    let l2 = accesses(&t.mem.l2.counts) as f64 * e.l2_access;
    let icache = fetches as f64 * e.icache_access;
    let c = &t.shw.counts;
    let big = c.scene_buffer_accesses + c.vector_buffer_accesses + c.frame_buffer_accesses;
    let stream = big as f64 * e.stream_buffer_access + (c.staging_hits + c.staging_fills) as f64 * e.staging_access;
    let local: u64 = t.tm_counts.iter().map(|c| c.local_store).sum();
    let l1 = l1 + local as f64 * e.local_store_access;
    let total = compute + icache + l1 + l2 + stream;
    [compute, icache, l1, l2, stream, total]
}

/// Fills a chip's registered statistics at the end of a run; returns its energy by component
/// (`ENERGY_STATS` order).
pub fn fill(reg: &mut Registry, g: &Groups, t: &ChipTiming, op_counts: &[u64]) -> [f64; 6] {
    let cycles = t.finish_cycle().max(1);
    let threads = t.thread_totals();
    let instructions: u64 = threads.iter().map(|x| x.0).sum();
    let tps = threads.len().max(1) as f64;
    let per_tm = threads.len() / g.tms.len().max(1);
    let m = &t.mem.counts;
    let overflows = t.calendar_overflows();
    reg.set(
        g.chip,
        &[
            cycles as f64,
            instructions as f64,
            instructions as f64 / cycles as f64 / tps,
            m.l1_l2_lines as f64,
            m.l2_l3_lines as f64,
            overflows as f64,
        ],
    );
    for (tm, (tp_g, unit_g, ic_g, l1_g)) in g.tms.iter().enumerate() {
        let mine = &threads[tm * per_tm..(tm + 1) * per_tm];
        let issued: u64 = mine.iter().map(|x| x.0).sum();
        let mut v = vec![issued as f64];
        for r in REASONS {
            v.push(mine.iter().map(|x| x.1[r as usize]).sum::<u64>() as f64);
        }
        v.push(issued as f64 / cycles as f64 / per_tm.max(1) as f64);
        reg.set(*tp_g, &v);
        let c = &t.tm_counts[tm];
        for (k, ug) in unit_g.iter().enumerate() {
            let lanes = f64::from(t.p.unit_counts[k].max(1));
            reg.set(
                *ug,
                &[
                    c.unit_ops[k] as f64,
                    c.unit_busy[k] as f64,
                    c.unit_wait[k] as f64,
                    c.unit_busy[k] as f64 / (cycles as f64 * lanes),
                ],
            );
        }
        reg.set(*ic_g, &[issued as f64, c.icache_wait as f64]);
        reg.set(*l1_g, &cache_values(&t.mem.l1[tm].counts, m.l1_bank_wait[tm], m.l1_mshr_wait[tm]));
    }
    reg.set(g.l2, &cache_values(&t.mem.l2.counts, m.l2_bank_wait, m.l2_mshr_wait));
    let c = &t.shw.counts;
    reg.set(
        g.stream,
        &[
            c.treelet_prefetches,
            c.early_prefetches,
            c.prefetch_lines,
            c.prefetches_queued,
            c.fetches_waiting_for_treelet,
            c.treelet_wait_cycles,
            c.scene_buffer_accesses,
            c.scene_buffer_bank_wait,
            c.buffer_bank_wait,
            c.staging_hits,
            c.staging_fills,
            c.vector_buffer_accesses,
            c.frame_buffer_accesses,
            c.ray_lines_read,
            c.ray_lines_written,
            c.rays_spilled,
            c.hits_spilled,
        ]
        .map(|v| v as f64),
    );
    let e = energy(t, op_counts);
    reg.set(g.energy, &e);
    e
}
