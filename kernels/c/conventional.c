/* conventional.c: the path tracer on a conventional many-thread ray-tracing processor
 * (TRaX / STRaTA style), in C: the twin of kernels/asm/conventional.s, built with the stock
 * clang-19 and the Xrt instructions of machrt.h. Each thread takes pixels one at a time from
 * its chip's work counter (one atomic add) and traces each pixel's whole path itself, frame
 * after frame, walking the whole BVH with a stack of its own. The image is the reference
 * renderer's, bit for bit (the arithmetic is path.h, the twin of kernels/src/render.rs).
 *
 *   clang-19 --target=riscv32-unknown-elf -march=rv32imaf_zicsr -mabi=ilp32f -O2 \
 *       -ffp-contract=off -fno-math-errno -ffreestanding -mno-relax -Ikernels/include \
 *       -c kernels/c/conventional.c -o conventional.o
 *   machrt link conventional.o -o conventional
 *   machrt render --arch conventional --kernel conventional -o out */
#include "path.h"

/* The closest hit's triangle (0: none), or (any) whether anything blocks the ray. */
static u32 walk(int any) { return any ? walk_from(lb_u(LB_ROOT), WHOLE_ANY) : walk_from(lb_u(LB_ROOT), WHOLE_CLOSEST); }

/* Radiance arriving through one sample of `pixel` in frame `frame` (render.rs's `sample`). */
static v3 sample(u32 pixel, u32 frame) {
    u32 width = lb_u(LB_WIDTH), max_depth = lb_u(LB_MAX_DEPTH);
    pcg32 rng = pcg_for_pixel(pixel, frame);
    float jx = pcg_float(&rng);
    float jy = pcg_float(&rng);
    v3 pos = lb_v3(LB_CAM_POS);
    v3 origin = pos, dir = camera_dir((float)(pixel % width) + jx, (float)(pixel / width) + jy);
    set_ray(origin, dir, F_INF);
    count(RC_CAMERA);
    v3 radiance = vec(0.0f, 0.0f, 0.0f), throughput = vec(1.0f, 1.0f, 1.0f);
    float bsdf_pdf = 0.0f;
    v3 prev = pos;
    for (u32 segment = 1; segment <= max_depth; segment++) {
        u32 tri = walk(0);
        float t = rt_getf(RT_HIT_T);
        log_hit(pixel, segment, 0, (u32)rt_geti(RT_HIT_PRIM), float_bits(t));
        if (tri == 0)
            break;
        vertex v;
        v3 emitted;
        if (surface(tri, origin, dir, t, throughput, bsdf_pdf, prev, &v, &emitted))
            radiance = add(radiance, emitted);
        draws u = draw5(&rng);
        if (segment == max_depth)
            break;
        v3 from = offset_origin(v.p, v.n, lb_f(LB_ORIGIN_STEP));
        v3 wi, light;
        float reach;
        if (next_event(&v, from, throughput, &u, &wi, &reach, &light)) {
            set_ray(from, wi, reach);
            count(RC_SHADOW);
            u32 blocked = walk(1);
            log_hit(pixel, segment + 1, 1, blocked, 1);
            if (!blocked)
                radiance = add(radiance, light);
        }
        if (!bounce(&v, &u, &throughput, &bsdf_pdf, &dir))
            break;
        prev = from;
        origin = from;
        set_ray(origin, dir, F_INF);
        count(RC_BOUNCE);
    }
    return radiance;
}

void _start(void) {
    check_scene();
    u32 chip = rt_chip(), chips = rt_nchips();
    u32 *work = (u32 *)lb_u(LB_WORK_COUNTERS) + chip;
    u32 pixels = lb_u(LB_WIDTH) * lb_u(LB_HEIGHT);
    u32 spp = lb_u(LB_SPP), first = lb_u(LB_FIRST_FRAME);
    float *fb = (float *)lb_u(LB_FRAMEBUFFER);
    for (;;) {
        u32 pixel = chip_pixel(__atomic_fetch_add(work, 1, __ATOMIC_RELAXED), chip, chips);
        if (pixel >= pixels)
            break;
        /* The frames of this pixel, summed in order, then averaged: as the reference does. */
        v3 sum = vec(0.0f, 0.0f, 0.0f);
        for (u32 f = 0; f < spp; f++)
            sum = add(sum, sample(pixel, first + f));
        float inv = 1.0f / (float)spp;
        fb[pixel * 3] = sum.x * inv;
        fb[pixel * 3 + 1] = sum.y * inv;
        fb[pixel * 3 + 2] = sum.z * inv;
    }
    sys_exit(0);
}
