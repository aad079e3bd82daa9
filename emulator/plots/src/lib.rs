//! machrt-plots: pictures of a simulated frame, drawn from its report (`report.json`) with
//! plotters as SVG (and rasterised to PNG with resvg), and `report.html`, one self-contained page (the image inline, the charts
//! as inline SVG, the figures as text; nothing fetched from a network). Reads the report
//! only, so a report written earlier can be drawn again.

use base64::Engine;
use plotters::prelude::*;
use serde_json::Value;

/// One chart: its file name (`stalls.svg`), a title and the SVG text.
pub struct Plot {
    pub name: String,
    pub title: String,
    pub svg: String,
}

type Error = Box<dyn std::error::Error>;

fn svg(
    width: u32,
    height: u32,
    draw: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<(), Error>,
) -> Result<String, Error> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(out)
}

/// The label of a category axis at `at`: the category drawn there when `at` is a whole
/// number (categories sit at 0, 1, 2, ...), else none.
fn category(labels: &[String], at: f64) -> String {
    let i = at.round();
    if (at - i).abs() < 1e-6 && i >= 0.0 { labels.get(i as usize).cloned().unwrap_or_default() } else { String::new() }
}

/// The legend of a chart's labelled series, in its upper right corner.
fn legend<'a, 'b: 'a, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>,
) -> Result<(), Error> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Where the TP-cycles went: issuing, and each kind of stall, as fractions.
fn stalls(timing: &Value) -> Result<Option<Plot>, Error> {
    let (Some(issue), Some(Value::Object(st))) = (timing["issue_rate"].as_f64(), timing.get("stalls")) else {
        return Ok(None);
    };
    let mut rows: Vec<(String, f64)> = vec![("issue".into(), issue)];
    rows.extend(st.iter().filter_map(|(k, v)| v["fraction"].as_f64().map(|f| (k.clone(), f))));
    let n = rows.len();
    let labels = rows.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>();
    let text = svg(720, 40 + 28 * n as u32, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Where the thread processors' cycles went", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(110)
            .build_cartesian_2d(0f64..1f64, -0.5f64..n as f64 - 0.5)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .disable_y_mesh()
            .y_labels(n)
            .y_label_formatter(&|y| category(&labels, *y))
            .x_desc("fraction of TP-cycles")
            .draw()?;
        chart.draw_series(rows.iter().enumerate().map(|(i, (k, f))| {
            let color = if k == "issue" { GREEN.mix(0.8) } else { RED.mix(0.6) };
            Rectangle::new([(0.0, i as f64 - 0.35), (*f, i as f64 + 0.35)], color.filled())
        }))?;
        Ok(())
    })?;
    Ok(Some(Plot { name: "stalls.svg".into(), title: "Stall breakdown".into(), svg: text }))
}

/// Each TM's issue rate over time, as a heat map (TMs down, time across).
fn tm_heat_map(timing: &Value) -> Result<Option<Plot>, Error> {
    let Some(rows) = timing["timeline"]["tm_issue_rate"].as_array() else { return Ok(None) };
    let bucket = timing["timeline"]["bucket_cycles"].as_f64().unwrap_or(1.0);
    let grid: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.as_array().map(|c| c.iter().filter_map(Value::as_f64).collect()).unwrap_or_default())
        .collect();
    let cols = grid.iter().map(Vec::len).max().unwrap_or(0);
    if grid.is_empty() || cols == 0 {
        return Ok(None);
    }
    let tms = grid.len();
    let top = grid.iter().flatten().copied().fold(0.0f64, f64::max).max(1e-9);
    // The last bucket ends with the frame.
    let span = cols as f64 * bucket;
    let end = timing["cycles"].as_f64().filter(|c| *c > 0.0 && *c < span).unwrap_or(span);
    let text = svg(760, 420, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Issue rate per TM over time (brightest: {top:.2} per TP-cycle)"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..end, 0f64..tms as f64)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .disable_mesh()
            .x_desc("cycle")
            .y_desc("TM")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()?;
        chart.draw_series(grid.iter().enumerate().flat_map(|(tm, row)| {
            row.iter().enumerate().filter(|(b, _)| (*b as f64) * bucket < end).map(move |(b, v)| {
                let c = ViridisRGB::get_color_normalized(*v, 0.0, top);
                let (x0, y0) = (b as f64 * bucket, tm as f64);
                Rectangle::new([(x0, y0), ((x0 + bucket).min(end), y0 + 1.0)], c.filled())
            })
        }))?;
        Ok(())
    })?;
    Ok(Some(Plot { name: "tm-issue-rate.svg".into(), title: "Per-TM issue rate over time".into(), svg: text }))
}

/// Series over simulated time, each a value per bucket (`None`: nothing to show there),
/// drawn as steps across each bucket's cycles.
struct TimeSeries<'a> {
    name: &'a str,
    title: &'a str,
    y_desc: &'a str,
    bucket: f64,
    /// Where the x axis ends (cycles).
    end: f64,
    /// The y axis's top (the data's highest when `None`).
    y_max: Option<f64>,
    series: Vec<(String, Vec<Option<f64>>)>,
}

impl TimeSeries<'_> {
    fn draw(self) -> Result<Option<Plot>, Error> {
        let top = self.series.iter().flat_map(|(_, v)| v.iter().flatten()).copied().fold(0.0f64, f64::max);
        if self.series.is_empty() || top <= 0.0 || self.end <= 0.0 {
            return Ok(None);
        }
        let y_max = self.y_max.unwrap_or(top * 1.1);
        let (bucket, end) = (self.bucket.max(1.0), self.end);
        let text = svg(720, 360, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption(self.title, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(60)
                .build_cartesian_2d(0f64..end, 0f64..y_max)?;
            chart
                .configure_mesh()
                .light_line_style(TRANSPARENT)
                .x_desc("cycle")
                .y_desc(self.y_desc)
                .x_label_formatter(&|x| format!("{x:.0}"))
                .draw()?;
            for (k, (label, values)) in self.series.iter().enumerate() {
                let color = Palette99::pick(k).to_rgba();
                // A step per bucket; a gap where a bucket has no value.
                let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for (i, v) in values.iter().enumerate() {
                    let (a, b) = (i as f64 * bucket, ((i + 1) as f64 * bucket).min(end));
                    match v {
                        Some(y) if a < end => runs.last_mut().expect("a run").extend([(a, *y), (b, *y)]),
                        _ => runs.push(Vec::new()),
                    }
                }
                let mut first = true;
                for run in runs.into_iter().filter(|r| !r.is_empty()) {
                    let s = chart.draw_series(LineSeries::new(run, color.stroke_width(2)))?;
                    if first && self.series.len() > 1 {
                        s.label(label.clone())
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
                    }
                    first = false;
                }
            }
            if self.series.len() > 1 {
                legend(&mut chart)?;
            }
            Ok(())
        })?;
        Ok(Some(Plot { name: self.name.into(), title: self.title.into(), svg: text }))
    }
}

fn numbers(v: &Value) -> Vec<Option<f64>> {
    v.as_array().map(|a| a.iter().map(Value::as_f64).collect()).unwrap_or_default()
}

/// The board's DRAM bandwidth over time, with its average.
fn dram_bandwidth(timing: &Value) -> Result<Option<Plot>, Error> {
    let t = &timing["timeline"];
    let gbs = numbers(&t["dram_bandwidth_gbs"]);
    let mut series = vec![("per bucket".to_string(), gbs.clone())];
    if let Some(a) = timing["dram"]["avg_bandwidth_gbs"].as_f64() {
        series.push(("frame average".into(), vec![Some(a); gbs.len()]));
    }
    let bucket = t["bucket_cycles"].as_f64().unwrap_or(1.0);
    TimeSeries {
        name: "dram-bandwidth.svg",
        title: "DRAM bandwidth over time",
        y_desc: "GB/s",
        bucket,
        end: timing["cycles"].as_f64().unwrap_or(gbs.len() as f64 * bucket),
        y_max: None,
        series,
    }
    .draw()
}

/// The board's L3 hit rate and each chip's down link's utilisation over time.
fn board_over_time(timing: &Value) -> Result<Vec<Plot>, Error> {
    let t = &timing["timeline"];
    let bucket = t["bucket_cycles"].as_f64().unwrap_or(1.0);
    let end = timing["cycles"].as_f64().unwrap_or(0.0);
    let l3 = TimeSeries {
        name: "l3-hit-rate.svg",
        title: "L3 hit rate over time",
        y_desc: "hit rate",
        bucket,
        end,
        y_max: Some(1.0),
        series: vec![("L3".into(), numbers(&t["l3_hit_rate"]))],
    }
    .draw()?;
    let links: Vec<(String, Vec<Option<f64>>)> = t["link_down_utilisation"]
        .as_array()
        .map(|a| a.iter().enumerate().map(|(c, v)| (format!("chip {c}"), numbers(v))).collect())
        .unwrap_or_default();
    let link = TimeSeries {
        name: "link-utilisation.svg",
        title: "Board-to-chip link utilisation over time",
        y_desc: "busy fraction",
        bucket,
        end,
        y_max: Some(1.05),
        series: links,
    }
    .draw()?;
    Ok(l3.into_iter().chain(link).collect())
}

/// The run as Chrome trace events (the JSON that ui.perfetto.dev and chrome://tracing load):
/// one process per chip with its TMs' issue rates and its link's utilisation as counters over
/// time, and one for the board with the DRAM's bandwidth and the L3's hit rate; timestamps in
/// microseconds of simulated time.
pub fn trace_events(report: &Value) -> Value {
    let t = &report["timing"];
    let clock_ghz = t["clock_ghz"].as_f64().filter(|c| *c > 0.0).unwrap_or(1.0);
    let us = |cycle: f64| cycle / (clock_ghz * 1e3);
    let mut events = Vec::new();
    let tms_per_chip = report["board"]["tms_per_chip"].as_u64().unwrap_or(1).max(1) as usize;
    let bucket = t["timeline"]["bucket_cycles"].as_f64().unwrap_or(1.0);
    let rows = t["timeline"]["tm_issue_rate"].as_array().cloned().unwrap_or_default();
    let chips = rows.len().div_ceil(tms_per_chip);
    for chip in 0..chips {
        events.push(serde_json::json!({ "name": "process_name", "ph": "M", "pid": chip, "tid": 0,
            "args": { "name": format!("chip {chip}") } }));
        let tms = &rows[chip * tms_per_chip..((chip + 1) * tms_per_chip).min(rows.len())];
        let buckets = tms.iter().filter_map(Value::as_array).map(Vec::len).max().unwrap_or(0);
        for b in 0..buckets {
            let mut args = serde_json::Map::new();
            for (k, tm) in tms.iter().enumerate() {
                let v = tm.get(b).and_then(Value::as_f64).unwrap_or(0.0);
                args.insert(format!("TM {k}"), serde_json::json!(v));
            }
            events.push(serde_json::json!({ "name": "issue rate per TP", "ph": "C", "pid": chip, "tid": 0,
                "ts": us(b as f64 * bucket), "args": args }));
        }
    }
    let board = chips;
    events.push(
        serde_json::json!({ "name": "process_name", "ph": "M", "pid": board, "tid": 0, "args": { "name": "board" } }),
    );
    for (b, g) in t["timeline"]["dram_bandwidth_gbs"].as_array().into_iter().flatten().enumerate() {
        events.push(serde_json::json!({ "name": "DRAM bandwidth (GB/s)", "ph": "C", "pid": board, "tid": 0,
            "ts": us(b as f64 * bucket), "args": { "GB/s": g.as_f64().unwrap_or(0.0) } }));
    }
    for (b, h) in t["timeline"]["l3_hit_rate"].as_array().into_iter().flatten().enumerate() {
        if let Some(h) = h.as_f64() {
            events.push(serde_json::json!({ "name": "L3 hit rate", "ph": "C", "pid": board, "tid": 0,
                "ts": us(b as f64 * bucket), "args": { "hit rate": h } }));
        }
    }
    for (chip, link) in t["timeline"]["link_down_utilisation"].as_array().into_iter().flatten().enumerate() {
        for (b, u) in link.as_array().into_iter().flatten().enumerate() {
            events.push(serde_json::json!({ "name": "link down utilisation", "ph": "C", "pid": chip, "tid": 0,
                "ts": us(b as f64 * bucket), "args": { "busy": u.as_f64().unwrap_or(0.0) } }));
        }
    }
    serde_json::json!({ "traceEvents": events, "displayTimeUnit": "ns",
        "otherData": { "clock_ghz": clock_ghz, "source": "machrt" } })
}

/// Stream hardware: each chip's wavefront sizes, wavefront by wavefront.
fn wavefronts(report: &Value) -> Result<Option<Plot>, Error> {
    let Some(chips) = report["stream"]["per_chip"].as_array() else { return Ok(None) };
    let series: Vec<Vec<f64>> = chips
        .iter()
        .map(|c| {
            c["wavefront_sizes"].as_array().map(|w| w.iter().filter_map(Value::as_f64).collect()).unwrap_or_default()
        })
        .collect();
    let longest = series.iter().map(Vec::len).max().unwrap_or(0);
    let top = series.iter().flatten().copied().fold(0.0f64, f64::max);
    if longest == 0 || top <= 0.0 {
        return Ok(None);
    }
    let text = svg(720, 360, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Rays per wavefront, per chip", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(1f64..longest.max(2) as f64, 0f64..top * 1.05)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc("wavefront")
            .y_desc("rays")
            .x_labels(longest.max(2))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()?;
        for (i, s) in series.iter().enumerate() {
            let color = Palette99::pick(i);
            chart.draw_series(LineSeries::new(
                s.iter().enumerate().map(|(k, v)| (k as f64 + 1.0, *v)),
                color.stroke_width(2),
            ))?;
        }
        Ok(())
    })?;
    Ok(Some(Plot { name: "wavefronts.svg".into(), title: "Wavefront sizes".into(), svg: text }))
}

/// Every chart the report has the figures for: the stall breakdown, the per-TM heat map, the
/// DRAM bandwidth, the L3 hit rate and the links' utilisation over time of a timed run, the
/// wavefront sizes of a stream kernel.
pub fn frame_plots(report: &Value) -> Result<Vec<Plot>, String> {
    let timing = &report["timing"];
    let mut out = Vec::new();
    let bad = |e: Error| format!("drawing a chart: {e}");
    for p in [stalls(timing), tm_heat_map(timing), dram_bandwidth(timing)] {
        out.extend(p.map_err(bad)?);
    }
    out.extend(board_over_time(timing).map_err(bad)?);
    out.extend(wavefronts(report).map_err(bad)?);
    Ok(out)
}

/// One bar per run (`labels`), stacked from `parts` (name, one value per run) bottom up.
fn stacked_bars(
    name: &str,
    title: &str,
    unit: &str,
    labels: &[String],
    parts: &[(String, Vec<f64>)],
) -> Result<Plot, Error> {
    let n = labels.len();
    let top = (0..n).map(|i| parts.iter().map(|(_, v)| v[i]).sum::<f64>()).fold(0.0f64, f64::max).max(1e-12);
    let text = svg(160 + 90 * n as u32, 400, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            // Headroom for the legend above the tallest bar.
            .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..top * if parts.len() > 1 { 1.45 } else { 1.1 })?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| category(labels, *x))
            .y_desc(unit)
            .draw()?;
        for (k, (part, values)) in parts.iter().enumerate() {
            let color = Palette99::pick(k).mix(0.85);
            let below: Vec<f64> = (0..n).map(|i| parts[..k].iter().map(|(_, v)| v[i]).sum()).collect();
            let series = chart.draw_series(values.iter().enumerate().map(|(i, v)| {
                Rectangle::new([(i as f64 - 0.35, below[i]), (i as f64 + 0.35, below[i] + v)], color.filled())
            }))?;
            if parts.len() > 1 {
                series
                    .label(part.clone())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled()));
            }
        }
        if parts.len() > 1 {
            legend(&mut chart)?;
        }
        Ok(())
    })?;
    Ok(Plot { name: name.into(), title: title.into(), svg: text })
}

/// The charts of `machrt compare` from its `compare.json`: frame time, energy by component and
/// DRAM bytes per ray for every run, and frame time against chips for each architecture run
/// on more than one chip count.
pub fn compare_plots(compare: &Value) -> Result<Vec<Plot>, String> {
    let rows = compare["rows"].as_array().cloned().unwrap_or_default();
    if rows.is_empty() {
        return Ok(Vec::new());
    }
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap_or(0.0);
    let labels: Vec<String> = rows
        .iter()
        .map(|r| format!("{} x{}", r["arch"].as_str().unwrap_or("?"), r["chips"].as_u64().unwrap_or(0)))
        .collect();
    let column = |k: &str| rows.iter().map(|r| f(r, k)).collect::<Vec<_>>();
    let bad = |e: Error| format!("drawing a chart: {e}");
    let mut out = vec![
        stacked_bars("frame-time.svg", "Frame time", "ms", &labels, &[("frame time".into(), column("frame_time_ms"))])
            .map_err(bad)?,
        stacked_bars(
            "energy.svg",
            "Energy by component",
            "mJ",
            &labels,
            &[
                ("compute".into(), column("energy_compute_mj")),
                ("on-chip memory".into(), column("energy_on_chip_memory_mj")),
                ("L3".into(), column("energy_l3_mj")),
                ("DRAM".into(), column("energy_dram_mj")),
            ],
        )
        .map_err(bad)?,
        stacked_bars(
            "dram-bytes-per-ray.svg",
            "DRAM bytes per ray",
            "B/ray",
            &labels,
            &[("DRAM bytes per ray".into(), column("dram_bytes_per_ray"))],
        )
        .map_err(bad)?,
    ];
    // Frame time against chips, one line per architecture with more than one chip count.
    let mut archs: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in &rows {
        let a = r["arch"].as_str().unwrap_or("?").to_string();
        let point = (f(r, "chips"), f(r, "frame_time_ms"));
        match archs.iter_mut().find(|(name, _)| *name == a) {
            Some((_, pts)) => pts.push(point),
            None => archs.push((a, vec![point])),
        }
    }
    archs.retain(|(_, pts)| pts.len() > 1);
    if !archs.is_empty() {
        let max_chips = archs.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).fold(1.0f64, f64::max);
        let top = archs.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)).fold(0.0f64, f64::max).max(1e-12);
        let text = svg(720, 380, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption("Frame time against chips", ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(70)
                .build_cartesian_2d(1f64..max_chips.max(2.0), 0f64..top * 1.1)?;
            chart.configure_mesh().light_line_style(TRANSPARENT).x_desc("chips").y_desc("ms").draw()?;
            for (k, (a, pts)) in archs.iter().enumerate() {
                let color = Palette99::pick(k);
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))?
                    .label(a.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
            }
            legend(&mut chart)?;
            Ok(())
        })
        .map_err(bad)?;
        out.push(Plot { name: "chips.svg".into(), title: "Chip sweep".into(), svg: text });
    }
    Ok(out)
}

/// The host's fonts, loaded once, with `sans-serif` (what the charts ask for) mapped to a
/// face the host has.
fn fonts() -> &'static std::sync::Arc<resvg::usvg::fontdb::Database> {
    static FONTS: std::sync::OnceLock<std::sync::Arc<resvg::usvg::fontdb::Database>> = std::sync::OnceLock::new();
    FONTS.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_system_fonts();
        let has = |name: &str| db.faces().any(|f| f.families.iter().any(|(n, _)| n == name));
        let pick = ["DejaVu Sans", "Liberation Sans", "Noto Sans", "FreeSans", "Arial"]
            .into_iter()
            .find(|n| has(n))
            .map(str::to_string)
            .or_else(|| db.faces().next().and_then(|f| f.families.first()).map(|(n, _)| n.clone()));
        if let Some(p) = pick {
            db.set_sans_serif_family(p);
        }
        std::sync::Arc::new(db)
    })
}

/// A chart as PNG: the SVG rasterised at its own size. Text needs a font on the host (any
/// will do); a host without fonts gets the charts without their words.
pub fn png(svg: &str) -> Result<Vec<u8>, String> {
    let opt = resvg::usvg::Options { fontdb: std::sync::Arc::clone(fonts()), ..Default::default() };
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| format!("reading a chart: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("a chart of no size")?;
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| format!("encoding a chart: {e}"))
}

impl Plot {
    /// The PNG file's name beside the SVG (`stalls.png`).
    pub fn png_name(&self) -> String {
        self.name.strip_suffix(".svg").unwrap_or(&self.name).to_string() + ".png"
    }
}

/// A figure against an axis whose values are `xs` (in order, as labels): one line per series
/// (label, points by x label), drawn at the x values' positions.
pub fn lines(
    name: &str,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    xs: &[String],
    series: &[(String, Vec<(String, f64)>)],
) -> Result<Plot, String> {
    let top = series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)).fold(0.0f64, f64::max).max(1e-12);
    let n = xs.len().max(1);
    let text = svg(760, 400, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.25f64..n as f64 - 0.75, 0f64..top * 1.3)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_labels(n)
            .x_label_formatter(&|x| category(xs, *x))
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()?;
        for (k, (label, pts)) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let at: Vec<(f64, f64)> =
                pts.iter().filter_map(|(x, y)| xs.iter().position(|v| v == x).map(|i| (i as f64, *y))).collect();
            chart
                .draw_series(LineSeries::new(at.iter().copied(), color.stroke_width(2)))?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
            chart.draw_series(at.iter().map(|p| Circle::new(*p, 3, color.filled())))?;
        }
        legend(&mut chart)?;
        Ok(())
    })
    .map_err(|e| format!("drawing a chart: {e}"))?;
    Ok(Plot { name: name.into(), title: title.into(), svg: text })
}

/// Writes each chart into `dir` as SVG and PNG; returns the files' names.
pub fn write_all(dir: &std::path::Path, plots: &[Plot]) -> Result<Vec<String>, String> {
    let mut names = Vec::new();
    for p in plots {
        for (name, bytes) in [(p.name.clone(), p.svg.clone().into_bytes()), (p.png_name(), png(&p.svg)?)] {
            let path = dir.join(&name);
            std::fs::write(&path, bytes).map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
            names.push(name);
        }
    }
    Ok(names)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// One self-contained page: `title`, the image (PNG bytes, inline) when there is one, the
/// charts, and the report's text.
pub fn report_html(title: &str, image_png: Option<&[u8]>, plots: &[Plot], text: &str) -> String {
    let image = match image_png {
        Some(png) => format!(
            "<section><img class=\"frame\" alt=\"the rendered image\" src=\"data:image/png;base64,{}\"></section>\n",
            base64::engine::general_purpose::STANDARD.encode(png)
        ),
        None => String::new(),
    };
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>\
         body {{ font-family: sans-serif; margin: 2em; color: #222; }} \
         img.frame {{ image-rendering: pixelated; width: 512px; max-width: 100%; border: 1px solid #ccc; }} \
         section {{ margin: 1.5em 0; }} pre {{ background: #f6f6f6; padding: 1em; overflow-x: auto; }}\
         </style></head><body>\n<h1>{t}</h1>\n{image}",
        t = escape(title)
    );
    for p in plots {
        html.push_str(&format!("<section><h2>{}</h2>\n{}\n</section>\n", escape(&p.title), p.svg));
    }
    html.push_str(&format!("<section><h2>Figures</h2>\n<pre>{}</pre></section>\n</body></html>\n", escape(text)));
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> Value {
        serde_json::json!({
            "timing": {
                "issue_rate": 0.25,
                "stalls": { "data": { "fraction": 0.5 }, "stream": { "fraction": 0.25 } },
                "cycles": 150, "clock_ghz": 2.0, "dram": { "avg_bandwidth_gbs": 3.0 },
                "timeline": { "bucket_cycles": 100, "tm_issue_rate": [[0.1, 0.2], [0.3, 0.0]],
                    "dram_bandwidth_gbs": [2.0, 5.0], "l3_hit_rate": [0.5, null], "link_down_utilisation": [[0.2, 0.9]] }
            },
            "board": { "tms_per_chip": 1 },
            "stream": { "per_chip": [ { "wavefront_sizes": [64, 30, 5] } ] }
        })
    }

    #[test]
    fn every_chart_the_figures_allow_is_drawn() {
        let plots = frame_plots(&report()).unwrap();
        let names: Vec<_> = plots.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "stalls.svg",
                "tm-issue-rate.svg",
                "dram-bandwidth.svg",
                "l3-hit-rate.svg",
                "link-utilisation.svg",
                "wavefronts.svg"
            ]
        );
        for p in &plots {
            assert!(p.svg.starts_with("<svg") && p.svg.trim_end().ends_with("</svg>"), "{}", p.name);
            let png = png(&p.svg).unwrap();
            assert_eq!(&png[..4], b"\x89PNG", "{}", p.png_name());
        }
        assert_eq!(plots[0].png_name(), "stalls.png");
        // The stall chart labels its bars; the heat map has a cell per TM and bucket.
        for label in ["issue", "data", "stream"] {
            assert!(plots[0].svg.contains(&format!("\n{label}\n")), "the bar {label} has no label");
        }
        assert!(plots[1].svg.matches("<rect").count() >= 4);
        // A functional report without timing has only what it has.
        let functional = serde_json::json!({ "timing": null, "stream": { "per_chip": [] } });
        assert!(frame_plots(&functional).unwrap().is_empty());
    }

    /// The trace-event schema: a `traceEvents` array of metadata (`M`) and counter (`C`)
    /// events, each with a name, a process and thread id, counters with a timestamp in
    /// microseconds and numeric series.
    #[test]
    fn trace_events_follow_the_schema() {
        let t = trace_events(&report());
        let events = t["traceEvents"].as_array().unwrap();
        assert!(!events.is_empty());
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
                other => panic!("unexpected phase {other}"),
            }
        }
        // Two chips of one TM, two buckets each; the DRAM's two buckets; at 2 GHz a bucket
        // of 100 cycles is 0.05 us.
        let counters = |name: &str| events.iter().filter(|e| e["name"] == name).count();
        assert_eq!(counters("issue rate per TP"), 4);
        assert_eq!(counters("DRAM bandwidth (GB/s)"), 2);
        assert_eq!(counters("L3 hit rate"), 1, "a bucket without L3 accesses has no hit rate");
        assert_eq!(counters("link down utilisation"), 2);
        assert!(events.iter().any(|e| e["ts"].as_f64() == Some(0.05)));
    }

    #[test]
    fn a_comparison_has_its_bars_and_a_chip_sweep_line() {
        let row = |arch: &str, chips: u32, t: f64| {
            serde_json::json!({ "arch": arch, "chips": chips, "frame_time_ms": t, "energy_compute_mj": 1.0,
                "energy_on_chip_memory_mj": 2.0, "energy_l3_mj": 0.5, "energy_dram_mj": 3.0, "dram_bytes_per_ray": 8.0 })
        };
        let c = serde_json::json!({ "rows": [row("mach-rt", 1, 2.0), row("mach-rt", 2, 1.1), row("conventional", 1, 3.0)] });
        let plots = compare_plots(&c).unwrap();
        let names: Vec<_> = plots.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["frame-time.svg", "energy.svg", "dram-bytes-per-ray.svg", "chips.svg"]);
        // Four components stacked on three runs, and their legend.
        assert!(plots[1].svg.matches("<rect").count() >= 12 && plots[1].svg.contains("on-chip memory"));
        assert!(plots[0].svg.contains("mach-rt x2") && plots[3].svg.contains("<polyline"));
        assert!(compare_plots(&serde_json::json!({ "rows": [] })).unwrap().is_empty());
    }

    #[test]
    fn the_page_holds_the_image_the_charts_and_the_figures() {
        let plots = frame_plots(&report()).unwrap();
        let html = report_html("a <frame>", Some(&[0x89, b'P', b'N', b'G']), &plots, "cycles  100 & more");
        assert!(html.contains("data:image/png;base64,iVBORw=="));
        assert_eq!(html.matches("<svg").count(), 6);
        assert!(html.contains("a &lt;frame&gt;") && html.contains("100 &amp; more"));
        assert!(!report_html("x", None, &[], "").contains("<img"));
        assert!(
            !html.contains("http://")
                || html.matches("http://").count() == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
        );
    }
}
