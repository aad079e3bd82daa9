//! Named statistics (gem5 style): each component registers its statistics under a dotted
//! path (`chip0.tm3.ray_tri.busy_cycles`) with a unit and a description when it is built; at
//! the end of a run the values are filled in, in registration order, and dumped as text and
//! JSON.

/// One registered statistic.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Def {
    pub path: String,
    pub unit: &'static str,
    pub desc: &'static str,
}

/// The statistics a kind of component has: (name, unit, description).
pub type Table = &'static [(&'static str, &'static str, &'static str)];

/// A component instance's statistics: a run of consecutive entries.
#[derive(Clone, Copy, Debug)]
pub struct Group {
    base: usize,
    len: usize,
}

#[derive(Clone, Debug, Default)]
pub struct Registry {
    pub defs: Vec<Def>,
    pub values: Vec<f64>,
}

impl Registry {
    /// Registers `table` under `prefix` (e.g. `chip0.tm3.l1`).
    pub fn group(&mut self, prefix: &str, table: Table) -> Group {
        let base = self.defs.len();
        for (name, unit, desc) in table {
            self.defs.push(Def { path: format!("{prefix}.{name}"), unit, desc });
            self.values.push(0.0);
        }
        Group { base, len: table.len() }
    }

    /// Fills a group's values, in its table's order.
    pub fn set(&mut self, g: Group, values: &[f64]) {
        debug_assert_eq!(values.len(), g.len);
        self.values[g.base..g.base + g.len].copy_from_slice(&values[..g.len]);
    }

    /// Appends another registry (a chip's into the board's).
    pub fn extend(&mut self, other: &Registry) {
        self.defs.extend(other.defs.iter().cloned());
        self.values.extend(&other.values);
    }

    pub fn get(&self, path: &str) -> Option<f64> {
        self.defs.iter().position(|d| d.path == path).map(|i| self.values[i])
    }

    /// `path value unit # description`, one per line (gem5's stats.txt layout).
    pub fn text(&self) -> String {
        let width = self.defs.iter().map(|d| d.path.len()).max().unwrap_or(0);
        let mut s = String::new();
        for (d, v) in self.defs.iter().zip(&self.values) {
            let v = if v.fract() == 0.0 && v.abs() < 1e15 { format!("{v:.0}") } else { format!("{v:.6}") };
            s.push_str(&format!("{:<width$} {v:>20} {:<10} # {}\n", d.path, d.unit, d.desc));
        }
        s
    }

    /// `{path: {value, unit, desc}}` in registration order.
    pub fn json(&self) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        for (d, v) in self.defs.iter().zip(&self.values) {
            m.insert(d.path.clone(), serde_json::json!({ "value": v, "unit": d.unit, "desc": d.desc }));
        }
        serde_json::Value::Object(m)
    }
}

pub const TP_STATS: Table = &[
    ("issued", "instr", "instructions issued by the TM's TPs"),
    ("stall.data", "cycles", "TP cycles waiting for a compute result"),
    ("stall.unit", "cycles", "TP cycles waiting for a shared unit's input slot"),
    ("stall.icache", "cycles", "TP cycles lost to instruction-cache bank conflicts"),
    ("stall.mem_l1", "cycles", "TP cycles waiting for data from the L1"),
    ("stall.mem_l2", "cycles", "TP cycles waiting for data from the L2"),
    ("stall.mem_board", "cycles", "TP cycles waiting for data from the board (L3 or DRAM) or for an MSHR"),
    ("stall.stream", "cycles", "TP cycles waiting in rt.fetch / rt.sync"),
    ("issue_rate", "instr/cycle", "instructions per cycle per TP, over the chip's cycles"),
];

pub const UNIT_STATS: Table = &[
    ("ops", "ops", "operations issued into the unit"),
    ("busy_cycles", "cycles", "input-slot cycles taken, summed over the unit's pipelines"),
    ("wait_cycles", "cycles", "issue cycles TPs lost waiting for a free slot"),
    ("utilisation", "ratio", "busy cycles / (chip cycles x pipelines)"),
];

pub const ICACHE_STATS: Table = &[
    ("fetches", "fetches", "instruction fetches"),
    ("bank_wait_cycles", "cycles", "issue cycles lost to bank conflicts"),
];

pub const CACHE_STATS: Table = &[
    ("load_hits", "accesses", "line loads that hit"),
    ("load_misses", "accesses", "line loads that missed"),
    ("store_hits", "accesses", "line stores that hit"),
    ("store_misses", "accesses", "line stores that missed"),
    ("hits_in_flight", "accesses", "hits on a line whose fill was still on its way"),
    ("evictions", "lines", "valid lines replaced"),
    ("writebacks", "lines", "dirty lines written to the next level"),
    ("hit_rate", "ratio", "hits / accesses"),
    ("bank_wait_cycles", "cycles", "cycles accesses waited for a busy bank"),
    ("mshr_wait_cycles", "cycles", "cycles misses waited for a free MSHR"),
];

pub const DRAM_STATS: Table = &[
    ("reads", "lines", "line reads"),
    ("writes", "lines", "line writes"),
    ("row_hits", "accesses", "accesses to the open row"),
    ("row_misses", "accesses", "accesses to a precharged bank"),
    ("row_conflicts", "accesses", "accesses that closed another row"),
    ("row_hit_rate", "ratio", "row hits / accesses"),
    ("activates", "commands", "ACT commands"),
    ("refreshes", "commands", "all-bank refreshes scheduled"),
    ("avg_read_latency", "cycles", "mean cycles from a read's arrival to its data"),
    ("bytes", "bytes", "bytes read and written"),
    ("avg_bandwidth", "GB/s", "bytes over the frame time"),
    ("peak_bandwidth", "GB/s", "highest bandwidth over one timeline bucket"),
    ("busy_cycles", "cycles", "data-bus cycles carrying data, summed over channels"),
];

pub const ENERGY_STATS: Table = &[
    ("compute", "nJ", "functional units and register files"),
    ("icache", "nJ", "instruction fetches"),
    ("l1", "nJ", "L1 and local-store (stack) accesses"),
    ("l2", "nJ", "L2 accesses"),
    ("stream_buffers", "nJ", "stream hardware buffer accesses"),
    ("total", "nJ", "everything above"),
];

pub const BOARD_ENERGY_STATS: Table = &[
    ("l3", "nJ", "L3 accesses"),
    ("dram_background", "nJ", "DRAM background power (IDD3N)"),
    ("dram_activate", "nJ", "DRAM activate/precharge"),
    ("dram_read_write", "nJ", "DRAM read and write bursts"),
    ("dram_refresh", "nJ", "DRAM refresh"),
    ("total", "nJ", "everything above"),
];

pub const LINK_STATS: Table = &[
    ("lines_up", "lines", "lines the chip sent to the L3 (reads and write-backs)"),
    ("lines_down", "lines", "lines the L3 sent to the chip"),
    ("up_wait_cycles", "cycles", "cycles requests waited for the link to the L3"),
    ("down_wait_cycles", "cycles", "cycles answers waited for the link to the chip"),
];

pub const L3_STATS: Table = &[
    ("load_hits", "accesses", "line reads that hit"),
    ("load_misses", "accesses", "line reads that missed"),
    ("store_hits", "accesses", "line write-backs that hit"),
    ("store_misses", "accesses", "line write-backs that missed (allocated without a fetch)"),
    ("hits_in_flight", "accesses", "hits on a line whose fill was still on its way"),
    ("evictions", "lines", "valid lines replaced"),
    ("writebacks", "lines", "dirty lines written to DRAM"),
    ("hit_rate", "ratio", "hits / accesses"),
    ("bank_wait_cycles", "cycles", "cycles requests waited for a busy bank"),
];

pub const CHIP_STATS: Table = &[
    ("cycles", "cycles", "cycles until the chip's last instruction or memory answer"),
    ("instructions", "instr", "instructions executed"),
    ("issue_rate", "instr/cycle", "instructions per cycle per TP"),
    ("l1_l2_lines", "lines", "lines moved between the L1s and the L2"),
    ("l2_l3_lines", "lines", "lines moved between the L2 and the board's L3"),
    ("calendar_overflows", "requests", "reservations beyond the calendars' horizon (granted unrecorded)"),
];

pub const STREAM_HW_STATS: Table = &[
    ("treelet_prefetches", "treelets", "treelets streamed into the scene buffer"),
    ("early_prefetches", "treelets", "of those, streamed in while still waiting for their parent"),
    ("prefetch_lines", "lines", "lines read to fill the scene buffer"),
    ("prefetches_queued", "treelets", "treelets that waited for a free prefetch slot"),
    ("fetches_waiting_for_treelet", "fetches", "rays handed out before their treelet had arrived"),
    (
        "treelet_wait_cycles",
        "cycles",
        "cycles those fetches waited (latency fidelity; at contention the wait is booked as a stream stall)",
    ),
    ("scene_buffer_accesses", "accesses", "L1 misses on treelet data served by the scene buffer"),
    ("scene_buffer_bank_wait", "cycles", "cycles those misses waited for a busy bank"),
    ("buffer_bank_wait", "cycles", "cycles wide vector buffer and frame buffer accesses waited for a busy bank"),
    ("staging_hits", "rays", "rays handed to a TP from its TM's staging buffer"),
    ("staging_fills", "fills", "staging-buffer halves filled from the ray storage"),
    ("vector_buffer_accesses", "accesses", "wide vector buffer (ray storage and queue) accesses"),
    ("frame_buffer_accesses", "accesses", "frame buffer (hit record, pixel) accesses"),
    ("ray_lines_read", "lines", "lines of rays, queues and hit records read from DRAM"),
    ("ray_lines_written", "lines", "lines of rays, queues and hit records written to DRAM"),
    ("rays_spilled", "rays", "ray reads and writes beyond the wide vector buffer (to DRAM)"),
    ("hits_spilled", "records", "hit-record accesses beyond the frame buffer (to DRAM)"),
];
