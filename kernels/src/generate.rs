//! Generated geometry for scene files (`[[generate]]`): fields of icospheres scattered in a
//! box, sized by their count and subdivision level, so that a scene of any size (ten million
//! triangles, the paper's San Miguel class) needs no asset. Deterministic: a seed picks every
//! centre and radius.

use crate::pcg::Pcg32;
use serde::Deserialize;

/// The most triangles a scene's `[[generate]]` entries may make together. The scene region
/// holds about ten million (the layout says so when a scene is too large); this bounds the
/// host memory and time spent before it can.
pub const MAX_GENERATED_TRIANGLES: u64 = 20_000_000;

/// The largest magnitude of `min`, `max` and `radius`: a vertex, a centre plus a radius, then
/// stays well inside binary32.
pub const MAX_COORDINATE: f32 = 1e30;

/// The deepest icosphere subdivision (20 x 4^6 = 81,920 triangles a sphere).
pub const MAX_SUBDIVISIONS: u32 = 6;

/// A `[[generate]]` entry of a scene file: `count` icospheres of `20 x 4^subdivisions`
/// triangles each, centres uniform in the box `min`..`max`, radii uniform in `radius`.
#[derive(Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SphereField {
    pub kind: Kind,
    pub count: u32,
    pub subdivisions: u32,
    pub min: [f32; 3],
    pub max: [f32; 3],
    pub radius: [f32; 2],
    #[serde(default)]
    pub seed: u64,
    /// Diffuse albedo of the spheres.
    pub kd: [f32; 3],
}

/// What a `[[generate]]` entry makes.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    Spheres,
}

impl SphereField {
    /// Triangles this entry makes.
    pub fn triangles(&self) -> u64 {
        u64::from(self.count) * 20 * 4u64.pow(self.subdivisions.min(MAX_SUBDIVISIONS))
    }

    /// Checks the entry: the key at fault and what is wrong, or nothing.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if self.count == 0 {
            return Err(("count", "`count` must be at least 1".into()));
        }
        if self.subdivisions > MAX_SUBDIVISIONS {
            return Err((
                "subdivisions",
                format!("`subdivisions` is {}; allowed 0..={MAX_SUBDIVISIONS}", self.subdivisions),
            ));
        }
        if self.triangles() > MAX_GENERATED_TRIANGLES {
            return Err((
                "count",
                format!(
                    "{} spheres of {} triangles make {}; at most {MAX_GENERATED_TRIANGLES} in a scene",
                    self.count,
                    self.triangles() / u64::from(self.count),
                    self.triangles()
                ),
            ));
        }
        let fields: [(&'static str, &[f32]); 3] = [("min", &self.min), ("max", &self.max), ("radius", &self.radius)];
        for (key, values) in fields {
            if values.iter().any(|v| v.is_nan() || v.abs() > MAX_COORDINATE) {
                return Err((key, format!("`{key}` must hold numbers within ±{MAX_COORDINATE:e}")));
            }
        }
        if (0..3).any(|i| self.min[i] > self.max[i]) {
            return Err(("max", "`max` must be at least `min` on every axis".into()));
        }
        if !(self.radius[0] > 0.0 && self.radius[0] <= self.radius[1]) {
            return Err(("radius", "`radius` is [smallest, largest], both positive, smallest first".into()));
        }
        if self.kd.iter().any(|v| !(0.0..=1.0).contains(v)) {
            return Err(("kd", "`kd` must lie in [0, 1]".into()));
        }
        Ok(())
    }

    /// The entry's triangles (call [`SphereField::check`] first).
    pub fn build(&self) -> Vec<[[f32; 3]; 3]> {
        let unit = icosphere_triangles(self.subdivisions);
        let mut rng = Pcg32::new(self.seed, 0x6d61_6368_7274);
        let mut out = Vec::with_capacity(self.triangles() as usize);
        let lerp = |lo: f32, hi: f32, t: f32| lo + (hi - lo) * t;
        for _ in 0..self.count {
            let c: [f32; 3] = std::array::from_fn(|i| lerp(self.min[i], self.max[i], rng.next_f32()));
            let r = lerp(self.radius[0], self.radius[1], rng.next_f32());
            out.extend(unit.iter().map(|t| t.map(|v| std::array::from_fn(|i| v[i] * r + c[i]))));
        }
        out
    }
}

/// The icosahedron the spheres start from: twelve vertices (golden-ratio rectangles, not yet
/// on the unit sphere) and twenty counter-clockwise faces seen from outside.
pub const ICOSAHEDRON_VERTICES: [[f32; 3]; 12] = {
    const P: f32 = 1.618_034; // (1 + sqrt 5) / 2
    [
        [-1.0, P, 0.0],
        [1.0, P, 0.0],
        [-1.0, -P, 0.0],
        [1.0, -P, 0.0],
        [0.0, -1.0, P],
        [0.0, 1.0, P],
        [0.0, -1.0, -P],
        [0.0, 1.0, -P],
        [P, 0.0, -1.0],
        [P, 0.0, 1.0],
        [-P, 0.0, -1.0],
        [-P, 0.0, 1.0],
    ]
};

/// The icosahedron's faces, indices into [`ICOSAHEDRON_VERTICES`].
pub const ICOSAHEDRON_FACES: [[usize; 3]; 20] = [
    [0, 11, 5],
    [0, 5, 1],
    [0, 1, 7],
    [0, 7, 10],
    [0, 10, 11],
    [1, 5, 9],
    [5, 11, 4],
    [11, 10, 2],
    [10, 7, 6],
    [7, 1, 8],
    [3, 9, 4],
    [3, 4, 2],
    [3, 2, 6],
    [3, 6, 8],
    [3, 8, 9],
    [4, 9, 5],
    [2, 4, 11],
    [6, 2, 10],
    [8, 6, 7],
    [9, 8, 1],
];

/// The unit icosphere as an indexed mesh: the icosahedron's faces, each split in four
/// `subdivisions` times with every edge's one midpoint pushed out to the sphere (so the mesh
/// is closed: neighbouring faces share their vertices).
pub fn icosphere(subdivisions: u32) -> (Vec<[f32; 3]>, Vec<[usize; 3]>) {
    let mut v: Vec<[f32; 3]> = ICOSAHEDRON_VERTICES.map(normalised).to_vec();
    let mut f = ICOSAHEDRON_FACES.to_vec();
    for _ in 0..subdivisions.min(MAX_SUBDIVISIONS) {
        let mut mids = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        for t in &f {
            let m: [usize; 3] = std::array::from_fn(|k| {
                let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                *mids.entry((a, b)).or_insert_with(|| {
                    v.push(normalised(std::array::from_fn(|i| (v[a][i] + v[b][i]) * 0.5)));
                    v.len() - 1
                })
            });
            next.extend([[t[0], m[0], m[2]], [t[1], m[1], m[0]], [t[2], m[2], m[1]], m]);
        }
        f = next;
    }
    (v, f)
}

/// [`icosphere`]'s triangles, vertices in place.
pub fn icosphere_triangles(subdivisions: u32) -> Vec<[[f32; 3]; 3]> {
    let (v, f) = icosphere(subdivisions);
    f.iter().map(|t| t.map(|i| v[i])).collect()
}

fn normalised(v: [f32; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / l)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(count: u32, subdivisions: u32) -> SphereField {
        SphereField {
            kind: Kind::Spheres,
            count,
            subdivisions,
            min: [-1.0, 0.0, -1.0],
            max: [1.0, 1.0, 1.0],
            radius: [0.1, 0.2],
            seed: 7,
            kd: [0.5; 3],
        }
    }

    #[test]
    fn icospheres_have_their_triangle_count_and_close_around_their_centre() {
        for s in 0..=3 {
            let t = icosphere_triangles(s);
            assert_eq!(t.len(), 20 * 4usize.pow(s));
            // Every vertex lies on the unit sphere; the triangles' signed volumes sum to
            // the enclosed volume, which tends to 4/3 pi from below.
            assert!(t.iter().flatten().all(|v| ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-6));
            let vol: f64 = t
                .iter()
                .map(|[a, b, c]| {
                    let (a, b, c) = (a.map(f64::from), b.map(f64::from), c.map(f64::from));
                    (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                        + a[2] * (b[0] * c[1] - b[1] * c[0]))
                        / 6.0
                })
                .sum();
            let sphere = 4.0 / 3.0 * std::f64::consts::PI;
            assert!(vol > 0.6 * sphere && vol < sphere, "subdivision {s}: volume {vol}");
        }
    }

    #[test]
    fn a_field_is_deterministic_and_stays_in_its_box() {
        let f = field(50, 1);
        let t = f.build();
        assert_eq!(t.len() as u64, f.triangles());
        assert_eq!(t, f.build());
        assert_ne!(t, SphereField { seed: 8, ..f.clone() }.build());
        let reach = f.radius[1] + 1e-5;
        for v in t.iter().flatten() {
            for ((x, lo), hi) in v.iter().zip(f.min).zip(f.max) {
                assert!(*x >= lo - reach && *x <= hi + reach);
            }
        }
    }

    #[test]
    fn bad_entries_name_their_key() {
        assert_eq!(field(0, 1).check().unwrap_err().0, "count");
        assert_eq!(field(1, 7).check().unwrap_err().0, "subdivisions");
        assert_eq!(field(1_000_000, 6).check().unwrap_err().0, "count");
        assert_eq!(SphereField { radius: [0.2, 0.1], ..field(1, 1) }.check().unwrap_err().0, "radius");
        assert_eq!(SphereField { max: [-2.0, 1.0, 1.0], ..field(1, 1) }.check().unwrap_err().0, "max");
        assert_eq!(SphereField { kd: [1.5, 0.0, 0.0], ..field(1, 1) }.check().unwrap_err().0, "kd");
        assert_eq!(SphereField { radius: [0.1, f32::NAN], ..field(1, 1) }.check().unwrap_err().0, "radius");
        assert_eq!(SphereField { max: [1.0, 2e30, 1.0], ..field(1, 1) }.check().unwrap_err().0, "max");
        assert!(field(3, 2).check().is_ok());
    }
}
