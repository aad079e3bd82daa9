/* machrt_layout.h: the memory image's offsets and the path tracer's constants, for C
 * kernels (what kernels/asm/machrt.inc is for assembly ones). Generated from
 * kernels/src/layout.rs and kernels/src/render.rs by kernels/src/asm.rs; do not edit
 * (a test compares it; MACHRT_BLESS=1 cargo test -p machrt-kernels rewrites it). */
#ifndef MACHRT_LAYOUT_H
#define MACHRT_LAYOUT_H

#define LAUNCH_BLOCK         0x90000000u        /* launch block address */
#define LAYOUT_MAGIC         0x4c54524du        /* launch block magic ("MRTL") */
#define LAYOUT_VERSION       0x00000003u        /* launch block layout version */
#define LB_MAGIC             0x00000000u        /* u32 magic */
#define LB_VERSION           0x00000004u        /* u32 layout version */
#define LB_WIDTH             0x00000008u        /* u32 image width */
#define LB_HEIGHT            0x0000000cu        /* u32 image height */
#define LB_SPP               0x00000010u        /* u32 samples per pixel (frames) */
#define LB_MAX_DEPTH         0x00000014u        /* u32 max path segments */
#define LB_FIRST_FRAME       0x00000018u        /* u32 first frame index */
#define LB_CAM_POS           0x00000020u        /* f32[3] camera position */
#define LB_CAM_CORNER        0x00000030u        /* f32[3] direction to pixel (0,0)'s corner */
#define LB_CAM_DU            0x00000040u        /* f32[3] direction step per pixel right */
#define LB_CAM_DV            0x00000050u        /* f32[3] direction step per pixel down */
#define LB_ROOT              0x00000060u        /* u32 root node address */
#define LB_TREELETS          0x0000006cu        /* u32 treelet table address */
#define LB_MATERIALS         0x00000078u        /* u32 material table address */
#define LB_LIGHTS            0x00000080u        /* u32 light table address */
#define LB_LIGHT_COUNT       0x00000084u        /* u32 light triangles */
#define LB_LIGHT_AREA        0x00000088u        /* f32 total emitting area */
#define LB_FRAMEBUFFER       0x0000008cu        /* u32 frame buffer address */
#define LB_PRIMITIVES        0x00000094u        /* u32 primitive table address */
#define LB_PATHS             0x00000098u        /* u32 path states address */
#define LB_WORK_COUNTERS     0x0000009cu        /* u32 per-chip work counters address */
#define LB_RAY_COUNTERS      0x000000a0u        /* u32 per-thread ray counters address */
#define LB_HIT_LOG           0x000000a4u        /* u32 hit log address (0: off) */
#define LB_ORIGIN_STEP       0x000000a8u        /* f32 secondary-ray origin step */
#define NODE_REF0            0x00000030u        /* node: child 0 ref */
#define NODE_REF1            0x00000034u        /* node: child 1 ref */
#define NODE_META0           0x00000038u        /* node: child 0 meta */
#define NODE_META1           0x0000003cu        /* node: child 1 meta */
#define META_CROSS           0x80000000u        /* meta: inner child in another treelet (| id) */
#define META_EMPTY           0x40000000u        /* meta: empty child */
#define TRI_BYTES            0x00000030u        /* triangle record size */
#define TRI_PRIM             0x00000024u        /* triangle: primitive id */
#define TRI_MATERIAL         0x00000028u        /* triangle: material id */
#define TREELET_ENTRY        0x00000020u        /* treelet table entry size */
#define TREELET_ROOT         0x0000000cu        /* treelet entry: root node address */
#define MATERIAL_BYTES       0x00000020u        /* material record size */
#define MAT_KD               0x00000000u        /* material: f32[3] Kd */
#define MAT_KE               0x0000000cu        /* material: f32[3] Ke */
#define LIGHT_BYTES          0x00000040u        /* light record size */
#define LIGHT_CDF            0x00000028u        /* light: f32 cumulative area */
#define LIGHT_MATERIAL       0x00000030u        /* light: u32 material id */
#define PATH_BYTES           0x00000050u        /* path state size */
#define PATH_TP              0x00000000u        /* path: f32[3] throughput */
#define PATH_PDF             0x0000000cu        /* path: f32 BSDF pdf */
#define PATH_PREV            0x00000010u        /* path: f32[3] previous vertex */
#define PATH_RNG             0x0000001cu        /* path: u32[2] PCG32 state (low, high) */
#define PATH_NEE             0x00000028u        /* path: f32[3][2] pending light, by segment parity */
#define PATH_SUM             0x00000040u        /* path: f32[3] sum of finished frames */
#define RAY_COUNTER_BYTES    0x00000010u        /* per-thread ray counters size */
#define RC_CAMERA            0x00000000u        /* counter: camera rays */
#define RC_BOUNCE            0x00000004u        /* counter: bounce rays */
#define RC_SHADOW            0x00000008u        /* counter: shadow rays */
#define HIT_LOG_BYTES        0x00000008u        /* hit log slot size */
#define PIXEL_BLOCK          0x00000100u        /* pixels dealt to chips in blocks of this many */
#define PIXEL_BLOCK_SHIFT    0x00000008u        /* log2 of PIXEL_BLOCK */
#define KIND_PATH            0x00000001u        /* ray kind bit: a path ray (else a shadow ray) */
#define PCG_MUL_LO           0x4c957f2du        /* PCG32 multiplier, low word */
#define PCG_MUL_HI           0x5851f42du        /* PCG32 multiplier, high word */
#define F_ONE                0x1.000000p+0f     /* binary32 1e0 */
#define F_HALF               0x1.000000p-1f     /* binary32 5e-1 */
#define F_FOUR               0x1.000000p+2f     /* binary32 4e0 */
#define F_MINUS_ONE          (-0x1.000000p+0f)  /* binary32 -1e0 */
#define F_INF                (1.0f / 0.0f)      /* binary32 inf */
#define F_UNIT_24            0x1.000000p-24f    /* binary32 5.9604645e-8 */
#define F_HALF_PI            0x1.921fb6p+0f     /* binary32 1.5707964e0 */
#define F_INV_SQRT2          0x1.6a09e6p-1f     /* binary32 7.0710677e-1 */
#define F_INV_PI             0x1.45f306p-2f     /* binary32 3.1830987e-1 */
#define F_SIN3               (-0x1.555556p-3f)  /* binary32 -1.6666667e-1 */
#define F_SIN5               0x1.111112p-7f     /* binary32 8.333334e-3 */
#define F_SIN7               (-0x1.a01a02p-13f) /* binary32 -1.984127e-4 */
#define F_SIN9               0x1.71de3ap-19f    /* binary32 2.7557319e-6 */
#define F_COS2               (-0x1.000000p-1f)  /* binary32 -5e-1 */
#define F_COS4               0x1.555556p-5f     /* binary32 4.1666668e-2 */
#define F_COS6               (-0x1.6c16c2p-10f) /* binary32 -1.3888889e-3 */
#define F_COS8               0x1.a01a02p-16f    /* binary32 2.4801588e-5 */
#define F_SHADOW_REACH       0x1.ffe000p-1f     /* binary32 9.9975586e-1 */
#define F_OFFSET_ULP         0x1.000000p-21f    /* binary32 4.7683716e-7 */

#endif /* MACHRT_LAYOUT_H */
