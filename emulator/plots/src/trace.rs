//! The run as Chrome trace events (the JSON that ui.perfetto.dev and chrome://tracing load):
//! counters over time from the report's timelines, and spans (wavefront phases from the
//! report, treelet stream-ins passed beside it), each track's spans laid out in lanes so
//! that none overlaps another on its thread.

use serde_json::{Map, Value, json};

/// A span of simulated time on one chip's track, given beside the report (a frame streams
/// in thousands of treelets a chip, too many to keep in `report.json`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Span {
    pub chip: usize,
    /// The track's name ("treelet stream-ins"); each lane of it is a thread.
    pub track: String,
    pub name: String,
    pub start_cycle: u64,
    pub end_cycle: u64,
}

/// One process per chip with its TMs' issue rates, its links' utilisation and its scene
/// buffer's treelets as counters, its wavefront phases and `spans` as spans; one process for
/// the board with the DRAM's bandwidth and the L3's hit rate; timestamps in microseconds of
/// simulated time.
pub fn trace_events(report: &Value, spans: &[Span]) -> Value {
    let t = &report["timing"];
    let tl = &t["timeline"];
    let clock_ghz = t["clock_ghz"].as_f64().filter(|c| *c > 0.0).unwrap_or(1.0);
    let us = |cycle: f64| cycle / (clock_ghz * 1e3);
    let bucket = tl["bucket_cycles"].as_f64().unwrap_or(1.0);
    let mut events = Vec::new();
    let mut counter = |pid: usize, name: &str, b: usize, args: Map<String, Value>| {
        events
            .push(json!({ "name": name, "ph": "C", "pid": pid, "tid": 0, "ts": us(b as f64 * bucket), "args": args }));
    };
    let tms_per_chip = report["board"]["tms_per_chip"].as_u64().unwrap_or(1).max(1) as usize;
    let rows = tl["tm_issue_rate"].as_array().cloned().unwrap_or_default();
    let chips = rows.len().div_ceil(tms_per_chip);
    for chip in 0..chips {
        let tms = &rows[chip * tms_per_chip..((chip + 1) * tms_per_chip).min(rows.len())];
        let buckets = tms.iter().filter_map(Value::as_array).map(Vec::len).max().unwrap_or(0);
        for b in 0..buckets {
            let args = tms
                .iter()
                .enumerate()
                .map(|(k, tm)| (format!("TM {k}"), json!(tm.get(b).and_then(Value::as_f64).unwrap_or(0.0))))
                .collect();
            counter(chip, "issue rate per TP", b, args);
        }
    }
    let board = chips;
    for (b, g) in array(&tl["dram_bandwidth_gbs"]).iter().enumerate() {
        counter(board, "DRAM bandwidth (GB/s)", b, one("GB/s", g.as_f64().unwrap_or(0.0)));
    }
    for (b, h) in array(&tl["l3_hit_rate"]).iter().enumerate() {
        if let Some(h) = h.as_f64() {
            counter(board, "L3 hit rate", b, one("hit rate", h));
        }
    }
    let per_chip = [
        ("link_down_utilisation", "link down utilisation", "busy"),
        ("link_up_utilisation", "link up utilisation", "busy"),
        ("treelets_resident", "treelets resident", "treelets"),
        ("treelet_admissions", "treelets admitted", "treelets"),
        ("treelet_stream_ins", "treelet stream-ins", "treelets"),
    ];
    for (key, name, unit) in per_chip {
        for (chip, line) in array(&tl[key]).iter().enumerate() {
            for (b, v) in array(line).iter().enumerate() {
                counter(chip, name, b, one(unit, v.as_f64().unwrap_or(0.0)));
            }
        }
    }
    let mut all: Vec<Span> = phases(tl);
    all.extend(spans.iter().cloned());
    let chips = chips.max(all.iter().map(|s| s.chip + 1).max().unwrap_or(0));
    let mut names =
        vec![json!({ "name": "process_name", "ph": "M", "pid": chips, "tid": 0, "args": { "name": "board" } })];
    for chip in 0..chips {
        names.push(json!({ "name": "process_name", "ph": "M", "pid": chip, "tid": 0,
            "args": { "name": format!("chip {chip}") } }));
    }
    for (lane, s) in lanes(&all) {
        if let Some(name) = lane.first {
            names.push(json!({ "name": "thread_name", "ph": "M", "pid": s.chip, "tid": lane.tid,
                "args": { "name": name } }));
        }
        let dur = us(s.end_cycle.saturating_sub(s.start_cycle) as f64);
        events.push(json!({ "name": s.name, "cat": s.track, "ph": "X", "pid": s.chip, "tid": lane.tid,
            "ts": us(s.start_cycle as f64), "dur": dur }));
    }
    names.extend(events);
    json!({ "traceEvents": names, "displayTimeUnit": "ns",
        "otherData": { "clock_ghz": clock_ghz, "source": "machrt" } })
}

fn array(v: &Value) -> &[Value] {
    v.as_array().map_or(&[], Vec::as_slice)
}

fn one(key: &str, v: f64) -> Map<String, Value> {
    Map::from_iter([(key.to_string(), json!(v))])
}

/// The report's wavefront phases (`timeline.wavefront_phases`, per chip) as spans.
fn phases(timeline: &Value) -> Vec<Span> {
    let mut out = Vec::new();
    for (chip, list) in array(&timeline["wavefront_phases"]).iter().enumerate() {
        for p in array(list) {
            let (Some(start), Some(end)) = (p["start_cycle"].as_u64(), p["end_cycle"].as_u64()) else { continue };
            out.push(Span {
                chip,
                track: "wavefronts".into(),
                name: format!("wave {} {}", p["wave"], p["phase"].as_str().unwrap_or("?")),
                start_cycle: start,
                end_cycle: end.max(start),
            });
        }
    }
    out
}

/// A span's thread: each (chip, track) has lanes, each lane a thread of the chip numbered
/// from 1 in order of first use, named after its track.
struct Lane {
    tid: usize,
    /// The lane's name, the first time the lane is used.
    first: Option<String>,
}

/// Deals each (chip, track)'s spans, in order of their start, to the first of its lanes free
/// by then (a span ending at a cycle frees its lane for one starting at it), so that the
/// spans of a thread never overlap, which trace viewers require of complete events.
fn lanes(spans: &[Span]) -> Vec<(Lane, &Span)> {
    let mut order: Vec<&Span> = spans.iter().collect();
    order.sort_by(|a, b| (a.chip, &a.track, a.start_cycle).cmp(&(b.chip, &b.track, b.start_cycle)));
    let mut out = Vec::new();
    let mut current: Option<(usize, &str)> = None;
    // Per lane of the current track: its thread and the cycle it is free from.
    let mut track_lanes: Vec<(usize, u64)> = Vec::new();
    let mut next_tid = 1;
    for s in order {
        if current != Some((s.chip, s.track.as_str())) {
            if current.is_none_or(|(chip, _)| chip != s.chip) {
                next_tid = 1;
            }
            current = Some((s.chip, s.track.as_str()));
            track_lanes.clear();
        }
        let mut first = None;
        let lane = match track_lanes.iter().position(|&(_, free)| free <= s.start_cycle) {
            Some(l) => l,
            None => {
                let n = track_lanes.len();
                first = Some(if n == 0 { s.track.clone() } else { format!("{} ({})", s.track, n + 1) });
                track_lanes.push((next_tid, 0));
                next_tid += 1;
                n
            }
        };
        track_lanes[lane].1 = s.end_cycle.max(s.start_cycle + 1);
        out.push((Lane { tid: track_lanes[lane].0, first }, s));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> Value {
        crate::tests::report()
    }

    /// The trace-event schema: a `traceEvents` array of metadata (`M`), counter (`C`) and
    /// complete (`X`) events, each with a name, a process and thread id; counters and spans
    /// with a timestamp in microseconds, counters with numeric series, spans with a duration;
    /// no two spans of one thread overlap.
    #[test]
    fn trace_events_follow_the_schema() {
        let stream_in = |name: &str, start, end| Span {
            chip: 0,
            track: "treelet stream-ins".into(),
            name: name.into(),
            start_cycle: start,
            end_cycle: end,
        };
        let spans = [stream_in("treelet 0", 0, 40), stream_in("treelet 1", 10, 60), stream_in("treelet 2", 40, 70)];
        let t = trace_events(&report(), &spans);
        let events = t["traceEvents"].as_array().unwrap();
        let mut threads = std::collections::BTreeMap::new();
        for e in events {
            let ph = e["ph"].as_str().unwrap();
            assert!(e["name"].is_string() && e["pid"].is_u64() && e["tid"].is_u64(), "{e}");
            match ph {
                "M" => assert!(e["args"]["name"].is_string(), "{e}"),
                "C" => {
                    assert!(e["ts"].as_f64().is_some_and(|ts| ts >= 0.0), "{e}");
                    let args = e["args"].as_object().unwrap();
                    assert!(!args.is_empty() && args.values().all(Value::is_number), "{e}");
                }
                "X" => {
                    let (ts, dur) = (e["ts"].as_f64().unwrap(), e["dur"].as_f64().unwrap());
                    assert!(ts >= 0.0 && dur >= 0.0, "{e}");
                    let key = (e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap());
                    threads.entry(key).or_insert_with(Vec::new).push((ts, ts + dur));
                }
                other => panic!("unexpected phase {other}"),
            }
        }
        for spans in threads.values_mut() {
            spans.sort_by(|a, b| a.partial_cmp(b).unwrap());
            assert!(spans.windows(2).all(|w| w[0].1 <= w[1].0), "overlapping spans on one thread: {spans:?}");
        }
        // Two chips of one TM, two buckets each; the DRAM's two buckets; at 2 GHz a bucket
        // of 100 cycles is 0.05 us.
        let count = |name: &str| events.iter().filter(|e| e["name"] == name).count();
        assert_eq!(count("issue rate per TP"), 4);
        assert_eq!(count("DRAM bandwidth (GB/s)"), 2);
        assert_eq!(count("L3 hit rate"), 1, "a bucket without L3 accesses has no hit rate");
        assert_eq!(count("link down utilisation") + count("link up utilisation"), 4);
        assert_eq!(count("treelets resident") + count("treelets admitted") + count("treelet stream-ins"), 6);
        assert!(events.iter().any(|e| e["ts"].as_f64() == Some(0.05)));
        // The phases overlap (a chip shades while its last rays finish traversal), the
        // stream-ins need two lanes: each of the four lanes is named once.
        assert_eq!(count("wave 1 traversal") + count("wave 1 shading") + count("wave 2 traversal"), 3);
        let lanes: Vec<&str> =
            events.iter().filter(|e| e["name"] == "thread_name").filter_map(|e| e["args"]["name"].as_str()).collect();
        assert_eq!(lanes, ["treelet stream-ins", "treelet stream-ins (2)", "wavefronts", "wavefronts (2)"]);
        // Wave 2 starts when wave 1's traversal has ended, in the first lane again.
        let tid = |name: &str| events.iter().find(|e| e["name"] == name).map(|e| e["tid"].clone());
        assert_eq!(tid("wave 2 traversal"), tid("wave 1 traversal"));
        assert_eq!(tid("treelet 2"), tid("treelet 0"));
    }
}
