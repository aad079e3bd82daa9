//! The Xrt intersection numerics: analytic answers, agreement with an f64 reference,
//! conservativeness of the slab test (watertightness on closed meshes is in
//! `kernels/tests/watertight.rs`, beside the generated icospheres), and the extremes of
//! DESIGN.md 4.3 (axis-parallel rays, origins on slab planes, ±0, denormals, 1e-30..1e30,
//! degenerate and needle triangles, grazing rays, NaN and infinities).

use machrt_isa::intersect::*;
use proptest::prelude::*;

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(o, d, 0.0, f32::INFINITY)
}

const UNIT: Aabb = Aabb { min: [-1.0; 3], max: [1.0; 3] };

#[test]
fn box_analytic_answers() {
    assert_eq!(ray_box(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), &UNIT), Some(4.0));
    assert_eq!(ray_box(&ray([0.0, 0.0, -5.0], [0.0, 0.0, -1.0]), &UNIT), None, "box behind");
    assert_eq!(ray_box(&ray([0.0, 0.0, 0.0], [0.3, -0.2, 0.9]), &UNIT), Some(0.0), "inside: entry at tmin");
    assert_eq!(ray_box(&ray([2.0, 0.0, -5.0], [0.0, 0.0, 1.0]), &UNIT), None, "parallel outside the x slab");
    // Origin on a slab plane of a parallel ray: 0 * inf = NaN is ignored, so it is inside.
    assert_eq!(ray_box(&ray([1.0, 0.0, -5.0], [0.0, 0.0, 1.0]), &UNIT), Some(4.0));
    assert_eq!(ray_box(&ray([-1.0, -1.0, -5.0], [0.0, 0.0, 1.0]), &UNIT), Some(4.0), "on an edge of the box");
    // Signed zeros in the direction: 1/-0 = -inf picks the right slab order.
    assert_eq!(ray_box(&ray([0.0, 0.0, -5.0], [-0.0, 0.0, 1.0]), &UNIT), Some(4.0));
    assert_eq!(ray_box(&ray([0.5, 0.5, -5.0], [-0.0, -0.0, 1.0]), &UNIT), Some(4.0));
    // tmax before the box.
    assert_eq!(ray_box(&Ray::new([0.0, 0.0, -5.0], [0.0, 0.0, 1.0], 0.0, 3.9), &UNIT), None);
    // A node: child 1 nearer sets bit 2; ties keep child 0 first.
    let near = Aabb { min: [-1.0, -1.0, -3.0], max: [1.0, 1.0, -2.0] };
    let node = ray_node(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), &[UNIT, near]);
    assert_eq!(node.mask(), 0b111);
    assert_eq!(node.t, [Some(4.0), Some(2.0)]);
    assert_eq!(ray_node(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), &[UNIT, UNIT]).mask(), 0b011);
    assert_eq!(ray_node(&ray([0.0, 0.0, -5.0], [0.0, 1.0, 0.0]), &[UNIT, near]).mask(), 0);
}

#[test]
fn riscv_min_max_rules() {
    let nan = f32::NAN;
    assert_eq!(fmin(nan, 1.0), 1.0);
    assert_eq!(fmax(2.0, nan), 2.0);
    assert_eq!(fmin(nan, nan).to_bits(), 0x7fc0_0000, "canonical NaN");
    assert!(fmin(-0.0, 0.0).is_sign_negative() && fmin(0.0, -0.0).is_sign_negative());
    assert!(fmax(-0.0, 0.0).is_sign_positive() && fmax(0.0, -0.0).is_sign_positive());
}

#[test]
fn box_extremes_are_defined() {
    for scale in [1e-30f32, 1e-20, 1e-10, 1.0, 1e10, 1e20, 1e30] {
        let b = Aabb { min: [-scale; 3], max: [scale; 3] };
        let r = ray([0.0, 0.0, -5.0 * scale], [0.0, 0.0, 1.0]);
        let t = ray_box(&r, &b).unwrap_or_else(|| panic!("scale {scale}"));
        assert!((t / (4.0 * scale) - 1.0).abs() < 1e-6, "scale {scale}: t {t}");
    }
    // Denormal direction components and boxes.
    let tiny = f32::from_bits(1);
    assert!(ray_box(&ray([0.0, 0.0, -1.0], [tiny, 0.0, 1.0]), &UNIT).is_some());
    let thin = Aabb { min: [0.0, 0.0, 0.0], max: [tiny, tiny, tiny] };
    assert!(ray_box(&ray([tiny / 2.0 * 0.0, 0.0, -1.0], [0.0, 0.0, 1.0]), &thin).is_some());
    // NaN and infinities: no panic, and rays that are not rays hit nothing.
    let nan = f32::NAN;
    for r in [
        ray([nan, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ray([0.0, 0.0, 0.0], [nan, 0.0, 1.0]),
        ray([f32::INFINITY, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ray([0.0, 0.0, -5.0], [0.0, 0.0, 0.0]),
        Ray::new([0.0, 0.0, -5.0], [0.0, 0.0, 1.0], nan, 1.0),
        Ray::new([0.0, 0.0, -5.0], [0.0, 0.0, 1.0], 2.0, 1.0),
    ] {
        assert!(!r.valid);
        assert_eq!(ray_box(&r, &UNIT), None);
        assert_eq!(ray_triangle(&r, &[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), None);
    }
    let nan_box = Aabb { min: [nan, -1.0, -1.0], max: [1.0, 1.0, 1.0] };
    let _ = ray_box(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), &nan_box);
}

/// The exact slab test in f64 (binary32 inputs make each difference and product nearly exact).
fn box_f64(o: [f32; 3], d: [f32; 3], b: &Aabb) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let (o, d, lo, hi) = (f64::from(o[a]), f64::from(d[a]), f64::from(b.min[a]), f64::from(b.max[a]));
        if d == 0.0 {
            if o < lo || o > hi {
                return None;
            }
            continue;
        }
        let (mut n, mut f) = ((lo - o) / d, (hi - o) / d);
        if n > f {
            std::mem::swap(&mut n, &mut f);
        }
        t0 = t0.max(n);
        t1 = t1.min(f);
    }
    (t0 <= t1).then_some((t0, t1))
}

fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![-10.0f32..10.0, (-3i32..4).prop_map(|v| v as f32 * 0.5)]
}

fn v3() -> impl Strategy<Value = [f32; 3]> {
    [coord(), coord(), coord()]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    /// Never a false miss: whenever the exact ray crosses the box (with some overlap), the
    /// binary32 test reports a hit, with an entry distance no later than the exact one allows.
    #[test]
    fn slab_test_is_conservative(o in v3(), d in v3(), lo in v3(), ext in [0.0f32..5.0, 0.0f32..5.0, 0.0f32..5.0]) {
        let b = Aabb { min: lo, max: [lo[0] + ext[0], lo[1] + ext[1], lo[2] + ext[2]] };
        let r = ray(o, d);
        prop_assume!(r.valid);
        if let Some((t0, t1)) = box_f64(o, d, &b) {
            let got = ray_box(&r, &b);
            prop_assert!(got.is_some(), "missed: exact [{t0}, {t1}]");
            let t = f64::from(got.unwrap());
            prop_assert!(t <= t0 * (1.0 + 1e-6) + 1e-30, "entry {t} after the exact {t0}");
        }
    }

    /// Against an f64 reference: hits away from edges agree, with t, u, v to f32 precision.
    #[test]
    fn triangle_agrees_with_f64(o in v3(), d in v3(), v0 in v3(), v1 in v3(), v2 in v3()) {
        let r = ray(o, d);
        prop_assume!(r.valid);
        let tri = [v0, v1, v2];
        let exact = tri_f64(o, d, &tri);
        let got = ray_triangle(&r, &tri);
        match (exact, got) {
            (Some((t, u, v, margin)), g) if margin > 1e-4 && t > 1e-3 => {
                let g = g.expect("a clear hit was missed");
                prop_assert!((f64::from(g.t) - t).abs() <= 1e-4 * t.max(1.0), "t {} vs {t}", g.t);
                prop_assert!((f64::from(g.u) - u).abs() < 1e-3 && (f64::from(g.v) - v).abs() < 1e-3);
            }
            (None, Some(g)) => {
                // Only near an edge (or t near 0) may binary32 hit where f64 missed.
                let near = tri_f64_margin(o, d, &tri);
                prop_assert!(near < 1e-3 || g.t < 1e-3, "spurious hit, margin {near}");
            }
            _ => {}
        }
    }
}

/// f64 Möller-Trumbore; `margin` is the smallest barycentric (distance from an edge).
fn tri_f64(o: [f32; 3], d: [f32; 3], t: &[[f32; 3]; 3]) -> Option<(f64, f64, f64, f64)> {
    let f = |v: [f32; 3]| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])];
    let (o, d, a, b, c) = (f(o), f(d), f(t[0]), f(t[1]), f(t[2]));
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let cross =
        |p: [f64; 3], q: [f64; 3]| [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let (e1, e2) = (sub(b, a), sub(c, a));
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = sub(o, a);
    let bu = dot(s, p) / det;
    let q = cross(s, e1);
    let bv = dot(d, q) / det;
    let t = dot(e2, q) / det;
    let w0 = 1.0 - bu - bv;
    let margin = w0.min(bu).min(bv);
    // Our convention: u weights v0, v weights v1.
    (margin >= 0.0 && t > 0.0).then_some((t, w0, bu, margin))
}

fn tri_f64_margin(o: [f32; 3], d: [f32; 3], t: &[[f32; 3]; 3]) -> f64 {
    tri_f64(o, d, t).map(|x| x.3).unwrap_or(0.0)
}

#[test]
fn triangle_analytic_answers() {
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let h = ray_triangle(&ray([0.25, 0.25, -1.0], [0.0, 0.0, 1.0]), &tri).unwrap();
    assert_eq!((h.t, h.u, h.v), (1.0, 0.5, 0.25));
    // Two-sided: from behind as well.
    let h = ray_triangle(&ray([0.25, 0.25, 2.0], [0.0, 0.0, -1.0]), &tri).unwrap();
    assert_eq!((h.t, h.u, h.v), (2.0, 0.5, 0.25));
    assert_eq!(ray_triangle(&ray([0.75, 0.75, -1.0], [0.0, 0.0, 1.0]), &tri), None, "outside the hypotenuse");
    assert_eq!(ray_triangle(&ray([0.25, 0.25, 1.0], [0.0, 0.0, 1.0]), &tri), None, "behind the origin");
    assert_eq!(
        ray_triangle(&Ray::new([0.25, 0.25, -1.0], [0.0, 0.0, 1.0], 0.0, 1.0), &tri),
        None,
        "t == tmax is not closer"
    );
    assert_eq!(
        ray_triangle(&Ray::new([0.25, 0.25, -1.0], [0.0, 0.0, 1.0], 1.0, 9.0), &tri),
        None,
        "t == tmin is excluded"
    );
    // Grazing: a ray in the triangle's plane hits nothing.
    assert_eq!(ray_triangle(&ray([-1.0, 0.25, 0.0], [1.0, 0.0, 0.0]), &tri), None);
    // Degenerate (collinear) and needle triangles.
    assert_eq!(
        ray_triangle(&ray([0.5, 0.0, -1.0], [0.0, 0.0, 1.0]), &[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]),
        None
    );
    let needle = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1e-6, 0.0]];
    assert!(ray_triangle(&ray([0.25, 1e-7, -1.0], [0.0, 0.0, 1.0]), &needle).is_some());
    assert!(ray_triangle(&ray([0.25, 1e-6, -1.0], [0.0, 0.0, 1.0]), &needle).is_none());
    // Any-hit agrees.
    assert!(ray_triangle_any(&ray([0.25, 0.25, -1.0], [0.0, 0.0, 1.0]), &tri));
    // Scales from 1e-30 to 1e30.
    for s in [1e-30f32, 1e-15, 1e15, 1e30] {
        let t = [[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0]];
        let h =
            ray_triangle(&ray([0.25 * s, 0.25 * s, -s], [0.0, 0.0, 1.0]), &t).unwrap_or_else(|| panic!("scale {s}"));
        assert!((h.t / s - 1.0).abs() < 1e-6 && (h.u - 0.5).abs() < 1e-6, "scale {s}: {h:?}");
    }
}

#[test]
fn shared_edges_belong_to_exactly_one_triangle() {
    // Two triangles sharing the edge (0,0,0)-(1,1,0), wound consistently and inconsistently.
    let a = [0.0, 0.0, 0.0];
    let b = [1.0, 1.0, 0.0];
    let (c, d) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    for (t1, t2) in [([a, c, b], [a, b, d]), ([a, c, b], [b, a, d])] {
        for k in 0..=16 {
            let p = k as f32 / 16.0;
            for dir in [[0.0, 0.0, 1.0], [0.1, -0.2, 1.0], [-0.3, 0.3, -1.0]] {
                let o = [p - dir[0] * 2.0, p - dir[1] * 2.0, -dir[2] * 2.0];
                let r = ray(o, dir);
                let hits = ray_triangle(&r, &t1).is_some() as u32 + ray_triangle(&r, &t2).is_some() as u32;
                let on_ends = k == 0 || k == 16;
                if !on_ends {
                    assert_eq!(hits, 1, "point {p} of the shared edge, dir {dir:?}");
                }
            }
        }
    }
}

#[test]
fn origin_offset_moves_off_the_surface() {
    let n = [0.0, 0.0, 1.0];
    let step = origin_step(2.0);
    for z in [0.0f32, 1e-3, -1e-3, 1.0, -1.0, 1e6, -1e6] {
        let p = [0.5, -0.5, z];
        let q = offset_origin(p, n, step);
        assert!(q[2] > z, "z {z}: {}", q[2]);
        assert_eq!((q[0], q[1]), (0.5, -0.5), "no move across a zero normal component");
        // The new origin no longer hits the plane it sits on when leaving along n.
        let plane = [[-10.0, -10.0, z], [10.0, -10.0, z], [0.0, 10.0, z]];
        assert!(ray_triangle(&ray(q, [0.3, 0.2, 1.0]), &plane).is_none());
    }
    let _ = offset_origin([f32::NAN, f32::INFINITY, 0.0], [f32::INFINITY, f32::NAN, -1.0], step);
}

/// The offset is relative: a scene scaled by a power of two gets the offsets scaled by it,
/// exactly, and a coordinate far from the origin moves by a few units in its last place.
#[test]
fn origin_offset_follows_scale_and_position() {
    assert_eq!(origin_step(2.0), 1.0 / 65536.0);
    assert_eq!(origin_step(1.5), 1.0 / 65536.0);
    assert_eq!(origin_step(2.0001), 1.0 / 32768.0);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(origin_step(bad), origin_step(1.0), "{bad}");
    }
    assert!(origin_step(1e300).is_normal() && origin_step(1e-300).is_normal());
    let n = [0.6f32, -0.48, 0.64];
    let p = [0.3f32, -1.7, 0.01];
    let base = offset_origin(p, n, origin_step(2.0));
    for k in -40i32..=40 {
        let s = 2f32.powi(k);
        let q = offset_origin(p.map(|x| x * s), n, origin_step(2.0 * f64::from(s)));
        assert_eq!(q, base.map(|x| x * s), "scale 2^{k}");
    }
    // Moved 2e4 along x: a step of 4 units in the last place of 2e4 (2^-9 each) along x.
    let far = [20000.0f32, 0.0, 0.0];
    let q = offset_origin(far, [1.0, 0.0, 0.0], origin_step(2.0));
    let ulps = q[0].to_bits() - far[0].to_bits();
    assert!((4..=5).contains(&ulps), "{ulps} ulps");
}
