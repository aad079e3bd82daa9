//! The `machrt` command line as a user drives it: asm, link, objdump, isa, exit statuses.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn machrt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_machrt")).args(args).current_dir(root()).output().expect("run machrt")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("the workspace")
}

fn scratch(name: &str) -> PathBuf {
    let d = root().join("target/test-scratch/cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn asm_then_objdump_shows_the_program() {
    let d = scratch("asm");
    let exe = d.join("gradient");
    let o = machrt(&["asm", "kernels/asm/gradient.s", "-o", exe.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let o = machrt(&["objdump", "-d", exe.to_str().unwrap()]);
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("80000000 <_start>:"), "{out}");
    assert!(out.contains("amoadd.w\ts3, t0, (s0)"), "{out}");
}

#[test]
fn objects_link_and_reassemble() {
    let d = scratch("link");
    let (a, b, exe) = (d.join("a.s"), d.join("b.s"), d.join("prog"));
    std::fs::write(&a, "\t.globl _start\n_start:\tcall f\n1:\tj 1b\n").unwrap();
    std::fs::write(&b, "\t.globl f\nf:\tli a0, 0x12345678\n\tret\n").unwrap();
    for (src, obj) in [(&a, "a.o"), (&b, "b.o")] {
        let o = machrt(&["asm", "-c", src.to_str().unwrap(), "-o", d.join(obj).to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = machrt(&[
        "link",
        d.join("a.o").to_str().unwrap(),
        d.join("b.o").to_str().unwrap(),
        "-o",
        exe.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = machrt(&["objdump", "-d", "-r", d.join("a.o").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("R_RISCV_CALL_PLT\tf"), "{}", text(&o));
    let o = machrt(&["objdump", "--reassemble", exe.to_str().unwrap()]);
    assert!(o.status.success());
    let re = d.join("re.s");
    std::fs::write(&re, &o.stdout).unwrap();
    let exe2 = d.join("prog2");
    let o = machrt(&["asm", re.to_str().unwrap(), "-o", exe2.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    // The same program: entry, segments and symbols (its DWARF names other source files).
    let load = |p: &PathBuf| machrt_core::elf::parse(&std::fs::read(p).unwrap()).unwrap();
    let (p1, p2) = (load(&exe), load(&exe2));
    assert_eq!((p1.entry, &p1.symbols), (p2.entry, &p2.symbols), "the re-assembled executable is identical");
    for (a, b) in p1.segments.iter().zip(&p2.segments) {
        assert_eq!((a.vaddr, a.memsz, a.exec, &a.data), (b.vaddr, b.memsz, b.exec, &b.data));
    }
    assert_eq!(p1.segments.len(), p2.segments.len());
}

#[test]
fn errors_exit_non_zero_with_a_located_message() {
    let d = scratch("errors");
    let o = machrt(&["asm", "tests/bad/immediate_range.s", "-o", d.join("x").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("tests/bad/immediate_range.s:2:15") && e.contains("11 errors found"), "{e}");
    let o = machrt(&["objdump", "-d", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a valid ELF32 file"), "{}", text(&o));
    let o = machrt(&["link", "Cargo.toml", "-o", d.join("y").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let o = machrt(&["asm", "no/such/file.s", "-o", d.join("z").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read `no/such/file.s`"), "{}", text(&o));
    // A bad command line exits 2, like clap's own errors.
    let o = machrt(&["asm", "-c", "a.s", "b.s", "-o", "x.o"]);
    assert_eq!(o.status.code(), Some(2));
    let o = machrt(&["objdump", "-d", "-M", "bogus", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(2));
    let o = machrt(&["asm", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2));
    // An output that is an input is refused before anything is written.
    let src = d.join("self.s");
    std::fs::write(&src, ".globl _start\n_start:\n\tnop\n").unwrap();
    let o = machrt(&["asm", src.to_str().unwrap(), "-o", src.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("is the input"), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&src).unwrap(), ".globl _start\n_start:\n\tnop\n");
    let o = machrt(&["link", "Cargo.toml", "-o", "./Cargo.toml"]);
    assert!(text(&o).contains("is the input"), "{}", text(&o));
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        "asm",
        "link",
        "objdump",
        "isa",
        "render",
        "run",
        "reference",
        "scene",
        "bench",
        "profile",
        "config",
        "dram",
        "compare",
    ] {
        let o = machrt(&[sub, "--help"]);
        assert!(o.status.success(), "{sub} --help");
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage: machrt"), "{sub}");
    }
    let o = machrt(&["isa"]);
    assert_eq!(String::from_utf8(o.stdout).unwrap(), std::fs::read_to_string(root().join("isa/ISA.md")).unwrap());
    assert_eq!(machrt(&["frobnicate"]).status.code(), Some(2), "clap's usage error status");
}

#[test]
fn scene_and_reference_on_the_embedded_scene() {
    let o = machrt(&["scene"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("triangles  36 (2 emitting), 8 materials") && out.contains("treelets"), "{out}");
    let d = scratch("reference");
    let png = d.join("c.png");
    let o = machrt(&["reference", "--res", "32x24", "--spp", "2", "-o", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("rays:"));
    let img = std::fs::read(&png).unwrap();
    assert_eq!(&img[1..4], b"PNG");
    for (bad, status) in [
        (vec!["reference", "-o", "x.jpg"], 2),
        (vec!["reference", "--res", "12", "-o", "x.png"], 2),
        (vec!["scene", "no/such.toml"], 1),
    ] {
        let o = machrt(&bad);
        assert_eq!(o.status.code(), Some(status), "{bad:?}: {}", text(&o));
    }
}

#[test]
fn run_assembles_on_the_fly_and_returns_the_exit_status() {
    let o = machrt(&["run", "examples/asm/hello_threads.s", "--threads", "16"]);
    assert!(o.status.success(), "{}", text(&o));
    let lines: Vec<String> = String::from_utf8_lossy(&o.stdout).lines().map(str::to_string).collect();
    assert_eq!(lines, (0..16).map(|i| i.to_string()).collect::<Vec<_>>(), "threads print in a fixed order");
    let d = scratch("run-status");
    let src = d.join("exit5.s");
    std::fs::write(&src, ".globl _start\n_start:\n li a0, 5\n li a7, SYS_EXIT\n ecall\n").unwrap();
    let o = machrt(&["run", src.to_str().unwrap(), "--threads", "1", "--stats"]);
    assert_eq!(o.status.code(), Some(5), "{}", text(&o));
    assert!(text(&o).contains("MIPS"), "{}", text(&o));
    // The same program as an ELF, traced.
    let exe = d.join("exit5");
    assert!(machrt(&["asm", src.to_str().unwrap(), "-o", exe.to_str().unwrap()]).status.success());
    let o = machrt(&["run", exe.to_str().unwrap(), "--threads", "1", "--trace", "0"]);
    assert_eq!(o.status.code(), Some(5));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("core    0: 0x80000000 (0x00500513: li a0, 0x5) x10 0x00000005\n"), "{out}");
}

#[test]
fn run_reports_bad_programs_configs_and_traps() {
    let d = scratch("run-bad");
    let good = d.join("good");
    let src = d.join("good.s");
    std::fs::write(&src, ".globl _start\n_start:\n li a7, SYS_EXIT\n ecall\n").unwrap();
    assert!(machrt(&["asm", src.to_str().unwrap(), "-o", good.to_str().unwrap()]).status.success());
    let bytes = std::fs::read(&good).unwrap();
    let mut cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", bytes[..40].to_vec(), "truncated"),
        (
            "elf64",
            {
                let mut b = bytes.clone();
                b[4] = 2;
                b
            },
            "ELF64",
        ),
        (
            "x86",
            {
                let mut b = bytes.clone();
                b[18] = 62;
                b[19] = 0;
                b
            },
            "wrong machine",
        ),
        (
            "entry",
            {
                let mut b = bytes.clone();
                b[24..28].copy_from_slice(&0x8100_0000u32.to_le_bytes());
                b
            },
            "entry point",
        ),
    ];
    // A segment moved below the program region.
    let phoff = u32::from_le_bytes(bytes[28..32].try_into().unwrap()) as usize;
    let mut low = bytes.clone();
    low[phoff + 8..phoff + 12].copy_from_slice(&0x1000u32.to_le_bytes());
    cases.push(("low", low, "outside the program region"));
    // A segment in the launch block, and one straddling the program region's end.
    for (name, vaddr) in [("launch", 0x9000_0000u32), ("straddle", 0x8fff_fffc)] {
        let mut b = bytes.clone();
        b[phoff + 8..phoff + 12].copy_from_slice(&vaddr.to_le_bytes());
        b[24..28].copy_from_slice(&vaddr.to_le_bytes());
        cases.push((name, b, "outside the program region"));
    }
    // Built for the double-float ABI or for RV32E.
    for (name, flag, want) in [("ilp32d", 0x4u32, "double-float (ilp32d) ABI"), ("rv32e", 0x8, "RV32E")] {
        let mut b = bytes.clone();
        let f = u32::from_le_bytes(b[36..40].try_into().unwrap()) & !0x6 | flag;
        b[36..40].copy_from_slice(&f.to_le_bytes());
        cases.push((name, b, want));
    }
    for (name, b, want) in cases {
        let p = d.join(name);
        std::fs::write(&p, b).unwrap();
        let o = machrt(&["run", p.to_str().unwrap(), "--threads", "1"]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", text(&o));
        assert!(text(&o).contains(want), "{name}: {}", text(&o));
        assert!(!text(&o).contains("panicked"), "{name}");
    }
    let cfg = d.join("board.toml");
    std::fs::write(&cfg, "[board]\nchips = 2\ncores = 3\n").unwrap();
    let o = machrt(&["run", good.to_str().unwrap(), "--config", cfg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("cores"), "{}", text(&o));
    let o = machrt(&["run", good.to_str().unwrap(), "--threads", "4", "--trace", "9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--trace"), "{}", text(&o));
    let o = machrt(&["run", good.to_str().unwrap(), "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = machrt(&["run", "no/such/program.s"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let trap = d.join("trap.s");
    std::fs::write(&trap, ".globl _start\n_start:\n nop\n sw zero, 0(zero)\n").unwrap();
    let o = machrt(&["run", trap.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(o.status.code(), Some(125));
    let t = text(&o);
    assert!(
        t.contains("thread 0 at pc 0x80000004") && t.contains("store/AMO access fault") && t.contains("sw zero"),
        "{t}"
    );
    let o = machrt(&["run", "--print-config", good.to_str().unwrap()]);
    assert!(o.status.success() && text(&o).contains("tps_per_tm = 16"), "{}", text(&o));
}

#[test]
fn render_writes_the_image_and_the_report() {
    let d = scratch("render");
    let out = d.join("frame");
    let o = machrt(&["render", "--res", "16x16", "--chips", "2", "--reference", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["image.png", "image.exr", "report.json", "report.txt"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["arch"], "mach-rt");
    assert_eq!(report["board"]["chips"], 2);
    assert_eq!(report["reference"]["identical"], true);
    assert_eq!(report["rays"]["camera"], 256);
    for key in ["total", "by_class", "per_thread", "per_ray"] {
        assert!(!report["instructions"][key].is_null(), "instructions.{key}");
    }
    for key in
        ["treelet_visits_per_ray", "duplicates_per_ray", "bytes_streamed_per_wavefront", "bytes_streamed_per_ray"]
    {
        assert!(report["stream"][key].is_number(), "stream.{key}");
    }
    assert!(report["host"]["simulated_mips"].as_f64().unwrap() > 0.0);
    // The figures name the machine they came from.
    assert!(!report["host"]["cpu"].as_str().unwrap().is_empty());
    // The PNG is the reference's.
    let reference = d.join("reference.png");
    let o = machrt(&["reference", "--res", "16x16", "-o", reference.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(std::fs::read(out.join("image.png")).unwrap(), std::fs::read(&reference).unwrap());
    let o = machrt(&["render", "--arch", "conventional", "--res", "8x8", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("on conventional (1 chips"), "{}", text(&o));
}

#[test]
fn bench_runs_one_frame_at_every_fidelity_and_gives_the_ratios() {
    let d = scratch("bench");
    let j = d.join("bench.json");
    let scene = "kernels/scenes/cornell-box/cornell-box.toml";
    let o = machrt(&[
        "bench",
        "--fidelity",
        "all",
        "--scene",
        scene,
        "--res",
        "8x8",
        "--chips",
        "1",
        "--repeat",
        "2",
        "-o",
        j.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("latency faster than contention"), "{}", text(&o));
    assert!(text(&o).contains("each run's least time of 2"), "{}", text(&o));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let runs = r["runs"].as_array().unwrap();
    let fidelities: Vec<&str> = runs.iter().map(|x| x["fidelity"].as_str().unwrap()).collect();
    assert!(
        fidelities.contains(&"functional") && fidelities.contains(&"latency") && fidelities.contains(&"contention")
    );
    // Every run simulates the same instructions (the conventional kernel does the same work
    // at every fidelity), and the timed ones say their cycles.
    assert!(runs.iter().all(|x| x["instructions"] == runs[0]["instructions"]), "{runs:?}");
    assert!(runs.iter().filter(|x| x["fidelity"] != "functional").all(|x| x["cycles"].as_u64().unwrap() > 0));
    assert!(r["emulation_overhead"].as_f64().unwrap() > 0.0 && r["contention_over_functional"].as_f64().unwrap() > 0.0);
    // Repeated: each run keeps its least time of the two.
    assert_eq!(r["repeats"], 2);
    for x in runs {
        let all: Vec<f64> = x["all_seconds"].as_array().unwrap().iter().map(|s| s.as_f64().unwrap()).collect();
        assert_eq!(all.len(), 2, "{x:?}");
        assert_eq!(x["seconds"].as_f64().unwrap(), all[0].min(all[1]), "{x:?}");
    }
    let o = machrt(&["bench", "--fidelity", "contention"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = machrt(&["bench", "--fidelity", "all", "--repeat", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--repeat 0"), "{}", text(&o));
    let o = machrt(&["bench", "--repeat", "3"]);
    assert_eq!(o.status.code(), Some(2), "--repeat is for --fidelity all: {}", text(&o));
}

#[test]
fn long_work_shows_a_header_first_then_progress_lines_off_a_terminal() {
    let d = scratch("progress");
    let o = d.join("out");
    let run = |quiet: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_machrt"));
        c.args(["render", "--res", "16x16", "-o", o.to_str().unwrap()]).current_dir(root());
        if quiet {
            c.arg("--quiet");
        }
        c.env("MACHRT_PROGRESS_EVERY", "0").output().expect("run machrt")
    };
    let r = run(false);
    let err = String::from_utf8_lossy(&r.stderr);
    let mut lines = err.lines();
    assert!(lines.next().is_some_and(|l| l.starts_with("simulating (embedded) cornell-box.toml at 16x16")), "{err}");
    assert!(lines.next().is_some_and(|l| l.contains("instructions simulated")), "{err}");
    let r = run(true);
    assert!(r.status.success() && r.stderr.is_empty(), "{}", text(&r));
}

#[test]
fn render_rejects_bad_input_and_reports_a_stopped_kernel() {
    let d = scratch("render-bad");
    let out = d.join("x");
    let o = out.to_str().unwrap();
    for (args, status, want) in [
        (vec!["render", "--arch", "gpu", "-o", o], 2, "unknown architecture `gpu`"),
        (vec!["render", "--fidelity", "exact", "-o", o], 2, "--fidelity `exact`"),
        (vec!["render", "--chips", "0", "-o", o], 2, "--chips 0"),
        (vec!["render", "--res", "0x4", "-o", o], 2, "--res `0x4`"),
        (vec!["render", "no-such-scene.toml", "-o", o], 1, "no-such-scene.toml"),
        (vec!["render", "--res", "4096x4096", "-o", o], 1, "use a smaller image"),
    ] {
        let r = machrt(&args);
        assert_eq!(r.status.code(), Some(status), "{args:?}: {}", text(&r));
        assert!(text(&r).contains(want), "{args:?}: {}", text(&r));
    }
    // A kernel run without a scene says what it needs.
    let r = machrt(&["run", "kernels/asm/conventional.s", "--threads", "4"]);
    assert_eq!(r.status.code(), Some(2), "{}", text(&r));
    assert!(text(&r).contains("no scene"), "{}", text(&r));
    let r = machrt(&["render", "--res", "8x8", "--max-instructions", "20000", "-o", o]);
    assert_eq!(r.status.code(), Some(125), "{}", text(&r));
    assert!(text(&r).contains("instruction limit reached") && text(&r).contains("thread "), "{}", text(&r));
}

#[test]
fn timed_runs_profiles_configs_and_dram_traces_from_the_command_line() {
    let d = scratch("timing");
    let prog = d.join("loop.s");
    std::fs::write(
        &prog,
        "    .globl _start\n_start:\n    li t0, 100\n1:\n    fdiv.s f1, f2, f3\n    fadd.s f4, f1, f1\n    addi t0, t0, -1\n    \
         bnez t0, 1b\n    li a0, 0\n    li a7, 93\n    ecall\n",
    )
    .unwrap();
    let p = prog.to_str().unwrap();
    // run --fidelity prints the timing summary with --stats and writes every statistic.
    let stats = d.join("stats.json");
    let o = machrt(&[
        "run",
        p,
        "--threads",
        "16",
        "--fidelity",
        "contention",
        "--stats",
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("timing (contention):") && text(&o).contains("cycles"), "{}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert!(j["stats"]["chip0.tm0.fp_div_sqrt.busy_cycles"]["value"].as_f64().unwrap() >= 1600.0, "{j:#}");
    assert_eq!(j["stats"]["chip0.tm0.l1.load_hits"]["unit"], "accesses");
    // profile: an annotated listing with source lines, and JSON.
    let prof = d.join("prof.json");
    let o = machrt(&["profile", "--program", p, "--threads", "16", "-o", prof.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("loop.s:5") && out.contains("fdiv.s"), "{out}");
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&prof).unwrap()).unwrap();
    let fadd = j["profile"]["pcs"].as_array().unwrap().iter().find(|r| r["line"] == 6).unwrap();
    assert_eq!(fadd["executions"], 1600);
    assert!(fadd["stall_cycles"]["data"].as_u64().unwrap() >= 1600 * 15, "{fadd:#}");
    // --top keeps the worst few; shares stay shares of all stall cycles.
    let o = machrt(&["profile", "--program", p, "--threads", "16", "--top", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let (instructions, groups) = out.split_once("# by source line").expect("the listing by line");
    let listed: Vec<&str> = instructions.lines().filter(|l| l.starts_with("  ")).collect();
    assert_eq!(listed.len(), 1, "{listed:?}");
    // The same few by line and by function: the loop's line, its label.
    let (by_line, by_function) = groups.split_once("# by function").expect("the listing by function");
    assert_eq!(by_line.lines().filter(|l| l.starts_with("  ")).count(), 1, "{by_line}");
    assert!(by_function.lines().any(|l| l.starts_with("  _start ")), "{by_function}");
    assert!(listed[0].contains("fadd.s") && !listed[0].contains("100.00%"), "{listed:?}");
    // profile and config refuse what they cannot do.
    let o = machrt(&["profile", "--program", p, "--fidelity", "functional"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = machrt(&["profile", "--program", p, "--res", "8x8"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--res applies to a frame"), "{}", text(&o));
    let o = machrt(&["run", p, "--fidelity", "exact"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o).contains("--fidelity `exact`"), "{}", text(&o));
    // config --preset prints a complete configuration that reads back.
    let o = machrt(&["config", "--preset", "conventional"]);
    assert!(o.status.success(), "{}", text(&o));
    let cfg = d.join("board.toml");
    std::fs::write(&cfg, &o.stdout).unwrap();
    assert!(text(&o).contains("chips = 1") && text(&o).contains("# Row (page) size per bank (bytes)."), "{}", text(&o));
    let o = machrt(&["run", p, "--config", cfg.to_str().unwrap(), "--fidelity", "latency"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = machrt(&["config", "--preset", "gpu"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("unknown preset `gpu`"), "{}", text(&o));
    std::fs::write(&cfg, "[l2]\nsize_bytes = 1000\nline_bytes = 64\nways = 4\nbanks = 4\nhit_cycles = 3\nmshrs = 8\nwrite_policy = \"write-back\"\n").unwrap();
    let o = machrt(&["run", p, "--config", cfg.to_str().unwrap()]);
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o).contains("l2: size_bytes 1000"), "{}", text(&o));
    // dram: a trace in, latency and row-hit rate out; bad lines are named.
    let trace = d.join("t.trace");
    std::fs::write(&trace, "0x0 READ 0\n0x400 READ 0\n0x200000 READ 0\n").unwrap();
    let o = machrt(&["dram", trace.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (j["row_hits"].as_u64(), j["row_misses"].as_u64(), j["row_conflicts"].as_u64()),
        (Some(1), Some(1), Some(1))
    );
    std::fs::write(&trace, "0x0 READ 0\n0x40 FETCH 3\n").unwrap();
    let o = machrt(&["dram", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("t.trace:2: `FETCH`"), "{}", text(&o));
}

#[test]
fn compare_writes_the_table_for_each_architecture_and_chip_count() {
    let d = scratch("compare");
    let out = d.join("cmp");
    let o = machrt(&[
        "compare",
        "--res",
        "16x16",
        "--archs",
        "mach-rt,dual-streaming,conventional",
        "--chips",
        "1,2",
        "--host-threads",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    let rows = j["rows"].as_array().unwrap();
    // mach-rt and conventional at 1 and 2 chips; dual-streaming once, on one chip.
    let runs: Vec<(String, u64)> =
        rows.iter().map(|r| (r["arch"].as_str().unwrap().to_string(), r["chips"].as_u64().unwrap())).collect();
    let want = [("mach-rt", 1), ("mach-rt", 2), ("dual-streaming", 1), ("conventional", 1), ("conventional", 2)];
    assert_eq!(runs, want.map(|(a, n)| (a.to_string(), n)));
    for r in rows {
        assert_eq!(r["image_identical"], true, "{r}");
        assert!(r["frame_time_ms"].as_f64().unwrap() > 0.0 && r["energy_total_mj"].as_f64().unwrap() > 0.0, "{r}");
    }
    // The ray stream in DRAM: Dual Streaming moves more DRAM bytes per ray than Mach-RT.
    let bpr = |i: usize| rows[i]["dram_bytes_per_ray"].as_f64().unwrap();
    assert!(bpr(2) > 5.0 * bpr(0), "{} vs {}", bpr(2), bpr(0));
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.starts_with("arch,chips,frame_time_ms,"), "{csv}");
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("| dual-streaming | 1 |"), "{md}");
    assert!(out.join("conventional-2chips/report.json").is_file());
    // The pictures: the comparison's bars and chip sweep, and each run's charts and page.
    for f in ["frame-time.svg", "energy.svg", "dram-bytes-per-ray.svg", "chips.svg", "report.html"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(page.matches("<svg").count(), 4, "the page holds the four charts");
    for f in ["stalls.svg", "tm-issue-rate.svg", "wavefronts.svg", "report.html"] {
        assert!(out.join("mach-rt-2chips").join(f).is_file(), "mach-rt-2chips/{f}");
    }
    // Refusals.
    let o = machrt(&["compare", "--archs", "gpu", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--archs"), "{}", text(&o));
    let o = machrt(&["compare", "--archs", "mach-rt,mach-rt", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("names mach-rt twice"), "{}", text(&o));
    let o = machrt(&["compare", "--fidelity", "functional", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("needs timing"), "{}", text(&o));
    let o = machrt(&["compare", "--chips", "1,x", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--chips: `x`"), "{}", text(&o));
}

/// `--trace-events` writes the run as Chrome trace events (counters per chip and the board's
/// DRAM, spans of wavefront phases and treelet stream-ins), and is refused (exit 2) where
/// there is no time to show.
#[test]
fn render_writes_trace_events_of_a_timed_run() {
    let d = scratch("trace-events");
    let (out, trace) = (d.join("out"), d.join("trace.json"));
    let o = machrt(&[
        "render",
        "--fidelity",
        "latency",
        "--chips",
        "2",
        "--res",
        "32x32",
        "-q",
        "--trace-events",
        trace.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&trace).unwrap()).unwrap();
    let events = t["traceEvents"].as_array().unwrap();
    let names: Vec<&str> =
        events.iter().filter(|e| e["name"] == "process_name").filter_map(|e| e["args"]["name"].as_str()).collect();
    assert_eq!(names, ["board", "chip 0", "chip 1"]);
    assert!(events.iter().any(|e| e["ph"] == "C" && e["args"]["TM 31"].is_number()), "a counter per TM");
    assert!(events.iter().any(|e| e["ph"] == "C" && e["name"] == "treelets resident"));
    // Spans: each chip's wavefront phases and treelet stream-ins, with the treelet named (at
    // 32x32 each of the two chips owns two blocks of pixels).
    for chip in 0..2 {
        let spans = |cat: &str| events.iter().filter(|e| e["ph"] == "X" && e["pid"] == chip && e["cat"] == cat).count();
        assert!(spans("wavefronts") >= 2 && spans("treelet stream-ins") >= 1, "chip {chip}");
    }
    assert!(events.iter().any(|e| e["name"] == "wave 1 traversal") && events.iter().any(|e| e["name"] == "treelet 0"));
    assert!(out.join("dram-bandwidth.svg").is_file() && out.join("dram-bandwidth.png").is_file());
    let o = machrt(&["render", "--res", "8x8", "--trace-events", trace.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--trace-events needs a timed run"), "{}", text(&o));
}

/// `machrt sweep`: a sweep run, resumed, one point alone and a merge; bad sweep files and
/// options with their exit statuses.
#[test]
fn sweep_runs_resumes_and_collects() {
    let d = scratch("sweep-cli");
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        "[base]\nres = \"8x8\"\nfidelity = \"latency\"\n[[axis]]\nkey = \"l3.size_bytes\"\nvalues = [0, 1048576]\n",
    )
    .unwrap();
    let out = d.join("out");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let r = machrt(&["sweep", f, "-o", o, "--jobs", "2"]);
    assert!(r.status.success(), "{}", text(&r));
    assert!(text(&r).contains("2 points: 2 done, 0 failed, 0 not run yet"), "{}", text(&r));
    let r = machrt(&["sweep", f, "-o", o]);
    assert!(text(&r).contains("2 point(s) were done already"), "{}", text(&r));
    // One point alone, into another folder, then merged.
    let one = d.join("one");
    let r = machrt(&["sweep", f, "-o", one.to_str().unwrap(), "--point", "1"]);
    assert!(r.status.success() && text(&r).contains("point 1: done"), "{}", text(&r));
    let r = machrt(&["sweep", "--collect", one.to_str().unwrap()]);
    assert!(text(&r).contains("2 points: 1 done, 0 failed, 1 not run yet"), "{}", text(&r));
    // Refusals: a point out of range (2), a bad file with its line (1).
    let r = machrt(&["sweep", f, "-o", o, "--point", "9"]);
    assert_eq!(r.status.code(), Some(2), "{}", text(&r));
    std::fs::write(&file, "[base]\n[[axis]]\nkey = \"l3.size\"\nvalues = [1]\n").unwrap();
    let r = machrt(&["sweep", f, "-o", o]);
    assert_eq!(r.status.code(), Some(1), "{}", text(&r));
    assert!(text(&r).contains("(axis 1, `l3.size`)") && text(&r).contains("no such key"), "{}", text(&r));
    let r = machrt(&["sweep", "--collect", d.join("nothing").to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1), "{}", text(&r));
}

/// `render --kernel`: a C kernel compiled on the fly, its object, and its linked executable
/// all render the reference image; no compiler, or a C error, is bad input (exit 1) that
/// says which file and why.
#[test]
fn render_runs_a_c_kernel_from_source_object_or_executable() {
    let cc = std::env::var("MACHRT_CLANG").unwrap_or_else(|_| "clang-19".into());
    if !Command::new(&cc).arg("--version").output().is_ok_and(|o| o.status.success()) {
        assert!(std::env::var_os("MACHRT_REQUIRE_TOOLS").is_none(), "no {cc}; MACHRT_REQUIRE_TOOLS is set");
        eprintln!("render --kernel: skipped, no {cc}");
        return;
    }
    let d = scratch("c-kernel");
    let run = |kernel: &str| {
        let out = d.join("out");
        let o = machrt(&[
            "render",
            "--arch",
            "conventional",
            "--res",
            "8x8",
            "--reference",
            "-q",
            "--kernel",
            kernel,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{kernel}: {}", text(&o));
        let r: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        assert_eq!(r["reference"]["identical"], serde_json::json!(true), "{kernel}");
        assert_eq!(r["kernel"], serde_json::json!(kernel));
    };
    run("kernels/c/conventional.c");
    // The same source compiled by hand, with the committed headers, then linked.
    let obj = d.join("conventional.o");
    let mut flags: Vec<&str> = machrt_kernels::csrc::CLANG_FLAGS.to_vec();
    flags.extend(["-Ikernels/include", "-c", "kernels/c/conventional.c", "-o", obj.to_str().unwrap()]);
    let o = Command::new(&cc).args(&flags).current_dir(root()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    run(obj.to_str().unwrap());
    let exe = d.join("conventional");
    let o = machrt(&["link", obj.to_str().unwrap(), "-o", exe.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    run(exe.to_str().unwrap());
    // Its profile names C lines and functions (clang's DWARF, through our linker).
    let prof = d.join("profile.json");
    let o = machrt(&[
        "profile",
        "kernels/scenes/cornell-box/cornell-box.toml",
        "--arch",
        "conventional",
        "--program",
        "kernels/c/conventional.c",
        "--res",
        "8x8",
        "--fidelity",
        "latency",
        "--top",
        "5",
        "-o",
        prof.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("# by function") && text(&o).contains("walk"), "{}", text(&o));
    let p: serde_json::Value = serde_json::from_slice(&std::fs::read(&prof).unwrap()).unwrap();
    let names = |k: &str| -> Vec<String> {
        p["profile"][k].as_array().unwrap().iter().map(|g| g["name"].as_str().unwrap().to_string()).collect()
    };
    assert!(names("functions").iter().any(|f| f == "walk") && names("functions").iter().any(|f| f == "sample"));
    let c_line = |n: &String| n.contains("kernels/c/conventional.c:") && !n.ends_with(":0");
    assert!(names("lines").iter().any(c_line), "{:?}", names("lines"));
    assert!(
        p["profile"]["pcs"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["file"].as_str().is_some_and(|f| f.ends_with("path.h")))
    );
    // No compiler.
    let o = Command::new(env!("CARGO_BIN_EXE_machrt"))
        .args(["render", "--res", "8x8", "--kernel", "kernels/c/conventional.c", "-o", d.join("x").to_str().unwrap()])
        .env("MACHRT_CLANG", "/nonexistent/clang-19")
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("cannot run the C compiler `/nonexistent/clang-19`"), "{}", text(&o));
    // A C error: clang's message, with the file and line.
    let bad = d.join("bad.c");
    std::fs::write(&bad, "#include \"machrt.h\"\nvoid _start(void) { rt_box(); }\n").unwrap();
    let o = machrt(&["render", "--res", "8x8", "--kernel", bad.to_str().unwrap(), "-o", d.join("y").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("bad.c:2:") && text(&o).contains("failed"), "{}", text(&o));
}

/// `objdump -l` puts instructions under their source lines (our assembler's DWARF).
#[test]
fn objdump_shows_source_lines() {
    let d = scratch("objdump-lines");
    let (src, exe) = (d.join("p.s"), d.join("p"));
    std::fs::write(&src, "\t.globl _start\n_start:\n\tli a0, 1\nloop:\taddi a0, a0, 1\n\tj loop\n").unwrap();
    let o = machrt(&["asm", src.to_str().unwrap(), "-o", exe.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let o = machrt(&["objdump", "-d", "-l", exe.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let at = |line: u32, instr: &str| {
        let want = format!("p.s:{line}\n");
        let i = out.find(&want).unwrap_or_else(|| panic!("no {want:?} in:\n{out}"));
        assert!(out[i..].lines().nth(1).is_some_and(|l| l.contains(instr)), "p.s:{line} is not above {instr}:\n{out}");
    };
    at(3, "li");
    at(4, "addi");
    at(5, "j");
    // Without -l, no source lines.
    let o = machrt(&["objdump", "-d", exe.to_str().unwrap()]);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("p.s:"));
}
