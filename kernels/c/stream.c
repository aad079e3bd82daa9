/* stream.c: the path tracer on stream hardware (Dual Streaming, Mach-RT), in C: the twin of
 * kernels/asm/stream.s (read its notes for how the stream hardware works), built with the
 * stock clang-19 and the Xrt instructions of machrt.h. Rays, not threads, carry the work:
 * each thread emits camera rays for its share of its chip's pixels, meets the others at
 * rt_sync, then loops on rt_fetch, walking one treelet per fetched ray (queueing the ray at
 * the child treelets it reaches with rt_enq) and shading each ray once traversal is over
 * (rt_accum for light, rt_emit for the next wavefront's shadow and bounce rays). A path's
 * state between wavefronts lives in memory, per pixel. The image is the reference
 * renderer's, bit for bit.
 *
 *   clang-19 --target=riscv32-unknown-elf -march=rv32imaf_zicsr -mabi=ilp32f -O2 \
 *       -ffp-contract=off -fno-math-errno -ffreestanding -mno-relax -Ikernels/include \
 *       -c kernels/c/stream.c -o stream.o
 *   machrt link stream.o -o stream
 *   machrt render --arch mach-rt --kernel stream -o out */
#include "path.h"

/* A path's state between wavefronts (layout.rs: path state). */
static inline u32 path_state(u32 pixel) { return lb_u(LB_PATHS) + pixel * PATH_BYTES; }

static inline void save_path(u32 pixel, v3 throughput, float pdf, v3 prev, const pcg32 *rng) {
    u32 a = path_state(pixel);
    float *f = (float *)a;
    f[PATH_TP / 4] = throughput.x;
    f[PATH_TP / 4 + 1] = throughput.y;
    f[PATH_TP / 4 + 2] = throughput.z;
    f[PATH_PDF / 4] = pdf;
    f[PATH_PREV / 4] = prev.x;
    f[PATH_PREV / 4 + 1] = prev.y;
    f[PATH_PREV / 4 + 2] = prev.z;
    u32 *w = (u32 *)a;
    w[PATH_RNG / 4] = (u32)rng->state;
    w[PATH_RNG / 4 + 1] = (u32)(rng->state >> 32);
}

/* The increment follows from the pixel. */
static inline void load_path(u32 pixel, v3 *throughput, float *pdf, v3 *prev, pcg32 *rng) {
    u32 a = path_state(pixel);
    *throughput = rd_v3(a + PATH_TP);
    *pdf = rd_f(a + PATH_PDF);
    *prev = rd_v3(a + PATH_PREV);
    rng->state = (u64)rd_u(a + PATH_RNG) | ((u64)rd_u(a + PATH_RNG + 4) << 32);
    rng->inc = ((u64)pixel << 1) | 1;
}

/* The light a shadow ray of segment `segment` brings, waiting in the path state by parity. */
static inline u32 pending_light(u32 pixel, u32 segment) { return path_state(pixel) + PATH_NEE + (segment & 1) * 12; }

/* Walks the fetched ray within `treelet` alone, as stream.s does: a child in another treelet
 * gets the ray queued (rt_enq), a shadow ray stops at its first hit; then the hit is
 * committed to the ray's record (rt_commit keeps the closer). */
static void traverse(int treelet) {
    int path = rt_geti(RT_KIND) & KIND_PATH;
    int recorded = rt_ldhit();
    if (!path && recorded >= 0)
        return; /* a shadow ray already blocked elsewhere: nothing to do */
    u32 root = rd_u(lb_u(LB_TREELETS) + (u32)treelet * TREELET_ENTRY + TREELET_ROOT);
    if (path)
        walk_from(root, TREELET_CLOSEST);
    else
        walk_from(root, TREELET_ANY); /* stops at its first hit */
    rt_commit();
}

/* A ray handed out with its final hit record, for shading. */
static void shade(void) {
    u32 pixel = (u32)rt_geti(RT_TAG);
    u32 kind = (u32)rt_geti(RT_KIND);
    u32 segment = kind >> 1;
    int prim = rt_geti(RT_HIT_PRIM);
    if (!(kind & KIND_PATH)) {
        /* A shadow ray: unoccluded, it brings the light its vertex computed. */
        log_hit(pixel, segment, 1, prim >= 0, 1);
        if (prim < 0) {
            v3 light = rd_v3(pending_light(pixel, segment));
            rt_accum(light.x, light.y, light.z);
        }
        return;
    }
    float t = rt_getf(RT_HIT_T);
    log_hit(pixel, segment, 0, (u32)prim, float_bits(t));
    if (prim < 0)
        return; /* a miss ends the path */
    u32 tri = rd_u(lb_u(LB_PRIMITIVES) + (u32)prim * 4);
    v3 throughput, prev;
    float bsdf_pdf;
    pcg32 rng;
    load_path(pixel, &throughput, &bsdf_pdf, &prev, &rng);
    v3 origin = vec(rt_getf(RT_ORIGIN_X), rt_getf(RT_ORIGIN_Y), rt_getf(RT_ORIGIN_Z));
    v3 dir = vec(rt_getf(RT_DIR_X), rt_getf(RT_DIR_Y), rt_getf(RT_DIR_Z));
    vertex v;
    v3 emitted;
    if (surface(tri, origin, dir, t, throughput, bsdf_pdf, prev, &v, &emitted))
        rt_accum(emitted.x, emitted.y, emitted.z);
    draws u = draw5(&rng);
    if (segment == lb_u(LB_MAX_DEPTH))
        return; /* the last segment: the path ends here */
    v3 from = offset_origin(v.p, v.n, lb_f(LB_ORIGIN_STEP));
    v3 wi, light;
    float reach;
    if (next_event(&v, from, throughput, &u, &wi, &reach, &light)) {
        set_ray(from, wi, reach);
        rt_emit((int)pixel, (int)((segment + 1) * 2));
        count(RC_SHADOW);
        float *pending = (float *)pending_light(pixel, segment + 1);
        pending[0] = light.x;
        pending[1] = light.y;
        pending[2] = light.z;
    }
    v3 wo;
    if (!bounce(&v, &u, &throughput, &bsdf_pdf, &wo))
        return;
    set_ray(from, wo, F_INF);
    rt_emit((int)pixel, (int)((segment + 1) * 2 + KIND_PATH));
    count(RC_BOUNCE);
    save_path(pixel, throughput, bsdf_pdf, from, &rng);
}

void _start(void) {
    check_scene();
    u32 chip = rt_chip(), chips = rt_nchips();
    u32 rank0 = rt_tm() * rt_ntp() + rt_tp(), step = rt_ntp() * rt_ntm();
    u32 pixels = lb_u(LB_WIDTH) * lb_u(LB_HEIGHT), width = lb_u(LB_WIDTH);
    u32 spp = lb_u(LB_SPP), first = lb_u(LB_FIRST_FRAME);
    float *fb = (float *)lb_u(LB_FRAMEBUFFER);
    for (u32 frame = 0; frame < spp; frame++) {
        /* Ray generation: this thread's share of the chip's pixels, one camera ray each. */
        for (u32 rank = rank0;; rank += step) {
            u32 pixel = chip_pixel(rank, chip, chips);
            if (pixel >= pixels)
                break;
            pcg32 rng = pcg_for_pixel(pixel, first + frame);
            float jx = pcg_float(&rng);
            float jy = pcg_float(&rng);
            v3 pos = lb_v3(LB_CAM_POS);
            set_ray(pos, camera_dir((float)(pixel % width) + jx, (float)(pixel / width) + jy), F_INF);
            save_path(pixel, vec(1.0f, 1.0f, 1.0f), 0.0f, pos, &rng);
            rt_emit((int)pixel, 1 * 2 + KIND_PATH);
            count(RC_CAMERA);
        }
        /* Wavefronts until none is left: traversal, then shading, of each. */
        while (rt_sync() != 0) {
            for (;;) {
                int treelet = rt_fetch();
                if (treelet >= 0)
                    traverse(treelet);
                else if (treelet == RT_FETCH_SHADE)
                    shade();
                else
                    break;
            }
        }
        /* The frame's light is in the frame buffer: add this thread's pixels into their sums
         * (the first frame's sum is 0 + frame, as the reference's is), clear them for the
         * next frame, or after the last frame write sum * (1 / spp). */
        float inv = 1.0f / (float)spp;
        int more = frame + 1 < spp;
        for (u32 rank = rank0;; rank += step) {
            u32 pixel = chip_pixel(rank, chip, chips);
            if (pixel >= pixels)
                break;
            float *sum = (float *)(path_state(pixel) + PATH_SUM);
            for (int c = 0; c < 3; c++) {
                float s = sum[c] + fb[pixel * 3 + c];
                if (more) {
                    sum[c] = s;
                    fb[pixel * 3 + c] = 0.0f;
                } else {
                    fb[pixel * 3 + c] = s * inv;
                }
            }
        }
    }
    sys_exit(0);
}
