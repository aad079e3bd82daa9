//! What the reference-renderer tests share: rendering a scene, its means, the bunny when
//! ../shared/scenes is present, and the check against a committed Mitsuba 3 image.
#![allow(dead_code)] // each test file uses its own part

use machrt_kernels::render::{RayCounts, render};
use machrt_kernels::scene::Scene;
use std::path::Path;

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn set_first_frame(p: &mut machrt_kernels::Prepared, frame: u32) {
    p.image.launch[0x18..0x1c].copy_from_slice(&frame.to_le_bytes());
}

/// The reference renderer's frame buffer (RGB, row by row) of `scene` at `spp`.
pub fn frame(scene: Scene, spp: u32) -> Vec<f32> {
    let p = machrt_kernels::prepare(scene).unwrap();
    render(&p.image, spp, threads(), &RayCounts::default(), None).rgb
}

/// Per-channel means of the frame.
pub fn means(scene: Scene, spp: u32) -> [f64; 3] {
    let rgb = frame(scene, spp);
    let mut m = [0.0f64; 3];
    for (i, v) in rgb.iter().enumerate() {
        m[i % 3] += f64::from(*v);
    }
    m.map(|x| x / (rgb.len() / 3) as f64)
}

/// The bunny scene file, or None (with a message) when ../shared/scenes is absent.
pub fn bunny() -> Option<Scene> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !dir.join("../../shared/scenes").is_dir() {
        eprintln!("bunny: skipped, ../shared/scenes is absent");
        return None;
    }
    Some(Scene::load(&dir.join("scenes/bunny.toml")).unwrap_or_else(|e| panic!("{e}")))
}

/// The committed Mitsuba 3 references, rendered by `kernels/mitsuba/render_mitsuba.py` at
/// 64x64 and 16,384 samples a pixel (the command is in README).
#[derive(Clone, Copy)]
pub enum Mitsuba {
    Cornell,
    Bunny,
}

impl Mitsuba {
    fn path(self) -> &'static str {
        match self {
            Mitsuba::Cornell => "scenes/cornell-box/mitsuba-64x64-16384spp.exr",
            Mitsuba::Bunny => "scenes/bunny-mitsuba-64x64-16384spp.exr",
        }
    }
}

const SPP: u32 = 128;

/// Renders `scene` at 64x64 and checks it against the Mitsuba reference within Monte Carlo
/// noise.
///
/// The bound: ours is rendered as two independent halves A and B of S/2 samples each, so the
/// noise of their mean is estimated from the data as var = mean((A - B)^2) / 4 per pixel and
/// channel; Mitsuba's noise at 16384 samples adds var * S / 16384. The RMSE between ours and
/// Mitsuba must be at most 1.25 x sqrt(that sum): with no bias the ratio is 1 up to a few
/// percent of sampling error, so the bound lets through a bias of about three quarters of our
/// own noise (at S = 128, noise RMSE about 0.05 on values averaging 0.15) while the per-channel
/// means must agree within 1%.
pub fn agrees_with_mitsuba(name: &str, mut scene: Scene, reference: Mitsuba) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(reference.path());
    let theirs = image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).into_rgb32f();
    assert_eq!(theirs.dimensions(), (64, 64));
    scene.image.width = 64;
    scene.image.height = 64;
    let mut p = machrt_kernels::prepare(scene).unwrap();
    set_first_frame(&mut p, 0);
    let a = render(&p.image, SPP / 2, threads(), &RayCounts::default(), None);
    set_first_frame(&mut p, SPP / 2);
    let b = render(&p.image, SPP / 2, threads(), &RayCounts::default(), None);
    let n = a.rgb.len();
    let (mut noise, mut mse) = (0.0f64, 0.0f64);
    let mut means = [[0.0f64; 2]; 3];
    for i in 0..n {
        let (x, y) = (f64::from(a.rgb[i]), f64::from(b.rgb[i]));
        let ours = (x + y) / 2.0;
        let m = f64::from(theirs.as_raw()[i]);
        noise += (x - y) * (x - y) / 4.0;
        mse += (ours - m) * (ours - m);
        means[i % 3][0] += ours;
        means[i % 3][1] += m;
    }
    let (noise, mse) = (noise / n as f64, mse / n as f64);
    let allowed = 1.25 * (noise * (1.0 + f64::from(SPP) / 16384.0)).sqrt();
    println!("{name}: rmse {:.5}, estimated noise {:.5}, allowed {allowed:.5}", mse.sqrt(), noise.sqrt());
    for (c, [o, m]) in means.iter().enumerate() {
        let rel = (o - m).abs() / m;
        println!(
            "{name}: channel {c}: mean {:.5} vs Mitsuba {:.5} ({:.3}%)",
            o / (n / 3) as f64,
            m / (n / 3) as f64,
            100.0 * rel
        );
        assert!(rel < 0.01, "{name}: channel {c} mean differs by {:.2}%", 100.0 * rel);
    }
    assert!(mse.sqrt() <= allowed, "{name}: rmse {} above the noise bound {allowed}", mse.sqrt());
}
