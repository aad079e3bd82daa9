//! A 4-wide BVH collapsed from the kernels' binary BVH, for host throughput: it finds the same
//! closest hits as the binary walk the kernels make ([`View::closest`](crate::render::View)),
//! testing four boxes per SSE operation. It is a measurement of what a wide host structure
//! gains (see BENCHMARKS.md); the reference renderer itself walks the binary BVH, whose node
//! tests and treelet visits are the kernels' own.
//!
//! Same hits: triangles are tested over the ray's own (tmin, tmax) and the closer rule
//! (`machrt_isa::intersect::closer`) picks among the hits, and boxes are entered up to
//! `cull_distance` of the best hit, so the closest hit does not depend on the order in which
//! a walk meets the triangles, nor on the tree that orders them.

use crate::layout::{Image, META_CROSS, META_EMPTY};
use machrt_isa::intersect::{FAR_WIDEN, Ray, closer, cull_distance, ray_triangle};
use machrt_isa::memmap::{LAUNCH_BLOCK, SCENE_BASE};

/// A lane's child: an inner node, a run of triangles, or nothing.
const UNUSED: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct WideNode {
    lo: [[f32; 4]; 3],
    hi: [[f32; 4]; 3],
    /// Inner: node index (count 0); leaf: first triangle (count > 0); unused lane: UNUSED.
    index: [u32; 4],
    count: [u32; 4],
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
        let words: Vec<u32> =
            image.scene.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let w = |a: u32| words[((a - SCENE_BASE) / 4) as usize];
        let f = |a: u32| f32::from_bits(w(a));
        let children = |node: u32| -> Vec<BinChild> {
            (0..2u32)
                .map(|k| BinChild {
                    lo: [f(node + 24 * k), f(node + 24 * k + 4), f(node + 24 * k + 8)],
                    hi: [f(node + 24 * k + 12), f(node + 24 * k + 16), f(node + 24 * k + 20)],
                    addr: w(node + 48 + 4 * k),
                    meta: w(node + 56 + 4 * k),
                })
                .filter(|c| c.meta != META_EMPTY)
                .collect()
        };
        let lb = |o: usize| {
            u32::from_le_bytes([image.launch[o], image.launch[o + 1], image.launch[o + 2], image.launch[o + 3]])
        };
        debug_assert_eq!(LAUNCH_BLOCK & 0xfff, 0);
        let root = lb(0x60);
        let mut bvh = WideBvh { nodes: Vec::new(), tris: Vec::new() };
        // (wide node to fill, binary node whose subtree it stands for)
        let mut work = vec![(0usize, root)];
        bvh.nodes.push(empty_node());
        while let Some((slot, bin)) = work.pop() {
            let mut kids = children(bin);
            while kids.len() < 4 {
                let open = kids
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.inner())
                    .max_by(|a, b| a.1.area().total_cmp(&b.1.area()))
                    .map(|(i, _)| i);
                let Some(i) = open else { break };
                let c = kids.remove(i);
                kids.extend(children(c.addr));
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
                        let t = c.addr + 48 * j;
                        let v = |o: u32| [f(t + o), f(t + o + 4), f(t + o + 8)];
                        bvh.tris.push(WideTri { v: [v(0), v(12), v(24)], prim: w(t + 36), addr: t });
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
        if !ray.valid {
            return None;
        }
        let mut best: Option<(f32, u32, u32)> = None;
        let mut cull = ray.tmax;
        let mut stack = Stack::default();
        stack.push((0, 0, ray.tmin));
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
            let (mask, t0) = four_boxes(ray, node, cull);
            if mask == 0 {
                continue;
            }
            // Hit lanes, far first onto the stack so the nearest comes off next.
            let mut lanes: [(f32, usize); 4] = [(0.0, 0); 4];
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

/// The traversal stack: fixed-size for the usual depths, growing past them.
struct Stack {
    fixed: [(u32, u32, f32); 64],
    len: usize,
    spill: Vec<(u32, u32, f32)>,
}

impl Default for Stack {
    fn default() -> Self {
        Stack { fixed: [(0, 0, 0.0); 64], len: 0, spill: Vec::new() }
    }
}

impl Stack {
    #[inline]
    fn push(&mut self, v: (u32, u32, f32)) {
        if self.len < 64 {
            self.fixed[self.len] = v;
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }
    #[inline]
    fn pop(&mut self) -> Option<(u32, u32, f32)> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.fixed[self.len])
    }
}

impl WideBvh {
    /// Whether any triangle is hit in (tmin, tmax): the shadow-ray query, as
    /// `View::occluded` answers it.
    pub fn occluded(&self, ray: &Ray) -> bool {
        if !ray.valid {
            return false;
        }
        let mut stack = Stack::default();
        stack.push((0, 0, ray.tmin));
        while let Some((index, count, _)) = stack.pop() {
            if count > 0 {
                let first = index as usize;
                if self.tris[first..first + count as usize].iter().any(|t| ray_triangle(ray, &t.v).is_some()) {
                    return true;
                }
                continue;
            }
            let node = &self.nodes[index as usize];
            let (mask, t0) = four_boxes(ray, node, ray.tmax);
            for (k, &t) in t0.iter().enumerate() {
                if mask & (1 << k) != 0 {
                    stack.push((node.index[k], node.count[k], t));
                }
            }
        }
        false
    }
}

fn empty_node() -> WideNode {
    WideNode { lo: [[0.0; 4]; 3], hi: [[0.0; 4]; 3], index: [UNUSED; 4], count: [UNUSED; 4] }
}

/// The slab test of `machrt_isa::intersect::ray_box` (the same far widening) on four boxes at
/// once, against [tmin, tmax]: the hit mask of the used lanes and their entry distances.
#[inline(always)]
fn four_boxes(ray: &Ray, node: &WideNode, tmax: f32) -> (u32, [f32; 4]) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::*;
        // SAFETY: SSE is part of the x86-64 baseline; the loads read 16-byte-aligned fields of
        // a #[repr(C, align(64))] struct.
        unsafe {
            let mut t0 = _mm_set1_ps(ray.tmin);
            let mut t1 = _mm_set1_ps(tmax);
            let widen = _mm_set1_ps(FAR_WIDEN);
            for a in 0..3 {
                let o = _mm_set1_ps(ray.origin[a]);
                let inv = _mm_set1_ps(ray.inv_dir[a]);
                // The near plane follows the sign of the direction. Where 0 * inf makes a
                // distance NaN (an origin on a plane, the ray parallel to it), maxps/minps
                // keep the other operand: the test can only grow more conservative, never
                // miss a box the ray touches.
                let (near_planes, far_planes) = if ray.inv_dir[a].is_sign_negative() {
                    (&node.hi[a], &node.lo[a])
                } else {
                    (&node.lo[a], &node.hi[a])
                };
                let near = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(near_planes.as_ptr()), o), inv);
                let far = _mm_mul_ps(_mm_mul_ps(_mm_sub_ps(_mm_load_ps(far_planes.as_ptr()), o), inv), widen);
                // maxps/minps return the second operand for NaN: t0 and t1 are never NaN.
                t0 = _mm_max_ps(near, t0);
                t1 = _mm_min_ps(far, t1);
            }
            let mut used = 0;
            for k in 0..4 {
                if node.count[k] != UNUSED {
                    used |= 1 << k;
                }
            }
            let mask = _mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32 & used;
            let mut out = [0.0f32; 4];
            _mm_storeu_ps(out.as_mut_ptr(), t0);
            (mask, out)
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut mask = 0;
        let mut out = [0.0f32; 4];
        for k in 0..4 {
            if node.count[k] == UNUSED {
                continue;
            }
            let b = machrt_isa::intersect::Aabb {
                min: [node.lo[0][k], node.lo[1][k], node.lo[2][k]],
                max: [node.hi[0][k], node.hi[1][k], node.hi[2][k]],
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
