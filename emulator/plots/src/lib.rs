//! machrt-plots: pictures of a simulated frame, drawn from its report (`report.json`) with
//! plotters as SVG, and `report.html`, one self-contained page (the image inline, the charts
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
            .disable_y_mesh()
            .y_labels(n)
            .y_label_formatter(&|y| {
                let i = y.round();
                if (y - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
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

/// Every chart the report has the figures for: the stall breakdown and the per-TM heat map
/// of a timed run, the wavefront sizes of a stream kernel.
pub fn frame_plots(report: &Value) -> Result<Vec<Plot>, String> {
    let timing = &report["timing"];
    let mut out = Vec::new();
    for p in [stalls(timing), tm_heat_map(timing), wavefronts(report)] {
        if let Some(p) = p.map_err(|e| format!("drawing a chart: {e}"))? {
            out.push(p);
        }
    }
    Ok(out)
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
                "timeline": { "bucket_cycles": 100, "tm_issue_rate": [[0.1, 0.2], [0.3, 0.0]] }
            },
            "stream": { "per_chip": [ { "wavefront_sizes": [64, 30, 5] } ] }
        })
    }

    #[test]
    fn every_chart_the_figures_allow_is_drawn() {
        let plots = frame_plots(&report()).unwrap();
        let names: Vec<_> = plots.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["stalls.svg", "tm-issue-rate.svg", "wavefronts.svg"]);
        for p in &plots {
            assert!(p.svg.starts_with("<svg") && p.svg.trim_end().ends_with("</svg>"), "{}", p.name);
        }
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
        assert_eq!(html.matches("<svg").count(), 3);
        assert!(html.contains("a &lt;frame&gt;") && html.contains("100 &amp; more"));
        assert!(!report_html("x", None, &[], "").contains("<img"));
        assert!(
            !html.contains("http://")
                || html.matches("http://").count() == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
        );
    }
}
