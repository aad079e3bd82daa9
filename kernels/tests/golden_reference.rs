//! Pins the reference renderer, which is the kernels' executable specification: a change to
//! any of its binary32 operations changes this frame's bits. Refresh (after checking the
//! change is meant, and the Mitsuba test still passes) with `MACHRT_BLESS=1 cargo test`.

use machrt_kernels::render::{RayCounts, render};
use machrt_kernels::scene::Scene;

fn fnv64(words: impl Iterator<Item = u32>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for w in words {
        for b in w.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

#[test]
fn the_reference_frame_is_pinned() {
    let mut s = Scene::default_scene();
    s.image.width = 32;
    s.image.height = 32;
    let p = machrt_kernels::prepare(s).unwrap();
    let f = render(&p.image, 4, 2, &RayCounts::default(), None);
    let got = format!("{:016x}\n", fnv64(f.rgb.iter().map(|v| v.to_bits())));
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/cornell-32x32-4spp.fnv64");
    if std::env::var_os("MACHRT_BLESS").is_some() {
        std::fs::write(path, &got).unwrap();
    }
    let want = std::fs::read_to_string(path).unwrap_or_default();
    assert_eq!(got, want, "the reference frame changed; if that is intended, refresh with MACHRT_BLESS=1");
}
