//! The host reference renderer against Mitsuba 3 on the embedded Cornell box: the committed
//! `kernels/scenes/cornell-box/mitsuba-64x64-16384spp.exr` was rendered by
//! `kernels/mitsuba/render_mitsuba.py` (box filter, RGB, face normals, max depth 5); this test
//! renders ours at 64x64 and checks agreement within Monte Carlo noise.
//!
//! The bound: ours is rendered as two independent halves A and B of S/2 samples each, so the
//! noise of their mean is estimated from the data as var = mean((A - B)^2) / 4 per pixel and
//! channel; Mitsuba's noise at 16384 samples adds var * S / 16384. The RMSE between ours and
//! Mitsuba must be at most 1.25 x sqrt(that sum): with no bias the ratio is 1 up to a few
//! percent of sampling error, so the bound lets through a bias of about three quarters of our
//! own noise (at S = 128, noise RMSE about 0.05 on values averaging 0.15) while the per-channel
//! means must agree within 1%.

use machrt_kernels::render::{RayCounts, render};
use machrt_kernels::scene::Scene;

const SPP: u32 = 128;

fn set_first_frame(p: &mut machrt_kernels::Prepared, frame: u32) {
    p.image.launch[0x18..0x1c].copy_from_slice(&frame.to_le_bytes());
}

#[test]
fn reference_agrees_with_mitsuba_within_noise() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box/mitsuba-64x64-16384spp.exr");
    let theirs = image::open(path).expect("the committed Mitsuba EXR").into_rgb32f();
    assert_eq!(theirs.dimensions(), (64, 64));
    let mut scene = Scene::default_scene();
    scene.image.width = 64;
    scene.image.height = 64;
    let mut p = machrt_kernels::prepare(scene).unwrap();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    set_first_frame(&mut p, 0);
    let a = render(&p.image, SPP / 2, threads, &RayCounts::default(), None);
    set_first_frame(&mut p, SPP / 2);
    let b = render(&p.image, SPP / 2, threads, &RayCounts::default(), None);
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
    println!("rmse {:.5}, estimated noise {:.5}, allowed {allowed:.5}", mse.sqrt(), noise.sqrt());
    for (c, [o, m]) in means.iter().enumerate() {
        let rel = (o - m).abs() / m;
        println!(
            "channel {c}: mean {:.5} vs Mitsuba {:.5} ({:.3}%)",
            o / (n / 3) as f64,
            m / (n / 3) as f64,
            100.0 * rel
        );
        assert!(rel < 0.01, "channel {c} mean differs by {:.2}%", 100.0 * rel);
    }
    assert!(mse.sqrt() <= allowed, "rmse {} above the noise bound {allowed}", mse.sqrt());
}
