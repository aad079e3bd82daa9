# machrt.inc: the memory image's offsets and the path tracer's constants, for kernels.
# Generated from kernels/src/layout.rs and kernels/src/render.rs; do not edit (a test
# compares it; MACHRT_BLESS=1 cargo test -p machrt-kernels rewrites it).
	.equ LAUNCH_BLOCK,        0x90000000    # launch block address
	.equ LAYOUT_MAGIC,        0x4c54524d    # launch block magic ("MRTL")
	.equ LAYOUT_VERSION,      0x00000003    # launch block layout version
	.equ LB_MAGIC,            0x00000000    # u32 magic
	.equ LB_VERSION,          0x00000004    # u32 layout version
	.equ LB_WIDTH,            0x00000008    # u32 image width
	.equ LB_HEIGHT,           0x0000000c    # u32 image height
	.equ LB_SPP,              0x00000010    # u32 samples per pixel (frames)
	.equ LB_MAX_DEPTH,        0x00000014    # u32 max path segments
	.equ LB_FIRST_FRAME,      0x00000018    # u32 first frame index
	.equ LB_CAM_POS,          0x00000020    # f32[3] camera position
	.equ LB_CAM_CORNER,       0x00000030    # f32[3] direction to pixel (0,0)'s corner
	.equ LB_CAM_DU,           0x00000040    # f32[3] direction step per pixel right
	.equ LB_CAM_DV,           0x00000050    # f32[3] direction step per pixel down
	.equ LB_ROOT,             0x00000060    # u32 root node address
	.equ LB_TREELETS,         0x0000006c    # u32 treelet table address
	.equ LB_MATERIALS,        0x00000078    # u32 material table address
	.equ LB_LIGHTS,           0x00000080    # u32 light table address
	.equ LB_LIGHT_COUNT,      0x00000084    # u32 light triangles
	.equ LB_LIGHT_AREA,       0x00000088    # f32 total emitting area
	.equ LB_FRAMEBUFFER,      0x0000008c    # u32 frame buffer address
	.equ LB_PRIMITIVES,       0x00000094    # u32 primitive table address
	.equ LB_PATHS,            0x00000098    # u32 path states address
	.equ LB_WORK_COUNTERS,    0x0000009c    # u32 per-chip work counters address
	.equ LB_RAY_COUNTERS,     0x000000a0    # u32 per-thread ray counters address
	.equ LB_HIT_LOG,          0x000000a4    # u32 hit log address (0: off)
	.equ LB_ORIGIN_STEP,      0x000000a8    # f32 secondary-ray origin step
	.equ NODE_REF0,           0x00000030    # node: child 0 ref
	.equ NODE_REF1,           0x00000034    # node: child 1 ref
	.equ NODE_META0,          0x00000038    # node: child 0 meta
	.equ NODE_META1,          0x0000003c    # node: child 1 meta
	.equ META_CROSS,          0x80000000    # meta: inner child in another treelet (| id)
	.equ META_EMPTY,          0x40000000    # meta: empty child
	.equ TRI_BYTES,           0x00000030    # triangle record size
	.equ TRI_PRIM,            0x00000024    # triangle: primitive id
	.equ TRI_MATERIAL,        0x00000028    # triangle: material id
	.equ TREELET_ENTRY,       0x00000020    # treelet table entry size
	.equ TREELET_ROOT,        0x0000000c    # treelet entry: root node address
	.equ MATERIAL_BYTES,      0x00000020    # material record size
	.equ MAT_KD,              0x00000000    # material: f32[3] Kd
	.equ MAT_KE,              0x0000000c    # material: f32[3] Ke
	.equ LIGHT_BYTES,         0x00000040    # light record size
	.equ LIGHT_CDF,           0x00000028    # light: f32 cumulative area
	.equ LIGHT_MATERIAL,      0x00000030    # light: u32 material id
	.equ PATH_BYTES,          0x00000050    # path state size
	.equ PATH_TP,             0x00000000    # path: f32[3] throughput
	.equ PATH_PDF,            0x0000000c    # path: f32 BSDF pdf
	.equ PATH_PREV,           0x00000010    # path: f32[3] previous vertex
	.equ PATH_RNG,            0x0000001c    # path: u32[2] PCG32 state (low, high)
	.equ PATH_NEE,            0x00000028    # path: f32[3][2] pending light, by segment parity
	.equ PATH_SUM,            0x00000040    # path: f32[3] sum of finished frames
	.equ RAY_COUNTER_BYTES,   0x00000010    # per-thread ray counters size
	.equ RC_CAMERA,           0x00000000    # counter: camera rays
	.equ RC_BOUNCE,           0x00000004    # counter: bounce rays
	.equ RC_SHADOW,           0x00000008    # counter: shadow rays
	.equ HIT_LOG_BYTES,       0x00000008    # hit log slot size
	.equ PIXEL_BLOCK,         0x00000100    # pixels dealt to chips in blocks of this many
	.equ PIXEL_BLOCK_SHIFT,   0x00000008    # log2 of PIXEL_BLOCK
	.equ KIND_PATH,           0x00000001    # ray kind bit: a path ray (else a shadow ray)
	.equ PCG_MUL_LO,          0x4c957f2d    # PCG32 multiplier, low word
	.equ PCG_MUL_HI,          0x5851f42d    # PCG32 multiplier, high word
	.equ F_ONE,               0x3f800000    # binary32 1e0
	.equ F_HALF,              0x3f000000    # binary32 5e-1
	.equ F_FOUR,              0x40800000    # binary32 4e0
	.equ F_MINUS_ONE,         0xbf800000    # binary32 -1e0
	.equ F_INF,               0x7f800000    # binary32 inf
	.equ F_UNIT_24,           0x33800000    # binary32 5.9604645e-8
	.equ F_HALF_PI,           0x3fc90fdb    # binary32 1.5707964e0
	.equ F_INV_SQRT2,         0x3f3504f3    # binary32 7.0710677e-1
	.equ F_INV_PI,            0x3ea2f983    # binary32 3.1830987e-1
	.equ F_SIN3,              0xbe2aaaab    # binary32 -1.6666667e-1
	.equ F_SIN5,              0x3c088889    # binary32 8.333334e-3
	.equ F_SIN7,              0xb9500d01    # binary32 -1.984127e-4
	.equ F_SIN9,              0x3638ef1d    # binary32 2.7557319e-6
	.equ F_COS2,              0xbf000000    # binary32 -5e-1
	.equ F_COS4,              0x3d2aaaab    # binary32 4.1666668e-2
	.equ F_COS6,              0xbab60b61    # binary32 -1.3888889e-3
	.equ F_COS8,              0x37d00d01    # binary32 2.4801588e-5
	.equ F_SHADOW_REACH,      0x3f7ff000    # binary32 9.9975586e-1
	.equ F_OFFSET_ULP,        0x35000000    # binary32 4.7683716e-7
