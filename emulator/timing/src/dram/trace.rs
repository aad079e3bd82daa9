//! The DRAM model alone on a request trace (DRAMsim3's text format: `ADDRESS READ|WRITE
//! CYCLE` per line, address in hex, cycle in DRAM clocks), for checking a DRAM configuration
//! against other simulators: parsing with located errors, the trace-driven replay, and its
//! report (reads, writes, average read latency, bandwidth, row-buffer hit rate).

use super::Dram;
use crate::config::DramConfig;
use crate::time::Cycle;
use machrt_core::memory::Addr;
use std::collections::HashMap;

/// One request of a trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceRequest {
    pub addr: Addr,
    pub write: bool,
    /// Arrival, in DRAM clocks.
    pub cycle: u64,
}

/// A line of a trace that is not a request (1-based line number).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", if *line == 0 { String::new() } else { format!("{line}: ") })]
pub struct TraceError {
    /// 0 for the trace as a whole (it has no requests).
    pub line: usize,
    pub message: String,
}

/// The latest arrival a trace may give: far beyond any real trace (39 hours at 2 GHz), and
/// far enough below 2^64 that no time the model computes from it can overflow.
pub const MAX_CYCLE: u64 = 1 << 48;

/// The requests of a trace's text. Blank lines and `#` comments are skipped; cycles must not
/// decrease.
pub fn parse(text: &str) -> Result<Vec<TraceRequest>, TraceError> {
    let mut out = Vec::new();
    let mut last = 0;
    for (i, line) in text.lines().enumerate() {
        let at = |message: String| TraceError { line: i + 1, message };
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        let [addr, op, cycle] = f[..] else {
            return Err(at("expected `ADDRESS READ|WRITE CYCLE`".into()));
        };
        let digits = addr.strip_prefix("0x").or_else(|| addr.strip_prefix("0X")).unwrap_or(addr);
        let wide = u64::from_str_radix(digits, 16).map_err(|_| at(format!("`{addr}` is not a hex address")))?;
        let addr = u32::try_from(wide).map_err(|_| at(format!("address {addr} is beyond 32 bits")))?;
        let write = match op {
            "READ" | "read" => false,
            "WRITE" | "write" => true,
            other => return Err(at(format!("`{other}`: expected READ or WRITE"))),
        };
        let cycle: u64 = cycle.parse().map_err(|_| at(format!("`{cycle}` is not a cycle number")))?;
        if cycle > MAX_CYCLE {
            return Err(at(format!("cycle {cycle} is beyond the model's range (2^48 cycles)")));
        }
        if cycle < last {
            return Err(at(format!("cycle {cycle} is before the previous request's {last}")));
        }
        last = cycle;
        out.push(TraceRequest { addr: Addr(addr), write, cycle });
    }
    if out.is_empty() {
        return Err(TraceError { line: 0, message: "no requests".into() });
    }
    Ok(out)
}

/// What a replay measured (cycles are DRAM clocks).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TraceReport {
    pub requests: usize,
    pub reads: u64,
    pub writes: u64,
    pub cycles: u64,
    pub avg_read_latency_cycles: f64,
    pub cycles_waiting_for_queue_room: u64,
    pub bandwidth_gbs: f64,
    pub row_hit_rate: f64,
    pub row_hits: u64,
    pub row_misses: u64,
    pub row_conflicts: u64,
    pub refreshes: u64,
}

/// Replays `requests` of `request_bytes` each through a DRAM of `cfg` (checked by the caller).
///
/// Requests go in trace order; one that finds its channel's queue full waits (and so do the
/// ones after it) until a decision makes room, as DRAMsim3's trace-driven CPU does. Latency
/// counts from acceptance to data.
pub fn replay(cfg: &DramConfig, request_bytes: u32, requests: &[TraceRequest]) -> TraceReport {
    // The model runs at the DRAM clock: one core cycle is one DRAM cycle here.
    let mut d = Dram::new(cfg, cfg.clock_ghz, request_bytes, false);
    let mut issued = HashMap::new();
    let mut next = 0;
    let mut done = Cycle::ZERO;
    let (mut read_latency, mut waited, mut reads) = (0u64, 0u64, 0u64);
    let mut blocked_since: Option<Cycle> = None;
    loop {
        let due = requests.get(next).map(|r| Cycle(r.cycle));
        let room = requests.get(next).is_some_and(|r| d.can_accept(r.addr, r.write));
        match (d.next_event(), due) {
            (Some(e), Some(c)) if e < c || !room => {}
            (_, Some(c)) => {
                let r = &requests[next];
                let at = blocked_since.take().map_or(c, |_| c.max(d.last_decision));
                waited += at - c;
                if let Some(id) = d.enqueue(r.addr, r.write, at) {
                    issued.insert(id, at);
                }
                next += 1;
                continue;
            }
            (None, None) => break,
            (Some(_), None) => {}
        }
        if !room && due.is_some() {
            blocked_since.get_or_insert(d.last_decision);
        }
        if let Some((id, t)) = d.step() {
            let arrival = issued.remove(&id).unwrap_or(t);
            read_latency += t - arrival;
            reads += 1;
            done = done.max(t);
        }
    }
    let c = d.counts;
    let end = c.last_data.max(done.get()).max(1);
    let bytes = (c.reads + c.writes) * u64::from(request_bytes);
    let seconds = end as f64 / (cfg.clock_ghz * 1e9);
    TraceReport {
        requests: requests.len(),
        reads: c.reads,
        writes: c.writes,
        cycles: end,
        avg_read_latency_cycles: if reads == 0 { 0.0 } else { read_latency as f64 / reads as f64 },
        cycles_waiting_for_queue_room: waited,
        bandwidth_gbs: bytes as f64 / seconds / 1e9,
        row_hit_rate: c.row_hit_rate(),
        row_hits: c.row_hits,
        row_misses: c.row_misses,
        row_conflicts: c.row_conflicts,
        refreshes: c.refreshes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_lines_are_named_by_number() {
        let e = |t: &str| parse(t).unwrap_err().to_string();
        assert_eq!(e("0x40 READ 1\n\n0x80 MOVE 2"), "3: `MOVE`: expected READ or WRITE");
        assert_eq!(e("0x40 READ 5\n0x80 READ 2"), "2: cycle 2 is before the previous request's 5");
        assert_eq!(e("zz READ 1"), "1: `zz` is not a hex address");
        assert_eq!(e("0x1_0000_0000 READ 1"), "1: `0x1_0000_0000` is not a hex address");
        assert_eq!(e("0x100000000 READ 1"), "1: address 0x100000000 is beyond 32 bits");
        assert_eq!(e("0x40 READ"), "1: expected `ADDRESS READ|WRITE CYCLE`");
        assert_eq!(e("# nothing\n"), "no requests");
        assert_eq!(
            e("0x40 READ 281474976710657"),
            "1: cycle 281474976710657 is beyond the model's range (2^48 cycles)"
        );
    }

    #[test]
    fn one_read_to_a_closed_row_takes_rcd_cas_and_a_burst() {
        let cfg = DramConfig::default();
        let r = replay(&cfg, 64, &parse("0x0 READ 10 # a comment\n").unwrap());
        // A 64-byte burst at 16 bytes a clock takes 4 clocks.
        let burst = 64 / cfg.bytes_per_clock;
        assert_eq!((r.reads, r.writes, r.requests, r.row_misses), (1, 0, 1, 1));
        assert_eq!(r.avg_read_latency_cycles, f64::from(cfg.t_rcd + cfg.t_cas + burst), "{r:?}");
        assert_eq!(r.cycles, 10 + u64::from(cfg.t_rcd + cfg.t_cas + burst));
    }

    #[test]
    fn far_apart_requests_take_no_time_or_memory_for_the_gap() {
        // Without refresh and with it: the idle channel's refreshes are taken at once, and
        // the bandwidth timeline keeps the two buckets that moved data, not those between.
        let mut cfg = DramConfig::default();
        let requests = parse(&format!("0x0 READ 0\n0x40 READ {MAX_CYCLE}\n")).unwrap();
        let with = replay(&cfg, 64, &requests);
        let interval = u64::from(cfg.t_refi);
        assert_eq!(with.refreshes, MAX_CYCLE / interval, "{with:?}");
        cfg.t_refi = 0;
        let without = replay(&cfg, 64, &requests);
        assert_eq!((without.refreshes, without.reads), (0, 2));
        assert!(without.cycles > MAX_CYCLE);
    }
}
