//! How the reference renderer's image depends on the scene's scale and position (issue 19's
//! scale invariance): the Cornell box scaled by 10^k and moved away from the origin, per-channel
//! means against the unscaled box. A measurement, not yet a requirement (the epsilons are not
//! scene-relative yet): `cargo test --release -p machrt-kernels --test scale -- --ignored
//! --nocapture` prints the table.

use machrt_kernels::render::{RayCounts, render};
use machrt_kernels::scene::Scene;

/// The embedded box, every position mapped by `x -> x * scale + shift`.
fn moved(scale: f32, shift: [f32; 3]) -> Scene {
    let mut s = Scene::default_scene();
    s.image.width = 64;
    s.image.height = 64;
    let map = |v: [f32; 3]| [v[0] * scale + shift[0], v[1] * scale + shift[1], v[2] * scale + shift[2]];
    for t in &mut s.mesh.triangles {
        *t = t.map(map);
    }
    s.camera.position = map(s.camera.position);
    s.camera.look_at = map(s.camera.look_at);
    s
}

fn means(scene: Scene, spp: u32) -> [f64; 3] {
    let p = machrt_kernels::prepare(scene).unwrap();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let f = render(&p.image, spp, threads, &RayCounts::default(), None);
    let mut m = [0.0f64; 3];
    for (i, v) in f.rgb.iter().enumerate() {
        m[i % 3] += f64::from(*v);
    }
    m.map(|x| x / (f.rgb.len() / 3) as f64)
}

#[test]
#[ignore = "a measurement (minutes at 256 spp); run with --ignored --nocapture"]
fn the_image_against_the_scenes_scale_and_position() {
    let spp = std::env::var("MACHRT_SCALE_SPP").ok().and_then(|v| v.parse().ok()).unwrap_or(256);
    let base = means(moved(1.0, [0.0; 3]), spp);
    println!("unscaled means {base:.5?} at {spp} spp");
    let mut cases: Vec<(String, f32, [f32; 3])> =
        (-4..=4).map(|k| (format!("scale 1e{k}"), 10f32.powi(k), [0.0; 3])).collect();
    // The box is about 2 units across: moved 2e2, 2e3 and 2e4 away along x.
    for d in [2e2f32, 2e3, 2e4] {
        cases.push((format!("moved {d:e}"), 1.0, [d, 0.0, 0.0]));
    }
    for (name, scale, shift) in cases {
        let m = means(moved(scale, shift), spp);
        let rel = [0, 1, 2].map(|c| 100.0 * (m[c] / base[c] - 1.0));
        println!("{name:>12}: means {m:.5?}, against unscaled {rel:+.2?} %");
    }
}
