//! The host reference renderer: the executable specification of the path-tracing kernels
//! (DESIGN.md section 8). It reads the same memory image the kernels read and does the same
//! binary32 operations in the same order, so an emulated frame equals it bit for bit.
//!
//! Per pixel and frame: a PCG32 stream (`Pcg32::for_pixel`); the camera ray through a point
//! jittered uniformly in the pixel (box filter). At each hit: emission if the ray is a camera
//! ray or a BSDF-sampled ray (weighted by multiple importance sampling against light
//! sampling), then, while the path may grow, next-event estimation (a light point chosen by
//! area, one shadow ray, MIS-weighted against BSDF sampling) and a cosine-weighted bounce.
//! Materials are two-sided Lambertian; emitters emit on the side of their counter-clockwise
//! normal and also reflect. `max_depth` counts path segments as Mitsuba does. Random numbers
//! per vertex, always five in this order: light choice, light point (2), bounce (2).

use crate::layout::{
    self, Image, LIGHT_BYTES, MATERIAL_BYTES, META_CROSS, META_EMPTY, TREELET_ENTRY_BYTES, lb, read_u32,
};
use crate::pcg::Pcg32;
use crate::treelet::TRIANGLE_BYTES;
use machrt_isa::intersect::{Aabb, Ray, closer, cull_distance, offset_origin, ray_node, ray_triangle};
use machrt_isa::memmap::SCENE_BASE;
use std::sync::atomic::{AtomicU64, Ordering};

type V3 = [f32; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn mul(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn hadamard(a: V3, b: V3) -> V3 {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalize(a: V3) -> V3 {
    let inv = 1.0 / dot(a, a).sqrt();
    mul(a, inv)
}

/// The binary32 constants of the path tracer, by name; `kernels/asm/machrt.inc` gives the
/// kernels the same bits ([`crate::asm::header`]).
pub mod consts {
    pub const HALF_PI: f32 = std::f32::consts::FRAC_PI_2;
    pub const INV_SQRT2: f32 = std::f32::consts::FRAC_1_SQRT_2;
    pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
    /// Taylor coefficients of sin (theta^3 .. theta^9) and cos (theta^2 .. theta^8).
    pub const SIN3: f32 = -1.0 / 6.0;
    pub const SIN5: f32 = 1.0 / 120.0;
    pub const SIN7: f32 = -1.0 / 5040.0;
    pub const SIN9: f32 = 1.0 / 362_880.0;
    pub const COS2: f32 = -0.5;
    pub const COS4: f32 = 1.0 / 24.0;
    pub const COS6: f32 = -1.0 / 720.0;
    pub const COS8: f32 = 1.0 / 40_320.0;
    /// A shadow ray stops this fraction of the way to its light point.
    pub const SHADOW_REACH: f32 = 1.0 - 1.0 / 4096.0;
    /// 2^-24: a 24-bit random integer times this is a float in [0, 1).
    pub const UNIT_24: f32 = 1.0 / 16_777_216.0;
}

/// sin and cos of 2 pi u for u in [0, 1), by a fixed polynomial a kernel can follow: the
/// quadrant q = floor(4u), theta = (4u - q - 1/2) pi/2 in [-pi/4, pi/4), Taylor terms to
/// theta^9, a rotation by pi/4, then by q quarter turns.
pub fn sincos_2pi(u: f32) -> (f32, f32) {
    use consts::*;
    let t = u * 4.0;
    let q = (t as i32).clamp(0, 3);
    let theta = (t - q as f32 - 0.5) * HALF_PI;
    let x2 = theta * theta;
    // Horner forms of the Taylor series.
    let s = theta * (1.0 + x2 * (SIN3 + x2 * (SIN5 + x2 * (SIN7 + x2 * SIN9))));
    let c = 1.0 + x2 * (COS2 + x2 * (COS4 + x2 * (COS6 + x2 * COS8)));
    let (sa, ca) = ((s + c) * INV_SQRT2, (c - s) * INV_SQRT2);
    match q {
        0 => (sa, ca),
        1 => (ca, -sa),
        2 => (-sa, -ca),
        _ => (-ca, sa),
    }
}

/// An orthonormal basis around unit `n` (Duff et al., JCGT 2017).
fn basis(n: V3) -> (V3, V3) {
    let sign = 1.0f32.copysign(n[2]);
    let a = -1.0 / (sign + n[2]);
    let b = n[0] * n[1] * a;
    ([1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]], [b, sign + n[1] * n[1] * a, -n[1]])
}

/// Counts of rays traced, by kind.
#[derive(Debug, Default)]
pub struct RayCounts {
    pub camera: AtomicU64,
    pub bounce: AtomicU64,
    pub shadow: AtomicU64,
    /// `rt.box` executions (each tests a node's two children) and triangle tests.
    pub box_tests: AtomicU64,
    pub tri_tests: AtomicU64,
    /// Treelets a ray enters (its root treelet and every treelet boundary it crosses), and
    /// their bytes: what a treelet-streaming machine would bring in for it alone.
    pub treelet_visits: AtomicU64,
    pub treelet_bytes: AtomicU64,
}

impl RayCounts {
    /// Rays of every kind (camera, bounce, shadow).
    pub fn total(&self) -> u64 {
        self.camera.load(Ordering::Relaxed) + self.bounce.load(Ordering::Relaxed) + self.shadow.load(Ordering::Relaxed)
    }
}

/// How the renderer finds hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Walk {
    /// The kernels' own walk over the binary BVH, counting node and triangle tests and
    /// treelet visits as the kernels will make them.
    Binary,
    /// An 8-wide BVH collapsed from the binary one ([`crate::wide`]): the same hits and the
    /// same image, faster; it counts rays but not node tests or treelets.
    Wide,
}

/// The scene as the renderer reads it: the memory image as words.
pub struct View<'a> {
    words: Vec<u32>,
    launch: &'a [u8],
    wide: Option<crate::wide::WideBvh>,
}

impl<'a> View<'a> {
    pub fn new(image: &'a Image) -> View<'a> {
        View::with_walk(image, Walk::Binary)
    }

    pub fn with_walk(image: &'a Image, walk: Walk) -> View<'a> {
        let words = image.scene_words();
        let wide = (walk == Walk::Wide).then(|| crate::wide::WideBvh::from_words(&words, &image.launch));
        View { words, launch: &image.launch, wide }
    }

    /// The closest hit by this view's walk.
    fn find_hit(&self, ray: &Ray, counts: &RayCounts) -> Option<(f32, u32, u32)> {
        match &self.wide {
            Some(w) => w.closest(ray),
            None => self.closest(ray, counts),
        }
    }

    /// Any hit by this view's walk.
    fn find_any(&self, ray: &Ray, counts: &RayCounts) -> bool {
        match &self.wide {
            Some(w) => w.occluded(ray),
            None => self.occluded(ray, counts),
        }
    }
    fn w(&self, addr: u32) -> u32 {
        self.words[((addr - SCENE_BASE) / 4) as usize]
    }
    fn f(&self, addr: u32) -> f32 {
        f32::from_bits(self.w(addr))
    }
    fn v3(&self, addr: u32) -> V3 {
        [self.f(addr), self.f(addr + 4), self.f(addr + 8)]
    }
    fn lb_u(&self, o: u32) -> u32 {
        read_u32(self.launch, o as usize)
    }
    fn lb_f(&self, o: u32) -> f32 {
        f32::from_bits(read_u32(self.launch, o as usize))
    }
    fn lb_v3(&self, o: u32) -> V3 {
        [self.lb_f(o), self.lb_f(o + 4), self.lb_f(o + 8)]
    }

    /// The geometric (counter-clockwise) normal of a triangle record.
    pub fn normal(&self, tri: u32) -> [f32; 3] {
        let (v0, v1, v2) =
            (self.v3(tri + layout::tri::V[0]), self.v3(tri + layout::tri::V[1]), self.v3(tri + layout::tri::V[2]));
        normalize(cross(sub(v1, v0), sub(v2, v0)))
    }

    /// The camera ray through the point (fx, fy) of the image plane, in pixels.
    pub fn camera_ray(&self, fx: f32, fy: f32) -> Ray {
        let (pos, corner, du, dv) = (
            self.lb_v3(lb::CAMERA_POSITION),
            self.lb_v3(lb::CAMERA_CORNER),
            self.lb_v3(lb::CAMERA_DU),
            self.lb_v3(lb::CAMERA_DV),
        );
        Ray::new(pos, normalize(add(add(corner, mul(du, fx)), mul(dv, fy))), 0.0, f32::INFINITY)
    }

    /// A cosine-distributed direction around unit `n` from two uniform numbers.
    pub fn cosine_direction(n: [f32; 3], u1: f32, u2: f32) -> [f32; 3] {
        let r = u1.sqrt();
        let (s, c) = sincos_2pi(u2);
        let (b1v, b2v) = basis(n);
        let local = [r * c, r * s, (1.0 - u1).max(0.0).sqrt()];
        normalize(add(add(mul(b1v, local[0]), mul(b2v, local[1])), mul(n, local[2])))
    }

    /// Walks the BVH as the kernels do: pop a node, test both children with `rt.box`, take
    /// the hit leaves' triangles near child first (calling `leaf(ray, triangle address)`,
    /// which may shrink `ray.tmax` or return `true` to stop), then push the hit inner
    /// children far first so the near one is visited next. Counts tests and treelets.
    fn traverse(&self, ray: &mut Ray, counts: &RayCounts, mut leaf: impl FnMut(&mut Ray, u32) -> bool) {
        let mut stack = crate::stack::Stack::new(self.lb_u(lb::ROOT));
        let (mut nbox, mut ntri) = (0u64, 0u64);
        let (mut visits, mut bytes) = (1u64, u64::from(self.treelet_size(0)));
        'walk: while let Some(node) = stack.pop() {
            // One bounds check for the whole 64-byte node record.
            let i = ((node - SCENE_BASE) / 4) as usize;
            let rec: &[u32; 16] = self.words[i..i + 16].try_into().expect("a node record is 16 words");
            let f = |k: usize| f32::from_bits(rec[k]);
            let boxes = [
                Aabb { min: [f(0), f(1), f(2)], max: [f(3), f(4), f(5)] },
                Aabb { min: [f(6), f(7), f(8)], max: [f(9), f(10), f(11)] },
            ];
            nbox += 1;
            let mask = ray_node(ray, &boxes).mask();
            let order = if mask & 4 != 0 { [1usize, 0] } else { [0, 1] };
            let mut inner = [0u32; 2];
            let mut ninner = 0;
            for k in order {
                if mask & (1 << k) == 0 {
                    continue;
                }
                let (cref, meta) = (rec[layout::node::REF[k] as usize / 4], rec[layout::node::META[k] as usize / 4]);
                if meta == META_EMPTY {
                    continue;
                }
                if meta == 0 || meta & META_CROSS != 0 {
                    if meta & META_CROSS != 0 {
                        visits += 1;
                        bytes += u64::from(self.treelet_size(meta & !META_CROSS));
                    }
                    inner[ninner] = cref;
                    ninner += 1;
                    continue;
                }
                for j in 0..meta {
                    ntri += 1;
                    if leaf(ray, cref + j * TRIANGLE_BYTES) {
                        break 'walk;
                    }
                }
            }
            for i in (0..ninner).rev() {
                stack.push(inner[i]);
            }
        }
        counts.box_tests.fetch_add(nbox, Ordering::Relaxed);
        counts.tri_tests.fetch_add(ntri, Ordering::Relaxed);
        counts.treelet_visits.fetch_add(visits, Ordering::Relaxed);
        counts.treelet_bytes.fetch_add(bytes, Ordering::Relaxed);
    }

    fn triangle(&self, t: u32) -> [V3; 3] {
        let i = ((t - SCENE_BASE) / 4) as usize;
        let w: &[u32; 9] = self.words[i..i + 9].try_into().expect("a triangle record holds 9 coordinates");
        let f = |k: usize| f32::from_bits(w[k]);
        [[f(0), f(1), f(2)], [f(3), f(4), f(5)], [f(6), f(7), f(8)]]
    }

    /// Closest hit: (t, primitive id, triangle record address); ties in t go to the lower id.
    pub fn closest(&self, ray: &Ray, counts: &RayCounts) -> Option<(f32, u32, u32)> {
        let mut best: Option<(f32, u32, u32)> = None;
        let mut r = *ray;
        self.traverse(&mut r, counts, |r, t| {
            let prim = self.w(t + layout::tri::PRIM);
            // Triangles are tested over the ray's own (tmin, tmax) and the closer rule picks
            // among the hits; boxes are entered just past the best hit (`cull_distance`), so
            // the result does not depend on the order of the walk.
            if let Some(h) = ray_triangle(ray, &self.triangle(t))
                && closer(h.t, prim, best.map(|b| (b.0, b.1)))
            {
                best = Some((h.t, prim, t));
                r.tmax = cull_distance(h.t, ray.tmax);
            }
            false
        });
        best
    }

    /// Any hit in (tmin, tmax): the shadow-ray query.
    pub fn occluded(&self, ray: &Ray, counts: &RayCounts) -> bool {
        let mut hit = false;
        let mut r = *ray;
        self.traverse(&mut r, counts, |r, t| {
            hit = ray_triangle(r, &self.triangle(t)).is_some();
            hit
        });
        hit
    }

    fn treelet_size(&self, id: u32) -> u32 {
        self.w(self.lb_u(lb::TREELET_TABLE) + id * TREELET_ENTRY_BYTES + layout::treelet_entry::SIZE)
    }

    fn material(&self, id: u32) -> (V3, V3) {
        let a = self.lb_u(lb::MATERIALS) + id * MATERIAL_BYTES;
        (self.v3(a + layout::material::KD), self.v3(a + layout::material::KE))
    }

    /// Radiance arriving through one sample of pixel (x, y) in frame `frame`.
    pub fn sample(&self, x: u32, y: u32, frame: u32, counts: &RayCounts) -> V3 {
        let width = self.lb_u(lb::WIDTH);
        let max_depth = self.lb_u(lb::MAX_DEPTH);
        let mut rng = Pcg32::for_pixel(y * width + x, frame);
        let jx = rng.next_f32();
        let jy = rng.next_f32();
        let mut ray = self.camera_ray(x as f32 + jx, y as f32 + jy);
        let pos = ray.origin;
        counts.camera.fetch_add(1, Ordering::Relaxed);
        let (lights, nlights, total_area) =
            (self.lb_u(lb::LIGHTS), self.lb_u(lb::LIGHT_COUNT), self.lb_f(lb::LIGHT_AREA));
        let origin_step = self.lb_f(lb::ORIGIN_STEP);
        let mut radiance = [0.0f32; 3];
        let mut throughput = [1.0f32; 3];
        // The BSDF pdf (solid angle) of the ray being traced, for MIS at an emitter it hits;
        // zero for the camera ray (its emission counts fully).
        let mut bsdf_pdf = 0.0f32;
        let mut prev = pos;
        for segment in 1..=max_depth {
            let Some((t, _prim, tri)) = self.find_hit(&ray, counts) else { break };
            let (kd, ke) = self.material(self.w(tri + layout::tri::MATERIAL));
            let p = add(ray.origin, mul(ray.dir, t));
            let ng = self.normal(tri);
            let cos_out = -dot(ng, ray.dir);
            // Emission, on the front side only.
            if cos_out > 0.0 && (ke[0] > 0.0 || ke[1] > 0.0 || ke[2] > 0.0) {
                let weight = if bsdf_pdf == 0.0 {
                    1.0
                } else {
                    let d = sub(p, prev);
                    let light_pdf = dot(d, d) / (cos_out * total_area);
                    let (a2, b2) = (bsdf_pdf * bsdf_pdf, light_pdf * light_pdf);
                    a2 / (a2 + b2)
                };
                radiance = add(radiance, mul(hadamard(throughput, ke), weight));
            }
            // Shade with the normal facing the incoming ray (two-sided surfaces).
            let n = if cos_out < 0.0 { mul(ng, -1.0) } else { ng };
            let (u_light, u_p1, u_p2, u_b1, u_b2) =
                (rng.next_f32(), rng.next_f32(), rng.next_f32(), rng.next_f32(), rng.next_f32());
            if segment == max_depth {
                break;
            }
            let origin = offset_origin(p, n, origin_step);
            let albedo = mul(kd, consts::INV_PI);
            // Next-event estimation: a light triangle by area, a uniform point on it.
            if nlights > 0 {
                let target = u_light * total_area;
                let mut k = 0;
                while k + 1 < nlights && self.f(lights + k * LIGHT_BYTES + layout::light::CDF) <= target {
                    k += 1;
                }
                let l = lights + k * LIGHT_BYTES;
                let (l0, l1, l2) = (
                    self.v3(l + layout::light::V[0]),
                    self.v3(l + layout::light::V[1]),
                    self.v3(l + layout::light::V[2]),
                );
                let su = u_p1.sqrt();
                let b0 = 1.0 - su;
                let b1 = u_p2 * su;
                let b2 = 1.0 - b0 - b1;
                let nl = normalize(cross(sub(l1, l0), sub(l2, l0)));
                // The light's point, moved off the light toward the vertex by the bound of its
                // rounding error, as the vertex is off its surface: the shadow ray between
                // them crosses neither surface, however far the scene is from the origin.
                let q = offset_origin(add(add(mul(l0, b0), mul(l1, b1)), mul(l2, b2)), nl, origin_step);
                let d = sub(q, origin);
                let dist2 = dot(d, d);
                let dist = dist2.sqrt();
                let wi = mul(d, 1.0 / dist);
                let cos_surf = dot(n, wi);
                let cos_light = -dot(nl, wi);
                if cos_surf > 0.0 && cos_light > 0.0 {
                    let shadow = Ray::new(origin, wi, 0.0, dist * consts::SHADOW_REACH);
                    counts.shadow.fetch_add(1, Ordering::Relaxed);
                    if !self.find_any(&shadow, counts) {
                        let (_, le) = self.material(self.w(l + layout::light::MATERIAL));
                        let light_pdf = dist2 / (cos_light * total_area);
                        let bp = cos_surf * consts::INV_PI;
                        let (a2, b2) = (light_pdf * light_pdf, bp * bp);
                        let weight = a2 / (a2 + b2);
                        let f = mul(albedo, cos_surf * weight / light_pdf);
                        radiance = add(radiance, hadamard(hadamard(throughput, f), le));
                    }
                }
            }
            // Cosine-weighted bounce: f cos / pdf = kd.
            let wo = View::cosine_direction(n, u_b1, u_b2);
            throughput = hadamard(throughput, kd);
            bsdf_pdf = dot(n, wo) * consts::INV_PI;
            if throughput.iter().all(|v| *v == 0.0) || bsdf_pdf <= 0.0 {
                break;
            }
            prev = origin;
            ray = Ray::new(origin, wo, 0.0, f32::INFINITY);
            counts.bounce.fetch_add(1, Ordering::Relaxed);
        }
        radiance
    }
}

/// A rendered frame: linear RGB, row 0 at the top.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<f32>,
}

impl Frame {
    /// Whether `rgb` is this frame's image bit for bit (the kernels' promise to the reference).
    pub fn same_bits(&self, rgb: &[f32]) -> bool {
        self.rgb.len() == rgb.len() && self.rgb.iter().zip(rgb).all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// Renders `spp` frames (samples per pixel) in fixed order and averages them, on `threads`
/// host threads (the result does not depend on the thread count), with the binary walk;
/// `row_done` is called as each row of pixels is finished (for progress displays).
pub fn render(
    image: &Image,
    spp: u32,
    threads: usize,
    counts: &RayCounts,
    row_done: Option<&(dyn Fn() + Sync)>,
) -> Frame {
    render_with(image, spp, threads, counts, row_done, Walk::Binary)
}

/// [`render`] with a choice of walk; both give the same image.
pub fn render_with(
    image: &Image,
    spp: u32,
    threads: usize,
    counts: &RayCounts,
    row_done: Option<&(dyn Fn() + Sync)>,
    walk: Walk,
) -> Frame {
    let view = View::with_walk(image, walk);
    let (w, h) = (view.lb_u(lb::WIDTH), view.lb_u(lb::HEIGHT));
    let first = view.lb_u(lb::FIRST_FRAME);
    let mut rgb = vec![0.0f32; (w * h * 3) as usize];
    let next_row = std::sync::atomic::AtomicU32::new(0);
    let rows: Vec<std::sync::Mutex<Vec<f32>>> = (0..h).map(|_| std::sync::Mutex::new(Vec::new())).collect();
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let y = next_row.fetch_add(1, Ordering::Relaxed);
                    if y >= h {
                        break;
                    }
                    let mut row = vec![0.0f32; (w * 3) as usize];
                    for x in 0..w {
                        let mut sum = [0.0f32; 3];
                        for f in 0..spp {
                            sum = add(sum, view.sample(x, y, first + f, counts));
                        }
                        let inv = 1.0 / spp as f32;
                        row[(x * 3) as usize..(x * 3 + 3) as usize].copy_from_slice(&mul(sum, inv));
                    }
                    *rows[y as usize].lock().expect("row lock") = row;
                    if let Some(done) = row_done {
                        done();
                    }
                }
            });
        }
    });
    for (y, r) in rows.into_iter().enumerate() {
        let r = r.into_inner().expect("row lock");
        rgb[y * (w * 3) as usize..(y + 1) * (w * 3) as usize].copy_from_slice(&r);
    }
    Frame { width: w, height: h, rgb }
}

/// sRGB transfer of a linear value, clamped to [0, 1], as an 8-bit code.
pub fn srgb8(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

/// An image that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    #[error("cannot write {}: {source}", path.display())]
    Write { path: std::path::PathBuf, source: image::ImageError },
    #[error("`{}`: the output must end in .png or .exr", path.display())]
    Format { path: std::path::PathBuf },
}

impl Frame {
    /// Writes PNG (sRGB, 8 bits) or EXR (linear, f32) by the file's extension.
    pub fn save(&self, path: &std::path::Path) -> Result<(), SaveError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        let write = |source| SaveError::Write { path: path.to_path_buf(), source };
        // The buffer holds width x height x 3 values by construction.
        let size = "a frame's buffer matches its size";
        match ext.as_str() {
            "png" => {
                let bytes: Vec<u8> = self.rgb.iter().map(|&v| srgb8(v)).collect();
                image::RgbImage::from_raw(self.width, self.height, bytes).expect(size).save(path).map_err(write)
            }
            "exr" => image::Rgb32FImage::from_raw(self.width, self.height, self.rgb.clone())
                .expect(size)
                .save(path)
                .map_err(write),
            _ => Err(SaveError::Format { path: path.to_path_buf() }),
        }
    }
}
