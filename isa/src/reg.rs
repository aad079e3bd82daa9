//! Register names: the integer and FP register files, with their ABI names.

use crate::fxhash::FxHashMap;

/// ABI names of the integer registers, by number (what the disassembler prints).
pub const X_ABI: [&str; 32] = [
    "zero", "ra", "sp", "gp", "tp", "t0", "t1", "t2", "s0", "s1", "a0", "a1", "a2", "a3", "a4", "a5", "a6", "a7", "s2",
    "s3", "s4", "s5", "s6", "s7", "s8", "s9", "s10", "s11", "t3", "t4", "t5", "t6",
];

/// ABI names of the FP registers, by number.
pub const F_ABI: [&str; 32] = [
    "ft0", "ft1", "ft2", "ft3", "ft4", "ft5", "ft6", "ft7", "fs0", "fs1", "fa0", "fa1", "fa2", "fa3", "fa4", "fa5",
    "fa6", "fa7", "fs2", "fs3", "fs4", "fs5", "fs6", "fs7", "fs8", "fs9", "fs10", "fs11", "ft8", "ft9", "ft10", "ft11",
];

static NAMES: std::sync::LazyLock<(FxHashMap<String, u8>, FxHashMap<String, u8>)> = std::sync::LazyLock::new(|| {
    let mut x: FxHashMap<String, u8> = FxHashMap::default();
    let mut f: FxHashMap<String, u8> = FxHashMap::default();
    for i in 0..32u8 {
        x.insert(X_ABI[i as usize].to_string(), i);
        x.insert(format!("x{i}"), i);
        f.insert(F_ABI[i as usize].to_string(), i);
        f.insert(format!("f{i}"), i);
    }
    x.insert("fp".into(), 8);
    (x, f)
});

/// Parses an integer register: `x0`..`x31`, an ABI name, or `fp` (= `s0`).
pub fn parse_x(name: &str) -> Option<u8> {
    NAMES.0.get(name).copied()
}

/// Parses an FP register: `f0`..`f31` or an ABI name.
pub fn parse_f(name: &str) -> Option<u8> {
    NAMES.1.get(name).copied()
}

/// Names of the rounding modes by `rm` value (5 and 6 are reserved).
pub const ROUNDING_MODES: [(&str, u8); 6] = [("rne", 0), ("rtz", 1), ("rdn", 2), ("rup", 3), ("rmm", 4), ("dyn", 7)];

pub fn parse_rm(name: &str) -> Option<u8> {
    ROUNDING_MODES.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

pub fn rm_name(rm: u8) -> Option<&'static str> {
    ROUNDING_MODES.iter().find(|(_, v)| *v == rm).map(|(n, _)| *n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for i in 0..32u8 {
            assert_eq!(parse_x(X_ABI[i as usize]), Some(i));
            assert_eq!(parse_x(&format!("x{i}")), Some(i));
            assert_eq!(parse_f(F_ABI[i as usize]), Some(i));
            assert_eq!(parse_f(&format!("f{i}")), Some(i));
        }
        assert_eq!(parse_x("x32"), None);
        assert_eq!(parse_x("x01"), None);
        assert_eq!(parse_f("fa8"), None);
        assert_eq!(parse_x("fp"), Some(8));
    }
}
