//! Collecting a sweep's finished points into `sweep.db` (SQLite: a row per point with its
//! axes and figures, and every number of its report), `sweep.csv`, and charts of the chosen
//! figures against each axis.

use crate::file::Sweep;
use crate::run::PointResult;
use machrt_plots::Plot;
use serde_json::Value;
use std::path::Path;

/// What a folder's points came to.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Collected {
    pub points: usize,
    pub done: usize,
    pub failed: usize,
    /// Points of the sweep with no result yet.
    pub missing: usize,
}

/// Reads every result file in `out/points`.
pub fn results(out: &Path) -> Result<Vec<PointResult>, String> {
    let dir = out.join("points");
    let mut found = Vec::new();
    let entries = std::fs::read_dir(&dir).map_err(|e| format!("cannot read `{}`: {e}", dir.display()))?;
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "json") {
            let text = std::fs::read_to_string(&p).map_err(|e| format!("cannot read `{}`: {e}", p.display()))?;
            let v: Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            found.push(PointResult::from_json(&v).ok_or_else(|| format!("{}: not a point's result", p.display()))?);
        }
    }
    found.sort_by_key(|r| r.index);
    Ok(found)
}

fn sql_value(v: &Value) -> rusqlite::types::Value {
    use rusqlite::types::Value as S;
    match v {
        Value::Number(n) => n.as_i64().map_or_else(|| S::Real(n.as_f64().unwrap_or(f64::NAN)), S::Integer),
        Value::String(s) => S::Text(s.clone()),
        Value::Bool(b) => S::Integer(i64::from(*b)),
        Value::Null => S::Null,
        other => S::Text(other.to_string()),
    }
}

fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// Writes `out/sweep.db` afresh from `found`.
fn write_db(sweep: &Sweep, out: &Path, found: &[PointResult]) -> Result<(), String> {
    let path = out.join("sweep.db");
    let _ = std::fs::remove_file(&path);
    let e = |e: rusqlite::Error| format!("{}: {e}", path.display());
    let mut db = rusqlite::Connection::open(&path).map_err(e)?;
    let columns: Vec<&str> = machrt_frame::compare::COLUMNS.iter().map(|c| c.name).collect();
    let axes: Vec<String> = sweep.axes.iter().map(|a| format!("axis_{}", a.key)).collect();
    let mut create =
        String::from("CREATE TABLE points (idx INTEGER PRIMARY KEY, status TEXT NOT NULL, error TEXT, seconds REAL");
    for c in axes.iter().map(String::as_str).chain(columns.iter().copied()) {
        create.push_str(&format!(", {}", quoted(c)));
    }
    create.push(')');
    db.execute_batch(&format!(
        "{create}; CREATE TABLE figures (idx INTEGER NOT NULL, name TEXT NOT NULL, value REAL, PRIMARY KEY (idx, name));
         CREATE TABLE sweep (sweep_toml TEXT NOT NULL);"
    ))
    .map_err(e)?;
    let tx = db.transaction().map_err(e)?;
    tx.execute("INSERT INTO sweep VALUES (?1)", [&sweep.text]).map_err(e)?;
    let marks: Vec<String> = (1..=4 + axes.len() + columns.len()).map(|i| format!("?{i}")).collect();
    let insert = format!("INSERT INTO points VALUES ({})", marks.join(", "));
    for r in found {
        let mut values = vec![
            rusqlite::types::Value::Integer(r.index as i64),
            rusqlite::types::Value::Text(if r.error.is_none() { "done" } else { "failed" }.into()),
            r.error.clone().map_or(rusqlite::types::Value::Null, rusqlite::types::Value::Text),
            rusqlite::types::Value::Real(r.seconds),
        ];
        values.extend(sweep.axes.iter().map(|a| sql_value(&r.params[&a.key])));
        values.extend(
            columns.iter().map(|c| r.row.as_ref().map_or(rusqlite::types::Value::Null, |row| sql_value(&row[*c]))),
        );
        tx.execute(&insert, rusqlite::params_from_iter(values)).map_err(e)?;
        if let Some(Value::Object(f)) = &r.figures {
            for (name, v) in f {
                tx.execute(
                    "INSERT INTO figures VALUES (?1, ?2, ?3)",
                    rusqlite::params![r.index as i64, name, v.as_f64()],
                )
                .map_err(e)?;
            }
        }
    }
    tx.commit().map_err(e)
}

fn csv_cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) if s.contains([',', '"', '\n']) => format!("\"{}\"", s.replace('"', "\"\"")),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn csv(sweep: &Sweep, found: &[PointResult]) -> String {
    let mut out = String::from("index");
    for a in &sweep.axes {
        out.push_str(&format!(",{}", a.key));
    }
    out.push_str(",status");
    for f in &sweep.figures {
        out.push_str(&format!(",{f}"));
    }
    out.push_str(",error\n");
    for r in found {
        out.push_str(&r.index.to_string());
        for a in &sweep.axes {
            out.push_str(&format!(",{}", csv_cell(&r.params[&a.key])));
        }
        out.push_str(if r.error.is_none() { ",done" } else { ",failed" });
        for f in &sweep.figures {
            out.push_str(&format!(",{}", r.row.as_ref().map_or(String::new(), |row| csv_cell(&row[f]))));
        }
        out.push_str(&format!(
            ",{}\n",
            r.error.as_deref().map_or(String::new(), |e| csv_cell(&Value::String(e.into())))
        ));
    }
    out
}

/// The charts: each chosen figure against each axis, one line for every combination of the
/// other axes' values.
fn charts(sweep: &Sweep, found: &[PointResult]) -> Result<Vec<Plot>, String> {
    let mut plots = Vec::new();
    for a in &sweep.axes {
        for f in &sweep.figures {
            let mut series: Vec<(String, Vec<(String, f64)>)> = Vec::new();
            for r in found {
                let Some(y) = r.row.as_ref().and_then(|row| row[f].as_f64()) else { continue };
                let others: Vec<String> = sweep
                    .axes
                    .iter()
                    .filter(|b| b.key != a.key)
                    .map(|b| format!("{}={}", b.key, csv_cell(&r.params[&b.key])))
                    .collect();
                let label = if others.is_empty() { f.clone() } else { others.join(" ") };
                let x = csv_cell(&r.params[&a.key]);
                match series.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, pts)) => pts.push((x, y)),
                    None => series.push((label, vec![(x, y)])),
                }
            }
            if series.is_empty() {
                continue;
            }
            let xs: Vec<String> = a.values.iter().map(|v| csv_cell(&serde_json::json!(v))).collect();
            let name = format!("{f}-vs-{}.svg", a.key.replace('.', "_"));
            plots.push(machrt_plots::lines(&name, &format!("{f} against {}", a.key), &a.key, f, &xs, &series)?);
        }
    }
    Ok(plots)
}

/// Collects `out`'s points: the database, the CSV and the charts (SVG and PNG).
pub fn collect(sweep: &Sweep, out: &Path) -> Result<Collected, String> {
    let found = results(out)?;
    write_db(sweep, out, &found)?;
    let write = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        std::fs::write(&p, bytes).map_err(|e| format!("cannot write `{}`: {e}", p.display()))
    };
    write("sweep.csv", csv(sweep, &found).as_bytes())?;
    machrt_plots::write_all(out, &charts(sweep, &found)?)?;
    let points = sweep.points().len();
    let failed = found.iter().filter(|r| r.error.is_some()).count();
    Ok(Collected { points, done: found.len() - failed, failed, missing: points.saturating_sub(found.len()) })
}
