//! The memory image the kernels read, byte by byte: the one place this layout is defined.
//! All values are little-endian; addresses are absolute (the image is loaded at `SCENE_BASE`).
//!
//! **Launch block** (at `machrt_isa::memmap::LAUNCH_BLOCK`, 4096 bytes; offsets in bytes):
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0x00 | u32 | magic `0x4c54524d` ("MRTL") |
//! | 0x04 | u32 | layout version (3) |
//! | 0x08 | u32 | image width in pixels |
//! | 0x0c | u32 | image height in pixels |
//! | 0x10 | u32 | samples per pixel (frames to accumulate) |
//! | 0x14 | u32 | max depth (path segments, Mitsuba's meaning) |
//! | 0x18 | u32 | first frame index (seeds the per-pixel random streams) |
//! | 0x1c | u32 | reserved (0) |
//! | 0x20 | f32[3] | camera position |
//! | 0x2c | f32 | reserved |
//! | 0x30 | f32[3] | direction through the top-left corner of pixel (0,0), unnormalised |
//! | 0x3c | f32 | reserved |
//! | 0x40 | f32[3] | `du`: step of the direction per pixel to the right |
//! | 0x4c | f32 | reserved |
//! | 0x50 | f32[3] | `dv`: step of the direction per pixel down |
//! | 0x5c | f32 | reserved |
//! | 0x60 | u32 | address of the BVH root node (the first node of treelet 0) |
//! | 0x64 | u32 | number of BVH nodes |
//! | 0x68 | u32 | number of triangles |
//! | 0x6c | u32 | address of the treelet table |
//! | 0x70 | u32 | number of treelets |
//! | 0x74 | u32 | address of the treelet child lists |
//! | 0x78 | u32 | address of the material table |
//! | 0x7c | u32 | number of materials |
//! | 0x80 | u32 | address of the light table |
//! | 0x84 | u32 | number of light triangles |
//! | 0x88 | f32 | total emitting area (the light table's CDF is over area) |
//! | 0x8c | u32 | address of the frame buffer |
//! | 0x90 | u32 | treelet capacity in bytes |
//! | 0x94 | u32 | address of the primitive table (u32 triangle record address per primitive id) |
//! | 0x98 | u32 | work area: address of the path states (`PATH_BYTES` per pixel) |
//! | 0x9c | u32 | work area: address of the per-chip work counters (u32 per chip) |
//! | 0xa0 | u32 | work area: address of the per-thread ray counters (`RAY_COUNTER_BYTES` per thread) |
//! | 0xa4 | u32 | work area: address of the hit log (`HIT_LOG_BYTES` per ray slot), 0 when off |
//! | 0xa8 | f32 | secondary-ray origin step: `machrt_isa::intersect::origin_step` of the scene's size |
//!
//! The work-area fields are 0 in a scene image; [`place_work_areas`] lays the areas out past the
//! frame buffer for a given board (they are untouched memory until a kernel writes them).
//!
//! **Path state** (`PATH_BYTES` = 80, per pixel; the stream kernel's memory of a path between
//! wavefronts): f32[3] throughput at 0, f32 BSDF pdf of the ray in flight at 12, f32[3] the
//! previous vertex at 16, u32 PCG32 state low and high words at 28 and 32, u32 reserved at 36,
//! f32[3] next-event contributions waiting for their shadow rays at 40 (even segments) and 52
//! (odd segments), f32[3] the sum over finished frames at 64, u32 reserved at 76.
//!
//! **Ray counters** (`RAY_COUNTER_BYTES` = 16, per thread): u32 camera, bounce and shadow rays
//! this thread traced or emitted, u32 reserved.
//!
//! **Hit log** (for differential checks between kernels): one `HIT_LOG_BYTES` = 8 slot per
//! pixel, segment and kind, at `((pixel * max_depth + segment - 1) * 2 + kind) * 8`, kind 0 the
//! path ray of that segment and 1 the shadow ray traced alongside it. A path slot holds the hit's
//! primitive id (-1: a miss) and the bits of its t (+inf for a miss); a shadow slot holds 1
//! (occluded) or 0, then 1. A slot left zero was not traced (no hit lies at t = 0).
//!
//! **Node** (64 bytes, 64-aligned): f32[6] box of child 0 (min x y z, max x y z), f32[6] box
//! of child 1, then per child a `ref` u32 at 48 (child 0) and 52 (child 1) and a `meta` u32 at
//! 56 and 60. A leaf child: `ref` = address of its first triangle record, `meta` = triangle
//! count (1..=16). An inner child in the same treelet: `ref` = its node's address, `meta` = 0.
//! An inner child in another treelet: `ref` = its node's address (that treelet's root),
//! `meta` = `0x8000_0000 | treelet id`. An empty child: `ref` = 0, `meta` = `0x4000_0000`,
//! with a box no ray hits. `rt.box` reads the first 48 bytes.
//!
//! **Triangle** (48 bytes): f32[3] v0, f32[3] v1, f32[3] v2 (what `rt.tri` reads), u32
//! primitive id (the triangle's index in the scene), u32 material id, u32 reserved.
//!
//! **Treelet** (a contiguous block, 64-aligned): its nodes, root first, then the triangle
//! records of their leaves. **Treelet table entry** (32 bytes): u32 address, u32 size in
//! bytes, u32 parent treelet id (`0xffff_ffff` for treelet 0), u32 root node address, u32
//! number of child treelets, u32 index of the first child in the child lists (u32 ids), u32[2]
//! reserved.
//!
//! **Material** (32 bytes): f32[3] diffuse albedo Kd, f32[3] emitted radiance Ke, u32 flags
//! (bit 0: emitter), u32 reserved.
//!
//! **Light triangle** (64 bytes): f32[3] v0, f32[3] v1, f32[3] v2, f32 area, f32 cumulative
//! area up to and including this triangle, u32 primitive id, u32 material id, u32[3] reserved.
//!
//! **Frame buffer**: width x height pixels, row 0 at the top, f32[3] linear RGB each.

use crate::bvh::{Bvh, Child};
use crate::scene::Scene;
use crate::treelet::{NODE_BYTES, TRIANGLE_BYTES, Treelets};
use glam::{DVec3, Vec3};
use machrt_isa::memmap::{LAUNCH_BLOCK_SIZE, SCENE_BASE, SCENE_END};

pub const MAGIC: u32 = 0x4c54_524d;
pub const VERSION: u32 = 3;
pub const TREELET_ENTRY_BYTES: u32 = machrt_isa::memmap::launch::TREELET_ENTRY_BYTES;
pub const MATERIAL_BYTES: u32 = 32;
pub const LIGHT_BYTES: u32 = 64;
pub const META_CROSS: u32 = 0x8000_0000;
pub const META_EMPTY: u32 = 0x4000_0000;
pub const PATH_BYTES: u32 = machrt_isa::memmap::launch::PATH_STATE_BYTES;
pub const RAY_COUNTER_BYTES: u32 = 16;
pub const HIT_LOG_BYTES: u32 = 8;

/// Node record fields (byte offsets; the table above). `rt.box` reads the two boxes.
pub mod node {
    /// f32[6] per child: min x y z, max x y z.
    pub const BOX: [u32; 2] = [0, 24];
    /// u32 per child: the child's triangles or node.
    pub const REF: [u32; 2] = [48, 52];
    /// u32 per child: triangle count, 0 (inner) or a `META_*` flag.
    pub const META: [u32; 2] = [56, 60];
    const _: () = assert!(REF[0] == machrt_isa::table::BOX_PAIR_BYTES as u32);
}

/// Triangle record fields (byte offsets). `rt.tri` reads the three vertices.
pub mod tri {
    /// f32[3] each.
    pub const V: [u32; 3] = [0, 12, 24];
    /// u32: the triangle's index in the scene.
    pub const PRIM: u32 = 36;
    /// u32: its material id.
    pub const MATERIAL: u32 = 40;
    const _: () = assert!(PRIM == machrt_isa::table::TRIANGLE_BYTES as u32);
}

/// Treelet table entry fields (byte offsets); the first three are the scheduler's.
pub mod treelet_entry {
    pub use machrt_isa::memmap::launch::treelet_entry::{ADDR, PARENT, SIZE};
    /// u32: the root node's address.
    pub const ROOT: u32 = 12;
    /// u32: how many child treelets.
    pub const CHILD_COUNT: u32 = 16;
    /// u32: index of the first child in the child lists.
    pub const FIRST_CHILD: u32 = 20;
}

/// Material record fields (byte offsets).
pub mod material {
    /// f32[3] diffuse albedo.
    pub const KD: u32 = 0;
    /// f32[3] emitted radiance.
    pub const KE: u32 = 12;
    /// u32: bit 0 set for an emitter.
    pub const FLAGS: u32 = 24;
}

/// Light triangle record fields (byte offsets).
pub mod light {
    /// f32[3] each.
    pub const V: [u32; 3] = [0, 12, 24];
    /// f32: the triangle's area.
    pub const AREA: u32 = 36;
    /// f32: cumulative area up to and including this triangle.
    pub const CDF: u32 = 40;
    /// u32: its primitive id.
    pub const PRIM: u32 = 44;
    /// u32: its material id.
    pub const MATERIAL: u32 = 48;
}

/// Path state fields (byte offsets; `PATH_BYTES` a pixel).
pub mod path {
    /// f32[3] throughput.
    pub const THROUGHPUT: u32 = 0;
    /// f32: BSDF pdf of the ray in flight.
    pub const PDF: u32 = 12;
    /// f32[3]: the previous vertex.
    pub const PREV: u32 = 16;
    /// u32[2]: PCG32 state, low word then high.
    pub const RNG: u32 = 28;
    /// f32[3][2]: next-event contributions waiting for their shadow rays, by segment parity.
    pub const NEE: u32 = 40;
    /// f32[3]: the sum over finished frames.
    pub const SUM: u32 = 64;
}

/// Per-thread ray counter fields (byte offsets; `RAY_COUNTER_BYTES` a thread).
pub mod counters {
    pub const CAMERA: u32 = 0;
    pub const BOUNCE: u32 = 4;
    pub const SHADOW: u32 = 8;
}

/// Launch-block offsets of the fields kernels read (the table above).
pub mod lb {
    pub const MAGIC: u32 = 0x00;
    pub const VERSION: u32 = 0x04;
    pub const WIDTH: u32 = 0x08;
    pub const HEIGHT: u32 = 0x0c;
    pub const SPP: u32 = 0x10;
    pub const MAX_DEPTH: u32 = 0x14;
    pub const FIRST_FRAME: u32 = 0x18;
    pub const CAMERA_POSITION: u32 = 0x20;
    pub const CAMERA_CORNER: u32 = 0x30;
    pub const CAMERA_DU: u32 = 0x40;
    pub const CAMERA_DV: u32 = 0x50;
    pub const ROOT: u32 = 0x60;
    pub const NODE_COUNT: u32 = 0x64;
    pub const TRIANGLE_COUNT: u32 = 0x68;
    pub const TREELET_TABLE: u32 = 0x6c;
    pub const TREELET_COUNT: u32 = 0x70;
    pub const TREELET_CHILDREN: u32 = 0x74;
    pub const MATERIALS: u32 = 0x78;
    pub const MATERIAL_COUNT: u32 = 0x7c;
    pub const LIGHTS: u32 = 0x80;
    pub const LIGHT_COUNT: u32 = 0x84;
    pub const LIGHT_AREA: u32 = 0x88;
    pub const FRAMEBUFFER: u32 = 0x8c;
    pub const TREELET_CAPACITY: u32 = 0x90;
    pub const PRIMITIVES: u32 = 0x94;
    pub const PATHS: u32 = machrt_isa::memmap::launch::PATH_STATE;
    pub const WORK_COUNTERS: u32 = 0x9c;
    pub const RAY_COUNTERS: u32 = 0xa0;
    pub const HIT_LOG: u32 = 0xa4;
    pub const ORIGIN_STEP: u32 = 0xa8;
    // The fields the hardware reads are the hardware's constants.
    const _: () = assert!(WIDTH == machrt_isa::memmap::launch::WIDTH);
    const _: () = assert!(HEIGHT == machrt_isa::memmap::launch::HEIGHT);
    const _: () = assert!(TREELET_TABLE == machrt_isa::memmap::launch::TREELET_TABLE);
    const _: () = assert!(TREELET_COUNT == machrt_isa::memmap::launch::TREELET_COUNT);
    const _: () = assert!(FRAMEBUFFER == machrt_isa::memmap::launch::FRAMEBUFFER);
}

/// The camera as kernels use it: the ray through pixel (x, y) at jitter (jx, jy) has direction
/// `corner + du * (x + jx) + dv * (y + jy)` (each a binary32 operation, in that order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraRays {
    pub position: [f32; 3],
    pub corner: [f32; 3],
    pub du: [f32; 3],
    pub dv: [f32; 3],
}

impl CameraRays {
    pub fn new(scene: &Scene) -> CameraRays {
        // The basis is computed once on the host in binary64 (glam's DVec3); the kernels only
        // read its binary32 results. Normalising divides by the length, as it always has
        // (glam's `normalize` multiplies by a reciprocal, which rounds differently).
        let c = &scene.camera;
        let v = |a: [f32; 3]| Vec3::from_array(a).as_dvec3();
        let norm = |a: DVec3| a / a.length();
        let fwd = norm(v(c.look_at) - v(c.position));
        let right = norm(fwd.cross(v(c.up)));
        let up = right.cross(fwd);
        let (w, h) = (f64::from(scene.image.width), f64::from(scene.image.height));
        let half_w = (f64::from(c.fov).to_radians() * 0.5).tan();
        let half_h = half_w * h / w;
        let corner = fwd - right * half_w + up * half_h;
        let du = right * 2.0 * half_w / w;
        let dv = -up * 2.0 * half_h / h;
        let f = |a: DVec3| a.as_vec3().to_array();
        CameraRays { position: c.position, corner: f(corner), du: f(du), dv: f(dv) }
    }
}

/// The scene in memory, as the kernels and the reference renderer read it.
#[derive(Clone, Debug)]
pub struct Image {
    /// Bytes from `SCENE_BASE` up to the frame buffer (which is all zero and not stored).
    pub scene: Vec<u8>,
    pub launch: Vec<u8>,
    pub framebuffer: u32,
    pub framebuffer_bytes: u32,
    /// Address of each treelet.
    pub treelet_addr: Vec<u32>,
    /// Address of each BVH node.
    pub node_addr: Vec<u32>,
}

impl Image {
    /// The scene bytes as little-endian words (word i at `SCENE_BASE + 4 i`).
    pub fn scene_words(&self) -> Vec<u32> {
        self.scene.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
    }
}

fn put(buf: &mut Vec<u8>, at: usize, bytes: &[u8]) {
    if buf.len() < at + bytes.len() {
        buf.resize(at + bytes.len(), 0);
    }
    buf[at..at + bytes.len()].copy_from_slice(bytes);
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn u32s(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A record of `N` bytes filled field by field at the offsets of its module above (on the
/// stack: the scene has a record per node and per triangle).
struct Record<const N: usize>([u8; N]);

impl<const N: usize> Record<N> {
    fn new() -> Record<N> {
        Record([0; N])
    }

    fn put(&mut self, at: u32, words: impl IntoIterator<Item = [u8; 4]>) -> &mut Record<N> {
        for (k, w) in words.into_iter().enumerate() {
            let o = at as usize + 4 * k;
            self.0[o..o + 4].copy_from_slice(&w);
        }
        self
    }

    fn f32s(&mut self, at: u32, v: &[f32]) -> &mut Record<N> {
        self.put(at, v.iter().map(|x| x.to_le_bytes()))
    }

    fn u32s(&mut self, at: u32, v: &[u32]) -> &mut Record<N> {
        self.put(at, v.iter().map(|x| x.to_le_bytes()))
    }
}

#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct LayoutError(pub String);

/// Lays the scene out. The frame buffer follows the scene data.
pub fn build(scene: &Scene, bvh: &Bvh, treelets: &Treelets) -> Result<Image, LayoutError> {
    let mesh = &scene.mesh;
    let mut img: Vec<u8> = Vec::new();
    let base = SCENE_BASE;
    // Place treelets: nodes then triangles, and remember every node's and leaf's address.
    let mut node_addr = vec![0u32; bvh.nodes.len()];
    let mut leaf_addr: Vec<[u32; 2]> = vec![[0; 2]; bvh.nodes.len()];
    let mut treelet_addr = Vec::with_capacity(treelets.treelets.len());
    let mut off = 0u32;
    for t in &treelets.treelets {
        off = off.next_multiple_of(64);
        treelet_addr.push(base + off);
        for &n in &t.nodes {
            node_addr[n as usize] = base + off;
            off += NODE_BYTES;
        }
        for &n in &t.nodes {
            for (k, c) in bvh.nodes[n as usize].child.iter().enumerate() {
                if let Child::Leaf { count, .. } = *c
                    && count > 0
                {
                    leaf_addr[n as usize][k] = base + off;
                    off += count * TRIANGLE_BYTES;
                }
            }
        }
    }
    for (ti, t) in treelets.treelets.iter().enumerate() {
        for &n in &t.nodes {
            let node = &bvh.nodes[n as usize];
            let at = (node_addr[n as usize] - base) as usize;
            let mut rec = Record::<{ NODE_BYTES as usize }>::new();
            for (k, b) in node.bounds.iter().enumerate() {
                rec.f32s(node::BOX[k], &[b.min, b.max].concat());
            }
            let mut refs = [0u32; 2];
            let mut metas = [0u32; 2];
            for (k, c) in node.child.iter().enumerate() {
                match *c {
                    Child::Node(m) => {
                        refs[k] = node_addr[m as usize];
                        let tm = treelets.of_node[m as usize];
                        metas[k] = if tm as usize == ti { 0 } else { META_CROSS | tm };
                    }
                    Child::Leaf { first, count } => {
                        if count == 0 {
                            metas[k] = META_EMPTY;
                            continue;
                        }
                        refs[k] = leaf_addr[n as usize][k];
                        metas[k] = count;
                        for j in 0..count {
                            let prim = bvh.order[(first + j) as usize];
                            let tri = &mesh.triangles[prim as usize];
                            let mut r = Record::<{ TRIANGLE_BYTES as usize }>::new();
                            for (v, &o) in tri.iter().zip(&tri::V) {
                                r.f32s(o, v);
                            }
                            r.u32s(tri::PRIM, &[prim]).u32s(tri::MATERIAL, &[mesh.material[prim as usize]]);
                            put(&mut img, (refs[k] - base + j * TRIANGLE_BYTES) as usize, &r.0);
                        }
                    }
                }
            }
            for k in 0..2 {
                rec.u32s(node::REF[k], &[refs[k]]).u32s(node::META[k], &[metas[k]]);
            }
            put(&mut img, at, &rec.0);
        }
    }
    // Treelet table and child lists.
    off = off.next_multiple_of(64);
    let table = base + off;
    let mut children: Vec<u32> = Vec::new();
    for (i, t) in treelets.treelets.iter().enumerate() {
        let mut e = Record::<{ TREELET_ENTRY_BYTES as usize }>::new();
        e.u32s(treelet_entry::ADDR, &[treelet_addr[i]])
            .u32s(treelet_entry::SIZE, &[t.bytes])
            .u32s(treelet_entry::PARENT, &[t.parent.unwrap_or(u32::MAX)])
            .u32s(treelet_entry::ROOT, &[node_addr[t.nodes[0] as usize]])
            .u32s(treelet_entry::CHILD_COUNT, &[t.children.len() as u32])
            .u32s(treelet_entry::FIRST_CHILD, &[children.len() as u32]);
        children.extend(&t.children);
        put(&mut img, (off + i as u32 * TREELET_ENTRY_BYTES) as usize, &e.0);
    }
    off += treelets.treelets.len() as u32 * TREELET_ENTRY_BYTES;
    let child_lists = base + off;
    put(&mut img, off as usize, &u32s(&children));
    off += children.len() as u32 * 4;
    // Materials.
    off = off.next_multiple_of(32);
    let materials = base + off;
    for (i, m) in mesh.materials.iter().enumerate() {
        let mut r = Record::<{ MATERIAL_BYTES as usize }>::new();
        r.f32s(material::KD, &m.kd).f32s(material::KE, &m.ke).u32s(material::FLAGS, &[u32::from(m.is_emitter())]);
        put(&mut img, (off + i as u32 * MATERIAL_BYTES) as usize, &r.0);
    }
    off += mesh.materials.len() as u32 * MATERIAL_BYTES;
    // Lights: every triangle of an emitting material, with the area CDF.
    off = off.next_multiple_of(64);
    let lights = base + off;
    let mut total = 0.0f32;
    let mut nlights = 0u32;
    for (prim, tri) in mesh.triangles.iter().enumerate() {
        let mat = mesh.material[prim];
        if !mesh.materials[mat as usize].is_emitter() {
            continue;
        }
        let a = triangle_area(tri);
        total += a;
        let mut r = Record::<{ LIGHT_BYTES as usize }>::new();
        for (v, &o) in tri.iter().zip(&light::V) {
            r.f32s(o, v);
        }
        r.f32s(light::AREA, &[a])
            .f32s(light::CDF, &[total])
            .u32s(light::PRIM, &[prim as u32])
            .u32s(light::MATERIAL, &[mat]);
        put(&mut img, (off + nlights * LIGHT_BYTES) as usize, &r.0);
        nlights += 1;
    }
    off += nlights * LIGHT_BYTES;
    // Primitive table: where each primitive's triangle record lies (shading finds a hit's
    // material and vertices from the primitive id a hit record holds).
    off = off.next_multiple_of(64);
    let primitives = base + off;
    let mut prim_addr = vec![0u32; mesh.triangles.len()];
    for (n, node) in bvh.nodes.iter().enumerate() {
        for (k, c) in node.child.iter().enumerate() {
            if let Child::Leaf { first, count } = *c {
                for j in 0..count {
                    prim_addr[bvh.order[(first + j) as usize] as usize] = leaf_addr[n][k] + j * TRIANGLE_BYTES;
                }
            }
        }
    }
    put(&mut img, off as usize, &u32s(&prim_addr));
    off += mesh.triangles.len() as u32 * 4;
    off = off.next_multiple_of(64);
    let framebuffer = base + off;
    let fb_bytes = u64::from(scene.image.width) * u64::from(scene.image.height) * 12;
    if u64::from(framebuffer) + fb_bytes > u64::from(SCENE_END) {
        return Err(LayoutError(format!(
            "the scene ({off} bytes) and its frame buffer ({fb_bytes} bytes) do not fit the scene region (0x{SCENE_BASE:08x}..0x{SCENE_END:08x})"
        )));
    }
    img.resize(off as usize, 0);
    // Launch block.
    let cam = CameraRays::new(scene);
    let mut lb = vec![0u8; LAUNCH_BLOCK_SIZE as usize];
    let im = &scene.image;
    let words = [
        (lb::MAGIC, MAGIC),
        (lb::VERSION, VERSION),
        (lb::WIDTH, im.width),
        (lb::HEIGHT, im.height),
        (lb::SPP, im.spp),
        (lb::MAX_DEPTH, im.max_depth),
        (lb::FIRST_FRAME, 0),
        (lb::ROOT, node_addr[0]),
        (lb::NODE_COUNT, bvh.nodes.len() as u32),
        (lb::TRIANGLE_COUNT, mesh.triangles.len() as u32),
        (lb::TREELET_TABLE, table),
        (lb::TREELET_COUNT, treelets.treelets.len() as u32),
        (lb::TREELET_CHILDREN, child_lists),
        (lb::MATERIALS, materials),
        (lb::MATERIAL_COUNT, mesh.materials.len() as u32),
        (lb::LIGHTS, lights),
        (lb::LIGHT_COUNT, nlights),
        (lb::FRAMEBUFFER, framebuffer),
        (lb::TREELET_CAPACITY, treelets.capacity),
        (lb::PRIMITIVES, primitives),
    ];
    for (at, v) in words {
        put(&mut lb, at as usize, &u32s(&[v]));
    }
    put(&mut lb, lb::CAMERA_POSITION as usize, &f32s(&cam.position));
    put(&mut lb, lb::CAMERA_CORNER as usize, &f32s(&cam.corner));
    put(&mut lb, lb::CAMERA_DU as usize, &f32s(&cam.du));
    put(&mut lb, lb::CAMERA_DV as usize, &f32s(&cam.dv));
    put(&mut lb, lb::LIGHT_AREA as usize, &f32s(&[total]));
    put(&mut lb, lb::ORIGIN_STEP as usize, &f32s(&[machrt_isa::intersect::origin_step(scene.size())]));
    lb.truncate(LAUNCH_BLOCK_SIZE as usize);
    Ok(Image { scene: img, launch: lb, framebuffer, framebuffer_bytes: fb_bytes as u32, treelet_addr, node_addr })
}

/// Where [`place_work_areas`] put the kernels' work areas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkAreas {
    pub paths: u32,
    pub work_counters: u32,
    pub ray_counters: u32,
    /// 0 when the hit log is off.
    pub hit_log: u32,
    pub hit_log_bytes: u32,
    /// First address past the areas.
    pub end: u32,
}

/// Lays out the kernels' work areas past the frame buffer for a board of `chips` chips and
/// `threads` threads, with or without a hit log: the launch block with their addresses
/// written in, and where they are. Everything in them starts as zero.
pub fn place_work_areas(
    image: &Image,
    chips: u32,
    threads: u32,
    hit_log: bool,
) -> Result<(Vec<u8>, WorkAreas), LayoutError> {
    let areas = work_areas(image, chips, threads, hit_log)?;
    let mut launch = image.launch.clone();
    put(&mut launch, lb::PATHS as usize, &u32s(&[areas.paths, areas.work_counters, areas.ray_counters, areas.hit_log]));
    Ok((launch, areas))
}

/// Where [`place_work_areas`] would put the work areas, or why they do not fit.
pub fn work_areas(image: &Image, chips: u32, threads: u32, hit_log: bool) -> Result<WorkAreas, LayoutError> {
    let word = |o: u32| read_u32(&image.launch, o as usize);
    let (w, h, depth) = (word(lb::WIDTH), word(lb::HEIGHT), word(lb::MAX_DEPTH));
    let pixels = u64::from(w) * u64::from(h);
    let mut at = u64::from(image.framebuffer) + u64::from(image.framebuffer_bytes);
    let mut area = |bytes: u64| {
        at = at.next_multiple_of(64);
        let start = at;
        at += bytes;
        start
    };
    let paths = area(pixels * u64::from(PATH_BYTES));
    let work_counters = area(u64::from(chips) * 4);
    let ray_counters = area(u64::from(threads) * u64::from(RAY_COUNTER_BYTES));
    let log_bytes = if hit_log { pixels * u64::from(depth) * 2 * u64::from(HIT_LOG_BYTES) } else { 0 };
    let log = area(log_bytes);
    if at > u64::from(SCENE_END) {
        return Err(LayoutError(format!(
            "the kernels' work areas for {pixels} pixels and {threads} threads end at 0x{at:x}, past the scene region's end 0x{SCENE_END:08x}; use a smaller image"
        )));
    }
    let areas = WorkAreas {
        paths: paths as u32,
        work_counters: work_counters as u32,
        ray_counters: ray_counters as u32,
        hit_log: if hit_log { log as u32 } else { 0 },
        hit_log_bytes: log_bytes as u32,
        end: at as u32,
    };
    Ok(areas)
}

/// The little-endian word at byte `o` of an image part (the launch block, scene bytes).
pub(crate) fn read_u32(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

/// Triangle area in binary32, in a fixed order (kernels that sample lights use the table).
pub fn triangle_area(t: &[[f32; 3]; 3]) -> f32 {
    let e1 = [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]];
    let e2 = [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]];
    let c = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
}
