//! The board's statistics in a timed run's report: the L3, the DRAM, the links and their
//! energy, filled from the board's models.

use crate::shared::BoardMem;
use machrt_timing::config::Energy;
use machrt_timing::link::Uplink;
use machrt_timing::report::{accesses, cache_values};
use machrt_timing::stats::{BOARD_ENERGY_STATS, DRAM_STATS, L3_STATS, LINK_STATS, Registry};

/// Fills the board's statistics (L3, DRAM, links, energy) over a frame of `cycles`; returns
/// its energy by component (`BOARD_ENERGY_STATS` order).
pub fn fill_board(
    reg: &mut Registry,
    b: &BoardMem,
    links: &[&Uplink],
    energy: &Energy,
    clock_ghz: f64,
    line_bytes: u32,
    cycles: u64,
) -> [f64; 6] {
    let cycles = cycles.max(1);
    if let Some(l3) = &b.l3 {
        let g = reg.group("board.l3", L3_STATS);
        reg.set(g, &cache_values(&l3.counts, b.counts.l3_bank_wait, 0)[..9]);
    }
    let d = &b.dram.counts;
    let dram_acc = d.reads + d.writes;
    let bytes = dram_acc * u64::from(line_bytes);
    let seconds = cycles as f64 / (clock_ghz * 1e9);
    let bucket_s = b.dram.bucket_cycles.max(1) as f64 / (clock_ghz * 1e9);
    let peak =
        b.dram.timeline.iter().map(|&n| f64::from(n) * f64::from(line_bytes) / bucket_s / 1e9).fold(0.0, f64::max);
    let g = reg.group("board.dram", DRAM_STATS);
    reg.set(
        g,
        &[
            d.reads as f64,
            d.writes as f64,
            d.row_hits as f64,
            d.row_misses as f64,
            d.row_conflicts as f64,
            if dram_acc == 0 {
                0.0
            } else {
                d.row_hits as f64 / (d.row_hits + d.row_misses + d.row_conflicts).max(1) as f64
            },
            d.activates as f64,
            d.refreshes as f64,
            if d.reads == 0 { 0.0 } else { d.read_latency_sum as f64 / d.reads as f64 },
            bytes as f64,
            bytes as f64 / seconds / 1e9,
            peak,
            d.busy_cycles as f64,
        ],
    );
    for (c, l) in links.iter().enumerate() {
        let g = reg.group(&format!("board.link.chip{c}"), LINK_STATS);
        let down_wait = b.counts.link_down_wait.get(c).copied().unwrap_or(0);
        reg.set(g, &[l.lines_up as f64, l.lines_down as f64, l.wait as f64, down_wait as f64]);
    }
    let l3 = b.l3.as_ref().map_or(0, |l3| accesses(&l3.counts)) as f64 * energy.l3_access;
    let de = b.dram.energy_nj(cycles, clock_ghz);
    let e = [l3, de[0], de[1], de[2], de[3], l3 + de.iter().sum::<f64>()];
    let g = reg.group("board.energy", BOARD_ENERGY_STATS);
    reg.set(g, &e);
    e
}
