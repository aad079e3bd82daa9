//! `machrt dram`: the DRAM model alone on a request trace (DRAMsim3's text format: `ADDRESS
//! READ|WRITE CYCLE` per line, address in hex, cycle in DRAM clocks), for checking a DRAM
//! configuration against other simulators. Reports reads, writes, average read latency,
//! bandwidth and row-buffer hit rate.

use crate::say::Say;
use machrt::config::BoardConfig;
use machrt::timing::dram::Dram;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct DramArgs {
    /// The trace: one request per line, `0x1F40 READ 120` (address, READ or WRITE, arrival
    /// cycle in DRAM clocks, non-decreasing). Blank lines and `#` comments are skipped.
    pub trace: PathBuf,
    /// Board configuration whose [dram] section is used (default: the built-in GDDR5).
    #[arg(long, value_name = "BOARD.toml")]
    pub config: Option<PathBuf>,
    /// Bytes per request (one burst; the L2 line in full runs).
    #[arg(long, value_name = "BYTES", default_value_t = 64)]
    pub request_bytes: u32,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One parsed request.
struct Request {
    addr: u32,
    write: bool,
    cycle: u64,
}

fn parse(path: &Path) -> Result<Vec<Request>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
    let mut out = Vec::new();
    let mut last = 0;
    for (i, line) in text.lines().enumerate() {
        let at = |m: &str| format!("error: {}:{}: {m}", path.display(), i + 1);
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        let [addr, op, cycle] = f[..] else {
            return Err(at("expected `ADDRESS READ|WRITE CYCLE`"));
        };
        let digits = addr.strip_prefix("0x").or_else(|| addr.strip_prefix("0X")).unwrap_or(addr);
        let addr = u64::from_str_radix(digits, 16).map_err(|_| at(&format!("`{addr}` is not a hex address")))?;
        let addr = u32::try_from(addr).map_err(|_| at("address beyond 32 bits"))?;
        let write = match op {
            "READ" | "read" => false,
            "WRITE" | "write" => true,
            other => return Err(at(&format!("`{other}`: expected READ or WRITE"))),
        };
        let cycle: u64 = cycle.parse().map_err(|_| at(&format!("`{cycle}` is not a cycle number")))?;
        if cycle < last {
            return Err(at(&format!("cycle {cycle} is before the previous request's {last}")));
        }
        last = cycle;
        out.push(Request { addr, write, cycle });
    }
    if out.is_empty() {
        return Err(format!("error: {}: no requests", path.display()));
    }
    Ok(out)
}

pub fn dram(args: DramArgs) -> Result<(), String> {
    let config = match &args.config {
        Some(p) => BoardConfig::load(p).map_err(|e| e.say())?,
        None => BoardConfig::default(),
    };
    if !args.request_bytes.is_power_of_two() || args.request_bytes < 4 {
        return Err(format!("error: --request-bytes {}: a power of two, at least 4", args.request_bytes));
    }
    config.dram.validate(args.request_bytes).map_err(|e| format!("error: {e}"))?;
    let requests = parse(&args.trace)?;
    // Run the model at the DRAM clock: one core cycle is one DRAM cycle here.
    let mut d = Dram::new(&config.dram, config.dram.clock_ghz, args.request_bytes, false);
    let mut issued = std::collections::HashMap::new();
    let mut next = 0;
    let mut done = 0u64;
    let mut read_latency = 0u64;
    let mut waited = 0u64;
    let mut reads = 0u64;
    // Requests go in trace order; one that finds its channel's queue full waits (and so do
    // the ones after it) until a decision makes room, as DRAMsim3's trace-driven CPU does.
    // Latency counts from acceptance to data.
    let mut blocked_since: Option<u64> = None;
    loop {
        let due = requests.get(next).map(|r| r.cycle);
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
    let end = c.last_data.max(done).max(1);
    let bytes = (c.reads + c.writes) * u64::from(args.request_bytes);
    let seconds = end as f64 / (config.dram.clock_ghz * 1e9);
    let accesses = (c.row_hits + c.row_misses + c.row_conflicts).max(1);
    let report = serde_json::json!({
        "requests": requests.len(),
        "reads": c.reads,
        "writes": c.writes,
        "cycles": end,
        "avg_read_latency_cycles": if reads == 0 { 0.0 } else { read_latency as f64 / reads as f64 },
        "cycles_waiting_for_queue_room": waited,
        "bandwidth_gbs": bytes as f64 / seconds / 1e9,
        "row_hit_rate": c.row_hits as f64 / accesses as f64,
        "row_hits": c.row_hits,
        "row_misses": c.row_misses,
        "row_conflicts": c.row_conflicts,
        "refreshes": c.refreshes,
    });
    if args.json {
        println!("{report:#}");
    } else {
        println!(
            "{} requests ({} reads, {} writes) in {} DRAM cycles: average read latency {:.2} cycles, \
             bandwidth {:.2} GB/s, row-hit rate {:.1}% ({} hits, {} misses, {} conflicts), {} refreshes",
            requests.len(),
            c.reads,
            c.writes,
            end,
            report["avg_read_latency_cycles"].as_f64().unwrap_or(0.0),
            report["bandwidth_gbs"].as_f64().unwrap_or(0.0),
            100.0 * report["row_hit_rate"].as_f64().unwrap_or(0.0),
            c.row_hits,
            c.row_misses,
            c.row_conflicts,
            c.refreshes
        );
    }
    Ok(())
}
