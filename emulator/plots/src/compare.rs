//! The comparison's charts (frame time, energy by component and DRAM bytes per ray per
//! architecture, frame time against chip count) and lines of a figure against any axis, for
//! `compare` and sweeps.

use crate::{Error, Plot, category, legend, svg};
use plotters::prelude::*;
use serde_json::Value;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
