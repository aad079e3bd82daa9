//! The Xrt instructions whose work is more than a line: the intersection tests on records in
//! memory, the ray-state reads, and the chip barrier. The interpreter's one opcode match calls
//! these; they are inlined back into it.

use super::{Env, Flow, read_f32s};
use crate::hart::{Hart, RayState};
use crate::memory::Memory;
use machrt_isa::intersect::{Aabb, closer, cull_distance, ray_node, ray_triangle, ray_triangle_any};
use machrt_isa::table::{BOX_PAIR_BYTES, TRIANGLE_BYTES};
use machrt_isa::xrt::{GetfSelector, GetiSelector};

/// `rt.box`: tests the two child boxes of the node at `addr`; the hit mask and near-first bit,
/// with the entry distances left in the ray state.
#[inline(always)]
pub(super) fn ray_box<const FAST: bool>(h: &mut Hart, mem: &Memory, addr: u32) -> Result<u32, Flow> {
    let b: [f32; BOX_PAIR_BYTES as usize / 4] = read_f32s::<_, FAST>(mem, addr)?;
    let boxes = [
        Aabb { min: [b[0], b[1], b[2]], max: [b[3], b[4], b[5]] },
        Aabb { min: [b[6], b[7], b[8]], max: [b[9], b[10], b[11]] },
    ];
    // Boxes are entered up to tmax, or just past the current hit once there is one.
    let mut r = h.ray.ray;
    if h.ray.hit_prim >= 0 {
        r.tmax = cull_distance(h.ray.hit_t, r.tmax);
    }
    let hit = ray_node(&r, &boxes);
    h.ray.box_t = [hit.t[0].unwrap_or(f32::INFINITY), hit.t[1].unwrap_or(f32::INFINITY)];
    Ok(hit.mask())
}

/// The triangle record at `addr`: three vertices.
#[inline(always)]
fn triangle<const FAST: bool>(mem: &Memory, addr: u32) -> Result<[[f32; 3]; 3], Flow> {
    let v: [f32; TRIANGLE_BYTES as usize / 4] = read_f32s::<_, FAST>(mem, addr)?;
    Ok([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]])
}

/// `rt.tri`: the watertight test of the triangle at `addr` (primitive `prim`); whether its hit
/// became the ray's.
#[inline(always)]
pub(super) fn ray_tri<const FAST: bool>(h: &mut Hart, mem: &Memory, addr: u32, prim: u32) -> Result<bool, Flow> {
    let tri = triangle::<FAST>(mem, addr)?;
    let rs = &mut h.ray;
    // Hits within the ray's fixed (tmin, tmax); the closer rule picks among them, so the
    // result does not depend on the order triangles are tested in.
    let current = (rs.hit_prim >= 0).then_some((rs.hit_t, rs.hit_prim as u32));
    Ok(match ray_triangle(&rs.ray, &tri) {
        Some(hit) if closer(hit.t, prim, current) => {
            rs.hit_t = hit.t;
            rs.hit_u = hit.u;
            rs.hit_v = hit.v;
            rs.hit_prim = prim as i32;
            true
        }
        _ => false,
    })
}

/// `rt.tria`: whether the triangle at `addr` is hit at all.
#[inline(always)]
pub(super) fn ray_tri_any<const FAST: bool>(h: &mut Hart, mem: &Memory, addr: u32) -> Result<bool, Flow> {
    let tri = triangle::<FAST>(mem, addr)?;
    Ok(ray_triangle_any(&h.ray.ray, &tri))
}

/// `rt.getf`: a float of the ray state.
#[inline(always)]
pub fn getf(r: &RayState, sel: GetfSelector) -> f32 {
    use GetfSelector as S;
    match sel {
        S::OriginX => r.ray.origin[0],
        S::OriginY => r.ray.origin[1],
        S::OriginZ => r.ray.origin[2],
        S::DirX => r.ray.dir[0],
        S::DirY => r.ray.dir[1],
        S::DirZ => r.ray.dir[2],
        S::Tmin => r.ray.tmin,
        S::Tmax => r.ray.tmax,
        S::HitT => r.hit_t,
        S::HitU => r.hit_u,
        S::HitV => r.hit_v,
        S::BoxT0 => r.box_t[0],
        S::BoxT1 => r.box_t[1],
    }
}

/// `rt.geti`: an integer of the ray state.
#[inline(always)]
pub fn geti(r: &RayState, sel: GetiSelector) -> u32 {
    use GetiSelector as S;
    match sel {
        S::HitPrim => r.hit_prim as u32,
        S::RayId => r.ray_id as u32,
        S::Treelet => r.treelet as u32,
        S::Tag => r.tag,
        S::Kind => r.kind,
    }
}

/// `rt.sync`: the new wavefront's size once every live thread of the chip has arrived, or
/// `None` while the thread must wait.
#[inline(always)]
pub(super) fn sync(h: &mut Hart, env: &mut Env) -> Option<u32> {
    let released = match h.sync_gen {
        Some(g) if env.stream.generation() > g => Some(env.stream.released_with()),
        _ => {
            if h.sync_gen.is_none() {
                h.sync_gen = Some(env.stream.generation());
            }
            env.stream.sync(env.local, env.live, env.mem)
        }
    };
    if released.is_some() {
        h.sync_gen = None;
    }
    released
}
