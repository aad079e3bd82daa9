//! The committed scene files for the data in ../shared/scenes load and build; each test skips
//! with a message when that folder is absent.

use machrt_kernels::scene::Scene;
use std::path::Path;

fn check(file: &str, triangles: usize) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(file);
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/scenes");
    if !shared.is_dir() {
        eprintln!("{file}: skipped, ../shared/scenes is absent");
        return;
    }
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    // Plus the two triangles of the scene file's quad light.
    assert_eq!(scene.mesh.triangles.len(), triangles + 2, "{file}");
    let p = machrt_kernels::prepare(scene).unwrap();
    println!("{}", p.report());
    assert!(p.bvh.stats.sah_cost > 1.0 && p.treelets.treelets.len() > 1);
}

#[test]
fn bunny() {
    check("bunny.toml", 69_451);
}

#[test]
fn sponza() {
    check("sponza.toml", 66_454);
}

#[test]
fn dragon() {
    check("dragon.toml", 871_414);
}

#[test]
fn dragon_in_sponza() {
    check("dragon-sponza.toml", 66_454 + 871_414);
}

#[test]
fn dragon_in_the_cornell_box() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dragon-box.toml");
    if !Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/scenes").is_dir() {
        eprintln!("dragon-box.toml: skipped, ../shared/scenes is absent");
        return;
    }
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let boxed = Scene::default_scene();
    assert_eq!(scene.mesh.triangles.len(), boxed.mesh.triangles.len() + 871_414);
}
