//! What a timed run reports: each chip's and the board's registered statistics filled from
//! their models, and the energy by component.

use crate::engine::{ChipTiming, REASONS};
use crate::params::UNIT_NAMES;
use crate::stats::{
    CACHE_STATS, CHIP_STATS, CacheView, ChipEnergy, ChipView, ENERGY_STATS, Group, ICACHE_STATS, ICacheView, Registry,
    STREAM_HW_STATS, TP_STATS, TpView, UNIT_STATS, UnitView,
};
use crate::streamhw::StreamHwCounts;
use machrt_isa::{INSTRUCTIONS, TimingClass};

/// Handles of one chip's registered statistics.
#[derive(Clone, Debug)]
pub struct Groups {
    chip: Group<ChipView>,
    tms: Vec<TmGroups>,
    l2: Group<CacheView>,
    stream: Group<StreamHwCounts>,
    energy: Group<ChipEnergy>,
}

/// Handles of one TM's statistics.
#[derive(Clone, Debug)]
struct TmGroups {
    tp: Group<TpView>,
    units: [Group<UnitView>; 4],
    icache: Group<ICacheView>,
    l1: Group<CacheView>,
}

/// Registers a chip's statistics (called when the chip's models are built).
pub fn register(reg: &mut Registry, chip: u32, tms: usize) -> Groups {
    let p = format!("chip{chip}");
    let chip_g = reg.group(&p, CHIP_STATS);
    let tms = (0..tms)
        .map(|tm| {
            let t = format!("{p}.tm{tm}");
            TmGroups {
                tp: reg.group(&format!("{t}.tp"), TP_STATS),
                units: UNIT_NAMES.map(|u| reg.group(&format!("{t}.{u}"), UNIT_STATS)),
                icache: reg.group(&format!("{t}.icache"), ICACHE_STATS),
                l1: reg.group(&format!("{t}.l1"), CACHE_STATS),
            }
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

/// Energy of one chip by component (nJ).
pub fn energy(t: &ChipTiming, op_counts: &[u64]) -> ChipEnergy {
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
    let l1 = t.mem.l1_counts().accesses() as f64 * e.l1_access;
    let l2 = t.mem.l2.counts.accesses() as f64 * e.l2_access;
    let icache = fetches as f64 * e.icache_access;
    let c = &t.shw.counts;
    let big = c.scene_buffer_accesses + c.vector_buffer_accesses + c.frame_buffer_accesses;
    let stream = big as f64 * e.stream_buffer_access + (c.staging_hits + c.staging_fills) as f64 * e.staging_access;
    let local: u64 = t.tm_counts.iter().map(|c| c.local_store).sum();
    let l1 = l1 + local as f64 * e.local_store_access;
    ChipEnergy { compute, icache, l1, l2, stream_buffers: stream }
}

/// Fills a chip's registered statistics at the end of a run; returns its energy by component.
pub fn fill(reg: &mut Registry, g: &Groups, t: &ChipTiming, op_counts: &[u64]) -> ChipEnergy {
    let cycles = t.finish_cycle().get().max(1);
    let threads = t.thread_totals();
    let instructions: u64 = threads.iter().map(|x| x.0).sum();
    let per_tm = threads.len() / g.tms.len().max(1);
    let m = &t.mem.counts;
    reg.fill(
        g.chip,
        &ChipView {
            cycles,
            instructions,
            tps: threads.len(),
            l1_l2_lines: m.l1_l2_lines,
            l2_l3_lines: m.l2_l3_lines,
            calendar_overflows: t.calendar_overflows(),
        },
    );
    for (tm, tg) in g.tms.iter().enumerate() {
        let mine = &threads[tm * per_tm..(tm + 1) * per_tm];
        let issued: u64 = mine.iter().map(|x| x.0).sum();
        let stalls = REASONS.map(|r| mine.iter().map(|x| x.1[r as usize]).sum::<u64>());
        reg.fill(tg.tp, &TpView { issued, stalls, cycles, tps: per_tm });
        let c = &t.tm_counts[tm];
        for (k, ug) in tg.units.iter().enumerate() {
            let view = UnitView {
                ops: c.unit_ops[k],
                busy: c.unit_busy[k],
                wait: c.unit_wait[k],
                cycles,
                lanes: t.p.unit_counts[k],
            };
            reg.fill(*ug, &view);
        }
        reg.fill(tg.icache, &ICacheView { fetches: issued, bank_wait: c.icache_wait });
        let l1 =
            CacheView { counts: t.mem.l1[tm].counts, bank_wait: m.l1_bank_wait[tm], mshr_wait: m.l1_mshr_wait[tm] };
        reg.fill(tg.l1, &l1);
    }
    reg.fill(g.l2, &CacheView { counts: t.mem.l2.counts, bank_wait: m.l2_bank_wait, mshr_wait: m.l2_mshr_wait });
    reg.fill(g.stream, &t.shw.counts);
    let e = energy(t, op_counts);
    reg.fill(g.energy, &e);
    e
}
