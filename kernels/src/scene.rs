//! Scene files: strict TOML naming an OBJ, a camera, the image and optional lights, material
//! overrides, BVH and treelet settings. Every unknown or unused key is an error with
//! file:line:col. The Cornell box is embedded so everything runs on a fresh machine.

use crate::mesh::{Disk, Material, Mesh, TextSource, load_obj};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Name shown for the embedded default scene.
pub const DEFAULT_SCENE_NAME: &str = "(embedded) cornell-box.toml";

const DEFAULT_TOML: &str = include_str!("../scenes/cornell-box/cornell-box.toml");
const DEFAULT_OBJ: &str = include_str!("../scenes/cornell-box/CornellBox-Original.obj");
const DEFAULT_MTL: &str = include_str!("../scenes/cornell-box/CornellBox-Original.mtl");

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    /// The main OBJ; a scene of generated geometry alone may leave it out.
    obj: Option<String>,
    camera: CameraFile,
    image: ImageFile,
    #[serde(default)]
    bvh: BvhFile,
    #[serde(default)]
    treelets: TreeletFile,
    #[serde(default, rename = "light")]
    lights: Vec<LightFile>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialOverride>,
    /// More OBJs placed in the scene (the dragon in the Cornell box or in Sponza).
    #[serde(default, rename = "object")]
    objects: Vec<ObjectFile>,
    /// Generated geometry (`generate.rs`).
    #[serde(default)]
    generate: Vec<crate::generate::SphereField>,
}

/// An OBJ added to the scene, scaled then moved.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    obj: String,
    #[serde(default = "unit_scale")]
    scale: f32,
    #[serde(default)]
    translate: [f32; 3],
}

fn unit_scale() -> f32 {
    1.0
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    position: [f32; 3],
    look_at: [f32; 3],
    up: [f32; 3],
    fov: f32,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct ImageFile {
    width: u32,
    height: u32,
    spp: u32,
    max_depth: u32,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields, default)]
struct BvhFile {
    leaf_size: u32,
    bins: u32,
}

impl Default for BvhFile {
    fn default() -> Self {
        BvhFile { leaf_size: 4, bins: 16 }
    }
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields, default)]
struct TreeletFile {
    size: u32,
}

impl Default for TreeletFile {
    fn default() -> Self {
        TreeletFile { size: 64 * 1024 }
    }
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct LightFile {
    vertices: Vec<[f32; 3]>,
    radiance: [f32; 3],
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct MaterialOverride {
    kd: Option<[f32; 3]>,
    ke: Option<[f32; 3]>,
}

/// A pinhole camera: horizontal field of view in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: [f32; 3],
    pub look_at: [f32; 3],
    pub up: [f32; 3],
    pub fov: f32,
}

/// The largest image side (pixels) a scene file or `--res` may ask for.
pub const MAX_IMAGE_SIDE: u32 = 16384;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub max_depth: u32,
}

impl ImageSettings {
    /// Whether a `width` x `height` image is one the renderer takes (1..=MAX_IMAGE_SIDE each way).
    pub fn size_ok(width: u32, height: u32) -> bool {
        (1..=MAX_IMAGE_SIDE).contains(&width) && (1..=MAX_IMAGE_SIDE).contains(&height)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildSettings {
    /// Most triangles in one BVH leaf.
    pub leaf_size: u32,
    /// SAH bins per axis.
    pub bins: u32,
    /// Treelet capacity in bytes.
    pub treelet_bytes: u32,
}

/// A loaded scene, ready for the BVH builder and the renderers.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub mesh: Mesh,
    pub camera: Camera,
    pub image: ImageSettings,
    pub build: BuildSettings,
}

impl Scene {
    /// The box around the scene's triangles and camera, in binary64.
    fn extent(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = self.camera.position.map(f64::from);
        let mut hi = lo;
        for v in self.mesh.triangles.iter().flatten() {
            for i in 0..3 {
                lo[i] = lo[i].min(f64::from(v[i]));
                hi[i] = hi[i].max(f64::from(v[i]));
            }
        }
        (lo, hi)
    }

    /// How far the scene reaches across: the largest extent of the box around its triangles
    /// and its camera. The secondary-ray origin offset is relative to it
    /// (`machrt_isa::intersect::origin_step`).
    pub fn size(&self) -> f64 {
        let (lo, hi) = self.extent();
        (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max)
    }

    /// Moves a scene that lies far from the origin back to it, exactly, and returns the shift
    /// subtracted from every position (zero on an axis where the scene is near the origin).
    ///
    /// Far from the origin a binary32 coordinate is coarse: a hit point there is only known to
    /// half a unit in its last place, and the offset that keeps secondary rays off their
    /// surface must be that coarse too, which leaks light into fine detail. The shift is a
    /// whole multiple of the scene's power-of-two size and is made only on an axis where the
    /// scene's centre lies at least twice that size from the origin, so every shifted
    /// coordinate is exact (each is a multiple of its old unit in the last place, and no larger
    /// than the size): the scene is the same scene, only its coordinates gained precision.
    /// The image is then the one the file's own coordinates give wherever the scene sits.
    pub fn recentre(&mut self) -> [f64; 3] {
        let (lo, hi) = self.extent();
        let unit = machrt_isa::intersect::size_power_of_two(self.size());
        let mut shift = [0.0f64; 3];
        for i in 0..3 {
            let centre = (lo[i] + hi[i]) / 2.0;
            if centre.abs() >= 2.0 * unit {
                shift[i] = (centre / unit).round() * unit;
            }
        }
        // Exact by construction; checked anyway, axis by axis, so a shift can never round.
        let exact = |x: f32, s: f64| f64::from((f64::from(x) - s) as f32) + s == f64::from(x);
        for i in 0..3 {
            let s = shift[i];
            let fits = exact(self.camera.position[i], s)
                && exact(self.camera.look_at[i], s)
                && self.mesh.triangles.iter().flatten().all(|v| exact(v[i], s));
            if !fits {
                shift[i] = 0.0;
            }
        }
        if shift != [0.0; 3] {
            let moved = |v: [f32; 3]| [0, 1, 2].map(|i| (f64::from(v[i]) - shift[i]) as f32);
            for t in &mut self.mesh.triangles {
                *t = t.map(moved);
            }
            self.camera.position = moved(self.camera.position);
            self.camera.look_at = moved(self.camera.look_at);
        }
        shift
    }
}

/// A scene file problem, with where it is.
#[derive(Debug, thiserror::Error)]
#[error("{location}: error: {message}")]
pub struct SceneError {
    pub location: String,
    pub message: String,
}

/// A triangle's area (binary64, so that a tiny light is not taken for none).
fn triangle_area(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> f64 {
    let (a, b, c) =
        (glam::DVec3::from(a.map(f64::from)), glam::DVec3::from(b.map(f64::from)), glam::DVec3::from(c.map(f64::from)));
    0.5 * (b - a).cross(c - a).length()
}

fn err(location: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError { location: location.into(), message: message.into() }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Reads the embedded scene from memory and everything else from disk.
struct Embedded;

impl TextSource for Embedded {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        match path.file_name().and_then(|n| n.to_str()) {
            Some("CornellBox-Original.obj") => Ok(DEFAULT_OBJ.to_string()),
            Some("CornellBox-Original.mtl") => Ok(DEFAULT_MTL.to_string()),
            _ => Err(std::io::Error::new(std::io::ErrorKind::NotFound, "not part of the embedded scene")),
        }
    }
}

impl Scene {
    /// The embedded Cornell box.
    pub fn default_scene() -> Scene {
        Scene::parse(DEFAULT_SCENE_NAME, DEFAULT_TOML, Path::new(""), &Embedded).expect("the embedded scene is valid")
    }

    /// Loads a scene file; paths inside it are relative to its folder.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| err(&name, format!("cannot read the scene file: {e}")))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Scene::parse(&name, &text, &dir, &Disk)
    }

    fn parse(name: &str, text: &str, dir: &Path, src: &dyn TextSource) -> Result<Scene, SceneError> {
        let file: SceneFile = toml::from_str(text).map_err(|e| {
            let (l, c) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            err(format!("{name}:{l}:{c}"), e.message().trim_end().to_string())
        })?;
        // Values are checked here; the spans of their keys come from a second, untyped read.
        let at = |key: &str| -> String {
            let doc = toml::de::DeTable::parse(text);
            let span = doc.ok().and_then(|d| {
                let d = d.get_ref();
                let mut parts = key.split('.');
                let first = parts.next()?;
                let mut item = d.get(first)?;
                for p in parts {
                    // A number steps into an array of tables (`generate.0.count`).
                    item = match p.parse::<usize>() {
                        Ok(i) => item.get_ref().as_array()?.get(i)?,
                        Err(_) => item.get_ref().as_table()?.get(p)?,
                    };
                }
                Some(item.span())
            });
            match span {
                Some(s) => {
                    let (l, c) = line_col(text, s.start);
                    format!("{name}:{l}:{c}")
                }
                None => name.to_string(),
            }
        };
        let c = &file.camera;
        for (k, v) in [("camera.position", c.position), ("camera.look_at", c.look_at), ("camera.up", c.up)] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(err(at(k), format!("`{k}` must be finite numbers")));
            }
        }
        if !(c.fov > 0.0 && c.fov < 180.0) {
            return Err(err(
                at("camera.fov"),
                format!("`camera.fov` is {}; a horizontal field of view is in (0, 180) degrees", c.fov),
            ));
        }
        // In binary64 and relative to the vectors' lengths, so a scene of any scale is judged
        // alike: parallel means within a millionth of a radian.
        let (p, l, u) = (c.position.map(f64::from), c.look_at.map(f64::from), c.up.map(f64::from));
        let view = [l[0] - p[0], l[1] - p[1], l[2] - p[2]];
        let cross = [view[1] * u[2] - view[2] * u[1], view[2] * u[0] - view[0] * u[2], view[0] * u[1] - view[1] * u[0]];
        let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if view.iter().all(|v| *v == 0.0) {
            return Err(err(at("camera.look_at"), "`camera.look_at` equals `camera.position`"));
        }
        if len(cross) <= 1e-6 * len(view) * len(u) {
            return Err(err(at("camera.up"), "`camera.up` is zero or parallel to the view direction"));
        }
        let im = &file.image;
        if !ImageSettings::size_ok(im.width, im.height) {
            return Err(err(
                at("image"),
                format!("image size {}x{} is out of range: 1..={MAX_IMAGE_SIDE} each way", im.width, im.height),
            ));
        }
        if im.spp == 0 {
            return Err(err(at("image.spp"), "`image.spp` must be at least 1"));
        }
        if !(1..=64).contains(&im.max_depth) {
            return Err(err(at("image.max_depth"), format!("`image.max_depth` is {}; allowed 1..=64", im.max_depth)));
        }
        if !(1..=16).contains(&file.bvh.leaf_size) {
            return Err(err(at("bvh.leaf_size"), format!("`bvh.leaf_size` is {}; allowed 1..=16", file.bvh.leaf_size)));
        }
        if !(2..=64).contains(&file.bvh.bins) {
            // the builder's bin arrays hold 64
            return Err(err(at("bvh.bins"), format!("`bvh.bins` is {}; allowed 2..=64", file.bvh.bins)));
        }
        if !(4096..=1 << 20).contains(&file.treelets.size) {
            return Err(err(
                at("treelets.size"),
                format!("`treelets.size` is {} bytes; allowed 4096..=1048576 (4 KB to 1 MB)", file.treelets.size),
            ));
        }
        let mut mesh = match &file.obj {
            Some(obj) => {
                let obj_path: PathBuf = dir.join(obj);
                load_obj(&obj_path, src).map_err(|e| err(at("obj"), e.to_string()))?
            }
            None if file.generate.is_empty() => {
                return Err(err(name, "the scene has no geometry: give `obj`, or at least one [[generate]]"));
            }
            None => Mesh::default(),
        };
        let mut generated = 0;
        for (i, g) in file.generate.iter().enumerate() {
            let here = |key: &str| format!("{} (generate {})", at(&format!("generate.{i}.{key}")), i + 1);
            if let Err((key, message)) = g.check() {
                return Err(err(here(key), message));
            }
            generated += g.triangles();
            if generated > crate::generate::MAX_GENERATED_TRIANGLES {
                return Err(err(
                    here("count"),
                    format!(
                        "the [[generate]] entries make {generated} triangles so far; at most {} in a scene",
                        crate::generate::MAX_GENERATED_TRIANGLES
                    ),
                ));
            }
            let id = mesh.materials.len() as u32;
            mesh.materials.push(Material { name: format!("(generate {})", i + 1), kd: g.kd, ke: [0.0; 3] });
            let tris = g.build();
            mesh.material.extend(std::iter::repeat_n(id, tris.len()));
            mesh.triangles.extend(tris);
        }
        for (i, o) in file.objects.iter().enumerate() {
            let here = || format!("{} (object {})", at("object"), i + 1);
            if !(o.scale.is_finite() && o.scale > 0.0) || o.translate.iter().any(|v| !v.is_finite()) {
                return Err(err(here(), "an object's scale must be a positive number and its translate finite"));
            }
            let more = load_obj(&dir.join(&o.obj), src).map_err(|e| err(here(), e.to_string()))?;
            let base = mesh.materials.len() as u32;
            mesh.materials.extend(more.materials);
            for (tri, m) in more.triangles.iter().zip(&more.material) {
                let (scale, offset) = (o.scale, glam::Vec3::from_array(o.translate));
                mesh.triangles.push(tri.map(|v| (glam::Vec3::from_array(v) * scale + offset).to_array()));
                mesh.material.push(base + m);
            }
        }
        for (mname, o) in &file.materials {
            let key = format!("materials.{mname}");
            let Some(m) = mesh.materials.iter_mut().find(|m| m.name == *mname) else {
                let names: Vec<&str> = mesh.materials.iter().map(|m| m.name.as_str()).collect();
                return Err(err(
                    at(&key),
                    format!("material override `{mname}` names no material of the OBJ (it has: {})", names.join(", ")),
                ));
            };
            for v in o.kd.iter().chain(o.ke.iter()).flatten() {
                if !v.is_finite() || *v < 0.0 {
                    return Err(err(at(&key), "colours must be finite and not negative"));
                }
            }
            if let Some(kd) = o.kd {
                if kd.iter().any(|&v| v > 1.0) {
                    return Err(err(at(&key), "kd above 1: a diffuse surface reflects at most what it receives"));
                }
                m.kd = kd;
            }
            if let Some(ke) = o.ke {
                m.ke = ke;
            }
        }
        for (i, l) in file.lights.iter().enumerate() {
            let here = || format!("{} (light {})", at("light"), i + 1);
            if !(l.vertices.len() == 3 || l.vertices.len() == 4) {
                return Err(err(here(), format!("a light has 3 or 4 vertices, not {}", l.vertices.len())));
            }
            if l.vertices.iter().flatten().chain(&l.radiance).any(|v| !v.is_finite())
                || l.radiance.iter().any(|v| *v < 0.0)
            {
                return Err(err(here(), "light vertices must be finite and radiance not negative"));
            }
            let v = &l.vertices;
            let tris: &[[usize; 3]] = if v.len() == 4 { &[[0, 1, 2], [0, 2, 3]] } else { &[[0, 1, 2]] };
            if tris.iter().any(|t| triangle_area(v[t[0]], v[t[1]], v[t[2]]) == 0.0) {
                return Err(err(here(), "a light's vertices span no area (they coincide or lie on a line)"));
            }
            let id = mesh.materials.len() as u32;
            mesh.materials.push(Material { name: format!("(light {})", i + 1), kd: [0.0; 3], ke: l.radiance });
            mesh.triangles.push([v[0], v[1], v[2]]);
            mesh.material.push(id);
            if v.len() == 4 {
                mesh.triangles.push([v[0], v[2], v[3]]);
                mesh.material.push(id);
            }
        }
        let lit_area: f64 = mesh
            .triangles
            .iter()
            .zip(&mesh.material)
            .filter(|(_, m)| mesh.materials[**m as usize].is_emitter())
            .map(|(t, _)| triangle_area(t[0], t[1], t[2]))
            .sum();
        if mesh.materials.iter().any(Material::is_emitter) && lit_area == 0.0 {
            return Err(err(name, "the scene's emitting triangles span no area: no light can be sampled"));
        }
        if !mesh.materials.iter().any(Material::is_emitter) {
            return Err(err(
                name,
                "the scene has no light: give a material Ke in the MTL, a [materials.NAME] ke override, or a [[light]]",
            ));
        }
        Ok(Scene {
            name: name.to_string(),
            mesh,
            camera: Camera { position: c.position, look_at: c.look_at, up: c.up, fov: c.fov },
            image: ImageSettings { width: im.width, height: im.height, spp: im.spp, max_depth: im.max_depth },
            build: BuildSettings {
                leaf_size: file.bvh.leaf_size,
                bins: file.bvh.bins,
                treelet_bytes: file.treelets.size,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Scene;
    use proptest::prelude::*;

    fn moved(by: [f32; 3]) -> Scene {
        let mut s = Scene::default_scene();
        let map = |v: [f32; 3]| [v[0] + by[0], v[1] + by[1], v[2] + by[2]];
        for t in &mut s.mesh.triangles {
            *t = t.map(map);
        }
        s.camera.position = map(s.camera.position);
        s.camera.look_at = map(s.camera.look_at);
        s
    }

    #[test]
    fn a_scene_near_the_origin_stays_where_it_is() {
        let mut s = Scene::default_scene();
        let before = s.mesh.triangles.clone();
        assert_eq!(s.recentre(), [0.0; 3]);
        assert_eq!(s.mesh.triangles, before);
    }

    #[test]
    fn a_far_scene_comes_back_to_the_origin() {
        let mut s = moved([20_000.0, 0.0, -5_000.0]);
        let shift = s.recentre();
        assert!(shift[0] > 19_000.0 && shift[1] == 0.0 && shift[2] < -4_000.0, "{shift:?}");
        assert!(s.mesh.triangles.iter().flatten().all(|v| v[0].abs() < 16.0 && v[2].abs() < 16.0));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(64)))]
        /// Recentring never rounds: every moved coordinate plus the shift is the file's.
        #[test]
        fn recentring_is_exact(x in -1e7f32..1e7, y in -1e7f32..1e7, z in -1e7f32..1e7, k in -6i32..6) {
            let mut s = moved([x, y, z]);
            let scale = 2f32.powi(k) * 1.37;
            for t in &mut s.mesh.triangles {
                *t = t.map(|v| v.map(|c| c * scale));
            }
            s.camera.position = s.camera.position.map(|c| c * scale);
            s.camera.look_at = s.camera.look_at.map(|c| c * scale);
            let before = s.clone();
            let shift = s.recentre();
            // Exact by construction: far from the origin (the box is about 4.4 across with its
            // camera) the shift is always made, never dropped by the check.
            for (i, c) in [x, y, z].iter().enumerate() {
                prop_assert!(c.abs() < 100.0 || shift[i] != 0.0, "axis {} not recentred: {:?}", i, shift);
            }
            let points = s.mesh.triangles.iter().flatten().chain([&s.camera.position]);
            let was = before.mesh.triangles.iter().flatten().chain([&before.camera.position]);
            for (a, b) in points.zip(was) {
                for ((a, b), s) in a.iter().zip(b).zip(shift) {
                    prop_assert_eq!(f64::from(*a) + s, f64::from(*b));
                }
            }
        }
    }
}
