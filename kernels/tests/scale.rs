//! The image does not depend on the scene's scale or position where binary32 resolves the scene
//! (issue 19): the Cornell box and the bunny scaled by 10^k (k in -4..=4) and moved 10^4 of
//! their own sizes away from the origin keep their per-channel means within 1% at 256 spp;
//! scaled by a power of two they render the same image bit for bit; and the scaled and moved
//! images agree with Mitsuba 3's unscaled reference within Monte Carlo noise. Scale is the
//! origin offset's business (relative to the scene's size and each coordinate), position the
//! exact recentring `prepare` does (`Scene::recentre`).
//!
//! The sample sequence is the same in every run, so the differences measured are the
//! geometry's precision, not noise. `MACHRT_SCALE_TABLE=1 cargo test --release -p
//! machrt-kernels --test scale -- --nocapture` prints every case's means (VALIDATION.md).

mod common;

use common::{Mitsuba, agrees_with_mitsuba, bunny, means};
use machrt_kernels::scene::Scene;

/// The scene with every position mapped by `x -> x * scale + shift` (in binary32).
fn moved(mut s: Scene, scale: f32, shift: [f32; 3]) -> Scene {
    let map = |v: [f32; 3]| [v[0] * scale + shift[0], v[1] * scale + shift[1], v[2] * scale + shift[2]];
    for t in &mut s.mesh.triangles {
        *t = t.map(map);
    }
    s.camera.position = map(s.camera.position);
    s.camera.look_at = map(s.camera.look_at);
    s
}

/// The largest extent of the scene's triangles: "its own size".
fn geometry_size(s: &Scene) -> f32 {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for v in s.mesh.triangles.iter().flatten() {
        for i in 0..3 {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f32::max)
}

fn at(mut s: Scene, res: u32) -> Scene {
    s.image.width = res;
    s.image.height = res;
    s
}

/// The cases: scales 10^-4..10^4, and moved 10^4 sizes along x and along the diagonal.
fn cases(size: f32) -> Vec<(String, f32, [f32; 3])> {
    let mut cases: Vec<_> = (-4..=4).map(|k| (format!("scale 1e{k}"), 10f32.powi(k), [0.0; 3])).collect();
    let far = 1e4 * size;
    let diagonal = far / 3f32.sqrt();
    cases.push((format!("moved {far:.3e} along x"), 1.0, [far, 0.0, 0.0]));
    cases.push((format!("moved {far:.3e} diagonally"), 1.0, [diagonal; 3]));
    cases
}

fn keeps_its_means(name: &str, scene: Scene) {
    let spp = 256;
    let size = geometry_size(&scene);
    let base = means(at(scene.clone(), 32), spp);
    let table = std::env::var_os("MACHRT_SCALE_TABLE").is_some();
    let mut worst = 0.0f64;
    for (case, scale, shift) in cases(size) {
        let m = means(at(moved(scene.clone(), scale, shift), 32), spp);
        let rel = [0, 1, 2].map(|c| 100.0 * (m[c] / base[c] - 1.0));
        if table {
            println!("{name} {case:>26}: means {m:.5?}, against unscaled {rel:+.3?} %");
        }
        for (c, r) in rel.iter().enumerate() {
            worst = worst.max(r.abs());
            assert!(r.abs() < 1.0, "{name}, {case}: channel {c} mean differs by {r:+.3}% ({m:?} against {base:?})");
        }
    }
    println!("{name}: worst channel mean difference {worst:.3}% over {} cases", cases(size).len());
}

fn powers_of_two_change_nothing(name: &str, scene: Scene) {
    let base = common::frame(at(scene.clone(), 16), 8);
    for k in [-13, -7, 7, 13] {
        let s = 2f32.powi(k);
        let f = common::frame(at(moved(scene.clone(), s, [0.0; 3]), 16), 8);
        assert!(f == base, "{name} scaled by 2^{k}: the image changed");
    }
}

#[test]
fn the_cornell_box_keeps_its_means_at_every_scale_and_position() {
    keeps_its_means("cornell", Scene::default_scene());
}

#[test]
fn the_bunny_keeps_its_means_at_every_scale_and_position() {
    let Some(b) = bunny() else { return };
    keeps_its_means("bunny", b);
}

#[test]
fn a_power_of_two_scale_changes_no_bit() {
    powers_of_two_change_nothing("cornell", Scene::default_scene());
    if let Some(b) = bunny() {
        powers_of_two_change_nothing("bunny", b);
    }
}

/// Mitsuba's own images of the scaled and moved box drift (its ray epsilon is absolute near
/// the origin and relative to the coordinate far from it: VALIDATION.md), so the scaled
/// renders are held to its unscaled reference, which is the right answer at every scale.
#[test]
fn the_scaled_and_moved_box_agrees_with_mitsuba() {
    let box_ = Scene::default_scene();
    let far = 1e4 * geometry_size(&box_);
    for (scale, shift) in [(1e-4, [0.0; 3]), (1e4, [0.0; 3]), (1.0, [far, 0.0, 0.0])] {
        agrees_with_mitsuba(
            &format!("cornell x{scale:e} +{shift:?}"),
            moved(box_.clone(), scale, shift),
            Mitsuba::Cornell,
        );
    }
}

#[test]
fn the_scaled_and_moved_bunny_agrees_with_mitsuba() {
    let Some(b) = bunny() else { return };
    let far = 1e4 * geometry_size(&b);
    for (scale, shift) in [(1.0, [0.0; 3]), (1e-4, [0.0; 3]), (1e4, [0.0; 3]), (1.0, [far, 0.0, 0.0])] {
        agrees_with_mitsuba(&format!("bunny x{scale:e} +{shift:?}"), moved(b.clone(), scale, shift), Mitsuba::Bunny);
    }
}
