//! Host reference traversal speed on fixed ray sets, for comparison with Embree 4:
//! camera rays through pixel centres, then one cosine-distributed bounce from each hit.
//!
//!     cargo run --release -p machrt-examples --bin ray_bench -- kernels/scenes/bunny.toml [WxH]
//!     python3 kernels/embree/bench_embree.py target/ray-bench/bunny.rays
//!
//! Single thread. Writes the triangles and both ray sets (and our hits) for the Embree script.

use machrt_isa::intersect::{offset_origin, origin_step};
use machrt_kernels::pcg::Pcg32;
use machrt_kernels::render::{RayCounts, View};
use machrt_kernels::scene::Scene;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: ray_bench SCENE.toml [WxH]");
    let (w, h) = args
        .get(2)
        .and_then(|r| r.split_once('x'))
        .map_or((512, 512), |(a, b)| (a.parse().unwrap(), b.parse().unwrap()));
    let mut scene = Scene::load(Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    scene.image.width = w;
    scene.image.height = h;
    let tris = scene.mesh.triangles.clone();
    let step = origin_step(scene.size());
    let p = machrt_kernels::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let view = View::new(&p.image);
    let counts = RayCounts::default();
    let camera: Vec<_> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| view.camera_ray(x as f32 + 0.5, y as f32 + 0.5))
        .collect();
    let t = Instant::now();
    let hits: Vec<_> = camera.iter().map(|r| view.closest(r, &counts)).collect();
    let t_camera = t.elapsed().as_secs_f64();
    let mut bounce = Vec::new();
    for (i, (r, hit)) in camera.iter().zip(&hits).enumerate() {
        if let Some((t, _, tri)) = hit {
            let mut n = view.normal(*tri);
            if n[0] * r.dir[0] + n[1] * r.dir[1] + n[2] * r.dir[2] > 0.0 {
                n = [-n[0], -n[1], -n[2]];
            }
            let pt = [r.origin[0] + r.dir[0] * t, r.origin[1] + r.dir[1] * t, r.origin[2] + r.dir[2] * t];
            let mut rng = Pcg32::for_pixel(i as u32, 0);
            let d = View::cosine_direction(n, rng.next_f32(), rng.next_f32());
            bounce.push(machrt_isa::intersect::Ray::new(offset_origin(pt, n, step), d, 0.0, f32::INFINITY));
        }
    }
    let t = Instant::now();
    let bounce_hits: Vec<_> = bounce.iter().map(|r| view.closest(r, &counts)).collect();
    let t_bounce = t.elapsed().as_secs_f64();
    println!("{path}: {} triangles", tris.len());
    println!(
        "machrt camera  {} rays in {t_camera:.3} s: {:.2} M rays/s",
        camera.len(),
        camera.len() as f64 / t_camera / 1e6
    );
    println!(
        "machrt bounce  {} rays in {t_bounce:.3} s: {:.2} M rays/s",
        bounce.len(),
        bounce.len() as f64 / t_bounce / 1e6
    );
    // The same rays through the 8-wide BVH collapsed from the binary one (a measurement of
    // what a wide host structure gains; the reference renderer walks the binary BVH).
    let t = Instant::now();
    let wide = machrt_kernels::wide::WideBvh::build(&p.image);
    let t_build = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let wide_hits: Vec<_> = camera.iter().map(|r| wide.closest(r)).collect();
    let t_wide_camera = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let wide_bounce: Vec<_> = bounce.iter().map(|r| wide.closest(r)).collect();
    let t_wide_bounce = t.elapsed().as_secs_f64();
    let same = |a: &[Option<(f32, u32, u32)>], b: &[Option<(f32, u32, u32)>]| {
        a.iter().zip(b).filter(|(x, y)| x.map(|h| (h.0.to_bits(), h.1)) == y.map(|h| (h.0.to_bits(), h.1))).count()
    };
    println!(
        "wide8  camera  {:.2} M rays/s ({:.2}x), bounce {:.2} M rays/s ({:.2}x); {} nodes built in {t_build:.2} s; \
         same (t, prim) as the binary walk: {}/{} camera, {}/{} bounce",
        camera.len() as f64 / t_wide_camera / 1e6,
        t_camera / t_wide_camera,
        bounce.len() as f64 / t_wide_bounce / 1e6,
        t_bounce / t_wide_bounce,
        wide.node_count(),
        same(&hits, &wide_hits),
        hits.len(),
        same(&bounce_hits, &wide_bounce),
        bounce_hits.len()
    );
    let name = Path::new(path).file_stem().unwrap().to_string_lossy().to_string();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/ray-bench");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(format!("{name}.rays"));
    let mut f = std::io::BufWriter::new(std::fs::File::create(&out).unwrap());
    // Layout: u32 triangles, u32 camera rays, u32 bounce rays, f32 timings (camera, bounce),
    // triangles (9 f32 each), rays (6 f32 each), our hit primitive per ray (i32, -1 miss).
    for v in [tris.len() as u32, camera.len() as u32, bounce.len() as u32] {
        f.write_all(&v.to_le_bytes()).unwrap();
    }
    for v in [t_camera as f32, t_bounce as f32] {
        f.write_all(&v.to_le_bytes()).unwrap();
    }
    for t in &tris {
        for v in t.iter().flatten() {
            f.write_all(&v.to_le_bytes()).unwrap();
        }
    }
    for r in camera.iter().chain(&bounce) {
        for v in r.origin.iter().chain(&r.dir) {
            f.write_all(&v.to_le_bytes()).unwrap();
        }
    }
    for h in hits.iter().chain(&bounce_hits) {
        f.write_all(&h.map_or(-1, |x| x.1 as i32).to_le_bytes()).unwrap();
    }
    println!("wrote {}", out.display());
}
