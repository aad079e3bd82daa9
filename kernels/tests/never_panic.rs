//! Scene files and OBJ/MTL text of any content give a result or an error, never a panic.

use machrt_kernels::scene::Scene;
use proptest::prelude::*;

fn scratch() -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/test-scratch/never-panic");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn obj_line() -> impl Strategy<Value = String> {
    prop_oneof![
        (any::<f32>(), any::<f32>(), any::<f32>()).prop_map(|(a, b, c)| format!("v {a} {b} {c}")),
        prop::collection::vec(-12i32..12, 0..6)
            .prop_map(|v| format!("f {}", v.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" "))),
        Just("usemtl lamp".to_string()),
        Just("mtllib m.mtl".to_string()),
        Just("vt 0 0".to_string()),
        "[ -~]{0,20}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(300)))]

    #[test]
    fn arbitrary_meshes_and_scene_files(lines in prop::collection::vec(obj_line(), 0..30), toml_junk in "[ -~\n]{0,80}", mtl in "[ -~\n]{0,60}") {
        let d = scratch();
        let obj = lines.join("\n");
        std::fs::write(d.join("m.obj"), &obj).unwrap();
        std::fs::write(d.join("m.mtl"), format!("newmtl lamp\nKe 1 1 1\n{mtl}")).unwrap();
        let good = "obj = \"m.obj\"\n[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40.0\n[image]\nwidth = 4\nheight = 4\nspp = 1\nmax_depth = 3\n";
        for text in [good.to_string(), format!("{good}{toml_junk}"), toml_junk.clone()] {
            std::fs::write(d.join("s.toml"), &text).unwrap();
            if let Ok(s) = Scene::load(&d.join("s.toml"))
                && let Ok(p) = machrt_kernels::prepare(s)
            {
                let f = machrt_kernels::render::render(&p.image, 1, 1, &Default::default(), None);
                prop_assert!(f.rgb.iter().all(|v| !v.is_nan()));
                // The wide walk on the same odd meshes: no panic, and the same image.
                let wide = machrt_kernels::render::Walk::Wide;
                let g = machrt_kernels::render::render_with(&p.image, 1, 1, &Default::default(), None, wide);
                prop_assert!(f.rgb.iter().zip(&g.rgb).all(|(a, b)| a.to_bits() == b.to_bits()));
            }
        }
    }

    /// `[[generate]]` entries of any values (NaN, infinities and the largest floats among
    /// them) give a scene that renders, or an error.
    #[test]
    fn arbitrary_generated_spheres(count in 0u32..12, subdivisions in 0u32..8, v in proptest::array::uniform8(prop_oneof![any::<f32>(), -100f32..100.0, 0f32..2.0, Just(3e38f32), Just(-3e38f32)]), kd in proptest::array::uniform3(0f32..1.0), seed in any::<u64>()) {
        let d = scratch().join("generate");
        std::fs::create_dir_all(&d).unwrap();
        let f = |x: f32| if x.is_finite() { format!("{x:?}") } else if x.is_nan() { "nan".into() } else if x > 0.0 { "inf".into() } else { "-inf".into() };
        let text = format!(
            "[[generate]]\nkind = \"spheres\"\ncount = {count}\nsubdivisions = {subdivisions}\nmin = [{}, {}, {}]\nmax = [{}, {}, {}]\nradius = [{}, {}]\nseed = {seed}\nkd = [{}, {}, {}]\n[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40.0\n[image]\nwidth = 4\nheight = 4\nspp = 1\nmax_depth = 3\n[[light]]\nvertices = [[-1.0, 2.0, -1.0], [1.0, 2.0, -1.0], [1.0, 2.0, 1.0]]\nradiance = [1.0, 1.0, 1.0]\n",
            f(v[0]), f(v[1]), f(v[2]), f(v[3]), f(v[4]), f(v[5]), f(v[6]), f(v[7]), f(kd[0]), f(kd[1]), f(kd[2])
        );
        std::fs::write(d.join("s.toml"), &text).unwrap();
        if let Ok(s) = Scene::load(&d.join("s.toml")) {
            prop_assert!(s.mesh.triangles.iter().flatten().flatten().all(|c| c.is_finite()), "{}", text);
            if let Ok(p) = machrt_kernels::prepare(s) {
                let img = machrt_kernels::render::render(&p.image, 1, 1, &Default::default(), None);
                prop_assert!(img.rgb.iter().all(|v| !v.is_nan()));
            }
        }
    }
}
