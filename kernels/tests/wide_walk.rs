//! The 8-wide walk finds exactly the binary walk's hits: the same (t, primitive, triangle)
//! for every ray and the same occlusion answers, hence bit-identical images. On the embedded
//! Cornell box always; on the bunny, Sponza (many coplanar triangles) and the dragon when
//! ../shared/scenes is present.

use machrt_isa::intersect::Ray;
use machrt_kernels::pcg::Pcg32;
use machrt_kernels::render::{RayCounts, View, Walk, render_with};
use machrt_kernels::scene::Scene;
use std::path::Path;

fn check_scene(scene: Scene, rays: u32, res: u32) {
    let mut scene = scene;
    scene.image.width = res;
    scene.image.height = res;
    let p = machrt_kernels::prepare(scene).unwrap();
    let (binary, wide) = (View::new(&p.image), View::with_walk(&p.image, Walk::Wide));
    let counts = RayCounts::default();
    let wbvh = machrt_kernels::wide::WideBvh::build(&p.image);
    // Camera rays through random points of the image, and rays from random points in the
    // scene's box in random directions, some with a finite tmax.
    let b = p.bvh.bounds;
    let mut rng = Pcg32::for_pixel(7, 1);
    let mut differ = 0;
    for i in 0..rays {
        let ray = if i % 2 == 0 {
            binary.camera_ray(rng.next_f32() * res as f32, rng.next_f32() * res as f32)
        } else {
            let o = [0, 1, 2].map(|a| b.min[a] + (b.max[a] - b.min[a]) * rng.next_f32());
            let d = [0, 1, 2].map(|_| rng.next_f32() * 2.0 - 1.0);
            let tmax = if i % 4 == 1 { f32::INFINITY } else { rng.next_f32() * (b.max[0] - b.min[0]) };
            Ray::new(o, d, 0.0, tmax)
        };
        let (a, w) = (binary.closest(&ray, &counts), wbvh.closest(&ray));
        let key = |h: Option<(f32, u32, u32)>| h.map(|h| (h.0.to_bits(), h.1, h.2));
        let (oa, ow) = (binary.occluded(&ray, &counts), wbvh.occluded(&ray));
        if key(a) != key(w) || oa != ow {
            if differ < 5 {
                eprintln!("ray {i}: {ray:?}\n  binary {a:?} occluded {oa}\n  wide   {w:?} occluded {ow}");
            }
            differ += 1;
        }
    }
    assert_eq!(differ, 0, "{differ} of {rays} rays differ between the walks");
    let f = |walk| render_with(&p.image, 2, 2, &RayCounts::default(), None, walk).rgb;
    let (img_b, img_w) = (f(Walk::Binary), f(Walk::Wide));
    assert!(img_b.iter().zip(&img_w).all(|(x, y)| x.to_bits() == y.to_bits()), "images differ");
    drop(wide);
}

#[test]
fn cornell_box() {
    check_scene(Scene::default_scene(), 200_000, 32);
}

fn shared(file: &str) -> Option<Scene> {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/scenes");
    if !shared.is_dir() {
        eprintln!("{file}: skipped, ../shared/scenes is absent");
        return None;
    }
    Some(Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(file)).unwrap())
}

#[test]
fn bunny() {
    if let Some(s) = shared("bunny.toml") {
        check_scene(s, 100_000, 32);
    }
}

#[test]
fn sponza() {
    if let Some(s) = shared("sponza.toml") {
        check_scene(s, 100_000, 32);
    }
}

#[test]
fn dragon() {
    if let Some(s) = shared("dragon.toml") {
        check_scene(s, 50_000, 16);
    }
}
