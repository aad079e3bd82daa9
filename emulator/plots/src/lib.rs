//! machrt-plots: pictures of a simulated frame, drawn from its report (`report.json`) with
//! plotters as SVG (and rasterised to PNG with resvg), and `report.html`, one self-contained page (the image inline, the charts
//! as inline SVG, the figures as text; nothing fetched from a network). Reads the report
//! only, so a report written earlier can be drawn again.

mod compare;
mod trace;

pub use compare::{compare_plots, lines};
pub use trace::{Span, trace_events};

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

/// The board's L3 hit rate and each chip's links' utilisation over time.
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
    let mut out: Vec<Plot> = l3.into_iter().collect();
    for (key, name, title) in [
        ("link_down_utilisation", "link-utilisation.svg", "Board-to-chip link utilisation over time"),
        ("link_up_utilisation", "link-up-utilisation.svg", "Chip-to-board link utilisation over time"),
    ] {
        let link = TimeSeries {
            name,
            title,
            y_desc: "busy fraction",
            bucket,
            end,
            y_max: Some(1.05),
            series: per_chip(&t[key]),
        }
        .draw()?;
        out.extend(link);
    }
    Ok(out)
}

/// One series per chip of a per-chip timeline.
fn per_chip(v: &Value) -> Vec<(String, Vec<Option<f64>>)> {
    v.as_array()
        .map(|a| a.iter().enumerate().map(|(c, v)| (format!("chip {c}"), numbers(v))).collect())
        .unwrap_or_default()
}

/// The stream hardware's treelets over time: each chip's working set in its scene buffer, and
/// the board's admissions to working sets and stream-ins per bucket.
fn treelets_over_time(timing: &Value) -> Result<Vec<Plot>, Error> {
    let t = &timing["timeline"];
    let bucket = t["bucket_cycles"].as_f64().unwrap_or(1.0);
    let end = timing["cycles"].as_f64().unwrap_or(0.0);
    let resident = TimeSeries {
        name: "treelets-resident.svg",
        title: "Treelets resident in the scene buffer over time",
        y_desc: "treelets (most at once)",
        bucket,
        end,
        y_max: None,
        series: per_chip(&t["treelets_resident"]),
    }
    .draw()?;
    let board_sum = |key: &str| -> Vec<Option<f64>> {
        let mut sum: Vec<Option<f64>> = Vec::new();
        for chip in per_chip(&t[key]) {
            for (i, v) in chip.1.iter().enumerate() {
                if sum.len() <= i {
                    sum.resize(i + 1, Some(0.0));
                }
                sum[i] = Some(sum[i].unwrap_or(0.0) + v.unwrap_or(0.0));
            }
        }
        sum
    };
    let admitted = TimeSeries {
        name: "treelet-admissions.svg",
        title: "Treelets admitted and streamed in per bucket, all chips",
        y_desc: "treelets",
        bucket,
        end,
        y_max: None,
        series: vec![
            ("admitted to a working set".into(), board_sum("treelet_admissions")),
            ("streamed in".into(), board_sum("treelet_stream_ins")),
        ],
    }
    .draw()?;
    Ok(resident.into_iter().chain(admitted).collect())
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
/// DRAM bandwidth, the L3 hit rate and the links' utilisation over time of a timed run; the
/// treelets resident, admitted and streamed in over time and the wavefront sizes of a stream
/// kernel.
pub fn frame_plots(report: &Value) -> Result<Vec<Plot>, String> {
    let timing = &report["timing"];
    let mut out = Vec::new();
    let bad = |e: Error| format!("drawing a chart: {e}");
    for p in [stalls(timing), tm_heat_map(timing), dram_bandwidth(timing)] {
        out.extend(p.map_err(bad)?);
    }
    out.extend(board_over_time(timing).map_err(bad)?);
    out.extend(treelets_over_time(timing).map_err(bad)?);
    out.extend(wavefronts(report).map_err(bad)?);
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

    pub(crate) fn report() -> Value {
        serde_json::json!({
            "timing": {
                "issue_rate": 0.25,
                "stalls": { "data": { "fraction": 0.5 }, "stream": { "fraction": 0.25 } },
                "cycles": 150, "clock_ghz": 2.0, "dram": { "avg_bandwidth_gbs": 3.0 },
                "timeline": { "bucket_cycles": 100, "tm_issue_rate": [[0.1, 0.2], [0.3, 0.0]],
                    "dram_bandwidth_gbs": [2.0, 5.0], "l3_hit_rate": [0.5, null], "link_down_utilisation": [[0.2, 0.9]],
                    "link_up_utilisation": [[0.1, 0.3]], "treelets_resident": [[3, 5]],
                    "treelet_admissions": [[4, 2]], "treelet_stream_ins": [[3, 2]],
                    "wavefront_phases": [[
                        { "wave": 1, "phase": "traversal", "start_cycle": 0, "end_cycle": 90 },
                        { "wave": 1, "phase": "shading", "start_cycle": 80, "end_cycle": 140 },
                        { "wave": 2, "phase": "traversal", "start_cycle": 140, "end_cycle": 150 }
                    ]] }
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
                "link-up-utilisation.svg",
                "treelets-resident.svg",
                "treelet-admissions.svg",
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

    #[test]
    fn the_page_holds_the_image_the_charts_and_the_figures() {
        let plots = frame_plots(&report()).unwrap();
        let html = report_html("a <frame>", Some(&[0x89, b'P', b'N', b'G']), &plots, "cycles  100 & more");
        assert!(html.contains("data:image/png;base64,iVBORw=="));
        assert_eq!(html.matches("<svg").count(), 9);
        assert!(html.contains("a &lt;frame&gt;") && html.contains("100 &amp; more"));
        assert!(!report_html("x", None, &[], "").contains("<img"));
        assert!(
            !html.contains("http://")
                || html.matches("http://").count() == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
        );
    }
}
