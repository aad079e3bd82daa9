//! The assembly kernels as data: their sources (kept in `kernels/asm/`), and the header
//! `machrt.inc` they include, generated here from the layout's and the renderer's own constants
//! so that no offset or float constant is written twice. `kernels/asm/machrt.inc` is that
//! header committed for `machrt asm` users, and `kernels/include/machrt_layout.h` the same for
//! C kernels; a test keeps both equal (`MACHRT_BLESS=1` rewrites them).

use crate::layout::{self, lb};
use crate::render::consts;
use std::fmt::Write;

/// The two path-tracing kernels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Whole paths per thread over the whole BVH with a per-thread stack (TRaX/STRaTA).
    Conventional,
    /// Wavefronts through the stream hardware (Dual Streaming, Mach-RT).
    Stream,
}

impl Kernel {
    /// The kernel's main source file name.
    pub fn file(self) -> &'static str {
        match self {
            Kernel::Conventional => "conventional.s",
            Kernel::Stream => "stream.s",
        }
    }
}

/// Ray kinds as the stream kernel emits them: `segment * 2 + KIND_PATH` for the path ray of a
/// segment, `segment * 2` for the shadow ray traced in the same wavefront (so a pixel's shadow
/// ray sorts, and adds its light, before the path ray's).
pub const KIND_PATH: u32 = 1;

/// The sources `.include` can name, by file name.
pub const SOURCES: &[(&str, &str)] = &[
    ("conventional.s", include_str!("../asm/conventional.s")),
    ("stream.s", include_str!("../asm/stream.s")),
    ("path.s", include_str!("../asm/path.s")),
    ("pcg.s", include_str!("../asm/pcg.s")),
    ("walk.s", include_str!("../asm/walk.s")),
    ("fmath.s", include_str!("../asm/fmath.s")),
    ("gradient.s", include_str!("../asm/gradient.s")),
];

/// A source by file name (`machrt.inc` is generated).
pub fn source(name: &str) -> Option<String> {
    if name == "machrt.inc" {
        return Some(header());
    }
    SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| s.to_string())
}

/// One constant of the kernels' headers: an integer (offset, size, bit pattern) or a float.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Int(u32),
    Float(f32),
}

/// Every constant the kernels' headers hold, in order: (name, value, what it is).
pub fn constants() -> Vec<(&'static str, Value, String)> {
    let mut out = Vec::new();
    let mut int = |name: &'static str, v: u32, what: &str| out.push((name, Value::Int(v), what.to_string()));
    int("LAUNCH_BLOCK", machrt_isa::memmap::LAUNCH_BLOCK, "launch block address");
    int("LAYOUT_MAGIC", layout::MAGIC, "launch block magic (\"MRTL\")");
    int("LAYOUT_VERSION", layout::VERSION, "launch block layout version");
    let fields: &[(&'static str, u32, &str)] = &[
        ("LB_MAGIC", lb::MAGIC, "u32 magic"),
        ("LB_VERSION", lb::VERSION, "u32 layout version"),
        ("LB_WIDTH", lb::WIDTH, "u32 image width"),
        ("LB_HEIGHT", lb::HEIGHT, "u32 image height"),
        ("LB_SPP", lb::SPP, "u32 samples per pixel (frames)"),
        ("LB_MAX_DEPTH", lb::MAX_DEPTH, "u32 max path segments"),
        ("LB_FIRST_FRAME", lb::FIRST_FRAME, "u32 first frame index"),
        ("LB_CAM_POS", lb::CAMERA_POSITION, "f32[3] camera position"),
        ("LB_CAM_CORNER", lb::CAMERA_CORNER, "f32[3] direction to pixel (0,0)'s corner"),
        ("LB_CAM_DU", lb::CAMERA_DU, "f32[3] direction step per pixel right"),
        ("LB_CAM_DV", lb::CAMERA_DV, "f32[3] direction step per pixel down"),
        ("LB_ROOT", lb::ROOT, "u32 root node address"),
        ("LB_TREELETS", lb::TREELET_TABLE, "u32 treelet table address"),
        ("LB_MATERIALS", lb::MATERIALS, "u32 material table address"),
        ("LB_LIGHTS", lb::LIGHTS, "u32 light table address"),
        ("LB_LIGHT_COUNT", lb::LIGHT_COUNT, "u32 light triangles"),
        ("LB_LIGHT_AREA", lb::LIGHT_AREA, "f32 total emitting area"),
        ("LB_FRAMEBUFFER", lb::FRAMEBUFFER, "u32 frame buffer address"),
        ("LB_PRIMITIVES", lb::PRIMITIVES, "u32 primitive table address"),
        ("LB_PATHS", lb::PATHS, "u32 path states address"),
        ("LB_WORK_COUNTERS", lb::WORK_COUNTERS, "u32 per-chip work counters address"),
        ("LB_RAY_COUNTERS", lb::RAY_COUNTERS, "u32 per-thread ray counters address"),
        ("LB_HIT_LOG", lb::HIT_LOG, "u32 hit log address (0: off)"),
        ("LB_ORIGIN_STEP", lb::ORIGIN_STEP, "f32 secondary-ray origin step"),
    ];
    for (n, v, w) in fields {
        int(n, *v, w);
    }
    let records: &[(&'static str, u32, &str)] = &[
        ("NODE_REF0", layout::node::REF[0], "node: child 0 ref"),
        ("NODE_REF1", layout::node::REF[1], "node: child 1 ref"),
        ("NODE_META0", layout::node::META[0], "node: child 0 meta"),
        ("NODE_META1", layout::node::META[1], "node: child 1 meta"),
        ("META_CROSS", layout::META_CROSS, "meta: inner child in another treelet (| id)"),
        ("META_EMPTY", layout::META_EMPTY, "meta: empty child"),
        ("TRI_BYTES", crate::treelet::TRIANGLE_BYTES, "triangle record size"),
        ("TRI_PRIM", layout::tri::PRIM, "triangle: primitive id"),
        ("TRI_MATERIAL", layout::tri::MATERIAL, "triangle: material id"),
        ("TREELET_ENTRY", layout::TREELET_ENTRY_BYTES, "treelet table entry size"),
        ("TREELET_ROOT", layout::treelet_entry::ROOT, "treelet entry: root node address"),
        ("MATERIAL_BYTES", layout::MATERIAL_BYTES, "material record size"),
        ("MAT_KD", layout::material::KD, "material: f32[3] Kd"),
        ("MAT_KE", layout::material::KE, "material: f32[3] Ke"),
        ("LIGHT_BYTES", layout::LIGHT_BYTES, "light record size"),
        ("LIGHT_CDF", layout::light::CDF, "light: f32 cumulative area"),
        ("LIGHT_MATERIAL", layout::light::MATERIAL, "light: u32 material id"),
        ("PATH_BYTES", layout::PATH_BYTES, "path state size"),
        ("PATH_TP", layout::path::THROUGHPUT, "path: f32[3] throughput"),
        ("PATH_PDF", layout::path::PDF, "path: f32 BSDF pdf"),
        ("PATH_PREV", layout::path::PREV, "path: f32[3] previous vertex"),
        ("PATH_RNG", layout::path::RNG, "path: u32[2] PCG32 state (low, high)"),
        ("PATH_NEE", layout::path::NEE, "path: f32[3][2] pending light, by segment parity"),
        ("PATH_SUM", layout::path::SUM, "path: f32[3] sum of finished frames"),
        ("RAY_COUNTER_BYTES", layout::RAY_COUNTER_BYTES, "per-thread ray counters size"),
        ("RC_CAMERA", layout::counters::CAMERA, "counter: camera rays"),
        ("RC_BOUNCE", layout::counters::BOUNCE, "counter: bounce rays"),
        ("RC_SHADOW", layout::counters::SHADOW, "counter: shadow rays"),
        ("HIT_LOG_BYTES", layout::HIT_LOG_BYTES, "hit log slot size"),
        ("PIXEL_BLOCK", machrt_isa::memmap::PIXEL_BLOCK, "pixels dealt to chips in blocks of this many"),
        ("PIXEL_BLOCK_SHIFT", machrt_isa::memmap::PIXEL_BLOCK.trailing_zeros(), "log2 of PIXEL_BLOCK"),
        ("KIND_PATH", KIND_PATH, "ray kind bit: a path ray (else a shadow ray)"),
        ("PCG_MUL_LO", crate::pcg::MULTIPLIER as u32, "PCG32 multiplier, low word"),
        ("PCG_MUL_HI", (crate::pcg::MULTIPLIER >> 32) as u32, "PCG32 multiplier, high word"),
    ];
    for (n, v, w) in records {
        int(n, *v, w);
    }
    let floats: &[(&'static str, f32)] = &[
        ("F_ONE", 1.0),
        ("F_HALF", 0.5),
        ("F_FOUR", 4.0),
        ("F_MINUS_ONE", -1.0),
        ("F_INF", f32::INFINITY),
        ("F_UNIT_24", consts::UNIT_24),
        ("F_HALF_PI", consts::HALF_PI),
        ("F_INV_SQRT2", consts::INV_SQRT2),
        ("F_INV_PI", consts::INV_PI),
        ("F_SIN3", consts::SIN3),
        ("F_SIN5", consts::SIN5),
        ("F_SIN7", consts::SIN7),
        ("F_SIN9", consts::SIN9),
        ("F_COS2", consts::COS2),
        ("F_COS4", consts::COS4),
        ("F_COS6", consts::COS6),
        ("F_COS8", consts::COS8),
        ("F_SHADOW_REACH", consts::SHADOW_REACH),
        ("F_OFFSET_ULP", machrt_isa::intersect::offset::ULP_SCALE),
    ];
    for (n, v) in floats {
        out.push((n, Value::Float(*v), format!("binary32 {v:e}")));
    }
    out
}

/// The text of `machrt.inc`.
pub fn header() -> String {
    let mut s = String::new();
    s.push_str("# machrt.inc: the memory image's offsets and the path tracer's constants, for kernels.\n");
    s.push_str("# Generated from kernels/src/layout.rs and kernels/src/render.rs; do not edit (a test\n");
    s.push_str("# compares it; MACHRT_BLESS=1 cargo test -p machrt-kernels rewrites it).\n");
    for (name, v, what) in constants() {
        let bits = match v {
            Value::Int(v) => v,
            Value::Float(f) => f.to_bits(),
        };
        let _ = writeln!(s, "\t.equ {:<20} 0x{bits:08x}    # {what}", format!("{name},"));
    }
    s
}

/// The text of `kernels/include/machrt_layout.h`: the same constants for C kernels, floats as
/// exact hexadecimal literals.
pub fn c_header() -> String {
    let mut s = String::new();
    s.push_str("/* machrt_layout.h: the memory image's offsets and the path tracer's constants, for C\n");
    s.push_str(" * kernels (what kernels/asm/machrt.inc is for assembly ones). Generated from\n");
    s.push_str(" * kernels/src/layout.rs and kernels/src/render.rs by kernels/src/asm.rs; do not edit\n");
    s.push_str(" * (a test compares it; MACHRT_BLESS=1 cargo test -p machrt-kernels rewrites it). */\n");
    s.push_str("#ifndef MACHRT_LAYOUT_H\n#define MACHRT_LAYOUT_H\n\n");
    for (name, v, what) in constants() {
        let text = match v {
            Value::Int(v) => format!("0x{v:08x}u"),
            Value::Float(f) => c_float(f),
        };
        let _ = writeln!(s, "#define {name:<20} {text:<18} /* {what} */");
    }
    s.push_str("\n#endif /* MACHRT_LAYOUT_H */\n");
    s
}

/// A binary32 as a C literal that denotes exactly it (`0x1.921fb6p+0f`, `(1.0f / 0.0f)`).
pub fn c_float(f: f32) -> String {
    if f.is_infinite() {
        return if f > 0.0 { "(1.0f / 0.0f)".into() } else { "(-1.0f / 0.0f)".into() };
    }
    if f == 0.0 {
        return if f.is_sign_negative() { "(-0.0f)".into() } else { "0.0f".into() };
    }
    let bits = f.to_bits();
    let negative = bits >> 31 == 1;
    let exp = ((bits >> 23) & 0xff) as i32;
    let frac = bits & 0x7f_ffff;
    // 23 fraction bits, shifted left one to make six hex digits.
    let (lead, e) = if exp == 0 { (0, -126) } else { (1, exp - 127) };
    let text = format!("0x{lead}.{:06x}p{e:+}f", frac << 1);
    // In parentheses when negative, so that the macro is one operand wherever it is used.
    if negative { format!("(-{text})") } else { text }
}

#[cfg(test)]
mod tests {
    /// The committed file `rel` (under kernels/) equals `now`, or is rewritten to it with
    /// MACHRT_BLESS set.
    fn committed_is_generated(rel: &str, now: &str) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
        if std::env::var_os("MACHRT_BLESS").is_some() {
            std::fs::write(&path, now).unwrap();
            return;
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(have == now, "kernels/{rel} is stale: MACHRT_BLESS=1 cargo test -p machrt-kernels");
    }

    #[test]
    fn the_committed_c_header_is_the_generated_one() {
        committed_is_generated("include/machrt_layout.h", &super::c_header());
    }

    #[test]
    fn c_float_literals_are_exact() {
        use super::c_float;
        assert_eq!(c_float(1.0), "0x1.000000p+0f");
        assert_eq!(c_float(-0.5), "(-0x1.000000p-1f)");
        assert_eq!(c_float(std::f32::consts::FRAC_PI_2), "0x1.921fb6p+0f");
        assert_eq!(c_float(f32::from_bits(1)), "0x0.000002p-126f");
        assert_eq!(c_float(f32::INFINITY), "(1.0f / 0.0f)");
        // Read back as Rust reads a C hex float: mantissa times a power of two.
        for f in [1.0f32, 0.1, 3.4e38, 1.2e-38, 7.0710677e-1, -1.6666667e-1] {
            let t = c_float(f);
            let (m, e) =
                t.trim_matches(['(', ')', '-']).trim_start_matches("0x").trim_end_matches('f').split_once('p').unwrap();
            let (lead, frac) = m.split_once('.').unwrap();
            let mant = f64::from(u32::from_str_radix(lead, 16).unwrap())
                + f64::from(u32::from_str_radix(frac, 16).unwrap()) / 16f64.powi(6);
            let back = (mant * 2f64.powi(e.parse().unwrap())) as f32;
            assert_eq!(back.to_bits(), f.abs().to_bits(), "{t}");
        }
    }

    #[test]
    fn the_committed_header_is_the_generated_one() {
        committed_is_generated("asm/machrt.inc", &super::header());
    }
}
