//! The exact numerics of the Xrt ray instructions, as plain functions: what `rt.dir`
//! precomputes, the robust slab test of `rt.box`, the watertight triangle test of `rt.tri` and
//! `rt.tria`, and the secondary-ray origin offset. The emulator's instructions and the host
//! reference renderer both call these, so they agree bit for bit; every operation is a single
//! IEEE-754 binary32 operation in a fixed order (no fused multiply-add).
//!
//! Degenerate input has a defined result, never a panic: a ray with a NaN or infinite origin
//! or direction component, an all-zero direction, a NaN limit or `tmin > tmax` hits nothing.

/// Half the binary32 machine epsilon, 2^-24: the unit roundoff.
pub const UNIT_ROUNDOFF: f32 = 1.0 / 16_777_216.0;

/// pbrt's gamma(n) = n u / (1 - n u), a bound on the relative error of n operations.
pub const fn gamma(n: u32) -> f32 {
    let nu = n as f32 * UNIT_ROUNDOFF;
    nu / (1.0 - nu)
}

/// The factor by which the slab test widens each far distance: 1 + 2 gamma(3) (Ize 2013, pbrt),
/// so rounding can never make the test miss a box the exact ray passes through.
pub const FAR_WIDEN: f32 = 1.0 + 2.0 * gamma(3);

/// How far past a recorded hit boxes are still entered, relative to its distance: 2^-20, far
/// above the rounding that separates a box's computed entry from the computed distance of a
/// triangle on its face.
pub const CULL_MARGIN: f32 = 1.0 / 1_048_576.0;

/// The distance up to which boxes must still be entered once a hit at `t` is recorded (never
/// beyond the ray's `tmax`). The margin makes the closest hit independent of the order in
/// which a traversal meets the triangles: a triangle exactly as far as the current hit, in a
/// box whose rounded entry lands just past it, is still tested and can win on its lower id.
#[inline(always)]
pub fn cull_distance(t: f32, tmax: f32) -> f32 {
    let c = t + t.abs() * CULL_MARGIN;
    if c < tmax { c } else { tmax }
}

/// The closest-hit rule shared by `rt.tri`, `rt.commit` and the renderers: a hit (t, prim)
/// replaces the current one when nearer, or equally near with a lower primitive id.
#[inline(always)]
pub fn closer(t: f32, prim: u32, current: Option<(f32, u32)>) -> bool {
    match current {
        None => true,
        Some((ct, cp)) => t < ct || (t == ct && prim < cp),
    }
}

/// RISC-V `fmin.s`: the non-NaN operand when one is NaN, the canonical NaN when both are,
/// and -0 below +0.
#[inline(always)]
pub fn fmin(a: f32, b: f32) -> f32 {
    // Ordered and unequal, the common case: a select, no data-dependent branch.
    let (lt, gt) = (a < b, a > b);
    if lt | gt {
        return if lt { a } else { b };
    }
    min_max_rare(a, b, true)
}

/// RISC-V `fmax.s`: as [`fmin`], with +0 above -0.
#[inline(always)]
pub fn fmax(a: f32, b: f32) -> f32 {
    let (lt, gt) = (a < b, a > b);
    if lt | gt {
        return if gt { a } else { b };
    }
    min_max_rare(a, b, false)
}

/// `fmin`/`fmax` when the operands are equal (only ±0 differ) or one is NaN.
#[cold]
fn min_max_rare(a: f32, b: f32, min: bool) -> f32 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => f32::from_bits(0x7fc0_0000),
        (true, false) => b,
        (false, true) => a,
        // Equal: the minimum keeps a negative zero, the maximum a positive one.
        _ => {
            if a.is_sign_negative() == min {
                a
            } else {
                b
            }
        }
    }
}

/// A ray as `rt.orig`, `rt.dir` and `rt.tlim` set it, with what the hardware precomputes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: [f32; 3],
    pub dir: [f32; 3],
    pub tmin: f32,
    pub tmax: f32,
    /// Exact IEEE reciprocals of the direction (±inf for ±0).
    pub inv_dir: [f32; 3],
    /// The watertight test's axes: `kz` is the largest |dir| component, `kx`, `ky` the others
    /// (swapped when dir[kz] < 0 so the triangle's winding is kept).
    pub kx: usize,
    pub ky: usize,
    pub kz: usize,
    /// Shear constants: dir[kx]/dir[kz], dir[ky]/dir[kz], 1/dir[kz].
    pub sx: f32,
    pub sy: f32,
    pub sz: f32,
    /// Whether the ray can hit anything at all (see the module notes).
    pub valid: bool,
}

impl Ray {
    pub fn new(origin: [f32; 3], dir: [f32; 3], tmin: f32, tmax: f32) -> Ray {
        let inv_dir = [1.0 / dir[0], 1.0 / dir[1], 1.0 / dir[2]];
        let a = [dir[0].abs(), dir[1].abs(), dir[2].abs()];
        // Largest component, ties to the lower axis, so the choice is deterministic.
        let kz = if a[0] >= a[1] && a[0] >= a[2] {
            0
        } else if a[1] >= a[2] {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / dir[kz];
        let sx = dir[kx] * sz;
        let sy = dir[ky] * sz;
        let finite = origin.iter().chain(&dir).all(|v| v.is_finite());
        let valid = finite && a[kz] > 0.0 && !tmin.is_nan() && !tmax.is_nan() && tmin <= tmax;
        Ray { origin, dir, tmin, tmax, inv_dir, kx, ky, kz, sx, sy, sz, valid }
    }
}

/// An axis-aligned box: minimum and maximum corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

/// The slab test: the entry distance (at least `tmin`) when the ray's `[tmin, tmax]` overlaps
/// the box. NaN policy: a slab bound that evaluates to NaN (the origin on a slab plane of a
/// ray parallel to it: 0 * inf) is ignored, as `fmax`/`fmin` ignore NaN, so such a ray counts
/// as inside that slab.
#[inline(always)]
pub fn ray_box(ray: &Ray, b: &Aabb) -> Option<f32> {
    if !ray.valid {
        return None;
    }
    let (mut t0, mut t1) = (ray.tmin, ray.tmax);
    for a in 0..3 {
        let ta = (b.min[a] - ray.origin[a]) * ray.inv_dir[a];
        let tb = (b.max[a] - ray.origin[a]) * ray.inv_dir[a];
        // Swap when ta > tb (not when either is NaN), written as selects.
        let swap = ta > tb;
        let near = if swap { tb } else { ta };
        let far = if swap { ta } else { tb } * FAR_WIDEN;
        t0 = fmax(near, t0);
        t1 = fmin(far, t1);
    }
    (t0 <= t1).then_some(t0)
}

/// `rt.box` on a BVH node's two child boxes: which are hit and which to visit first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeHit {
    /// Entry distance of each child, `None` when missed.
    pub t: [Option<f32>; 2],
}

impl NodeHit {
    /// The result register of `rt.box`: bit 0 child 0 hit, bit 1 child 1 hit, bit 2 set when
    /// both are hit and child 1 is strictly nearer (ties visit child 0 first).
    pub fn mask(&self) -> u32 {
        let mut m = 0;
        if self.t[0].is_some() {
            m |= 1;
        }
        if self.t[1].is_some() {
            m |= 2;
        }
        if let [Some(a), Some(b)] = self.t
            && b < a
        {
            m |= 4;
        }
        m
    }
}

/// Tests both children of a node.
#[inline]
pub fn ray_node(ray: &Ray, children: &[Aabb; 2]) -> NodeHit {
    NodeHit { t: [ray_box(ray, &children[0]), ray_box(ray, &children[1])] }
}

/// A triangle hit: distance and the barycentric weights of vertices 0 and 1
/// (the hit point is u v0 + v v1 + (1 - u - v) v2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

/// Whether a point exactly on an edge belongs to this triangle: the edge, oriented by the
/// triangle's facing (`det_negative`), must point into one fixed half-plane. The triangle on
/// the other side of a shared edge sees the edge reversed, so exactly one of the two owns it
/// (the top-left rule of rasterisers, here in the ray's sheared projection).
fn owns_edge(from: (f32, f32), to: (f32, f32), det_negative: bool) -> bool {
    let (mut dx, mut dy) = (to.0 - from.0, to.1 - from.1);
    if det_negative {
        dx = -dx;
        dy = -dy;
    }
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

/// The watertight ray-triangle test (Woop, Benthin, Wald, JCGT 2013), two-sided, with a hit
/// only for `tmin < t < tmax`, decided without division. When an edge function is exactly
/// zero or not finite in binary32, the hit is decided and computed in binary64 (as the paper
/// recomputes zero edges in double; here the rest follows, so coordinates from 1e-30 to 1e30
/// neither underflow nor overflow), and a point exactly on an edge or vertex belongs to exactly
/// one of the triangles that share it.
#[inline(always)]
pub fn ray_triangle(ray: &Ray, v: &[[f32; 3]; 3]) -> Option<TriHit> {
    if !ray.valid {
        return None;
    }
    let (kx, ky, kz) = (ray.kx, ray.ky, ray.kz);
    let o = ray.origin;
    let rel = |p: &[f32; 3]| [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    let (a, b, c) = (rel(&v[0]), rel(&v[1]), rel(&v[2]));
    let ax = a[kx] - ray.sx * a[kz];
    let ay = a[ky] - ray.sy * a[kz];
    let bx = b[kx] - ray.sx * b[kz];
    let by = b[ky] - ray.sy * b[kz];
    let cx = c[kx] - ray.sx * c[kz];
    let cy = c[ky] - ray.sy * c[kz];
    let u = cx * by - cy * bx;
    let vv = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    // Nonzero binary32 edge values of mixed sign are a miss whichever path follows: a nonzero
    // rounded difference has the sign of the exact one. Most tests end here.
    if (u < 0.0 || vv < 0.0 || w < 0.0) && (u > 0.0 || vv > 0.0 || w > 0.0) {
        return None;
    }
    let az = ray.sz * a[kz];
    let bz = ray.sz * b[kz];
    let cz = ray.sz * c[kz];
    let det = u + vv + w;
    let t_scaled = u * az + vv * bz + w * cz;
    // Normal numbers throughout: no zero edge, no underflow, no overflow.
    let f32_ok = u.is_normal() && vv.is_normal() && w.is_normal() && det.is_normal() && t_scaled.is_normal();
    if f32_ok {
        let (any_neg, any_pos) = (u < 0.0 || vv < 0.0 || w < 0.0, u > 0.0 || vv > 0.0 || w > 0.0);
        if any_neg && any_pos {
            return None;
        }
        // tmin < T/det < tmax, multiplied through by det (whose sign flips the comparisons).
        let inside = if det > 0.0 {
            t_scaled > ray.tmin * det && t_scaled < ray.tmax * det
        } else {
            t_scaled < ray.tmin * det && t_scaled > ray.tmax * det
        };
        if !inside {
            return None;
        }
        let rcp = 1.0 / det;
        return Some(TriHit { t: t_scaled * rcp, u: u * rcp, v: vv * rcp });
    }
    ray_triangle_f64(ray, [ax, ay, bx, by, cx, cy], [az, bz, cz])
}

/// The rare path of [`ray_triangle`]: an edge function is zero (the ray meets an edge or
/// vertex), or a value underflowed or overflowed. Decided in binary64, where products of
/// binary32 values are exact, and a point exactly on an edge belongs to the edge's owner only.
#[cold]
#[inline(never)]
fn ray_triangle_f64(ray: &Ray, xy: [f32; 6], z: [f32; 3]) -> Option<TriHit> {
    let [ax, ay, bx, by, cx, cy] = xy;
    let [az, bz, cz] = z;
    let d = f64::from;
    let su = d(cx) * d(by) - d(cy) * d(bx);
    let sv = d(ax) * d(cy) - d(ay) * d(cx);
    let sw = d(bx) * d(ay) - d(by) * d(ax);
    let (any_neg, any_pos) = (su < 0.0 || sv < 0.0 || sw < 0.0, su > 0.0 || sv > 0.0 || sw > 0.0);
    if (any_neg && any_pos) || !(any_neg || any_pos) {
        return None;
    }
    let edges = [(su, (bx, by), (cx, cy)), (sv, (cx, cy), (ax, ay)), (sw, (ax, ay), (bx, by))];
    for (e, from, to) in edges {
        if e == 0.0 && !owns_edge(from, to, any_neg) {
            return None;
        }
    }
    let det = su + sv + sw;
    let t_scaled = su * d(az) + sv * d(bz) + sw * d(cz);
    let (tmin, tmax) = (d(ray.tmin), d(ray.tmax));
    let inside = if det > 0.0 {
        t_scaled > tmin * det && t_scaled < tmax * det
    } else {
        t_scaled < tmin * det && t_scaled > tmax * det
    };
    if !inside || !det.is_finite() || det == 0.0 {
        return None;
    }
    Some(TriHit { t: (t_scaled / det) as f32, u: (su / det) as f32, v: (sv / det) as f32 })
}

/// `rt.tria`: whether the ray hits the triangle anywhere in `(tmin, tmax)`.
pub fn ray_triangle_any(ray: &Ray, v: &[[f32; 3]; 3]) -> bool {
    ray_triangle(ray, v).is_some()
}

/// The constants of [`offset_origin`] and [`origin_step`].
pub mod offset {
    /// The offset per unit of a coordinate's power of two: 4 units in its last place (2^-23
    /// each). A hit point's coordinate is rounded by up to half a unit and the offset point's
    /// by another half, so this is twice the bound of both together.
    pub const ULP_SCALE: f32 = 1.0 / 2_097_152.0;
    /// The scene-relative step as a fraction of the scene's size (a power of two): 2^-17,
    /// 64 units in the last place of the largest coordinate differences a hit point is computed
    /// from, far above the error of a distance along a ray crossing the scene.
    pub const SCENE_FRACTION: f64 = 1.0 / 131_072.0;
    /// The largest power of two a scene size rounds to, either way (2^-100..2^100), so the
    /// step stays a normal binary32 number.
    pub const MAX_EXPONENT: i32 = 100;
}

/// The smallest power of two at least `size` (within 2^-100..2^100); a size that is zero,
/// negative or not finite counts as 1. The unit the origin offset and the scene's recentring
/// work in.
pub fn size_power_of_two(size: f64) -> f64 {
    let size = if size.is_finite() && size > 0.0 { size } else { 1.0 };
    let k = (size.log2().ceil() as i32).clamp(-offset::MAX_EXPONENT, offset::MAX_EXPONENT);
    // log2 can round down across a power of two; the next one up is always safe.
    let pow2 = 2f64.powi(k);
    if pow2 < size && k < offset::MAX_EXPONENT { pow2 * 2.0 } else { pow2 }
}

/// The scene-relative step of [`offset_origin`] for a scene `size` across (the largest extent
/// of its geometry and camera): `SCENE_FRACTION` of [`size_power_of_two`]. A power of two, so
/// scaling a scene by 2^k scales every offset exactly and the image does not change.
pub fn origin_step(size: f64) -> f32 {
    (size_power_of_two(size) * offset::SCENE_FRACTION) as f32
}

/// Offsets a secondary ray's origin along the geometric normal `n` (pointing to the side the
/// ray leaves on) so it cannot re-hit the surface it starts on: `p + d n` with
/// `d = step + ULP_SCALE * sum_i |n_i| 2^e(p_i)`, where `2^e(x)` is `x`'s power of two (its bits
/// with the mantissa cleared; 0 for zero and subnormals).
///
/// The two terms are the two errors of a hit point `o + t dir`: its coordinates' own rounding,
/// which grows with their magnitude (a scene far from the origin), and the error of the
/// distance, which grows with the scene's size (`step`, from [`origin_step`]; it also covers
/// the cancellation that leaves a coordinate near zero after a long ray). Moving along `n` by
/// the projected error bound (as pbrt-v4 does) keeps tilted surfaces safe on every axis.
/// Both terms are relative, so the offset follows the scene when it is scaled or moved.
pub fn offset_origin(p: [f32; 3], n: [f32; 3], step: f32) -> [f32; 3] {
    let magnitude = |x: f32| f32::from_bits(x.to_bits() & 0x7f80_0000);
    let a = [n[0].abs() * magnitude(p[0]), n[1].abs() * magnitude(p[1]), n[2].abs() * magnitude(p[2])];
    let d = step + offset::ULP_SCALE * ((a[0] + a[1]) + a[2]);
    [p[0] + d * n[0], p[1] + d * n[1], p[2] + d * n[2]]
}
