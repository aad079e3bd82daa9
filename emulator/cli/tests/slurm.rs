//! A sweep through a real Slurm (the single node `.ci/slurm-up` starts): `machrt sweep
//! --slurm` submits a four-point job array and its merge, and the database it leaves equals
//! the one a local run of the same sweep gives. Skips when no Slurm answers, unless
//! MACHRT_REQUIRE_TOOLS is set (as `.ci/run` does).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn slurm_answers() -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !up {
        let msg = "slurm: skipped, no Slurm answers (apt-get install -y slurm-wlm munge, then .ci/slurm-up)";
        assert!(std::env::var_os("MACHRT_REQUIRE_TOOLS").is_none(), "{msg}; MACHRT_REQUIRE_TOOLS is set");
        eprintln!("{msg}");
    }
    up
}

fn machrt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_machrt")).args(args).output().unwrap()
}

/// A figure of a point: its index, dotted name and value.
type Figure = (i64, String, Option<f64>);

/// The database's contents that do not depend on where or when a point ran.
fn contents(db: &Path) -> (Vec<String>, Vec<Figure>) {
    let c = rusqlite::Connection::open(db).unwrap();
    let mut points = Vec::new();
    let mut s = c.prepare("SELECT * FROM points ORDER BY idx").unwrap();
    let names: Vec<String> = s.column_names().map(str::to_string).collect();
    let mut rows = s.query([]).unwrap();
    while let Some(r) = rows.next().unwrap() {
        let cells: Vec<String> = (0..names.len())
            .filter(|&i| names[i] != "seconds")
            .map(|i| format!("{}={:?}", names[i], r.get_ref(i).unwrap()))
            .collect();
        points.push(cells.join(" "));
    }
    let figures = c
        .prepare("SELECT idx, name, value FROM figures WHERE name NOT LIKE 'host.%' ORDER BY idx, name")
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    (points, figures)
}

#[test]
fn a_sweep_through_slurm_gives_the_local_database() {
    if !slurm_answers() {
        return;
    }
    let d = scratch("slurm-sweep");
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        "[base]\nres = \"8x8\"\nfidelity = \"latency\"\n[[axis]]\nkey = \"chips\"\nvalues = [1, 2]\n\
         [[axis]]\nkey = \"l3.size_bytes\"\nvalues = [0, 1048576]\n",
    )
    .unwrap();
    let (local, cluster) = (d.join("local"), d.join("cluster"));
    let f = file.to_str().unwrap();
    let o = machrt(&["sweep", f, "-o", local.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = machrt(&["sweep", f, "-o", cluster.to_str().unwrap(), "--slurm"]);
    let said = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && said.contains("submitted job array"), "{said}");
    // The merge job writes its summary when the array has ended.
    let merged = cluster.join("slurm/merge.out");
    let start = Instant::now();
    while !std::fs::read_to_string(&merged).is_ok_and(|t| t.contains("points:")) {
        assert!(start.elapsed() < Duration::from_secs(300), "the Slurm jobs did not finish: {said}");
        std::thread::sleep(Duration::from_millis(500));
    }
    let text = std::fs::read_to_string(&merged).unwrap();
    assert!(text.contains("4 points: 4 done, 0 failed, 0 not run yet"), "{text}");
    assert_eq!(contents(&cluster.join("sweep.db")), contents(&local.join("sweep.db")));
}
