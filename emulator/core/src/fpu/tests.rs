//! Tests of `fpu`.

use super::*;
use proptest::prelude::*;

const MODES: [Round; 5] = [Round::NearestEven, Round::TowardZero, Round::Down, Round::Up, Round::NearestMaxMagnitude];

/// Operands that reach every corner: zeros, subnormals, the normal extremes, infinities,
/// quiet and signaling NaNs, and values near 1.
fn special() -> Vec<u32> {
    let mut v = vec![
        0,
        SIGN,
        1,
        2,
        0x007f_ffff,
        0x0080_0000,
        0x0080_0001,
        0x3f80_0000,
        0x3f80_0001,
        0x3f7f_ffff,
        0x4000_0000,
        0x7f7f_ffff,
        0x7f00_0000,
        EXP_MASK,
        0x7fc0_0000,
        0x7f80_0001,
        0x7fa0_0000,
        0x3400_0000,
        0x3300_0000,
        0x0040_0000,
        0x4b80_0000,
        0x4f00_0000,
        0x4f80_0000,
        0x3f00_0000,
        0x3fc0_0000,
    ];
    let neg: Vec<u32> = v.iter().map(|x| x ^ SIGN).collect();
    v.extend(neg);
    v
}

fn rne_f32(x: f64) -> f32 {
    x as f32
}

#[test]
fn fast_paths_equal_the_software_path() {
    let s = special();
    for &a in &s {
        for &b in &s {
            let rm = Round::NearestEven;
            assert_eq!(add(a, b, rm), soft_add(a, b, rm), "add {a:#x} {b:#x}");
            assert_eq!(mul(a, b, rm), soft_mul(a, b, rm), "mul {a:#x} {b:#x}");
            assert_eq!(div(a, b, rm), soft_div(a, b, rm), "div {a:#x} {b:#x}");
        }
        assert_eq!(sqrt(a, Round::NearestEven), soft_sqrt(a, Round::NearestEven), "sqrt {a:#x}");
    }
    // Integers: the edges of each width, of the 24-bit significand and of rounding ties.
    let ints = [0u32, 1, 2, 3, 0x7f_ffff, 0x80_0000, 0xff_ffff, 0x100_0000, 0x100_0001, 0x100_0002, 0x100_0003];
    for x in ints.iter().flat_map(|&i| [i, i.wrapping_neg(), i ^ 0x7fff_ffff, i ^ 0xffff_ffff]) {
        for signed in [false, true] {
            let rm = Round::NearestEven;
            assert_eq!(from_int(x, signed, rm), soft_from_int(x, signed, rm), "from_int {x:#x} {signed}");
        }
    }
}

#[test]
fn fast_paths_give_up_off_round_to_nearest_even() {
    for rm in [Round::TowardZero, Round::Down, Round::Up, Round::NearestMaxMagnitude] {
        let (a, b) = (0x3f80_0000, 0x4000_0000);
        assert_eq!(add_fast(a, b, rm), None);
        assert_eq!(sub_fast(a, b, rm), None);
        assert_eq!(mul_fast(a, b, rm), None);
        assert_eq!(div_fast(a, b, rm), None);
        assert_eq!(sqrt_fast(a, rm), None);
        assert_eq!(from_int_fast(7, true, rm), None);
    }
}

#[test]
fn software_rne_matches_the_host_on_values() {
    let s = special();
    for &a in &s {
        for &b in &s {
            let (x, y) = (f32::from_bits(a), f32::from_bits(b));
            let rm = Round::NearestEven;
            let canon = |r: f32| if is_nan(r.to_bits()) { CANONICAL_NAN } else { r.to_bits() };
            assert_eq!(soft_add(a, b, rm).0, canon(x + y), "{x:e} + {y:e}");
            assert_eq!(soft_mul(a, b, rm).0, canon(x * y), "{x:e} * {y:e}");
            assert_eq!(soft_div(a, b, rm).0, canon(x / y), "{x:e} / {y:e}");
            assert_eq!(soft_fma(a, b, 0x3f80_0000, false, false, rm).0, canon(x.mul_add(y, 1.0)));
        }
    }
}

#[test]
fn directed_modes_bracket_the_exact_result() {
    // For a finite exact result r, RDN <= r <= RUP, RTZ is the one toward zero, and the
    // nearest modes are one of the two.
    let s = special();
    for &a in &s {
        for &b in &s {
            let (x, y) = (f64::from(f32::from_bits(a)), f64::from(f32::from_bits(b)));
            let exact = x * y; // exact in binary64
            if !exact.is_finite() || exact.abs() > f64::from(f32::MAX) {
                continue;
            }
            let dn = f64::from(f32::from_bits(soft_mul(a, b, Round::Down).0));
            let up = f64::from(f32::from_bits(soft_mul(a, b, Round::Up).0));
            let tz = f64::from(f32::from_bits(soft_mul(a, b, Round::TowardZero).0));
            assert!(dn <= exact && exact <= up, "{x:e} * {y:e}: {dn:e} {up:e}");
            assert_eq!(tz, if exact >= 0.0 { dn } else { up });
            if dn != up {
                assert!(f32::from_bits(soft_mul(a, b, Round::Down).0).to_bits() != 0 || exact.abs() < 1e-44);
            }
        }
    }
}

#[test]
fn known_flag_cases() {
    let rne = Round::NearestEven;
    // 1/3 is inexact; 1/0 divides by zero; 0/0 and inf-inf are invalid.
    assert_eq!(div(0x3f80_0000, 0x4040_0000, rne), (0x3eaa_aaab, NX));
    assert_eq!(div(0x3f80_0000, 0, rne), (EXP_MASK, DZ));
    assert_eq!(div(0, 0, rne), (CANONICAL_NAN, NV));
    assert_eq!(add(EXP_MASK, EXP_MASK | SIGN, rne), (CANONICAL_NAN, NV));
    // MAX + MAX overflows: inf in RNE, MAX toward zero.
    assert_eq!(add(0x7f7f_ffff, 0x7f7f_ffff, rne), (EXP_MASK, OF | NX));
    assert_eq!(add(0x7f7f_ffff, 0x7f7f_ffff, Round::TowardZero), (0x7f7f_ffff, OF | NX));
    // The smallest normal squared underflows to zero, inexactly.
    assert_eq!(mul(0x0080_0000, 0x0080_0000, rne), (0, UF | NX));
    // x - x is +0, except -0 when rounding down.
    assert_eq!(sub(0x3f80_0000, 0x3f80_0000, Round::Down), (SIGN, 0));
    assert_eq!(sub(0x3f80_0000, 0x3f80_0000, rne), (0, 0));
    // sqrt(-1) is invalid; sqrt(-0) is -0.
    assert_eq!(sqrt(0xbf80_0000, rne), (CANONICAL_NAN, NV));
    assert_eq!(sqrt(SIGN, rne), (SIGN, 0));
    // Signaling NaN operands raise NV and give the canonical NaN.
    assert_eq!(add(0x7f80_0001, 0x3f80_0000, rne), (CANONICAL_NAN, NV));
    // fma(inf, 0, qNaN) is invalid too.
    assert_eq!(fma(EXP_MASK, 0, CANONICAL_NAN, false, false, rne), (CANONICAL_NAN, NV));
    // RMM rounds the tie 2.5 away from zero, RNE to even.
    assert_eq!(to_int(0x4020_0000, true, Round::NearestMaxMagnitude), (3, NX));
    assert_eq!(to_int(0x4020_0000, true, rne), (2, NX));
    assert_eq!(to_int(0xbf00_0000, false, Round::TowardZero), (0, NX));
    assert_eq!(to_int(0xbf80_0000, false, rne), (0, NV));
    assert_eq!(to_int(0x4f00_0000, true, rne), (i32::MAX as u32, NV));
    assert_eq!(to_int(0xcf00_0000, true, rne), (i32::MIN as u32, 0));
    assert_eq!(to_int(CANONICAL_NAN, false, rne), (u32::MAX, NV));
    assert_eq!(from_int(u32::MAX, false, rne), (0x4f80_0000, NX));
    assert_eq!(from_int(u32::MAX, false, Round::TowardZero), (0x4f7f_ffff, NX));
    assert_eq!(from_int(i32::MIN as u32, true, rne), (0xcf00_0000, 0));
    // Tininess after rounding: 0x1.fffffep-127 * (1 + 2^-23)... rounds up to the smallest
    // normal in RNE without underflow only when the unbounded result also reaches it.
    assert_eq!(classify(0x0000_0001), 1 << 5);
    assert_eq!(classify(0x7f80_0001), 1 << 8);
    assert_eq!(compare(CANONICAL_NAN, 0, Compare::Eq), (0, 0));
    assert_eq!(compare(CANONICAL_NAN, 0, Compare::Lt), (0, NV));
}

#[test]
fn underflow_is_detected_after_rounding() {
    // (1 - 2^-24) * 2^-126 = 2^-126 - 2^-150 exactly. Subnormals step by 2^-149, so it is
    // a tie that RNE rounds up to 2^-126; but with an unbounded exponent 24 bits hold it
    // exactly, below 2^-126: tiny, inexact, so UF.
    assert_eq!(mul(0x3f7f_ffff, 0x0080_0000, Round::NearestEven), (0x0080_0000, NX | UF));
}

proptest! {
    #[test]
    fn rne_agrees_with_the_host(a in any::<u32>(), b in any::<u32>(), c in any::<u32>()) {
        let (x, y, z) = (f32::from_bits(a), f32::from_bits(b), f32::from_bits(c));
        let canon = |r: f32| if is_nan(r.to_bits()) { CANONICAL_NAN } else { r.to_bits() };
        let rm = Round::NearestEven;
        prop_assert_eq!(add(a, b, rm), soft_add(a, b, rm));
        prop_assert_eq!(mul(a, b, rm), soft_mul(a, b, rm));
        prop_assert_eq!(div(a, b, rm), soft_div(a, b, rm));
        prop_assert_eq!(sqrt(a, rm), soft_sqrt(a, rm));
        prop_assert_eq!(from_int(a, true, rm), soft_from_int(a, true, rm));
        prop_assert_eq!(from_int(a, false, rm), soft_from_int(a, false, rm));
        prop_assert_eq!(soft_add(a, b, rm).0, canon(x + y));
        prop_assert_eq!(soft_div(a, b, rm).0, canon(x / y));
        prop_assert_eq!(soft_sqrt(a, rm).0, canon(x.sqrt()));
        prop_assert_eq!(soft_fma(a, b, c, false, false, rm).0, canon(x.mul_add(y, z)));
    }

    #[test]
    fn every_mode_brackets_the_exact_sum(sa in any::<bool>(), ea in 1u32..254, fa in 0u32..(1 << 23),
                                         sb in any::<bool>(), d in 0u32..26, fb in 0u32..(1 << 23)) {
        // Exponents at most 25 apart, so binary64 holds the sum exactly.
        let eb = ea.saturating_sub(d).max(1);
        let a = (u32::from(sa) << 31) | (ea << 23) | fa;
        let b = (u32::from(sb) << 31) | (eb << 23) | fb;
        let (x, y) = (f64::from(f32::from_bits(a)), f64::from(f32::from_bits(b)));
        let exact = x + y;
        prop_assume!(exact.abs() <= f64::from(f32::MAX) && exact != 0.0);
        let r = |m| f64::from(f32::from_bits(soft_add(a, b, m).0));
        prop_assert!(r(Round::Down) <= exact && exact <= r(Round::Up));
        let near = r(Round::NearestEven);
        prop_assert!(near == r(Round::Down) || near == r(Round::Up));
        prop_assert_eq!(near, f64::from(rne_f32(exact)));
        for m in MODES {
            let (_, f) = soft_add(a, b, m);
            prop_assert_eq!(f & NX != 0, r(m) != exact);
        }
    }
}
