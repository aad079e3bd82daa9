//! `report.html` as a user sees it: a timed render's page opened in headless Chromium
//! (Debian's `chromium`), and the screenshot must show the rendered image and charts that are
//! not empty. Skips without Chromium unless MACHRT_REQUIRE_TOOLS is set (as `.ci/run` does).

use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn chromium() -> Option<&'static str> {
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()));
    if found.is_none() {
        let msg = "report_html: skipped, no chromium (apt-get install -y chromium)";
        assert!(std::env::var_os("MACHRT_REQUIRE_TOOLS").is_none(), "{msg}; MACHRT_REQUIRE_TOOLS is set");
        eprintln!("{msg}");
    }
    found
}

#[test]
fn a_timed_renders_page_shows_its_image_and_charts_in_chromium() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("report-html");
    let out = Command::new(env!("CARGO_BIN_EXE_machrt"))
        .args(["render", "--fidelity", "contention", "--chips", "1", "--res", "32x32", "-q", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["report.html", "stalls.svg", "tm-issue-rate.svg", "wavefronts.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"), "the page fetches nothing");
    let shot = dir.join("shot.png");
    let profile = dir.join("chromium-profile");
    let run = Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1100,2400"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", dir.join("report.html").display()))
        .output()
        .unwrap();
    assert!(shot.is_file(), "no screenshot: {}", String::from_utf8_lossy(&run.stderr));
    let img = image::open(&shot).unwrap().into_rgb8();
    let count = |f: &dyn Fn(u8, u8, u8) -> bool| img.pixels().filter(|p| f(p[0], p[1], p[2])).count();
    // The frame: the Cornell box's red and green walls, drawn 512 pixels wide.
    let red_wall = count(&|r, g, b| r > 120 && g < 60 && b < 60);
    let green_wall = count(&|r, g, b| g > 90 && r < 80 && b < 60);
    // The charts: the issue bar (light green), the stall bars (light red) and the heat map's
    // viridis cells (blue-violet to yellow).
    let issue_bar = count(&|r, g, b| r < 90 && g > 230 && b < 90);
    let stall_bars = count(&|r, g, b| r > 240 && (80..130).contains(&g) && (80..130).contains(&b));
    let heat = count(&|r, g, b| (b > 60 && r < 80 && g < 40) || (r > 150 && g > 180 && b < 80 && r < 250));
    println!("red wall {red_wall}, green wall {green_wall}, issue {issue_bar}, stalls {stall_bars}, heat {heat}");
    assert!(red_wall > 2000 && green_wall > 2000, "the image is not on the page");
    assert!(issue_bar > 500 && stall_bars > 500, "the stall chart is empty");
    assert!(heat > 2000, "the heat map is empty");
}
