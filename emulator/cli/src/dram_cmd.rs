//! `machrt dram`: the DRAM model alone on a request trace (`machrt_timing::dram::trace`
//! parses, replays and measures; this reads the file and prints).

use crate::say::Say;
use crate::status::{Failure, usage};
use machrt::config::BoardConfig;
use machrt::timing::dram::trace;
use std::path::PathBuf;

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

pub fn dram(args: DramArgs) -> Result<(), Failure> {
    let config = match &args.config {
        Some(p) => BoardConfig::load(p).map_err(|e| e.say())?,
        None => BoardConfig::default(),
    };
    if !args.request_bytes.is_power_of_two() || args.request_bytes < 4 {
        return Err(usage(format!("error: --request-bytes {}: a power of two, at least 4", args.request_bytes)));
    }
    config.dram.validate(args.request_bytes).map_err(|e| format!("error: {e}"))?;
    let path = args.trace.display();
    let text = std::fs::read_to_string(&args.trace).map_err(|e| format!("error: cannot read `{path}`: {e}"))?;
    let requests = trace::parse(&text).map_err(|e| match e.line {
        0 => format!("error: {path}: {}", e.message),
        n => format!("error: {path}:{n}: {}", e.message),
    })?;
    let r = trace::replay(&config.dram, args.request_bytes, &requests);
    if args.json {
        println!("{:#}", serde_json::to_value(&r).map_err(|e| format!("error: {e}"))?);
    } else {
        println!(
            "{} requests ({} reads, {} writes) in {} DRAM cycles: average read latency {:.2} cycles, \
             bandwidth {:.2} GB/s, row-hit rate {:.1}% ({} hits, {} misses, {} conflicts), {} refreshes",
            r.requests,
            r.reads,
            r.writes,
            r.cycles,
            r.avg_read_latency_cycles,
            r.bandwidth_gbs,
            100.0 * r.row_hit_rate,
            r.row_hits,
            r.row_misses,
            r.row_conflicts,
            r.refreshes
        );
    }
    Ok(())
}
