//! The host reference renderer against Mitsuba 3: the committed 64x64 images of the embedded
//! Cornell box and of the bunny (`kernels/scenes/*mitsuba-64x64-16384spp.exr`) were rendered
//! by `kernels/mitsuba/render_mitsuba.py` (box filter, RGB, face normals, max depth 5); this
//! test renders ours and checks agreement within Monte Carlo noise (`common::agrees_with_mitsuba`).

mod common;

use common::{Mitsuba, agrees_with_mitsuba, bunny};
use machrt_kernels::scene::Scene;

#[test]
fn reference_agrees_with_mitsuba_within_noise() {
    agrees_with_mitsuba("cornell", Scene::default_scene(), Mitsuba::Cornell);
}

#[test]
fn the_bunny_agrees_with_mitsuba_within_noise() {
    let Some(b) = bunny() else { return };
    agrees_with_mitsuba("bunny", b, Mitsuba::Bunny);
}
