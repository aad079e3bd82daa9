//! DRAM microtests with the default GDDR5 parameters at a 2 GHz core and DRAM clock (so one
//! DRAM cycle is one core cycle): tRCD = tCAS = tRP = 28, tRAS 70, tRC 98, tRRD 13, tRTP 15,
//! tCWL 20, tWTR 15, tRFC 220, tREFI 15600, a 64 B line is a 4-cycle burst (16 B per clock).
//! Default mapping (row, bank, column, channel): line L is in channel L % 16; with r = L / 16,
//! column r % 128, bank (r / 128) % 16, row r / 2048. So lines 0 and 16 share channel 0, bank
//! 0 and row 0, and line 32768 is row 1 of the same bank.

use super::*;
use crate::config::DramConfig;
use machrt_core::memory::Addr;

fn dram() -> Dram {
    Dram::new(&DramConfig::default(), 2.0, 64, false)
}

const ROW0_A: u32 = 0;
const ROW0_B: u32 = 16 * 64;
const ROW1: u32 = 32768 * 64;

/// Runs the controller until it has nothing left; returns (request, data time) in answer order.
fn drain(d: &mut Dram) -> Vec<(ReqId, u64)> {
    let mut out = Vec::new();
    while d.next_event().is_some() {
        if let Some(x) = d.step() {
            out.push((x.0, x.1.get()));
        }
    }
    out
}

#[test]
fn mapping_matches_the_comment() {
    let d = dram();
    assert_eq!(d.map(Addr(ROW0_A)), (0, 0, 0));
    assert_eq!(d.map(Addr(ROW0_B)), (0, 0, 0));
    assert_eq!(d.map(Addr(ROW1)), (0, 0, 1));
    assert_eq!(d.map(Addr(64)), (1, 0, 0));
    assert_eq!(d.map(Addr(16 * 128 * 64)), (0, 1, 0));
}

#[test]
fn closed_row_then_row_hit_then_row_conflict() {
    let mut d = dram();
    let a = d.enqueue(Addr(ROW0_A), false, Cycle(0)).unwrap();
    let b = d.enqueue(Addr(ROW0_B), false, Cycle(0)).unwrap();
    let c = d.enqueue(Addr(ROW1), false, Cycle(0)).unwrap();
    // A: ACT 0, RD at tRCD = 28, data 28 + tCAS = 56..60.
    // B (decided at 1, a row hit): RD when tCCD allows, 32; data 60..64.
    // C (row 1): PRE at max(ACT + tRAS, RD + tRTP) = 70, ACT at max(70 + tRP, 0 + tRC) = 98,
    // RD 126, data 154..158.
    assert_eq!(drain(&mut d), vec![(a, 60), (b, 64), (c, 158)]);
    let k = d.counts;
    assert_eq!((k.row_misses, k.row_hits, k.row_conflicts, k.activates), (1, 1, 1, 2));
    assert_eq!(k.read_latency_sum, 60 + 64 + 158);
}

#[test]
fn fr_fcfs_serves_a_younger_row_hit_before_an_older_conflict() {
    let mut d = dram();
    let a = d.enqueue(Addr(ROW0_A), false, Cycle(0)).unwrap();
    assert_eq!(drain(&mut d), vec![(a, 60)]);
    let conflict = d.enqueue(Addr(ROW1), false, Cycle(100)).unwrap();
    let hit = d.enqueue(Addr(ROW0_B), false, Cycle(100)).unwrap();
    // At 100 both can issue: the hit goes first (RD 100, data 128..132). The conflict then
    // precharges at max(RD + tRTP = 115, ACT + tRAS = 70) = 115, activates at 143, reads at
    // 171: data 199..203.
    assert_eq!(drain(&mut d), vec![(hit, 132), (conflict, 203)]);
}

#[test]
fn a_refresh_blocks_activates_for_trfc() {
    let mut d = dram();
    let r = d.enqueue(Addr(ROW0_A), false, Cycle(15_600)).unwrap();
    // The refresh due at tREFI = 15600 starts then (no row open): no ACT before 15820; RD 15848,
    // data 15876..15880.
    assert_eq!(drain(&mut d), vec![(r, 15_880)]);
    assert_eq!(d.counts.refreshes, 1);
    // With a row open, refresh first precharges it (tRP): a read of the same row after the
    // next refresh is a row miss: refresh at 31200 + 28, ACT 31448, RD 31476, data ..31508.
    let r2 = d.enqueue(Addr(ROW0_B), false, Cycle(31_200)).unwrap();
    assert_eq!(drain(&mut d), vec![(r2, 31_508)]);
    assert_eq!((d.counts.refreshes, d.counts.row_hits, d.counts.row_misses), (2, 0, 2));
}

#[test]
fn writes_drain_at_the_high_watermark_before_a_waiting_read() {
    let mut d = dram();
    // 48 writes (the high watermark) to row 0 of bank 0, channel 0, and one read, all at 0.
    for k in 0..48 {
        assert_eq!(d.enqueue(Addr(16 * 64 * k), true, Cycle(0)), None);
    }
    let r = d.enqueue(Addr(ROW0_A), false, Cycle(0)).unwrap();
    // Draining: 32 writes go first (down to the low watermark, 16). Write k (from 0) issues
    // its column command at 28 + 4k; the last one's data ends at 176. The read then waits
    // tWTR after it: RD at 191, data 219..223.
    assert_eq!(drain(&mut d), vec![(r, 223)]);
    // The remaining 16 writes go once no read waits.
    assert_eq!(d.counts.writes, 48);
    assert!(!d.busy());
}

#[test]
fn fixed_latency_mode_ignores_state() {
    let mut d = Dram::new(&DramConfig::default(), 2.0, 64, true);
    let a = d.enqueue(Addr(ROW0_A), false, Cycle(10)).unwrap();
    let b = d.enqueue(Addr(ROW1), false, Cycle(10)).unwrap();
    // Every read takes the closed-row latency, tRCD + tCAS + burst = 60.
    assert_eq!(drain(&mut d), vec![(a, 70), (b, 70)]);
}

#[test]
fn simple_model_is_latency_plus_bandwidth() {
    let cfg = DramConfig { model: DramModel::Simple, simple_latency: 100, ..DramConfig::default() };
    let mut d = Dram::new(&cfg, 2.0, 64, false);
    let a = d.enqueue(Addr(ROW0_A), false, Cycle(0)).unwrap();
    let b = d.enqueue(Addr(ROW0_B), false, Cycle(0)).unwrap();
    // Same channel: the second line's burst follows the first's.
    assert_eq!(drain(&mut d), vec![(a, 100), (b, 104)]);
}
