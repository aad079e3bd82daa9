//! Generates `kernels/include/machrt.h`, the C kernels' view of the ISA: every Xrt instruction
//! as a function written with `.insn` (so that the stock clang-19 assembles it), the ray-state
//! selectors, the Xrt CSRs and the host services, from the same table as `ISA.md`. A test
//! compares the committed header with this output (refresh: `MACHRT_BLESS=1 cargo test`).

use crate::csr::CSRS;
use crate::table::{Extension, Field, INSTRUCTIONS, InstrSpec, Mem, Operand, TimingClass};
use crate::xrt::{GETF_SELECTORS, GETI_SELECTORS, HOST_SERVICES};
use std::fmt::Write;

/// How an Xrt instruction reads in C: its parameters' types and names (in operand order) and
/// its result's type. The function's name is the mnemonic's (`rt.box` -> `rt_box`); what it
/// does is the table's.
struct CForm {
    mnemonic: &'static str,
    result: &'static str,
    params: &'static [(&'static str, &'static str)],
}

const C_FORMS: &[CForm] = &[
    CForm { mnemonic: "rt.orig", result: "void", params: &[("float", "x"), ("float", "y"), ("float", "z")] },
    CForm { mnemonic: "rt.dir", result: "void", params: &[("float", "x"), ("float", "y"), ("float", "z")] },
    CForm { mnemonic: "rt.tlim", result: "void", params: &[("float", "tmin"), ("float", "tmax")] },
    CForm { mnemonic: "rt.box", result: "int", params: &[("const void *", "node")] },
    CForm { mnemonic: "rt.tri", result: "int", params: &[("const void *", "triangle"), ("int", "prim")] },
    CForm { mnemonic: "rt.tria", result: "int", params: &[("const void *", "triangle")] },
    CForm { mnemonic: "rt.getf", result: "float", params: &[("int", "sel")] },
    CForm { mnemonic: "rt.geti", result: "int", params: &[("int", "sel")] },
    CForm { mnemonic: "rt.fetch", result: "int", params: &[] },
    CForm { mnemonic: "rt.enq", result: "void", params: &[("int", "treelet")] },
    CForm { mnemonic: "rt.commit", result: "int", params: &[] },
    CForm { mnemonic: "rt.ldhit", result: "int", params: &[] },
    CForm { mnemonic: "rt.emit", result: "void", params: &[("int", "tag"), ("int", "kind")] },
    CForm { mnemonic: "rt.accum", result: "void", params: &[("float", "r"), ("float", "g"), ("float", "b")] },
    CForm { mnemonic: "rt.sync", result: "int", params: &[] },
];

/// A host service's C form: its function's parameter (in a0 or fa0), if any.
const SERVICE_PARAMS: &[(&str, Option<(&str, &str)>)] = &[
    ("SYS_PRINT_INT", Some(("int", "value"))),
    ("SYS_PRINT_FLOAT", Some(("float", "value"))),
    ("SYS_PRINT_STRING", Some(("const char *", "text"))),
    ("SYS_PRINT_CHAR", Some(("int", "c"))),
    ("SYS_EXIT", Some(("int", "status"))),
    ("SYS_STATS_BEGIN", Some(("int", "region"))),
    ("SYS_STATS_END", Some(("int", "region"))),
];

/// The C function's name of a mnemonic: `rt.box` -> `rt_box`.
pub fn c_name(mnemonic: &str) -> String {
    mnemonic.replace('.', "_")
}

/// The `.insn` text of a row, with `%0`, `%1`, ... for its operands in C order (result first).
/// Fixed register fields are written as `zero`, fixed opcode fields as numbers.
pub fn insn_text(r: &InstrSpec) -> String {
    let e = r.opcode.encoding();
    let (opcode, f3, f7) = (e.bits & 0x7f, (e.bits >> 12) & 7, e.bits >> 25);
    // The C operand numbers: the result, then the parameters, in the table's operand order.
    let mut next = 0;
    let mut slot = |f: Field| -> String {
        if !e.has(f) {
            return "zero".into();
        }
        let s = format!("%{next}");
        next += 1;
        s
    };
    let order: Vec<Field> = r
        .operands
        .iter()
        .filter_map(|o| match o {
            Operand::Xd | Operand::Fd => Some(Field::Rd),
            Operand::Xs1 | Operand::Fs1 => Some(Field::Rs1),
            Operand::Xs2 | Operand::Fs2 => Some(Field::Rs2),
            Operand::Fs3 => Some(Field::Rs3),
            Operand::ImmI => Some(Field::Imm12),
            _ => None,
        })
        .collect();
    let mut named = std::collections::HashMap::new();
    for f in order {
        named.insert(f, slot(f));
    }
    let get = |f: Field| named.get(&f).cloned().unwrap_or_else(|| "zero".into());
    if e.has(Field::Rs3) {
        let f2 = f7 & 3;
        format!(
            "r4 {opcode}, {f3}, {f2}, {}, {}, {}, {}",
            get(Field::Rd),
            get(Field::Rs1),
            get(Field::Rs2),
            get(Field::Rs3)
        )
    } else if e.has(Field::Imm12) {
        format!("i {opcode}, {f3}, {}, {}, {}", get(Field::Rd), get(Field::Rs1), get(Field::Imm12))
    } else {
        format!("r {opcode}, {f3}, {f7}, {}, {}, {}", get(Field::Rd), get(Field::Rs1), get(Field::Rs2))
    }
}

fn c_form(r: &InstrSpec) -> &'static CForm {
    C_FORMS.iter().find(|f| f.mnemonic == r.mnemonic).unwrap_or_else(|| {
        panic!("Xrt instruction {} has no C form in isa/src/cheader.rs (add one to C_FORMS)", r.mnemonic)
    })
}

/// The C constraint of a parameter or result register.
fn constraint(o: Operand) -> &'static str {
    match o {
        Operand::Fd | Operand::Fs1 | Operand::Fs2 | Operand::Fs3 => "f",
        Operand::ImmI => "i",
        _ => "r",
    }
}

/// One Xrt instruction as a C function (or, for a selector operand, a macro: an `asm`
/// immediate must be a constant where it is written).
fn function(out: &mut String, r: &InstrSpec) {
    let form = c_form(r);
    let name = c_name(r.mnemonic);
    let result = r.operands.iter().copied().find(|o| matches!(o, Operand::Xd | Operand::Fd));
    let inputs: Vec<Operand> =
        r.operands.iter().copied().filter(|o| !matches!(o, Operand::Xd | Operand::Fd | Operand::Rm)).collect();
    assert_eq!(inputs.len(), form.params.len(), "{}: the C form's parameters are its operands", r.mnemonic);
    assert_eq!(result.is_some(), form.result != "void", "{}: a result register is the C result", r.mnemonic);
    // Memory: a record read, and the stream instructions' effects on pixels and rays.
    let memory = matches!(r.opcode.spec().effects.mem, Mem::Record(_)) || r.class == TimingClass::Stream;
    let clobber = if memory { " : \"memory\"" } else { "" };
    let _ = writeln!(
        out,
        "/* `{}`: {}.\n * Timing class `{}`{}. */",
        crate::doc::syntax(r.mnemonic, r.operands, false),
        r.semantics,
        r.class.name(),
        crate::doc::effects_md(&r.effects)
    );
    let outs = match result {
        Some(o) => format!("\"={}\"(r_)", constraint(o)),
        None => String::new(),
    };
    let ins: Vec<String> =
        inputs.iter().zip(form.params).map(|(o, (_, n))| format!("\"{}\"({n})", constraint(*o))).collect();
    let asm = format!("__asm__ volatile(\".insn {}\" : {outs} : {}{clobber})", insn_text(r), ins.join(", "));
    if inputs.contains(&Operand::ImmI) {
        let params: Vec<&str> = form.params.iter().map(|(_, n)| *n).collect();
        let _ = writeln!(
            out,
            "#define {name}({}) __extension__({{ {} r_; {asm}; r_; }})\n",
            params.join(", "),
            form.result
        );
        return;
    }
    let params: Vec<String> = form.params.iter().map(|(t, n)| format!("{t}{}{n}", sep(t))).collect();
    let params = if params.is_empty() { "void".to_string() } else { params.join(", ") };
    let _ = writeln!(out, "static inline {} {name}({params}) {{", form.result);
    if result.is_some() {
        let _ = writeln!(out, "    {} r_;\n    {asm};\n    return r_;", form.result);
    } else {
        let _ = writeln!(out, "    {asm};");
    }
    out.push_str("}\n\n");
}

fn sep(t: &str) -> &'static str {
    if t.ends_with('*') { "" } else { " " }
}

/// The whole of `machrt.h`.
pub fn c_header() -> String {
    let mut out = String::new();
    out.push_str(
        "/* machrt.h: the Xrt ray-tracing instructions, ray-state selectors, thread-id CSRs and\n \
         * host services for C kernels built with the stock clang-19:\n \
         *\n \
         *   clang-19 --target=riscv32-unknown-elf -march=rv32imaf_zicsr -mabi=ilp32f -O2 -ffp-contract=off\n \
         *\n \
         * Generated from the instruction table (isa/src/table.rs) by isa/src/cheader.rs; do not\n \
         * edit. Refresh with `MACHRT_BLESS=1 cargo test -p machrt-isa`. isa/ISA.md says the same\n \
         * in more words.\n \
         *\n \
         * Each instruction is a `static inline` function named after it (`rt.box` -> `rt_box`)\n \
         * around one `.insn` line, `volatile` so that the compiler keeps the instructions in\n \
         * program order (they share the thread's hidden ray state), with a memory clobber where\n \
         * the instruction reads memory or changes what the stream hardware holds. `rt_getf` and\n \
         * `rt_geti` are macros: their selector is encoded in the instruction, so it must be a\n \
         * constant (one of the RT_* names below). */\n\
         #ifndef MACHRT_H\n#define MACHRT_H\n\n",
    );
    out.push_str("/* Ray-state selectors of rt_getf. */\n");
    for (n, v, d) in GETF_SELECTORS {
        let _ = writeln!(out, "#define {n} {v} /* {d} */");
    }
    out.push_str("\n/* Ray-state selectors of rt_geti. */\n");
    for (n, v, d) in GETI_SELECTORS {
        let _ = writeln!(out, "#define {n} {v} /* {d} */");
    }
    out.push_str("\n/* rt_fetch's results beside a treelet id. */\n");
    out.push_str("#define RT_FETCH_SHADE (-2) /* the ray comes with its hit record, for shading */\n");
    out.push_str("#define RT_FETCH_DONE (-1) /* no ray is left in this wavefront */\n\n");
    for r in INSTRUCTIONS.iter().filter(|r| r.ext == Extension::Xrt) {
        function(&mut out, r);
    }
    out.push_str("/* The Xrt CSRs: who and where this thread is. */\n");
    for c in CSRS.iter().filter(|c| c.name.starts_with("rt.")) {
        let name = c_name(c.name);
        let _ = writeln!(
            out,
            "/* {} */\nstatic inline unsigned {name}(void) {{\n    unsigned v_;\n    \
             __asm__ volatile(\"csrr %0, {:#x}\" : \"=r\"(v_));\n    return v_;\n}}\n",
            c.doc, c.number
        );
    }
    out.push_str("/* Host services: `ecall` with the service number in a7. */\n");
    for (n, v, d) in HOST_SERVICES {
        let _ = writeln!(out, "#define {n} {v}");
        let name = n.to_ascii_lowercase();
        let param = SERVICE_PARAMS
            .iter()
            .find(|(s, _)| s == n)
            .unwrap_or_else(|| panic!("host service {n} has no C form in isa/src/cheader.rs"))
            .1;
        let noreturn = if *n == "SYS_EXIT" { "__attribute__((noreturn)) " } else { "" };
        let _ = writeln!(out, "/* {d}. */");
        match param {
            Some(("float", p)) => {
                let _ = writeln!(
                    out,
                    "static inline {noreturn}void {name}(float {p}) {{\n    \
                     register float fa0_ __asm__(\"fa0\") = {p};\n    \
                     register int a7_ __asm__(\"a7\") = {v};\n    \
                     __asm__ volatile(\"ecall\" : : \"f\"(fa0_), \"r\"(a7_) : \"memory\");"
                );
            }
            Some((t, p)) => {
                let cast = if t.ends_with('*') { "(int)" } else { "" };
                let _ = writeln!(
                    out,
                    "static inline {noreturn}void {name}({t}{}{p}) {{\n    \
                     register int a0_ __asm__(\"a0\") = {cast}{p};\n    \
                     register int a7_ __asm__(\"a7\") = {v};\n    \
                     __asm__ volatile(\"ecall\" : \"+r\"(a0_) : \"r\"(a7_) : \"memory\");",
                    sep(t)
                );
            }
            None => unreachable!("every service takes one argument"),
        }
        if noreturn.is_empty() {
            out.push_str("}\n\n");
        } else {
            out.push_str("    __builtin_unreachable();\n}\n\n");
        }
    }
    out.push_str("#endif /* MACHRT_H */\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header_path() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../kernels/include/machrt.h")
    }

    #[test]
    fn the_committed_header_is_the_generated_one() {
        let want = c_header();
        let path = header_path();
        if std::env::var_os("MACHRT_BLESS").is_some() {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "kernels/include/machrt.h is stale: refresh with MACHRT_BLESS=1 cargo test -p machrt-isa"
        );
    }

    /// Every Xrt row of the table has its function in the committed header, and every C form
    /// and host-service form is of a row or service that exists.
    #[test]
    fn the_header_covers_every_xrt_instruction_and_service() {
        let have = std::fs::read_to_string(header_path()).unwrap_or_default();
        for r in INSTRUCTIONS.iter().filter(|r| r.ext == Extension::Xrt) {
            let name = c_name(r.mnemonic);
            let defined = have.contains(&format!(" {name}(")) || have.contains(&format!("#define {name}("));
            assert!(defined, "machrt.h has no {name} for {}", r.mnemonic);
            assert!(have.contains(&format!(".insn {}", insn_text(r))), "{name}: its .insn line");
        }
        for f in C_FORMS {
            assert!(INSTRUCTIONS.iter().any(|r| r.mnemonic == f.mnemonic && r.ext == Extension::Xrt), "{}", f.mnemonic);
        }
        for (n, _, _) in HOST_SERVICES {
            assert!(have.contains(&format!(" {}(", n.to_ascii_lowercase())), "machrt.h has no function for {n}");
        }
        assert_eq!(SERVICE_PARAMS.len(), HOST_SERVICES.len());
    }

    #[test]
    fn insn_lines_follow_the_encoding() {
        let row = |m: &str| INSTRUCTIONS.iter().find(|r| r.mnemonic == m).unwrap();
        assert_eq!(insn_text(row("rt.orig")), "r4 11, 0, 0, zero, %0, %1, %2");
        assert_eq!(insn_text(row("rt.box")), "r 11, 3, 0, %0, %1, zero");
        assert_eq!(insn_text(row("rt.tri")), "r 11, 4, 0, %0, %1, %2");
        assert_eq!(insn_text(row("rt.getf")), "i 11, 6, %0, zero, %1");
        assert_eq!(insn_text(row("rt.emit")), "r 43, 4, 0, zero, %0, %1");
        assert_eq!(insn_text(row("rt.fetch")), "r 43, 0, 0, %0, zero, zero");
    }
}
