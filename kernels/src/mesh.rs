//! Triangle meshes from OBJ/MTL (through tobj), with the checks that turn bad files into
//! clear errors: unreadable files, bad indices, non-finite coordinates, no triangles.

use std::path::{Path, PathBuf};

/// A material: diffuse albedo and emitted radiance (an emitter when `ke` is not zero).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub kd: [f32; 3],
    pub ke: [f32; 3],
}

impl Material {
    pub fn is_emitter(&self) -> bool {
        self.ke.iter().any(|&v| v > 0.0)
    }
}

/// A triangle soup with one material per triangle.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub triangles: Vec<[[f32; 3]; 3]>,
    pub material: Vec<u32>,
    pub materials: Vec<Material>,
}

#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{file}: {message}")]
    Bad { file: String, message: String },
}

fn bad(file: &Path, message: impl Into<String>) -> MeshError {
    MeshError::Bad { file: file.display().to_string(), message: message.into() }
}

/// Where a source's text comes from: disk, or the embedded default scene.
pub trait TextSource {
    fn read(&self, path: &Path) -> std::io::Result<String>;
}

pub struct Disk;

impl TextSource for Disk {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

/// The first line (1-based) of an MTL text whose `Ka`/`Kd`/`Ks`/`Ke` has fewer than three values.
fn short_colour(mtl: &str) -> Option<usize> {
    mtl.lines()
        .position(|l| {
            let mut w = l.split_whitespace();
            matches!(w.next(), Some("Ka" | "Kd" | "Ks" | "Ke")) && w.count() < 3
        })
        .map(|i| i + 1)
}

/// Loads an OBJ and the MTL files it names (relative to the OBJ's folder).
pub fn load_obj(path: &Path, src: &dyn TextSource) -> Result<Mesh, MeshError> {
    let text = src.read(path).map_err(|e| bad(path, format!("cannot read: {e}")))?;
    let dir: PathBuf = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
    let mtl_error: std::cell::RefCell<Option<MeshError>> = std::cell::RefCell::new(None);
    let (models, materials) = tobj::load_obj_buf(&mut text.as_bytes(), &opts, |p| {
        let full = dir.join(p);
        match src.read(&full) {
            Ok(t) => match short_colour(&t) {
                // tobj panics on a colour with fewer than three numbers: say where instead.
                Some(line) => {
                    *mtl_error.borrow_mut() = Some(bad(&full, format!("line {line}: a colour needs three numbers")));
                    Err(tobj::LoadError::MaterialParseError)
                }
                None => tobj::load_mtl_buf(&mut t.as_bytes()),
            },
            Err(e) => {
                *mtl_error.borrow_mut() =
                    Some(bad(&full, format!("cannot read material library named by {}: {e}", path.display())));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    })
    .map_err(|e| bad(path, format!("not a valid OBJ file: {e}")))?;
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let materials = materials.map_err(|e| bad(path, format!("bad material library: {e}")))?;
    let mut mesh = Mesh::default();
    for m in &materials {
        let kd = m.diffuse.unwrap_or([0.0; 3]);
        let ke = m.emissive.unwrap_or([0.0; 3]);
        for v in kd.iter().chain(&ke) {
            if !v.is_finite() || *v < 0.0 {
                return Err(bad(path, format!("material `{}` has a negative or non-finite colour", m.name)));
            }
        }
        if kd.iter().any(|&v| v > 1.0) {
            return Err(bad(
                path,
                format!("material `{}` has a Kd above 1: a diffuse surface reflects at most what it receives", m.name),
            ));
        }
        mesh.materials.push(Material { name: m.name.clone(), kd, ke });
    }
    // Faces without a material get a default grey one.
    let default_material = mesh.materials.len() as u32;
    let mut used_default = false;
    // Vertex numbers to OBJ line numbers, for error messages.
    let vertex_lines: Vec<usize> =
        text.lines().enumerate().filter(|(_, l)| l.trim_start().starts_with("v ")).map(|(i, _)| i + 1).collect();
    for model in &models {
        let m = &model.mesh;
        for (k, tri) in m.indices.chunks_exact(3).enumerate() {
            let mut t = [[0.0f32; 3]; 3];
            for (j, &vi) in tri.iter().enumerate() {
                let p = m.positions.get(3 * vi as usize..3 * vi as usize + 3).ok_or_else(|| {
                    bad(
                        path,
                        format!("object `{}`: face {} uses vertex {} that does not exist", model.name, k + 1, vi + 1),
                    )
                })?;
                if p.iter().any(|c| !c.is_finite()) {
                    let line = vertex_lines.get(vi as usize).map(|l| format!(" (line {l})")).unwrap_or_default();
                    return Err(bad(path, format!("vertex {}{line} has a non-finite coordinate {p:?}", vi + 1)));
                }
                t[j] = [p[0], p[1], p[2]];
            }
            mesh.triangles.push(t);
            let mat = match m.material_id {
                Some(id) if id < mesh.materials.len() => id as u32,
                _ => {
                    used_default = true;
                    default_material
                }
            };
            mesh.material.push(mat);
        }
    }
    if used_default {
        mesh.materials.push(Material { name: "(default)".into(), kd: [0.8; 3], ke: [0.0; 3] });
    }
    if mesh.triangles.is_empty() {
        return Err(bad(path, "has no triangles"));
    }
    Ok(mesh)
}
