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
    obj: String,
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
                    item = item.get_ref().as_table()?.get(p)?;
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
        let view = [c.look_at[0] - c.position[0], c.look_at[1] - c.position[1], c.look_at[2] - c.position[2]];
        let cross = [
            view[1] * c.up[2] - view[2] * c.up[1],
            view[2] * c.up[0] - view[0] * c.up[2],
            view[0] * c.up[1] - view[1] * c.up[0],
        ];
        if view.iter().all(|v| *v == 0.0) {
            return Err(err(at("camera.look_at"), "`camera.look_at` equals `camera.position`"));
        }
        if cross.iter().all(|v| v.abs() < 1e-12) {
            return Err(err(at("camera.up"), "`camera.up` is parallel to the view direction"));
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
        let obj_path: PathBuf = dir.join(&file.obj);
        let mut mesh = load_obj(&obj_path, src).map_err(|e| err(at("obj"), e.to_string()))?;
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
