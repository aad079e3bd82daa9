//! Generates `isa/ISA.md`, the instruction reference, from the table, the aliases and the CSRs.
//! A test compares the committed file with this output (refresh: `MACHRT_BLESS=1 cargo test`).

use crate::alias::ALIASES;
use crate::csr::CSRS;
use crate::table::{Effects, Mem, RayUse};
use crate::table::{Extension, Field, INSTRUCTIONS, InstrSpec, Operand, TimingClass};
use crate::xrt::{GETF_SELECTORS, GETI_SELECTORS, HOST_SERVICES};
use std::fmt::Write;

/// The syntax line of a row, e.g. `add rd, rs1, rs2`.
pub fn syntax(mnemonic: &str, operands: &[Operand], aqrl: bool) -> String {
    let m = if aqrl { format!("{mnemonic}[.aq|.rl|.aqrl]") } else { mnemonic.to_string() };
    let ops: Vec<&str> = operands.iter().map(|o| o.placeholder()).collect();
    let mut s = m;
    if !ops.is_empty() {
        s.push(' ');
        s.push_str(&ops.join(", ").replace(", [rm]", "[, rm]"));
    }
    s
}

/// A two-line bit diagram of a pattern: bit ranges over fields.
pub fn diagram(pattern: &str) -> String {
    let mut hi = 32u32;
    let (mut top, mut cells) = (String::new(), String::new());
    for tok in pattern.split_whitespace() {
        let width = match Field::from_name(tok) {
            Some(f) => f.position().1,
            None => tok.len() as u32,
        };
        let range = if width == 1 { format!("{}", hi - 1) } else { format!("{}:{}", hi - 1, hi - width) };
        let w = range.len().max(tok.len()) + 2;
        let _ = write!(top, "|{range:^w$}");
        let _ = write!(cells, "|{tok:^w$}");
        hi -= width;
    }
    format!("{top}|\n{cells}|")
}

fn row_md(out: &mut String, r: &InstrSpec) {
    let aqrl = r.pattern.split_whitespace().any(|t| t == "aq");
    let _ = writeln!(out, "#### `{}`\n", r.mnemonic);
    let _ = writeln!(out, "`{}`  \n", syntax(r.mnemonic, r.operands, aqrl));
    let _ = writeln!(out, "{}  \ntiming class: `{}`{}\n", r.semantics, r.class.name(), effects_md(&r.effects));
    let _ = writeln!(out, "```text\n{}\n```\n", diagram(r.pattern));
}

/// The row's effects beyond its registers, as a suffix of the timing-class line.
pub(crate) fn effects_md(fx: &Effects) -> String {
    let mut parts = Vec::new();
    match fx.mem {
        Mem::Nothing => {}
        Mem::Load(n) => parts.push(format!("loads {n} byte{}", if n == 1 { "" } else { "s" })),
        Mem::Store(n) => parts.push(format!("stores {n} byte{}", if n == 1 { "" } else { "s" })),
        Mem::Atomic => parts.push("an atomic word access at the L2".to_string()),
        Mem::Record(n) => parts.push(format!("reads a {n}-byte record")),
    }
    match fx.ray {
        RayUse::Untouched => {}
        RayUse::Read => parts.push("reads the ray state".to_string()),
        RayUse::ReadWrite => parts.push("reads and writes the ray state".to_string()),
    }
    if fx.waits {
        parts.push("may wait for the stream hardware".to_string());
    }
    if parts.is_empty() { String::new() } else { format!("; {}", parts.join(", ")) }
}

/// The whole of `ISA.md`.
pub fn isa_markdown() -> String {
    let mut out = String::new();
    out.push_str("# machrt ISA reference\n\n");
    out.push_str(
        "Generated from the instruction table in `isa/src/table.rs` by `isa/src/doc.rs`; do not edit by hand. \
         Refresh with `MACHRT_BLESS=1 cargo test -p machrt-isa`.\n\n",
    );
    out.push_str(
        "Base: RV32IMAF + Zicsr + Zifencei + machine mode, with the standard RISC-V encodings. \
         Xrt: the ray-tracing extension in the custom-0 (`0001011`) and custom-1 (`0101011`) major opcodes. \
         `target` operands are written as a symbol expression (an address) or as a plain number (a byte \
         offset from the instruction, as llvm-mc reads it). Immediates print in hex.\n\n",
    );
    let _ =
        writeln!(out, "{} instructions, {} aliases, {} named CSRs.\n", INSTRUCTIONS.len(), ALIASES.len(), CSRS.len());
    out.push_str("## Timing classes\n\n| class | instructions |\n|---|---|\n");
    for c in TimingClass::ALL {
        let names: Vec<&str> = INSTRUCTIONS.iter().filter(|r| r.class == c).map(|r| r.mnemonic).collect();
        let _ = writeln!(out, "| `{}` | {} |", c.name(), names.join(", "));
    }
    out.push('\n');
    for ext in Extension::ALL {
        let _ = writeln!(out, "## {}\n", ext.title());
        for r in INSTRUCTIONS.iter().filter(|r| r.ext == ext) {
            row_md(&mut out, r);
        }
    }
    out.push_str("## Xrt ray-state selectors\n\n`rt.getf fd, SEL`:\n\n| name | value | field |\n|---|---|---|\n");
    for (n, v, d) in GETF_SELECTORS {
        let _ = writeln!(out, "| `{n}` | {v} | {d} |");
    }
    out.push_str("\n`rt.geti rd, SEL`:\n\n| name | value | field |\n|---|---|---|\n");
    for (n, v, d) in GETI_SELECTORS {
        let _ = writeln!(out, "| `{n}` | {v} | {d} |");
    }
    out.push_str("\n## The closest-hit rule\n\n");
    let _ = writeln!(
        out,
        "`rt.tri` tests a triangle over the ray's own (tmin, tmax) as set by `rt.tlim`, and keeps a hit \
         that is nearer than the current one, or equally near with a lower primitive id; `rt.commit` \
         applies the same rule to the ray's hit record. Once a hit at distance t is recorded, `rt.box` \
         tests boxes up to cull_distance(t) = min(t + |t| * 2^-20, tmax) (2^-20 = {:e}), a margin far above the rounding \
         that separates a box's entry from a triangle on its face. So the closest hit of a ray does not \
         depend on the order in which a traversal meets the triangles.",
        crate::intersect::CULL_MARGIN
    );
    out.push_str("\n## Host services\n\n`ecall` with the service in a7:\n\n| name | a7 | service |\n|---|---|---|\n");
    for (n, v, d) in HOST_SERVICES {
        let _ = writeln!(out, "| `{n}` | {v} | {d} |");
    }
    out.push_str("\nThe assembler predefines every selector and service name above as a constant.\n");
    out.push_str("\n## Aliases (single-instruction pseudo-instructions)\n\n");
    out.push_str("`printed`: the disassembler prints the alias (first match in this order).\n\n");
    out.push_str("| alias | means | printed |\n|---|---|---|\n");
    for a in ALIASES {
        let fixed: Vec<String> = a.fixed.iter().map(|(s, v)| format!("{s:?}={v}").to_lowercase()).collect();
        let mut means = format!("`{}`", a.base.mnemonic());
        if !fixed.is_empty() {
            means.push_str(&format!(" with {}", fixed.join(", ")));
        }
        if let Some((x, y)) = a.tie {
            means.push_str(&format!(" with {x:?}={y:?}").to_lowercase());
        }
        let _ = writeln!(
            out,
            "| `{}` | {} | {} |",
            syntax(a.mnemonic, a.operands, false),
            means,
            if a.print { "yes" } else { "no" }
        );
    }
    out.push_str("\n## CSRs\n\n| name | number | meaning |\n|---|---|---|\n");
    for c in CSRS {
        let _ = writeln!(out, "| `{}` | `0x{:03x}` | {} |", c.name, c.number, c.doc);
    }
    out
}
