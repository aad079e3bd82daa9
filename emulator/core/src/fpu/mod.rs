//! IEEE-754 binary32 arithmetic as the F extension specifies it: every rounding mode (RNE, RTZ,
//! RDN, RUP, RMM), the five accrued exception flags, tininess detected after rounding, and the
//! canonical NaN (`0x7fc00000`) for every NaN result.
//!
//! Each operation has an exact software path (integer significands with a sticky bit, rounded
//! once) that handles every mode and every operand. Round-to-nearest-even on ordinary operands,
//! by far the common case, takes a fast path: the host computes the correctly rounded result and
//! an exact check in binary64 derives the inexact flag; anything unusual (special operands,
//! possible overflow or underflow) falls back to the software path, so both agree bit for bit
//! (tested below).

/// Accrued exception flags, in `fflags` bit order.
pub const NX: u8 = 1;
pub const UF: u8 = 2;
pub const OF: u8 = 4;
pub const DZ: u8 = 8;
pub const NV: u8 = 16;

/// The canonical NaN every NaN-producing operation returns.
pub const CANONICAL_NAN: u32 = 0x7fc0_0000;

/// A rounding mode, as encoded in `rm` and `frm`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Round {
    NearestEven,
    TowardZero,
    Down,
    Up,
    NearestMaxMagnitude,
}

impl Round {
    /// The mode an `rm` field or `frm` value selects; `None` for the reserved values.
    pub fn from_bits(bits: u8) -> Option<Round> {
        Some(match bits {
            0 => Round::NearestEven,
            1 => Round::TowardZero,
            2 => Round::Down,
            3 => Round::Up,
            4 => Round::NearestMaxMagnitude,
            _ => return None,
        })
    }
}

const SIGN: u32 = 0x8000_0000;
const EXP_MASK: u32 = 0x7f80_0000;
const FRAC_MASK: u32 = 0x007f_ffff;
const QUIET: u32 = 0x0040_0000;

fn is_nan(a: u32) -> bool {
    a & !SIGN > EXP_MASK
}
fn is_snan(a: u32) -> bool {
    is_nan(a) && a & QUIET == 0
}
fn is_inf(a: u32) -> bool {
    a & !SIGN == EXP_MASK
}
fn is_zero(a: u32) -> bool {
    a & !SIGN == 0
}

/// A finite nonzero value `sig * 2^exp` (sign apart).
fn unpack(a: u32) -> (u64, i32) {
    let e = ((a & EXP_MASK) >> 23) as i32;
    let f = u64::from(a & FRAC_MASK);
    if e == 0 { (f, -149) } else { (f | 1 << 23, e - 150) }
}

/// Rounds `(-1)^sign * sig * 2^exp` (sig nonzero; its lowest bit may be a sticky bit standing
/// for any nonzero tail) to binary32 in mode `rm`, returning the bits and the flags raised.
fn round_pack(sign: bool, exp: i32, sig: u128, rm: Round) -> (u32, u8) {
    debug_assert!(sig != 0);
    let lz = sig.leading_zeros() as i32;
    let sig = sig << lz;
    // The value lies in [2^e, 2^(e+1)).
    let e = exp - lz + 127;
    let sign_bit = if sign { SIGN } else { 0 };
    // Bits below the 24 kept (104 for a normal result; more for a subnormal one, up to all
    // 128 and beyond, when every bit lies below half the smallest subnormal).
    let shift = if e >= -126 { 104 } else { 104 + (-126 - e) };
    // (kept, remainder is nonzero, remainder compared with half a unit)
    let split = |shift: i32| -> (u128, bool, std::cmp::Ordering) {
        use std::cmp::Ordering::Less;
        match shift {
            0..=127 => {
                let rem = sig & ((1u128 << shift) - 1);
                (sig >> shift, rem != 0, rem.cmp(&(1u128 << (shift - 1))))
            }
            128 => (0, true, sig.cmp(&(1u128 << 127))),
            _ => (0, true, Less),
        }
    };
    let increment = |kept: u128, inexact: bool, half: std::cmp::Ordering| -> bool {
        use std::cmp::Ordering::{Equal, Greater};
        match rm {
            Round::NearestEven => half == Greater || (half == Equal && kept & 1 == 1),
            Round::TowardZero => false,
            Round::Down => sign && inexact,
            Round::Up => !sign && inexact,
            Round::NearestMaxMagnitude => half != std::cmp::Ordering::Less,
        }
    };
    let (kept, inexact, half) = split(shift);
    let mut flags = if inexact { NX } else { 0 };
    let m = kept + u128::from(increment(kept, inexact, half));
    if e < -126 {
        // Tininess after rounding: would the result, rounded to 24 bits with an unbounded
        // exponent, still be below 2^-126?
        let (kept_u, inexact_u, half_u) = split(104);
        let carries = kept_u + u128::from(increment(kept_u, inexact_u, half_u)) == 1 << 24;
        let tiny = !(e == -127 && carries);
        if tiny && inexact {
            flags |= UF;
        }
        // m counts units of 2^-149; a carry into 2^23 is the smallest normal, which the
        // packing below produces by itself.
        return (sign_bit | m as u32, flags);
    }
    let (m, e) = if m == 1 << 24 { (m >> 1, e + 1) } else { (m, e) };
    if e > 127 {
        let to_inf = match rm {
            Round::NearestEven | Round::NearestMaxMagnitude => true,
            Round::TowardZero => false,
            Round::Down => sign,
            Round::Up => !sign,
        };
        let bits = if to_inf { EXP_MASK } else { 0x7f7f_ffff };
        return (sign_bit | bits, OF | NX);
    }
    (sign_bit | (((e + 127) as u32) << 23) | (m as u32 & FRAC_MASK), flags)
}

/// Exact sum of two signed values `sig * 2^exp`, rounded once. Significands must leave at
/// least 2 bits of headroom below bit 127.
fn add_exact(sa: bool, ea: i32, ma: u128, sb: bool, eb: i32, mb: u128, rm: Round) -> (u32, u8) {
    // Put both at the top of the 128-bit range so the alignment shift loses only bits far
    // below the result's precision (kept as a sticky bit).
    let (la, lb) = (ma.leading_zeros() as i32 - 2, mb.leading_zeros() as i32 - 2);
    let (ma, ea, mb, eb) = (ma << la, ea - la, mb << lb, eb - lb);
    let ((sa, ea, ma), (sb, eb, mb)) =
        if ea >= eb { ((sa, ea, ma), (sb, eb, mb)) } else { ((sb, eb, mb), (sa, ea, ma)) };
    let d = (ea - eb) as u32;
    let mb = if d >= 127 { 1 } else { (mb >> d) | u128::from(mb & ((1u128 << d) - 1) != 0) };
    if sa == sb {
        return round_pack(sa, ea, ma + mb, rm);
    }
    let (sign, m) = if ma >= mb { (sa, ma - mb) } else { (sb, mb - ma) };
    if m == 0 {
        return (if rm == Round::Down { SIGN } else { 0 }, 0);
    }
    round_pack(sign, ea, m, rm)
}

/// The NaN result of a binary operation and its flags, if either operand is NaN.
fn nan_operands(a: u32, b: u32) -> Option<(u32, u8)> {
    if is_nan(a) || is_nan(b) {
        let nv = if is_snan(a) || is_snan(b) { NV } else { 0 };
        return Some((CANONICAL_NAN, nv));
    }
    None
}

fn soft_add(a: u32, b: u32, rm: Round) -> (u32, u8) {
    if let Some(r) = nan_operands(a, b) {
        return r;
    }
    let (sa, sb) = (a & SIGN != 0, b & SIGN != 0);
    match (is_inf(a), is_inf(b)) {
        (true, true) => return if sa == sb { (a, 0) } else { (CANONICAL_NAN, NV) },
        (true, false) => return (a, 0),
        (false, true) => return (b, 0),
        _ => {}
    }
    match (is_zero(a), is_zero(b)) {
        (true, true) => {
            let neg = if sa == sb { sa } else { rm == Round::Down };
            return (if neg { SIGN } else { 0 }, 0);
        }
        (true, false) => return (b, 0),
        (false, true) => return (a, 0),
        _ => {}
    }
    let ((ma, ea), (mb, eb)) = (unpack(a), unpack(b));
    add_exact(sa, ea, u128::from(ma), sb, eb, u128::from(mb), rm)
}

fn soft_mul(a: u32, b: u32, rm: Round) -> (u32, u8) {
    if let Some(r) = nan_operands(a, b) {
        return r;
    }
    let sign = (a ^ b) & SIGN;
    if is_inf(a) || is_inf(b) {
        if is_zero(a) || is_zero(b) {
            return (CANONICAL_NAN, NV);
        }
        return (sign | EXP_MASK, 0);
    }
    if is_zero(a) || is_zero(b) {
        return (sign, 0);
    }
    let ((ma, ea), (mb, eb)) = (unpack(a), unpack(b));
    round_pack(sign != 0, ea + eb, u128::from(ma * mb), rm)
}

fn soft_div(a: u32, b: u32, rm: Round) -> (u32, u8) {
    if let Some(r) = nan_operands(a, b) {
        return r;
    }
    let sign = (a ^ b) & SIGN;
    match (is_inf(a), is_inf(b)) {
        (true, true) => return (CANONICAL_NAN, NV),
        (true, false) => return (sign | EXP_MASK, 0),
        (false, true) => return (sign, 0),
        _ => {}
    }
    match (is_zero(a), is_zero(b)) {
        (true, true) => return (CANONICAL_NAN, NV),
        (false, true) => return (sign | EXP_MASK, DZ),
        (true, false) => return (sign, 0),
        _ => {}
    }
    let ((ma, ea), (mb, eb)) = (unpack(a), unpack(b));
    let n = u128::from(ma) << 80;
    let d = u128::from(mb);
    let (q, r) = (n / d, n % d);
    round_pack(sign != 0, ea - eb - 81, (q << 1) | u128::from(r != 0), rm)
}

fn isqrt(n: u128) -> u128 {
    // A binary64 estimate, then exact integer correction.
    let mut r = (n as f64).sqrt() as u128;
    while r * r > n {
        r -= 1;
    }
    while (r + 1) * (r + 1) <= n {
        r += 1;
    }
    r
}

fn soft_sqrt(a: u32, rm: Round) -> (u32, u8) {
    if is_nan(a) {
        return (CANONICAL_NAN, if is_snan(a) { NV } else { 0 });
    }
    if is_zero(a) {
        return (a, 0);
    }
    if a & SIGN != 0 {
        return (CANONICAL_NAN, NV);
    }
    if is_inf(a) {
        return (a, 0);
    }
    let (m, e) = unpack(a);
    let (m, e) = if e & 1 != 0 { (m << 1, e - 1) } else { (m, e) };
    // m < 2^25; m << 100 < 2^125 keeps the root above 2^50, far past the 26 bits needed.
    let n = u128::from(m) << 100;
    let r = isqrt(n);
    round_pack(false, (e - 100) / 2 - 1, (r << 1) | u128::from(r * r != n), rm)
}

/// `a * b + c` with one rounding; `negate_product` and `negate_addend` give the other three
/// fused forms.
fn soft_fma(a: u32, b: u32, c: u32, negate_product: bool, negate_addend: bool, rm: Round) -> (u32, u8) {
    let inf_times_zero = (is_inf(a) && is_zero(b)) || (is_zero(a) && is_inf(b));
    if is_nan(a) || is_nan(b) || is_nan(c) {
        let nv = if is_snan(a) || is_snan(b) || is_snan(c) || inf_times_zero { NV } else { 0 };
        return (CANONICAL_NAN, nv);
    }
    if inf_times_zero {
        return (CANONICAL_NAN, NV);
    }
    let sp = ((a ^ b) & SIGN != 0) ^ negate_product;
    let sc = (c & SIGN != 0) ^ negate_addend;
    let c_signed = if sc { c | SIGN } else { c & !SIGN };
    if is_inf(a) || is_inf(b) {
        if is_inf(c) && sc != sp {
            return (CANONICAL_NAN, NV);
        }
        return (if sp { SIGN } else { 0 } | EXP_MASK, 0);
    }
    if is_inf(c) {
        return (c_signed, 0);
    }
    if is_zero(a) || is_zero(b) {
        if is_zero(c) {
            let neg = if sp == sc { sp } else { rm == Round::Down };
            return (if neg { SIGN } else { 0 }, 0);
        }
        return (c_signed, 0);
    }
    let ((ma, ea), (mb, eb)) = (unpack(a), unpack(b));
    let p = u128::from(ma * mb);
    if is_zero(c) {
        return round_pack(sp, ea + eb, p, rm);
    }
    let (mc, ec) = unpack(c);
    add_exact(sp, ea + eb, p, sc, ec, u128::from(mc), rm)
}

/// The dynamic-rounding resolution the caller has already done: operations take a [`Round`].
/// Each returns the result bits and the flags to accrue.
pub fn add(a: u32, b: u32, rm: Round) -> (u32, u8) {
    add_fast(a, b, rm).unwrap_or_else(|| soft_add(a, b, rm))
}

/// [`add`]'s fast path alone: `None` where the software path must answer. The `_fast`
/// functions are small enough to inline into an interpreter's handler, which then calls
/// the full function only when they give up.
#[inline(always)]
pub fn add_fast(a: u32, b: u32, rm: Round) -> Option<(u32, u8)> {
    if rm != Round::NearestEven {
        return None;
    }
    let (x, y) = (f32::from_bits(a), f32::from_bits(b));
    let r = x + y;
    if !(x.is_finite() && y.is_finite() && r.is_finite()) {
        return None;
    }
    // TwoSum in binary64: s + err is the exact sum.
    let (xd, yd) = (f64::from(x), f64::from(y));
    let s = xd + yd;
    let bb = s - xd;
    let err = (xd - (s - bb)) + (yd - bb);
    let nx = err != 0.0 || f64::from(r) != s;
    Some((r.to_bits(), if nx { NX } else { 0 }))
}

pub fn sub(a: u32, b: u32, rm: Round) -> (u32, u8) {
    // Subtraction is addition of the negation; a NaN b stays NaN either way.
    add(a, b ^ SIGN, rm)
}

#[inline(always)]
pub fn sub_fast(a: u32, b: u32, rm: Round) -> Option<(u32, u8)> {
    add_fast(a, b ^ SIGN, rm)
}

pub fn mul(a: u32, b: u32, rm: Round) -> (u32, u8) {
    mul_fast(a, b, rm).unwrap_or_else(|| soft_mul(a, b, rm))
}

#[inline(always)]
pub fn mul_fast(a: u32, b: u32, rm: Round) -> Option<(u32, u8)> {
    if rm != Round::NearestEven {
        return None;
    }
    let (x, y) = (f64::from(f32::from_bits(a)), f64::from(f32::from_bits(b)));
    let s = x * y; // exact: 24 x 24 bits
    let r = s as f32;
    // Above the smallest normal: a result that rounded up to it may have been tiny.
    if r.is_finite() && r.abs() > f32::MIN_POSITIVE {
        return Some((r.to_bits(), if f64::from(r) != s { NX } else { 0 }));
    }
    (s == 0.0).then_some((r.to_bits(), 0))
}

pub fn div(a: u32, b: u32, rm: Round) -> (u32, u8) {
    div_fast(a, b, rm).unwrap_or_else(|| soft_div(a, b, rm))
}

#[inline(always)]
pub fn div_fast(a: u32, b: u32, rm: Round) -> Option<(u32, u8)> {
    if rm != Round::NearestEven {
        return None;
    }
    let (x, y) = (f32::from_bits(a), f32::from_bits(b));
    let r = x / y;
    if !(r.is_finite() && r.abs() > f32::MIN_POSITIVE && x.is_finite() && y.is_finite()) {
        return None;
    }
    let exact = f64::from(r) * f64::from(y) == f64::from(x);
    Some((r.to_bits(), if exact { 0 } else { NX }))
}

pub fn sqrt(a: u32, rm: Round) -> (u32, u8) {
    sqrt_fast(a, rm).unwrap_or_else(|| soft_sqrt(a, rm))
}

#[inline(always)]
pub fn sqrt_fast(a: u32, rm: Round) -> Option<(u32, u8)> {
    let x = f32::from_bits(a);
    if rm != Round::NearestEven || !(x.is_normal() && x > 0.0) {
        return None;
    }
    let r = x.sqrt();
    let exact = f64::from(r) * f64::from(r) == f64::from(x);
    Some((r.to_bits(), if exact { 0 } else { NX }))
}

/// `fmadd.s`, `fmsub.s`, `fnmsub.s`, `fnmadd.s`: `±(a * b) ± c`, one rounding.
pub fn fma(a: u32, b: u32, c: u32, negate_product: bool, negate_addend: bool, rm: Round) -> (u32, u8) {
    soft_fma(a, b, c, negate_product, negate_addend, rm)
}

/// `fcvt.w.s` (signed) and `fcvt.wu.s`: round to an integer in mode `rm`, saturating, with
/// NV for NaN and out-of-range values and NX for an inexact in-range conversion.
pub fn to_int(a: u32, signed: bool, rm: Round) -> (u32, u8) {
    let (max, min) = if signed { (i32::MAX as u32, i32::MIN as u32) } else { (u32::MAX, 0) };
    if is_nan(a) {
        return (max, NV);
    }
    let neg = a & SIGN != 0;
    if is_inf(a) {
        return (if neg { min } else { max }, NV);
    }
    if is_zero(a) {
        return (0, 0);
    }
    let (m, e) = unpack(a);
    // Magnitude rounded to an integer.
    let (mag, inexact): (u64, bool) = if e >= 0 {
        if e > 40 { (u64::MAX, false) } else { (m << e, false) }
    } else {
        let sh = (-e) as u32;
        let (kept, rem, half) =
            if sh >= 64 { (0, m, 1u64 << 63) } else { (m >> sh, m & ((1u64 << sh) - 1), 1u64 << (sh - 1)) };
        let inc = match rm {
            Round::NearestEven => rem > half || (rem == half && kept & 1 == 1),
            Round::TowardZero => false,
            Round::Down => neg && rem != 0,
            Round::Up => !neg && rem != 0,
            Round::NearestMaxMagnitude => rem >= half,
        };
        (kept + u64::from(inc), rem != 0)
    };
    let nx = if inexact { NX } else { 0 };
    if neg {
        if mag == 0 {
            return (0, nx);
        }
        if !signed || mag > 1 << 31 {
            return (min, NV);
        }
        return ((mag as u32).wrapping_neg(), nx);
    }
    if mag > u64::from(max) {
        return (max, NV);
    }
    (mag as u32, nx)
}

/// `fcvt.s.w` and `fcvt.s.wu`.
pub fn from_int(x: u32, signed: bool, rm: Round) -> (u32, u8) {
    from_int_fast(x, signed, rm).unwrap_or_else(|| soft_from_int(x, signed, rm))
}

/// [`from_int`] in round-to-nearest-even: the host's conversion rounds so, and a 32-bit
/// integer is exact in binary64, which tells whether it was inexact.
#[inline(always)]
pub fn from_int_fast(x: u32, signed: bool, rm: Round) -> Option<(u32, u8)> {
    if rm != Round::NearestEven {
        return None;
    }
    let (r, exact) = if signed { (x as i32 as f32, f64::from(x as i32)) } else { (x as f32, f64::from(x)) };
    Some((r.to_bits(), if f64::from(r) == exact { 0 } else { NX }))
}

fn soft_from_int(x: u32, signed: bool, rm: Round) -> (u32, u8) {
    let neg = signed && (x as i32) < 0;
    let mag = if neg { (x as i32).unsigned_abs() } else { x };
    if mag == 0 {
        return (0, 0);
    }
    round_pack(neg, 0, u128::from(mag), rm)
}

/// `feq.s` (quiet: NV only for a signaling NaN), `flt.s` and `fle.s` (signaling: NV for any
/// NaN). Returns (result, flags).
pub fn compare(a: u32, b: u32, kind: Compare) -> (u32, u8) {
    if is_nan(a) || is_nan(b) {
        let nv = match kind {
            Compare::Eq => is_snan(a) || is_snan(b),
            Compare::Lt | Compare::Le => true,
        };
        return (0, if nv { NV } else { 0 });
    }
    let (x, y) = (f32::from_bits(a), f32::from_bits(b));
    let r = match kind {
        Compare::Eq => x == y,
        Compare::Lt => x < y,
        Compare::Le => x <= y,
    };
    (u32::from(r), 0)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compare {
    Eq,
    Lt,
    Le,
}

/// `fmin.s`/`fmax.s`: values from the one definition in `machrt_isa::intersect`, which the
/// ray instructions use too; NV when either operand is a signaling NaN.
pub fn min_max(a: u32, b: u32, max: bool) -> (u32, u8) {
    let (x, y) = (f32::from_bits(a), f32::from_bits(b));
    let r = if max { machrt_isa::intersect::fmax(x, y) } else { machrt_isa::intersect::fmin(x, y) };
    (r.to_bits(), if is_snan(a) || is_snan(b) { NV } else { 0 })
}

/// `fclass.s`: one bit of ten.
pub fn classify(a: u32) -> u32 {
    let neg = a & SIGN != 0;
    let exp = a & EXP_MASK;
    let frac = a & FRAC_MASK;
    let bit = if is_nan(a) {
        if is_snan(a) { 8 } else { 9 }
    } else if is_inf(a) {
        if neg { 0 } else { 7 }
    } else if exp == 0 && frac == 0 {
        if neg { 3 } else { 4 }
    } else if exp == 0 {
        if neg { 2 } else { 5 }
    } else if neg {
        1
    } else {
        6
    };
    1 << bit
}

#[cfg(test)]
mod tests;
