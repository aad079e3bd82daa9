//! The scene pipeline: strict scene files, OBJ checks, BVH and treelet invariants, and the
//! memory image read back byte by byte.

use machrt_kernels::bvh::{Child, build};
use machrt_kernels::layout::{META_CROSS, META_EMPTY};
use machrt_kernels::scene::Scene;
use machrt_kernels::treelet::form;
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().join("target/test-scratch/pipeline").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CUBE_OBJ: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl lamp\nf 1 2 3\nf 1 3 4\n";
const MTL: &str = "newmtl lamp\nKd 0.5 0.5 0.5\nKe 1 1 1\n";
const TOML: &str = "obj = \"m.obj\"\n[camera]\nposition = [0.5, 0.5, 3.0]\nlook_at = [0.5, 0.5, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40.0\n[image]\nwidth = 8\nheight = 8\nspp = 1\nmax_depth = 5\n";

fn scene_with(name: &str, toml: &str, obj: &str, mtl: &str) -> Result<Scene, String> {
    let d = dir(name);
    std::fs::write(d.join("s.toml"), toml).unwrap();
    std::fs::write(d.join("m.obj"), obj).unwrap();
    std::fs::write(d.join("m.mtl"), mtl).unwrap();
    Scene::load(&d.join("s.toml")).map_err(|e| e.to_string())
}

#[test]
fn scene_files_are_strict() {
    assert!(scene_with("ok", TOML, CUBE_OBJ, MTL).is_ok());
    let e = scene_with("unknown", &TOML.replace("fov = 40.0", "fov = 40.0\nfocus = 2.0"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("s.toml:7:1") && e.contains("unknown field `focus`"), "{e}");
    let e = scene_with("fov", &TOML.replace("fov = 40.0", "fov = 190.0"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("s.toml:6:7") && e.contains("(0, 180)"), "{e}");
    let e = scene_with("missing", &TOML.replace("m.obj", "nope.obj"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("s.toml:1:7") && e.contains("nope.obj: cannot read"), "{e}");
    let e = scene_with("type", &TOML.replace("width = 8", "width = \"8\""), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("s.toml:8:9"), "{e}");
    let e =
        scene_with("override", &format!("{TOML}[materials.floor]\nkd = [1.0, 0.0, 0.0]\n"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("material override `floor` names no material") && e.contains("lamp"), "{e}");
    let e = scene_with("treelet", &format!("{TOML}[treelets]\nsize = 100\n"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("4096..=1048576"), "{e}");
    let e = scene_with("dark", TOML, CUBE_OBJ, "newmtl lamp\nKd 0.5 0.5 0.5\n").unwrap_err();
    assert!(e.contains("no light"), "{e}");
    // Materials that gain energy, lights without area.
    let e = scene_with("bright", TOML, CUBE_OBJ, "newmtl lamp\nKd 1.5 0.5 0.5\nKe 1 1 1\n").unwrap_err();
    assert!(e.contains("m.mtl") || e.contains("m.obj"), "{e}");
    assert!(e.contains("Kd above 1"), "{e}");
    let e =
        scene_with("brighter", &format!("{TOML}[materials.lamp]\nkd = [0.5, 1.01, 0.5]\n"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("kd above 1"), "{e}");
    let line =
        "[[light]]\nvertices = [[0.0, 2.0, 0.0], [1.0, 2.0, 0.0], [2.0, 2.0, 0.0]]\nradiance = [1.0, 1.0, 1.0]\n";
    let e = scene_with("line-light", &format!("{TOML}{line}"), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("light 1") && e.contains("span no area"), "{e}");
    let flat = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 2 0 0\nusemtl lamp\nf 1 2 3\n";
    let e = scene_with("flat-lamp", TOML, flat, MTL).unwrap_err();
    assert!(e.contains("span no area"), "{e}");
}

#[test]
fn bad_meshes_are_errors() {
    let e = scene_with("index", TOML, &CUBE_OBJ.replace("f 1 3 4", "f 1 3 9"), MTL).unwrap_err();
    assert!(e.contains("m.obj") && (e.contains("not a valid OBJ") || e.contains("does not exist")), "{e}");
    let e = scene_with("nan", TOML, &CUBE_OBJ.replace("v 1 1 0", "v 1 nan 0"), MTL).unwrap_err();
    assert!(e.contains("m.obj") && e.contains("line 4") && e.contains("non-finite"), "{e}");
    let e = scene_with("empty", TOML, "v 0 0 0\n", MTL).unwrap_err();
    assert!(e.contains("has no triangles"), "{e}");
    let e = scene_with("mtl", TOML, &CUBE_OBJ.replace("m.mtl", "gone.mtl"), MTL).unwrap_err();
    assert!(e.contains("gone.mtl"), "{e}");
    // A colour with two numbers (which the OBJ library would panic on) is an error with its line.
    let e = scene_with("short", TOML, CUBE_OBJ, "newmtl white\nKd 0.5 0.5\n").unwrap_err();
    assert!(e.contains("m.mtl") && e.contains("line 2") && e.contains("three numbers"), "{e}");
}

fn check_bvh(tris: &[[[f32; 3]; 3]], leaf: u32) {
    let bvh = build(tris, leaf, 16);
    let mut seen = vec![0u32; tris.len()];
    let mut stack = vec![0u32];
    while let Some(n) = stack.pop() {
        let node = &bvh.nodes[n as usize];
        for (c, b) in node.child.iter().zip(&node.bounds) {
            match *c {
                Child::Node(k) => {
                    let kb = bvh.nodes[k as usize].bounds;
                    for child_box in kb {
                        if child_box.min[0].is_finite() {
                            for a in 0..3 {
                                assert!(b.min[a] <= child_box.min[a] && child_box.max[a] <= b.max[a]);
                            }
                        }
                    }
                    stack.push(k);
                }
                Child::Leaf { first, count } => {
                    assert!(count <= leaf);
                    for j in first..first + count {
                        let t = bvh.order[j as usize] as usize;
                        seen[t] += 1;
                        for p in &tris[t] {
                            for (a, v) in p.iter().enumerate() {
                                assert!(b.min[a] <= *v && *v <= b.max[a], "a leaf box holds its triangles");
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(seen.iter().all(|&s| s == 1), "every triangle in exactly one leaf");
    // Treelets partition the nodes and respect the capacity.
    for cap in [4096u32, 65536] {
        let tl = form(&bvh, cap);
        let mut owner = vec![u32::MAX; bvh.nodes.len()];
        for (i, t) in tl.treelets.iter().enumerate() {
            assert!(t.bytes <= cap || t.nodes.len() == 1);
            for &n in &t.nodes {
                assert_eq!(owner[n as usize], u32::MAX, "a node in two treelets");
                owner[n as usize] = i as u32;
            }
            for &c in &t.children {
                assert_eq!(tl.treelets[c as usize].parent, Some(i as u32));
            }
        }
        assert!(owner.iter().all(|&o| o != u32::MAX));
        assert_eq!(owner, tl.of_node);
        assert_eq!(tl.of_node[0], 0);
    }
}

#[test]
fn bvh_and_treelet_invariants() {
    let mut tris = Vec::new();
    let mut s = 1u32;
    let mut r = || {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (s >> 8) as f32 / 16_777_216.0
    };
    for _ in 0..3000 {
        let (x, y, z) = (r() * 10.0, r() * 10.0, r() * 10.0);
        tris.push([[x, y, z], [x + r() * 0.3, y, z], [x, y + r() * 0.3, z + r() * 0.1]]);
    }
    check_bvh(&tris, 4);
    check_bvh(&tris, 1);
    check_bvh(&tris[..1], 4);
    check_bvh(&tris[..3], 4);
    // Coincident triangles: the builder splits the list, never loops.
    check_bvh(&vec![tris[0]; 100], 4);
}

#[test]
fn the_memory_image_reads_back() {
    let p = machrt_kernels::prepare(Scene::default_scene()).unwrap();
    let lb = &p.image.launch;
    let u = |b: &[u8], o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let f = |b: &[u8], o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    assert_eq!(u(lb, 0), 0x4c54_524d);
    assert_eq!((u(lb, 8), u(lb, 12), u(lb, 0x10), u(lb, 0x14)), (256, 256, 1, 5));
    assert_eq!(u(lb, 0x68) as usize, p.scene.mesh.triangles.len());
    let base = machrt_isa::memmap::SCENE_BASE;
    let img = &p.image.scene;
    // Walk the BVH from the root through the image alone and collect every primitive.
    let mut prims = Vec::new();
    let mut stack = vec![u(lb, 0x60)];
    while let Some(addr) = stack.pop() {
        let o = (addr - base) as usize;
        for k in 0..2 {
            let (r, meta) = (u(img, o + 48 + 4 * k), u(img, o + 56 + 4 * k));
            if meta == META_EMPTY {
                continue;
            }
            if meta == 0 || meta & META_CROSS != 0 {
                stack.push(r);
            } else {
                for j in 0..meta {
                    let t = (r - base + j * 48) as usize;
                    let prim = u(img, t + 36);
                    let tri = p.scene.mesh.triangles[prim as usize];
                    assert_eq!(f(img, t), tri[0][0]);
                    assert_eq!(f(img, t + 32), tri[2][2]);
                    prims.push(prim);
                }
            }
        }
    }
    prims.sort();
    assert_eq!(prims, (0..p.scene.mesh.triangles.len() as u32).collect::<Vec<_>>());
    // The light table: the Cornell box has one quad light of two triangles.
    assert_eq!(u(lb, 0x84), 2);
    let area = f(lb, 0x88);
    assert!((area - 0.47 * 0.38).abs() < 0.01, "light area {area}");
}

#[test]
fn sincos_polynomial_is_accurate() {
    let mut worst = 0.0f64;
    for i in 0..100_000 {
        let u = i as f32 / 100_000.0;
        let (s, c) = machrt_kernels::render::sincos_2pi(u);
        let a = 2.0 * std::f64::consts::PI * f64::from(u);
        worst = worst.max((f64::from(s) - a.sin()).abs()).max((f64::from(c) - a.cos()).abs());
    }
    assert!(worst < 3e-7, "max error {worst}");
}

fn small_scene(width: u32, height: u32, spp: u32) -> machrt_kernels::Prepared {
    let mut s = Scene::default_scene();
    s.image.width = width;
    s.image.height = height;
    s.image.spp = spp;
    machrt_kernels::prepare(s).unwrap()
}

#[test]
fn reference_images_do_not_depend_on_the_thread_count() {
    use machrt_kernels::render::{RayCounts, render};
    let p = small_scene(24, 16, 2);
    let one = render(&p.image, 2, 1, &RayCounts::default(), None);
    let three = render(&p.image, 2, 3, &RayCounts::default(), None);
    assert_eq!(
        one.rgb.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        three.rgb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert!(one.rgb.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(one.rgb.iter().any(|v| *v > 0.0));
}

/// A camera inside a closed box whose every face emits exactly 1 and reflects nothing: every
/// pixel must be exactly 1 (camera rays see emission with weight 1; nothing else adds).
#[test]
fn an_emitting_box_seen_from_inside_is_exactly_one() {
    let obj = "mtllib m.mtl\nusemtl glow\n\
        v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
        f 1 2 3 4\nf 8 7 6 5\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n";
    let toml = TOML
        .replace("position = [0.5, 0.5, 3.0]", "position = [0.1, 0.2, 0.3]")
        .replace("look_at = [0.5, 0.5, 0.0]", "look_at = [0.0, 0.0, -1.0]");
    let s = scene_with("glowbox", &toml, obj, "newmtl glow\nKd 0 0 0\nKe 1 1 1\n").unwrap();
    let p = machrt_kernels::prepare(s).unwrap();
    let f = machrt_kernels::render::render(&p.image, 3, 2, &Default::default(), None);
    assert!(f.rgb.iter().all(|v| *v == 1.0), "{:?}", &f.rgb[..12]);
}

#[test]
fn objects_are_added_scaled_then_moved() {
    let with = |extra: &str| scene_with("objects", &format!("{TOML}{extra}"), CUBE_OBJ, MTL);
    let s = with("[[object]]\nobj = \"m.obj\"\nscale = 2.0\ntranslate = [10.0, 0.0, -1.0]\n").unwrap();
    assert_eq!(s.mesh.triangles.len(), 4);
    // The second copy's vertex (1, 1, 0) is at (12, 2, -1), with its own copy of the material.
    assert_eq!(s.mesh.triangles[2][2], [12.0, 2.0, -1.0]);
    assert_eq!((s.mesh.materials.len(), s.mesh.material[3]), (2, 1));
    let e = with("[[object]]\nobj = \"m.obj\"\nscale = 0.0\n").unwrap_err();
    assert!(e.contains("(object 1)") && e.contains("scale"), "{e}");
    let e = with("[[object]]\nobj = \"gone.obj\"\n").unwrap_err();
    assert!(e.contains("(object 1)") && e.contains("gone.obj: cannot read"), "{e}");
    let e = with("[[object]]\nobj = \"m.obj\"\nrotate = 1.0\n").unwrap_err();
    assert!(e.contains("unknown field `rotate`"), "{e}");
}

#[test]
fn generated_spheres_stand_alone_or_join_an_obj() {
    let field = "[[generate]]\nkind = \"spheres\"\ncount = 3\nsubdivisions = 1\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\nradius = [0.1, 0.2]\nkd = [0.5, 0.5, 0.5]\n";
    let s = scene_with("gen-obj", &format!("{TOML}{field}"), CUBE_OBJ, MTL).unwrap();
    assert_eq!(s.mesh.triangles.len(), 2 + 3 * 80);
    assert_eq!(s.mesh.materials.last().map(|m| m.kd), Some([0.5; 3]));
    // Without an OBJ, with a light of its own.
    let light =
        "[[light]]\nvertices = [[0.0, 2.0, 0.0], [1.0, 2.0, 0.0], [1.0, 2.0, 1.0]]\nradiance = [1.0, 1.0, 1.0]\n";
    let alone = format!("{}{field}{light}", TOML.replace("obj = \"m.obj\"\n", ""));
    let s = scene_with("gen-alone", &alone, CUBE_OBJ, MTL).unwrap();
    assert_eq!(s.mesh.triangles.len(), 3 * 80 + 1);
    let e = scene_with("gen-none", &TOML.replace("obj = \"m.obj\"\n", ""), CUBE_OBJ, MTL).unwrap_err();
    assert!(e.contains("no geometry"), "{e}");
    let e = scene_with(
        "gen-bad",
        &format!("{TOML}{}", field.replace("subdivisions = 1", "subdivisions = 9")),
        CUBE_OBJ,
        MTL,
    )
    .unwrap_err();
    assert!(e.contains("s.toml:15:16 (generate 1)") && e.contains("`subdivisions` is 9; allowed 0..=6"), "{e}");
    let e = scene_with("gen-kind", &format!("{TOML}{}", field.replace("\"spheres\"", "\"cubes\"")), CUBE_OBJ, MTL)
        .unwrap_err();
    assert!(e.contains("unknown variant `cubes`"), "{e}");
}
