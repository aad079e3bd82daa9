//! An 8-wide BVH collapsed from the kernels' binary BVH, for host throughput: it finds the same
//! closest hits as the binary walk the kernels make ([`View::closest`](crate::render::View)),
//! testing a node's eight boxes in one AVX operation (two SSE ones without AVX), and opening
//! leaves into one box per triangle where a node has room. It is a measurement of what a wide host structure
//! gains (see BENCHMARKS.md); the reference renderer itself walks the binary BVH, whose node
//! tests and treelet visits are the kernels' own.
//!
//! Same hits: triangles are tested over the ray's own (tmin, tmax) and the closer rule
//! (`machrt_isa::intersect::closer`) picks among the hits, and boxes are entered up to
//! `cull_distance` of the best hit, so the closest hit does not depend on the order in which
//! a walk meets the triangles, nor on the tree that orders them.

use crate::layout::node::{BOX, META, REF};
use crate::layout::{Image, META_CROSS, META_EMPTY, tri};
use crate::stack::Stack;
use crate::treelet::TRIANGLE_BYTES;
use machrt_isa::intersect::{FAR_WIDEN, Ray, closer, cull_distance, ray_triangle};
use machrt_isa::memmap::{LAUNCH_BLOCK, SCENE_BASE};

/// A lane's child: an inner node, a run of triangles, or nothing.
const UNUSED: u32 = u32::MAX;

/// Children per node.
const W: usize = 8;

#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct WideNode {
    lo: [[f32; W]; 3],
    hi: [[f32; W]; 3],
    /// Inner: node index (count 0); leaf: first triangle (count > 0); unused lane: UNUSED.
    index: [u32; W],
    count: [u32; W],
}

#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct WideTri {
    v: [[f32; 3]; 3],
    prim: u32,
    addr: u32,
}

/// The collapsed BVH.
pub struct WideBvh {
    nodes: Vec<WideNode>,
    tris: Vec<WideTri>,
    /// The host has AVX: test a node's eight boxes in one operation.
    avx: bool,
}

#[derive(Clone, Copy)]
struct BinChild {
    lo: [f32; 3],
    hi: [f32; 3],
    addr: u32,
    meta: u32,
}

impl BinChild {
    fn inner(&self) -> bool {
        self.meta == 0 || self.meta & META_CROSS != 0
    }
    fn area(&self) -> f32 {
        let d = [self.hi[0] - self.lo[0], self.hi[1] - self.lo[1], self.hi[2] - self.lo[2]];
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
}

impl WideBvh {
    /// Collapses the binary BVH of a memory image: each wide node takes a binary node's
    /// children and keeps opening the inner child of largest surface area until it has four.
    pub fn build(image: &Image) -> WideBvh {
        WideBvh::from_words(&image.scene_words(), &image.launch)
    }

    /// [`WideBvh::build`] from the scene as words (a caller that already has them).
    pub fn from_words(words: &[u32], launch: &[u8]) -> WideBvh {
        let w = |a: u32| words[((a - SCENE_BASE) / 4) as usize];
        let f = |a: u32| f32::from_bits(w(a));
        let children = |node: u32| -> Vec<BinChild> {
            (0..2usize)
                .map(|k| BinChild {
                    lo: [f(node + BOX[k]), f(node + BOX[k] + 4), f(node + BOX[k] + 8)],
                    hi: [f(node + BOX[k] + 12), f(node + BOX[k] + 16), f(node + BOX[k] + 20)],
                    addr: w(node + REF[k]),
                    meta: w(node + META[k]),
                })
                .filter(|c| c.meta != META_EMPTY)
                .collect()
        };
        debug_assert_eq!(LAUNCH_BLOCK & 0xfff, 0);
        let root = crate::layout::read_u32(launch, crate::layout::lb::ROOT as usize);
        #[cfg(target_arch = "x86_64")]
        let avx = std::arch::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let avx = false;
        let mut bvh = WideBvh { nodes: Vec::new(), tris: Vec::new(), avx };
        // (wide node to fill, binary node whose subtree it stands for)
        let mut work = vec![(0usize, root)];
        bvh.nodes.push(empty_node());
        while let Some((slot, bin)) = work.pop() {
            let mut kids = children(bin);
            // Open the child of largest surface area while there is room: an inner node gives
            // its two children, a leaf of several triangles gives one child per triangle, each
            // with its own box (the exact bounds of its vertices), so the boxes of one test
            // cull triangles before the costlier triangle test.
            loop {
                let room = W - kids.len();
                let open = kids
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| if c.inner() { room >= 1 } else { c.meta > 1 && (c.meta as usize) <= room + 1 })
                    .max_by(|a, b| a.1.area().total_cmp(&b.1.area()))
                    .map(|(i, _)| i);
                let Some(i) = open else { break };
                let c = kids.remove(i);
                if c.inner() {
                    kids.extend(children(c.addr));
                } else {
                    for j in 0..c.meta {
                        let t = c.addr + TRIANGLE_BYTES * j;
                        let v = tri::V.map(|o| [f(t + o), f(t + o + 4), f(t + o + 8)]);
                        let lo = [0, 1, 2].map(|a| v[0][a].min(v[1][a]).min(v[2][a]));
                        let hi = [0, 1, 2].map(|a| v[0][a].max(v[1][a]).max(v[2][a]));
                        kids.push(BinChild { lo, hi, addr: t, meta: 1 });
                    }
                }
            }
            let mut node = empty_node();
            for (k, c) in kids.iter().enumerate() {
                for a in 0..3 {
                    node.lo[a][k] = c.lo[a];
                    node.hi[a][k] = c.hi[a];
                }
                if c.inner() {
                    node.index[k] = bvh.nodes.len() as u32;
                    node.count[k] = 0;
                    bvh.nodes.push(empty_node());
                    work.push((node.index[k] as usize, c.addr));
                } else {
                    node.index[k] = bvh.tris.len() as u32;
                    node.count[k] = c.meta;
                    for j in 0..c.meta {
                        let t = c.addr + TRIANGLE_BYTES * j;
                        let v = |o: u32| [f(t + o), f(t + o + 4), f(t + o + 8)];
                        bvh.tris.push(WideTri { v: tri::V.map(v), prim: w(t + tri::PRIM), addr: t });
                    }
                }
            }
            bvh.nodes[slot] = node;
        }
        bvh
    }

    #[inline(always)]
    fn prefetch(&self, index: u32, count: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let p = if count == 0 {
                self.nodes.as_ptr().wrapping_add(index as usize) as *const i8
            } else {
                self.tris.as_ptr().wrapping_add(index as usize) as *const i8
            };
            // SAFETY: a prefetch is a hint; it never faults, even on a bad address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p) };
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (index, count);
    }

    /// Wide nodes (for reports).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The closest hit as (t, primitive id, triangle record address), exactly as
    /// `View::closest` returns it.
    pub fn closest(&self, ray: &Ray) -> Option<(f32, u32, u32)> {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` was set from runtime detection of the AVX instructions.
            return unsafe { self.closest_avx(ray) };
        }
        self.closest_with::<false>(ray)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn closest_avx(&self, ray: &Ray) -> Option<(f32, u32, u32)> {
        self.closest_with::<true>(ray)
    }

    #[inline(always)]
    fn closest_with<const AVX: bool>(&self, ray: &Ray) -> Option<(f32, u32, u32)> {
        if !ray.valid {
            return None;
        }
        let lanes = Lanes::new(ray);
        let mut best: Option<(f32, u32, u32)> = None;
        let mut cull = ray.tmax;
        let mut stack = Stack::new((0u32, 0u32, ray.tmin));
        // Entries are inner nodes (count 0) and leaves (first triangle, count), taken near
        // first, so a far leaf is culled by a hit found in a nearer subtree.
        while let Some((index, count, entry)) = stack.pop() {
            if entry > cull {
                continue;
            }
            if count > 0 {
                let first = index as usize;
                for tri in &self.tris[first..first + count as usize] {
                    if let Some(h) = ray_triangle(ray, &tri.v)
                        && closer(h.t, tri.prim, best.map(|b| (b.0, b.1)))
                    {
                        best = Some((h.t, tri.prim, tri.addr));
                        cull = cull_distance(h.t, ray.tmax);
                    }
                }
                continue;
            }
            let node = &self.nodes[index as usize];
            let (mask, t0) = node_test::<AVX>(ray, &lanes, node, cull);
            if mask == 0 {
                continue;
            }
            // Hit lanes, far first onto the stack so the nearest comes off next.
            let mut lanes: [(f32, usize); W] = [(0.0, 0); W];
            let mut m = 0;
            for (k, &t) in t0.iter().enumerate() {
                if mask & (1 << k) != 0 {
                    lanes[m] = (t, k);
                    m += 1;
                }
            }
            for i in 1..m {
                let mut j = i;
                while j > 0 && lanes[j - 1].0 < lanes[j].0 {
                    lanes.swap(j - 1, j);
                    j -= 1;
                }
            }
            for &(t, k) in &lanes[..m] {
                stack.push((node.index[k], node.count[k], t));
            }
            // The nearest child comes off the stack next: start fetching it.
            let (_, k) = lanes[m - 1];
            self.prefetch(node.index[k], node.count[k]);
        }
        best
    }
}

impl WideBvh {
    /// Whether any triangle is hit in (tmin, tmax): the shadow-ray query, as
    /// `View::occluded` answers it.
    pub fn occluded(&self, ray: &Ray) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` was set from runtime detection of the AVX instructions.
            return unsafe { self.occluded_avx(ray) };
        }
        self.occluded_with::<false>(ray)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn occluded_avx(&self, ray: &Ray) -> bool {
        self.occluded_with::<true>(ray)
    }

    #[inline(always)]
    fn occluded_with<const AVX: bool>(&self, ray: &Ray) -> bool {
        if !ray.valid {
            return false;
        }
        let lanes = Lanes::new(ray);
        let mut stack = Stack::new((0u32, 0u32, ray.tmin));
        while let Some((index, count, _)) = stack.pop() {
            if count > 0 {
                let first = index as usize;
                if self.tris[first..first + count as usize].iter().any(|t| ray_triangle(ray, &t.v).is_some()) {
                    return true;
                }
                continue;
            }
            let node = &self.nodes[index as usize];
            let (mask, t0) = node_test::<AVX>(ray, &lanes, node, ray.tmax);
            for (k, &t) in t0.iter().enumerate() {
                if mask & (1 << k) != 0 {
                    stack.push((node.index[k], node.count[k], t));
                }
            }
        }
        false
    }
}

/// An unused lane's box is empty (+inf below, -inf above): every ray's entry distance to it
/// is +inf, so it is never hit.
fn empty_node() -> WideNode {
    WideNode { lo: [[f32::INFINITY; W]; 3], hi: [[f32::NEG_INFINITY; W]; 3], index: [UNUSED; W], count: [UNUSED; W] }
}

/// The eight boxes of a node: with AVX in one test, else in two SSE halves.
#[inline(always)]
fn node_test<const AVX: bool>(ray: &Ray, lanes: &Lanes, node: &WideNode, tmax: f32) -> (u32, [f32; W]) {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        use core::arch::x86_64::*;
        // SAFETY: only reached from the #[target_feature(enable = "avx")] walks, which run
        // after runtime detection; the loads read 32-byte-aligned fields of a 64-aligned struct.
        unsafe {
            let mut t0 = _mm256_set1_ps(lanes.tmin);
            let mut t1 = _mm256_set1_ps(tmax);
            let widen = _mm256_set1_ps(FAR_WIDEN);
            for a in 0..3 {
                let o = _mm256_set1_ps(ray.origin[a]);
                let inv = _mm256_set1_ps(ray.inv_dir[a]);
                let (near_planes, far_planes) =
                    if lanes.neg[a] { (&node.hi[a], &node.lo[a]) } else { (&node.lo[a], &node.hi[a]) };
                let near = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(near_planes.as_ptr()), o), inv);
                let far = _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(far_planes.as_ptr()), o), inv);
                t0 = _mm256_max_ps(near, t0);
                t1 = _mm256_min_ps(_mm256_mul_ps(far, widen), t1);
            }
            let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32;
            let mut out = [0.0f32; W];
            _mm256_storeu_ps(out.as_mut_ptr(), t0);
            return (mask, out);
        }
    }
    let (m0, a) = four_boxes(ray, lanes, node, 0, tmax);
    let (m1, b) = four_boxes(ray, lanes, node, 4, tmax);
    (m0 | (m1 << 4), [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]])
}

/// A ray's values broadcast to four SSE lanes once, for every node test of its walk.
struct Lanes {
    #[cfg(target_arch = "x86_64")]
    o: [core::arch::x86_64::__m128; 3],
    #[cfg(target_arch = "x86_64")]
    inv: [core::arch::x86_64::__m128; 3],
    neg: [bool; 3],
    tmin: f32,
}

impl Lanes {
    fn new(ray: &Ray) -> Lanes {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::_mm_set1_ps;
            // SAFETY: SSE is part of the x86-64 baseline.
            let splat = |v: f32| unsafe { _mm_set1_ps(v) };
            Lanes {
                o: ray.origin.map(splat),
                inv: ray.inv_dir.map(splat),
                neg: ray.inv_dir.map(f32::is_sign_negative),
                tmin: ray.tmin,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        Lanes { neg: ray.inv_dir.map(f32::is_sign_negative), tmin: ray.tmin }
    }
}

/// The slab test of `machrt_isa::intersect::ray_box` (the same far widening) on four boxes at
/// once, against [tmin, tmax]: the hit mask of the used lanes and their entry distances.
#[inline(always)]
fn four_boxes(ray: &Ray, lanes: &Lanes, node: &WideNode, half: usize, tmax: f32) -> (u32, [f32; 4]) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::*;
        let _ = ray;
        // SAFETY: SSE is part of the x86-64 baseline; the loads read 16-byte-aligned fields of
        // a #[repr(C, align(64))] struct.
        unsafe {
            let mut t0 = _mm_set1_ps(lanes.tmin);
            let mut t1 = _mm_set1_ps(tmax);
            let widen = _mm_set1_ps(FAR_WIDEN);
            for a in 0..3 {
                // The near plane follows the sign of the direction. Where 0 * inf makes a
                // distance NaN (an origin on a plane, the ray parallel to it), maxps/minps
                // keep the other operand: the test can only grow more conservative, never
                // miss a box the ray touches.
                let (near_planes, far_planes) =
                    if lanes.neg[a] { (&node.hi[a], &node.lo[a]) } else { (&node.lo[a], &node.hi[a]) };
                let near =
                    _mm_mul_ps(_mm_sub_ps(_mm_load_ps(near_planes.as_ptr().add(half)), lanes.o[a]), lanes.inv[a]);
                let far = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(far_planes.as_ptr().add(half)), lanes.o[a]), lanes.inv[a]);
                // maxps/minps return the second operand for NaN: t0 and t1 are never NaN.
                t0 = _mm_max_ps(near, t0);
                t1 = _mm_min_ps(_mm_mul_ps(far, widen), t1);
            }
            let mask = _mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32;
            let mut out = [0.0f32; 4];
            _mm_storeu_ps(out.as_mut_ptr(), t0);
            (mask, out)
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = lanes;
        let mut mask = 0;
        let mut out = [0.0f32; 4];
        for k in 0..4 {
            if node.count[half + k] == UNUSED {
                continue;
            }
            let j = half + k;
            let b = machrt_isa::intersect::Aabb {
                min: [node.lo[0][j], node.lo[1][j], node.lo[2][j]],
                max: [node.hi[0][j], node.hi[1][j], node.hi[2][j]],
            };
            let mut r = *ray;
            r.tmax = tmax;
            if let Some(t) = machrt_isa::intersect::ray_box(&r, &b) {
                mask |= 1 << k;
                out[k] = t;
            }
        }
        (mask, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sse_and_avx_node_tests_find_the_same_hits() {
        let p = crate::prepare(crate::scene::Scene::default_scene()).unwrap();
        let mut w = WideBvh::build(&p.image);
        let view = crate::render::View::new(&p.image);
        let mut rng = crate::pcg::Pcg32::for_pixel(3, 3);
        let rays: Vec<Ray> =
            (0..20_000).map(|_| view.camera_ray(rng.next_f32() * 256.0, rng.next_f32() * 256.0)).collect();
        let with = |w: &WideBvh| {
            rays.iter().map(|r| (w.closest(r).map(|h| (h.0.to_bits(), h.1)), w.occluded(r))).collect::<Vec<_>>()
        };
        let first = with(&w);
        w.avx = !w.avx;
        assert_eq!(first, with(&w));
        assert!(first.iter().filter(|h| h.0.is_some()).count() > 10_000);
    }

    #[test]
    fn every_triangle_is_in_exactly_one_leaf() {
        let p = crate::prepare(crate::scene::Scene::default_scene()).unwrap();
        let w = WideBvh::build(&p.image);
        let mut seen = vec![0; p.scene.mesh.triangles.len()];
        for t in &w.tris {
            seen[t.prim as usize] += 1;
        }
        assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
    }
}
