//! Watertightness of the Xrt triangle test on closed meshes (the generated icospheres): a ray
//! from inside crosses the surface an odd number of times, once for the undistorted sphere,
//! whatever it is aimed at (vertices and edge midpoints among the targets).

use machrt_isa::intersect::*;

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(o, d, 0.0, f32::INFINITY)
}

/// The generated unit icosphere, optionally with radially jittered vertices (still closed:
/// the faces share their vertices).
fn icosphere(levels: u32, jitter: u32) -> (Vec<[f32; 3]>, Vec<[usize; 3]>) {
    let (mut v, f) = machrt_kernels::generate::icosphere(levels);
    let mut seed = 0x9e37_79b9u32;
    for p in &mut v {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let r = 1.0 + jitter as f32 * 0.02 * ((seed >> 8) as f32 / 16_777_216.0 - 0.5);
        *p = p.map(|c| c * r);
    }
    (v, f)
}

/// Crossings of a ray from inside with every triangle; a closed mesh gives an odd count.
fn crossings(r: &Ray, v: &[[f32; 3]], f: &[[usize; 3]]) -> u32 {
    f.iter().filter(|t| ray_triangle(r, &[v[t[0]], v[t[1]], v[t[2]]]).is_some()).count() as u32
}

fn watertight_check(rays_per_mesh: usize) {
    let mut rng = 0x1234_5678u64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / 16_777_216.0 * 2.0 - 1.0
    };
    let (mut leaks, mut doubles, mut total) = (0u64, 0u64, 0u64);
    for (levels, jitter) in [(2, 0), (2, 1)] {
        let (v, f) = icosphere(levels, jitter);
        let mut origins: Vec<[f32; 3]> = vec![[0.0; 3]];
        for _ in 0..8 {
            origins.push([next() * 0.3, next() * 0.3, next() * 0.3]);
        }
        for o in &origins {
            let mut dirs: Vec<[f32; 3]> = Vec::new();
            // Aimed exactly at every vertex and at edge midpoints: the hard cases.
            for p in &v {
                dirs.push([p[0] - o[0], p[1] - o[1], p[2] - o[2]]);
            }
            for t in f.iter().take(200) {
                let (a, b) = (v[t[0]], v[t[1]]);
                dirs.push([(a[0] + b[0]) * 0.5 - o[0], (a[1] + b[1]) * 0.5 - o[1], (a[2] + b[2]) * 0.5 - o[2]]);
            }
            for _ in 0..rays_per_mesh / origins.len() {
                dirs.push([next(), next(), next()]);
            }
            for d in dirs {
                let r = ray(*o, d);
                if !r.valid {
                    continue;
                }
                let n = crossings(&r, &v, &f);
                total += 1;
                if n == 0 {
                    leaks += 1;
                } else if n.is_multiple_of(2) || (jitter == 0 && n != 1) {
                    doubles += 1;
                }
            }
        }
    }
    println!("watertightness: {total} rays, {leaks} leaks, {doubles} double hits");
    assert_eq!((leaks, doubles), (0, 0), "{total} rays");
}

#[test]
fn closed_meshes_have_no_leaks_and_no_double_hits() {
    watertight_check(20_000);
}

/// Millions of rays: `cargo test --release -p machrt-kernels --test watertight -- --ignored`.
#[test]
#[ignore]
fn closed_meshes_millions_of_rays() {
    watertight_check(2_000_000);
}
