/* path.h: the path tracer's arithmetic in C, shared by the C kernels: the twin of
 * kernels/src/render.rs (the host reference renderer) as kernels/asm/path.s is its twin in
 * assembly. Every binary32 operation is the reference's, on the same operands, in the same
 * order; built with -ffp-contract=off there is no fused multiply-add, so a frame equals the
 * reference frame bit for bit. When you change one, change the others.
 *
 *   clang-19 --target=riscv32-unknown-elf -march=rv32imaf_zicsr -mabi=ilp32f -O2
 *            -ffp-contract=off -fno-math-errno -ffreestanding -mno-relax -Ikernels/include -c */
#ifndef MACHRT_PATH_H
#define MACHRT_PATH_H

#include "machrt.h"
#include "machrt_layout.h"

typedef unsigned int u32;
typedef unsigned long long u64;

/* ---- The launch block and the scene, read as words ---- */

static inline u32 rd_u(u32 addr) { return *(const u32 *)addr; }
static inline float rd_f(u32 addr) { return *(const float *)addr; }
static inline u32 lb_u(u32 offset) { return rd_u(LAUNCH_BLOCK + offset); }
static inline float lb_f(u32 offset) { return rd_f(LAUNCH_BLOCK + offset); }

/* ---- Vectors: render.rs's add, sub, mul, hadamard, dot, cross, normalize ---- */

typedef struct {
    float x, y, z;
} v3;

static inline v3 vec(float x, float y, float z) {
    v3 r = {x, y, z};
    return r;
}
static inline v3 rd_v3(u32 addr) { return vec(rd_f(addr), rd_f(addr + 4), rd_f(addr + 8)); }
static inline v3 lb_v3(u32 offset) { return rd_v3(LAUNCH_BLOCK + offset); }
static inline v3 add(v3 a, v3 b) { return vec(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline v3 sub(v3 a, v3 b) { return vec(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline v3 mul(v3 a, float s) { return vec(a.x * s, a.y * s, a.z * s); }
static inline v3 hadamard(v3 a, v3 b) { return vec(a.x * b.x, a.y * b.y, a.z * b.z); }
static inline float dot(v3 a, v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline v3 cross(v3 a, v3 b) {
    return vec(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline v3 normalize(v3 a) {
    float inv = 1.0f / __builtin_sqrtf(dot(a, a));
    return mul(a, inv);
}

/* The geometric (counter-clockwise) normal of a triangle or light record. */
static inline v3 record_normal(u32 rec) {
    v3 v0 = rd_v3(rec), v1 = rd_v3(rec + 12), v2 = rd_v3(rec + 24);
    return normalize(cross(sub(v1, v0), sub(v2, v0)));
}

/* machrt_isa::intersect::offset_origin: p moved along n by the launch block's step plus the
 * projected bound of its rounding error (2^-21 of each coordinate's power of two). */
static inline float magnitude(float x) {
    union {
        float f;
        u32 u;
    } b = {x};
    b.u &= 0x7f800000u;
    return b.f;
}
static inline v3 offset_origin(v3 p, v3 n, float step) {
    float a0 = __builtin_fabsf(n.x) * magnitude(p.x);
    float a1 = __builtin_fabsf(n.y) * magnitude(p.y);
    float a2 = __builtin_fabsf(n.z) * magnitude(p.z);
    float d = step + F_OFFSET_ULP * ((a0 + a1) + a2);
    return vec(p.x + d * n.x, p.y + d * n.y, p.z + d * n.z);
}

/* ---- PCG32 (kernels/src/pcg.rs): the per-pixel random streams ---- */

typedef struct {
    u64 state, inc;
} pcg32;

static inline u32 pcg_next(pcg32 *r) {
    u64 old = r->state;
    r->state = old * (((u64)PCG_MUL_HI << 32) | PCG_MUL_LO) + r->inc;
    u32 xorshifted = (u32)(((old >> 18) ^ old) >> 27);
    u32 rot = (u32)(old >> 59);
    return (xorshifted >> rot) | (xorshifted << ((32 - rot) & 31));
}

/* pcg32_srandom_r(frame, pixel). */
static inline pcg32 pcg_for_pixel(u32 pixel, u32 frame) {
    pcg32 r = {0, ((u64)pixel << 1) | 1};
    pcg_next(&r);
    r.state += frame;
    pcg_next(&r);
    return r;
}

/* A float in [0, 1): the top 24 bits times 2^-24 (exact). */
static inline float pcg_float(pcg32 *r) { return (float)(pcg_next(r) >> 8) * F_UNIT_24; }

/* ---- Sampling ---- */

/* sin and cos of 2 pi u by render.rs's polynomial (sincos_2pi). */
static inline void sincos_2pi(float u, float *sin_out, float *cos_out) {
    float t = u * 4.0f;
    int q = (int)t;
    q = q < 0 ? 0 : q > 3 ? 3 : q;
    float theta = (t - (float)q - 0.5f) * F_HALF_PI;
    float x2 = theta * theta;
    float s = theta * (1.0f + x2 * (F_SIN3 + x2 * (F_SIN5 + x2 * (F_SIN7 + x2 * F_SIN9))));
    float c = 1.0f + x2 * (F_COS2 + x2 * (F_COS4 + x2 * (F_COS6 + x2 * F_COS8)));
    float sa = (s + c) * F_INV_SQRT2, ca = (c - s) * F_INV_SQRT2;
    switch (q) {
    case 0: *sin_out = sa; *cos_out = ca; break;
    case 1: *sin_out = ca; *cos_out = -sa; break;
    case 2: *sin_out = -sa; *cos_out = -ca; break;
    default: *sin_out = -ca; *cos_out = sa; break;
    }
}

/* A cosine-distributed direction around unit n (basis: Duff et al., JCGT 2017). */
static inline v3 cosine_direction(v3 n, float u1, float u2) {
    float r = __builtin_sqrtf(u1);
    float s, c;
    sincos_2pi(u2, &s, &c);
    float sign = __builtin_copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float b = n.x * n.y * a;
    v3 b1 = vec(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    v3 b2 = vec(b, sign + n.y * n.y * a, -n.y);
    float lx = r * c, ly = r * s, lz = __builtin_sqrtf(__builtin_fmaxf(1.0f - u1, 0.0f));
    return normalize(add(add(mul(b1, lx), mul(b2, ly)), mul(n, lz)));
}

/* ---- A path vertex: render.rs's `sample`, one segment at a time ---- */

/* What shading a hit needs: the hit point, the normal facing the incoming ray, Kd. */
typedef struct {
    v3 p, n, kd;
} vertex;

/* The hit at distance t on the triangle record `tri` of the ray (origin, dir), reached with
 * `throughput` by a ray of BSDF pdf `bsdf_pdf` (0: a camera ray) from `prev`: the vertex, and
 * the light it emits toward the ray, weighted by MIS against light sampling, in *emitted;
 * returns whether it emits (on the front side of an emitter only). */
static inline int surface(u32 tri, v3 origin, v3 dir, float t, v3 throughput, float bsdf_pdf, v3 prev,
                          vertex *out, v3 *emitted) {
    u32 mat = lb_u(LB_MATERIALS) + rd_u(tri + TRI_MATERIAL) * MATERIAL_BYTES;
    v3 kd = rd_v3(mat + MAT_KD), ke = rd_v3(mat + MAT_KE);
    v3 p = add(origin, mul(dir, t));
    v3 ng = record_normal(tri);
    float cos_out = -dot(ng, dir);
    int emits = 0;
    if (cos_out > 0.0f && (ke.x > 0.0f || ke.y > 0.0f || ke.z > 0.0f)) {
        float weight = 1.0f;
        if (bsdf_pdf != 0.0f) {
            v3 d = sub(p, prev);
            float light_pdf = dot(d, d) / (cos_out * lb_f(LB_LIGHT_AREA));
            float a2 = bsdf_pdf * bsdf_pdf, b2 = light_pdf * light_pdf;
            weight = a2 / (a2 + b2);
        }
        *emitted = mul(hadamard(throughput, ke), weight);
        emits = 1;
    }
    /* Shade with the normal facing the incoming ray (two-sided surfaces). */
    out->p = p;
    out->n = cos_out < 0.0f ? mul(ng, -1.0f) : ng;
    out->kd = kd;
    return emits;
}

/* The five random numbers of a vertex, in the reference's order. */
typedef struct {
    float light, p1, p2, b1, b2;
} draws;

static inline draws draw5(pcg32 *rng) {
    draws d;
    d.light = pcg_float(rng);
    d.p1 = pcg_float(rng);
    d.p2 = pcg_float(rng);
    d.b1 = pcg_float(rng);
    d.b2 = pcg_float(rng);
    return d;
}

/* Next-event estimation from the vertex's offset origin: a light triangle chosen by area, a
 * uniform point on it. Returns whether the point can light the vertex; then the shadow ray's
 * direction and reach, and the light it brings if unoccluded (throughput f Le). */
static inline int next_event(const vertex *v, v3 origin, v3 throughput, const draws *u, v3 *wi_out,
                             float *reach, v3 *light) {
    u32 lights = lb_u(LB_LIGHTS), nlights = lb_u(LB_LIGHT_COUNT);
    float total_area = lb_f(LB_LIGHT_AREA);
    if (nlights == 0)
        return 0;
    float target = u->light * total_area;
    u32 k = 0;
    while (k + 1 < nlights && rd_f(lights + k * LIGHT_BYTES + LIGHT_CDF) <= target)
        k++;
    u32 l = lights + k * LIGHT_BYTES;
    v3 l0 = rd_v3(l), l1 = rd_v3(l + 12), l2 = rd_v3(l + 24);
    float su = __builtin_sqrtf(u->p1);
    float b0 = 1.0f - su;
    float b1 = u->p2 * su;
    float b2 = 1.0f - b0 - b1;
    v3 nl = normalize(cross(sub(l1, l0), sub(l2, l0)));
    /* The light's point, moved off the light toward the vertex by its rounding error's bound. */
    v3 q = offset_origin(add(add(mul(l0, b0), mul(l1, b1)), mul(l2, b2)), nl, lb_f(LB_ORIGIN_STEP));
    v3 d = sub(q, origin);
    float dist2 = dot(d, d);
    float dist = __builtin_sqrtf(dist2);
    v3 wi = mul(d, 1.0f / dist);
    float cos_surf = dot(v->n, wi);
    float cos_light = -dot(nl, wi);
    if (!(cos_surf > 0.0f && cos_light > 0.0f))
        return 0;
    v3 le = rd_v3(lb_u(LB_MATERIALS) + rd_u(l + LIGHT_MATERIAL) * MATERIAL_BYTES + MAT_KE);
    float light_pdf = dist2 / (cos_light * total_area);
    float bp = cos_surf * F_INV_PI;
    float a2 = light_pdf * light_pdf, b2s = bp * bp;
    float weight = a2 / (a2 + b2s);
    v3 f = mul(mul(v->kd, F_INV_PI), cos_surf * weight / light_pdf);
    *light = hadamard(hadamard(throughput, f), le);
    *wi_out = wi;
    *reach = dist * F_SHADOW_REACH;
    return 1;
}

/* The cosine-weighted bounce (f cos / pdf = kd): the new direction, throughput and pdf;
 * returns 0 when the path ends (zero throughput or a pdf that is not positive). */
static inline int bounce(const vertex *v, const draws *u, v3 *throughput, float *bsdf_pdf, v3 *wo_out) {
    v3 wo = cosine_direction(v->n, u->b1, u->b2);
    *throughput = hadamard(*throughput, v->kd);
    *bsdf_pdf = dot(v->n, wo) * F_INV_PI;
    *wo_out = wo;
    v3 t = *throughput;
    return !((t.x == 0.0f && t.y == 0.0f && t.z == 0.0f) || *bsdf_pdf <= 0.0f);
}

static inline void set_ray(v3 origin, v3 dir, float tmax) {
    rt_orig(origin.x, origin.y, origin.z);
    rt_dir(dir.x, dir.y, dir.z);
    rt_tlim(0.0f, tmax);
}

/* The camera ray's direction through the point (fx, fy) of the image plane, in pixels. */
static inline v3 camera_dir(float fx, float fy) {
    v3 corner = lb_v3(LB_CAM_CORNER), du = lb_v3(LB_CAM_DU), dv = lb_v3(LB_CAM_DV);
    return normalize(add(add(corner, mul(du, fx)), mul(dv, fy)));
}

/* The a-th pixel of this chip: chips own blocks of PIXEL_BLOCK pixels, dealt round-robin
 * (memmap::pixel_owner). */
static inline u32 chip_pixel(u32 a, u32 chip, u32 chips) {
    return ((a >> PIXEL_BLOCK_SHIFT) * chips + chip) * PIXEL_BLOCK + (a & (PIXEL_BLOCK - 1));
}

/* ---- The BVH walk (walk.s): both kernels' ---- */

/* Nodes a walk may hold; a deeper BVH stops the thread with a message (exit status 3). */
#define STACK_NODES 1024

__attribute__((noinline, cold, noreturn)) static void stack_overflow(void) {
    sys_print_string("error: the BVH is deeper than the C kernel's traversal stack (1024 nodes)\n");
    sys_exit(3);
}

/* What a walk is for: the closest hit (rt_tri keeps it) or any hit (rt_tria), over the whole
 * BVH (a child in another treelet is just another inner child), or within one treelet (such
 * a child gets the ray queued with rt_enq; any hit then uses rt_tri too, so that the hit can
 * be committed to the ray's record). */
enum walk_mode { WHOLE_CLOSEST, WHOLE_ANY, TREELET_CLOSEST, TREELET_ANY };

/* Walks from the node `root` as render.rs's `traverse` does: pop a node, rt_box both children
 * (bit 2: child 1 is nearer), test hit leaves' triangles near child first, push hit inner
 * children so that the nearer one is popped next. Returns, for a closest-hit walk, the last
 * triangle rt_tri kept (the closest; 0: none), for an any-hit walk 1 at the first hit (0:
 * none). Always inlined, so that each caller's mode is a constant the compiler folds. */
__attribute__((always_inline)) static inline u32 walk_from(u32 root, enum walk_mode mode) {
    int any = mode == WHOLE_ANY || mode == TREELET_ANY, whole = mode == WHOLE_CLOSEST || mode == WHOLE_ANY;
    u32 stack[STACK_NODES];
    u32 depth = 0, found = 0;
    stack[depth++] = root;
    while (depth > 0) {
        u32 node = stack[--depth];
        int mask = rt_box((const void *)node);
        u32 order[2] = {0, 1};
        if (mask & 4) {
            order[0] = 1;
            order[1] = 0;
        }
        u32 inner[2], ninner = 0;
        for (int i = 0; i < 2; i++) {
            u32 k = order[i];
            if (!(mask & (1 << k)))
                continue;
            u32 ref = rd_u(node + (k ? NODE_REF1 : NODE_REF0));
            u32 meta = rd_u(node + (k ? NODE_META1 : NODE_META0));
            if (meta == META_EMPTY)
                continue;
            if (meta & META_CROSS) {
                if (whole)
                    inner[ninner++] = ref;
                else
                    rt_enq((int)(meta & ~META_CROSS));
                continue;
            }
            if (meta == 0) {
                inner[ninner++] = ref;
                continue;
            }
            for (u32 j = 0; j < meta; j++) {
                u32 tri = ref + j * TRI_BYTES;
                if (mode == WHOLE_ANY) {
                    if (rt_tria((const void *)tri))
                        return 1;
                } else if (rt_tri((const void *)tri, (int)rd_u(tri + TRI_PRIM))) {
                    if (any)
                        return 1;
                    found = tri;
                }
            }
        }
        if (depth + ninner > STACK_NODES)
            stack_overflow();
        while (ninner > 0)
            stack[depth++] = inner[--ninner];
    }
    return found;
}

/* A thread's ray counters. */
static inline void count(u32 offset) {
    volatile u32 *c = (volatile u32 *)(lb_u(LB_RAY_COUNTERS) + rt_tid() * RAY_COUNTER_BYTES + offset);
    *c = *c + 1;
}

/* When the launch block names a hit log, its slot for (pixel, segment, kind) gets two words. */
static inline void log_hit(u32 pixel, u32 segment, u32 kind, u32 w0, u32 w1) {
    u32 log = lb_u(LB_HIT_LOG);
    if (log == 0)
        return;
    u32 *slot = (u32 *)(log + ((pixel * lb_u(LB_MAX_DEPTH) + segment - 1) * 2 + kind) * HIT_LOG_BYTES);
    slot[0] = w0;
    slot[1] = w1;
}

static inline u32 float_bits(float f) {
    union {
        float f;
        u32 u;
    } b = {f};
    return b.u;
}

/* Without a scene of this layout in the launch block (a kernel run by `machrt run` rather
 * than `machrt render`), thread 0 says so and every thread exits with status 2. */
static inline void check_scene(void) {
    if (lb_u(LB_MAGIC) == LAYOUT_MAGIC && lb_u(LB_VERSION) == LAYOUT_VERSION)
        return;
    if (rt_tid() == 0)
        sys_print_string("error: the launch block holds no scene in the layout this kernel reads (render "
                         "kernels with machrt render)\n");
    sys_exit(2);
}

#endif /* MACHRT_PATH_H */
