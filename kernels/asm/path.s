# path.s: the path tracer's arithmetic, shared by the conventional and the stream kernel.
#
# This file is the assembly twin of kernels/src/render.rs (the host reference renderer). Every
# binary32 operation below is the reference's operation, on the same operands, in the same
# order, and there is no fused multiply-add on either side: that is what makes an emulated frame
# equal the reference frame bit for bit. When you change one, change the other.
#
# Register conventions (both kernels; the routines here keep them):
#   s0  launch block address          s6  segment of the ray being shaded (1 = camera ray)
#   s1  pixel index                   s7  max depth (path segments)
#   s2  PCG32 state, low word         s8  this thread's ray counters
#   s3  PCG32 state, high word        s9  this thread's vertex block (scratch, below)
#   s4  PCG32 increment, low word     s10, s11  the kernel's own
#   s5  PCG32 increment, high word    gp  the float constant table (K_* offsets)
#   fs0-fs2  path throughput          fs7-fs9  radiance (conventional kernel)
#   fs3      BSDF pdf of the ray      fs10     total emitting area
#   fs4-fs6  previous vertex          fs11     1.0
# Routines may use every t, a, ft and fa register. Those that call others keep their return
# address in the vertex block. fmath.s holds the constants and vector macros, pcg.s the
# random streams, walk.s the BVH walk.

	.include "pcg.s"
	.include "walk.s"

# The vertex block: what one path vertex needs between routines.
	.equ V_P, 0                  # f32[3] hit point
	.equ V_N, 12                 # f32[3] normal facing the incoming ray
	.equ V_KD, 24                # f32[3] diffuse albedo
	.equ V_ORIGIN, 36            # f32[3] offset origin of the rays leaving the vertex
	.equ V_U, 48                 # f32[5] the vertex's random numbers
	.equ V_WI, 68                # f32[3] shadow ray direction
	.equ V_REACH, 80             # f32 shadow ray t_max
	.equ V_NEE, 84               # f32[3] light the shadow ray brings if unoccluded
	.equ V_RA_KERNEL, 96         # return addresses of routines that call others
	.equ V_RA_CAMERA, 100
	.equ V_RA_DRAW, 104
	.equ V_FRAME, 108            # the kernel's frame counter
	.equ V_BYTES, 112

# Common setup of a thread: s0, gp, s7, s8, s9, fs10, fs11. Without a scene of this layout
# in the launch block (a kernel run by `machrt run` rather than `machrt render`) it says so.
.macro THREAD_SETUP
	li s0, LAUNCH_BLOCK
	lw t0, LB_MAGIC(s0)
	li t1, LAYOUT_MAGIC
	bne t0, t1, no_scene
	lw t0, LB_VERSION(s0)
	li t1, LAYOUT_VERSION
	bne t0, t1, no_scene
	la gp, fconsts
	lw s7, LB_MAX_DEPTH(s0)
	csrr t0, rt.tid
	li t1, RAY_COUNTER_BYTES
	mul t0, t0, t1
	lw s8, LB_RAY_COUNTERS(s0)
	add s8, s8, t0
	addi sp, sp, -V_BYTES
	mv s9, sp
	flw fs10, LB_LIGHT_AREA(s0)
	flw fs11, K_ONE(gp)
.endm

# counter += 1 at offset off of this thread's ray counters.
.macro COUNT off
	lw t0, \off(s8)
	addi t0, t0, 1
	sw t0, \off(s8)
.endm

# draw5: the vertex's five random numbers into V_U: light choice, light point (2), bounce (2).
draw5:
	sw ra, V_RA_DRAW(s9)
	mv a2, s9
	addi a3, s9, 20
1:	call rng_float
	fsw fa0, V_U(a2)
	addi a2, a2, 4
	bne a2, a3, 1b
	lw ra, V_RA_DRAW(s9)
	ret

# ---------------------------------------------------------------------------------------------
# out = (corner + du fx) + dv fy for the axis at byte offset `axis`; fx in ft0, fy in ft1.
.macro CAMERA_AXIS axis, out
	flw ft2, LB_CAM_CORNER+\axis(s0)
	flw ft3, LB_CAM_DU+\axis(s0)
	flw ft4, LB_CAM_DV+\axis(s0)
	fmul.s ft3, ft3, ft0
	fadd.s ft2, ft2, ft3
	fmul.s ft4, ft4, ft1
	fadd.s \out, ft2, ft4
.endm

# camera_ray: the ray through a jittered point of pixel s1 (the stream must be seeded): sets
# the ray state, and starts the path: throughput 1, pdf 0, previous vertex the camera.
camera_ray:
	sw ra, V_RA_CAMERA(s9)
	call rng_float
	fmv.s fa1, fa0               # jitter x
	call rng_float               # fa0: jitter y
	lw t0, LB_WIDTH(s0)
	remu t1, s1, t0
	divu t2, s1, t0
	fcvt.s.wu ft0, t1
	fcvt.s.wu ft1, t2
	fadd.s ft0, ft0, fa1         # fx = x + jx
	fadd.s ft1, ft1, fa0         # fy = y + jy
	CAMERA_AXIS 0, fa2           # dir = (corner + du fx) + dv fy, per axis
	CAMERA_AXIS 4, fa3
	CAMERA_AXIS 8, fa4
	NORMALIZE fa2, fa3, fa4, ft5, ft6
	flw fs4, LB_CAM_POS(s0)      # the camera is the path's first vertex
	flw fs5, LB_CAM_POS+4(s0)
	flw fs6, LB_CAM_POS+8(s0)
	rt.orig fs4, fs5, fs6
	rt.dir fa2, fa3, fa4
	fmv.w.x ft0, zero
	flw ft1, K_INF(gp)
	rt.tlim ft0, ft1
	fmv.s fs0, fs11
	fmv.s fs1, fs11
	fmv.s fs2, fs11
	fmv.w.x fs3, zero
	lw ra, V_RA_CAMERA(s9)
	ret

# ---------------------------------------------------------------------------------------------
# surface: the hit of the ray in ray state at distance fa0 on the triangle record at a0.
# Stores the hit point, the facing normal and Kd in the vertex block. Returns a0 = 1 with the
# emitted light, weighted by MIS against light sampling, in fa1-fa3; else a0 = 0.
surface:
	rt.getf ft3, RT_DIR_X
	rt.getf ft4, RT_DIR_Y
	rt.getf ft5, RT_DIR_Z
	rt.getf ft0, RT_ORIGIN_X     # p = origin + dir t
	fmul.s ft6, ft3, fa0
	fadd.s ft6, ft0, ft6
	rt.getf ft0, RT_ORIGIN_Y
	fmul.s ft7, ft4, fa0
	fadd.s ft7, ft0, ft7
	rt.getf ft0, RT_ORIGIN_Z
	fmul.s ft8, ft5, fa0
	fadd.s ft8, ft0, ft8
	fsw ft6, V_P(s9)
	fsw ft7, V_P+4(s9)
	fsw ft8, V_P+8(s9)
	TRI_NORMAL a0, fa1, fa2, fa3, fa4, fa5, fa6   # the geometric normal, ft9-ft11
	DOT fa7, ft9, ft10, ft11, ft3, ft4, ft5, ft0
	fneg.s fa7, fa7              # cos_out = -(ng . dir)
	# Material: Kd into the vertex block, Ke into fa4-fa6.
	lw t0, TRI_MATERIAL(a0)
	slli t0, t0, 5
	lw t1, LB_MATERIALS(s0)
	add t1, t1, t0
	flw ft0, MAT_KD(t1)
	flw ft1, MAT_KD+4(t1)
	flw ft2, MAT_KD+8(t1)
	fsw ft0, V_KD(s9)
	fsw ft1, V_KD+4(s9)
	fsw ft2, V_KD+8(s9)
	flw fa4, MAT_KE(t1)
	flw fa5, MAT_KE+4(t1)
	flw fa6, MAT_KE+8(t1)
	# The normal facing the ray: ng, or ng * -1 when the ray arrives from behind.
	fmv.w.x ft0, zero
	flt.s t0, fa7, ft0
	beqz t0, 1f
	flw ft1, K_MINUS_ONE(gp)
	fmul.s ft2, ft9, ft1
	fsw ft2, V_N(s9)
	fmul.s ft2, ft10, ft1
	fsw ft2, V_N+4(s9)
	fmul.s ft2, ft11, ft1
	fsw ft2, V_N+8(s9)
	j 2f
1:	fsw ft9, V_N(s9)
	fsw ft10, V_N+4(s9)
	fsw ft11, V_N+8(s9)
2:	# Emission, on the front side of an emitter only.
	li a0, 0
	flt.s t0, ft0, fa7           # cos_out > 0
	beqz t0, 9f
	flt.s t0, ft0, fa4
	flt.s t1, ft0, fa5
	or t0, t0, t1
	flt.s t1, ft0, fa6
	or t0, t0, t1
	beqz t0, 9f
	fmv.s ft1, fs11              # weight 1 for a camera ray (pdf 0)
	feq.s t0, fs3, ft0
	bnez t0, 3f
	fsub.s ft2, ft6, fs4         # d = p - prev
	fsub.s ft3, ft7, fs5
	fsub.s ft4, ft8, fs6
	DOT ft5, ft2, ft3, ft4, ft2, ft3, ft4, ft1
	fmul.s ft1, fa7, fs10
	fdiv.s ft5, ft5, ft1         # light pdf = |d|^2 / (cos_out area)
	fmul.s ft2, fs3, fs3         # weight = pdf^2 / (pdf^2 + light_pdf^2)
	fmul.s ft3, ft5, ft5
	fadd.s ft3, ft2, ft3
	fdiv.s ft1, ft2, ft3
3:	fmul.s fa1, fs0, fa4         # (throughput * Ke) * weight
	fmul.s fa1, fa1, ft1
	fmul.s fa2, fs1, fa5
	fmul.s fa2, fa2, ft1
	fmul.s fa3, fs2, fa6
	fmul.s fa3, fa3, ft1
	li a0, 1
9:	ret

# ---------------------------------------------------------------------------------------------
# V_NEE[axis] = (throughput * ((Kd / pi) * s)) * Le for the axis at byte offset `axis`, with
# 1/pi in ft2, s = cos_surf weight / light_pdf in ft4, the light's material at t1.
.macro NEE_AXIS axis, tp
	flw ft5, V_KD+\axis(s9)
	fmul.s ft5, ft5, ft2         # albedo = Kd / pi
	fmul.s ft5, ft5, ft4         # f
	fmul.s ft5, \tp, ft5         # (throughput f) Le
	flw ft6, MAT_KE+\axis(t1)
	fmul.s ft5, ft5, ft6
	fsw ft5, V_NEE+\axis(s9)
.endm

# vertex_lights: offsets the vertex's origin (V_ORIGIN), then next-event estimation: a light
# triangle chosen by area with V_U[0], a uniform point on it from V_U[1..2]. Returns a0 = 1
# when the point can light the vertex, with the shadow ray in V_WI / V_REACH and the light it
# brings if unoccluded in V_NEE; else a0 = 0.
vertex_lights:
	# origin = offset_origin(p, n): off the surface by its rounding error's bound.
	flw ft0, V_P(s9)
	flw ft1, V_P+4(s9)
	flw ft2, V_P+8(s9)
	flw ft3, V_N(s9)
	flw ft4, V_N+4(s9)
	flw ft5, V_N+8(s9)
	lui t3, 0x7f800
	OFFSET_ORIGIN ft0, ft1, ft2, ft3, ft4, ft5, t3, t0, ft6, ft7, ft8
	fsw ft0, V_ORIGIN(s9)
	fsw ft1, V_ORIGIN+4(s9)
	fsw ft2, V_ORIGIN+8(s9)
	# Choose the light: the first whose cumulative area exceeds u0 * total area.
	li a0, 0
	lw t1, LB_LIGHT_COUNT(s0)
	beqz t1, 9f
	lw t2, LB_LIGHTS(s0)
	flw ft0, V_U(s9)
	fmul.s ft0, ft0, fs10        # target
	li t3, 0
6:	addi t4, t3, 1
	bgeu t4, t1, 7f
	flw ft1, LIGHT_CDF(t2)
	fle.s t5, ft1, ft0
	beqz t5, 7f
	addi t3, t3, 1
	addi t2, t2, LIGHT_BYTES
	j 6b
7:	# t2: the light; its normal nl (ft9-ft11). Its point: barycentrics (1 - su, u2 su,
	# (1 - b0) - b1), su = sqrt(u1).
	TRI_NORMAL t2, ft3, ft4, ft5, ft6, ft7, ft8
	flw ft0, V_U+4(s9)
	fsqrt.s ft0, ft0             # su
	fsub.s ft1, fs11, ft0        # b0
	flw ft2, V_U+8(s9)
	fmul.s ft2, ft2, ft0         # b1
	fsub.s ft3, fs11, ft1
	fsub.s ft3, ft3, ft2         # b2
	# q = (l0 b0 + l1 b1) + l2 b2, per axis into V_WI for now.
	mv a1, t2
	mv a3, s9
	addi a4, a1, 12
8:	flw ft4, 0(a1)
	fmul.s ft4, ft4, ft1
	flw ft5, 12(a1)
	fmul.s ft5, ft5, ft2
	fadd.s ft4, ft4, ft5
	flw ft5, 24(a1)
	fmul.s ft5, ft5, ft3
	fadd.s ft4, ft4, ft5
	fsw ft4, V_WI(a3)
	addi a1, a1, 4
	addi a3, a3, 4
	bne a1, a4, 8b
	flw fa0, V_WI(s9)
	flw fa1, V_WI+4(s9)
	flw fa2, V_WI+8(s9)
	# q moved off the light toward the vertex by its rounding error's bound, then d = q - origin.
	lui t3, 0x7f800
	OFFSET_ORIGIN fa0, fa1, fa2, ft9, ft10, ft11, t3, t0, ft0, ft1, ft2
	flw ft0, V_ORIGIN(s9)
	fsub.s fa0, fa0, ft0
	flw ft0, V_ORIGIN+4(s9)
	fsub.s fa1, fa1, ft0
	flw ft0, V_ORIGIN+8(s9)
	fsub.s fa2, fa2, ft0
	DOT fa3, fa0, fa1, fa2, fa0, fa1, fa2, ft4   # dist2
	fsqrt.s fa4, fa3             # dist
	fdiv.s ft4, fs11, fa4
	fmul.s fa0, fa0, ft4         # wi = d * (1 / dist)
	fmul.s fa1, fa1, ft4
	fmul.s fa2, fa2, ft4
	flw ft0, V_N(s9)
	flw ft1, V_N+4(s9)
	flw ft2, V_N+8(s9)
	DOT fa5, ft0, ft1, ft2, fa0, fa1, fa2, ft4   # cos_surf = n . wi
	# cos_light = -(nl . wi).
	DOT fa6, ft9, ft10, ft11, fa0, fa1, fa2, ft0
	fneg.s fa6, fa6              # cos_light
	fmv.w.x ft0, zero
	flt.s t0, ft0, fa5
	beqz t0, 9f
	flt.s t0, ft0, fa6
	beqz t0, 9f
	fsw fa0, V_WI(s9)
	fsw fa1, V_WI+4(s9)
	fsw fa2, V_WI+8(s9)
	flw ft1, K_SHADOW_REACH(gp)
	fmul.s ft1, fa4, ft1
	fsw ft1, V_REACH(s9)
	# The light it brings: throughput * f * Le, f = (Kd / pi) (cos_surf weight / light_pdf).
	fmul.s ft1, fa6, fs10
	fdiv.s ft1, fa3, ft1         # light_pdf = dist2 / (cos_light area)
	flw ft2, K_INV_PI(gp)
	fmul.s ft3, fa5, ft2         # bsdf pdf = cos_surf / pi
	fmul.s ft4, ft1, ft1
	fmul.s ft3, ft3, ft3
	fadd.s ft3, ft4, ft3
	fdiv.s ft4, ft4, ft3         # weight
	fmul.s ft4, fa5, ft4
	fdiv.s ft4, ft4, ft1         # cos_surf weight / light_pdf
	lw t0, LIGHT_MATERIAL(t2)
	slli t0, t0, 5
	lw t1, LB_MATERIALS(s0)
	add t1, t1, t0               # the light's material: Le
	NEE_AXIS 0, fs0
	NEE_AXIS 4, fs1
	NEE_AXIS 8, fs2
	li a0, 1
9:	ret

# shadow_ray: the ray state from V_ORIGIN along V_WI over (0, V_REACH).
shadow_ray:
	flw ft0, V_ORIGIN(s9)
	flw ft1, V_ORIGIN+4(s9)
	flw ft2, V_ORIGIN+8(s9)
	rt.orig ft0, ft1, ft2
	flw ft0, V_WI(s9)
	flw ft1, V_WI+4(s9)
	flw ft2, V_WI+8(s9)
	rt.dir ft0, ft1, ft2
	fmv.w.x ft0, zero
	flw ft1, V_REACH(s9)
	rt.tlim ft0, ft1
	ret

# ---------------------------------------------------------------------------------------------
# bounce: a cosine-weighted direction around V_N from V_U[3..4]; throughput *= Kd, pdf =
# (n . wo) / pi. Returns a0 = 0 when the path ends (zero throughput or pdf <= 0); else a0 = 1,
# the previous vertex is the origin, and the ray state holds the bounce ray.
bounce:
	# sin and cos of 2 pi u4: quadrant q = floor(4 u), theta = (4u - q - 1/2) pi/2.
	flw ft0, V_U+16(s9)
	flw ft1, K_FOUR(gp)
	fmul.s ft0, ft0, ft1         # t = 4u
	fcvt.w.s t0, ft0, rtz
	bgez t0, 1f                  # clamp q to 0..3
	li t0, 0
1:	li t1, 3
	ble t0, t1, 2f
	mv t0, t1
2:	fcvt.s.w ft1, t0
	fsub.s ft0, ft0, ft1
	flw ft1, K_HALF(gp)
	fsub.s ft0, ft0, ft1
	flw ft1, K_HALF_PI(gp)
	fmul.s ft0, ft0, ft1         # theta
	fmul.s ft1, ft0, ft0         # x2
	flw ft2, K_SIN9(gp)          # s = theta (1 + x2 (S3 + x2 (S5 + x2 (S7 + x2 S9))))
	fmul.s ft2, ft1, ft2
	flw ft3, K_SIN7(gp)
	fadd.s ft2, ft3, ft2
	fmul.s ft2, ft1, ft2
	flw ft3, K_SIN5(gp)
	fadd.s ft2, ft3, ft2
	fmul.s ft2, ft1, ft2
	flw ft3, K_SIN3(gp)
	fadd.s ft2, ft3, ft2
	fmul.s ft2, ft1, ft2
	fadd.s ft2, fs11, ft2
	fmul.s ft2, ft0, ft2         # s
	flw ft3, K_COS8(gp)          # c = 1 + x2 (C2 + x2 (C4 + x2 (C6 + x2 C8)))
	fmul.s ft3, ft1, ft3
	flw ft4, K_COS6(gp)
	fadd.s ft3, ft4, ft3
	fmul.s ft3, ft1, ft3
	flw ft4, K_COS4(gp)
	fadd.s ft3, ft4, ft3
	fmul.s ft3, ft1, ft3
	flw ft4, K_COS2(gp)
	fadd.s ft3, ft4, ft3
	fmul.s ft3, ft1, ft3
	fadd.s ft3, fs11, ft3        # c
	flw ft4, K_INV_SQRT2(gp)     # rotate by pi/4
	fadd.s ft5, ft2, ft3
	fmul.s ft5, ft5, ft4         # sa = (s + c) / sqrt 2
	fsub.s ft6, ft3, ft2
	fmul.s ft6, ft6, ft4         # ca = (c - s) / sqrt 2
	# then by q quarter turns: (sin, cos) into (ft7, ft8).
	beqz t0, 3f
	li t1, 1
	beq t0, t1, 4f
	li t1, 2
	beq t0, t1, 5f
	fneg.s ft7, ft6              # q = 3: (-ca, sa)
	fmv.s ft8, ft5
	j 6f
3:	fmv.s ft7, ft5               # q = 0: (sa, ca)
	fmv.s ft8, ft6
	j 6f
4:	fmv.s ft7, ft6               # q = 1: (ca, -sa)
	fneg.s ft8, ft5
	j 6f
5:	fneg.s ft7, ft5              # q = 2: (-sa, -ca)
	fneg.s ft8, ft6
6:	# local = (r cos, r sin, sqrt(max(1 - u3, 0))), r = sqrt(u3).
	flw ft0, V_U+12(s9)
	fsqrt.s ft1, ft0             # r
	fmul.s fa0, ft1, ft8         # local x
	fmul.s fa1, ft1, ft7         # local y
	fsub.s ft2, fs11, ft0
	fmv.w.x ft3, zero
	fmax.s ft2, ft2, ft3
	fsqrt.s fa2, ft2             # local z
	# The basis around n (Duff et al. 2017): sign = copysign(1, nz), a = -1 / (sign + nz),
	# b = nx ny a, b1 = (1 + sign nx nx a, sign b, -sign nx), b2 = (b, sign + ny ny a, -ny).
	flw fa3, V_N(s9)
	flw fa4, V_N+4(s9)
	flw fa5, V_N+8(s9)
	fsgnj.s ft0, fs11, fa5       # sign
	fadd.s ft1, ft0, fa5
	flw ft2, K_MINUS_ONE(gp)
	fdiv.s ft1, ft2, ft1         # a
	fmul.s ft2, fa3, fa4
	fmul.s ft2, ft2, ft1         # b
	fmul.s ft3, ft0, fa3         # b1x = 1 + ((sign nx) nx) a
	fmul.s ft3, ft3, fa3
	fmul.s ft3, ft3, ft1
	fadd.s ft3, fs11, ft3
	fmul.s ft4, ft0, ft2         # b1y = sign b
	fneg.s ft5, ft0              # b1z = (-sign) nx
	fmul.s ft5, ft5, fa3
	fmul.s ft6, fa4, fa4         # b2y = sign + (ny ny) a   (b2x = b, b2z = -ny)
	fmul.s ft6, ft6, ft1
	fadd.s ft6, ft0, ft6
	fneg.s ft7, fa4
	# wo = (b1 lx + b2 ly) + n lz, normalised.
	fmul.s ft8, ft3, fa0
	fmul.s ft9, ft2, fa1
	fadd.s ft8, ft8, ft9
	fmul.s ft9, fa3, fa2
	fadd.s fa6, ft8, ft9         # wo x
	fmul.s ft8, ft4, fa0
	fmul.s ft9, ft6, fa1
	fadd.s ft8, ft8, ft9
	fmul.s ft9, fa4, fa2
	fadd.s fa7, ft8, ft9         # wo y
	fmul.s ft8, ft5, fa0
	fmul.s ft9, ft7, fa1
	fadd.s ft8, ft8, ft9
	fmul.s ft9, fa5, fa2
	fadd.s ft10, ft8, ft9        # wo z
	NORMALIZE fa6, fa7, ft10, ft0, ft1
	# throughput *= Kd; pdf = (n . wo) / pi.
	flw ft0, V_KD(s9)
	fmul.s fs0, fs0, ft0
	flw ft0, V_KD+4(s9)
	fmul.s fs1, fs1, ft0
	flw ft0, V_KD+8(s9)
	fmul.s fs2, fs2, ft0
	DOT fs3, fa3, fa4, fa5, fa6, fa7, ft10, ft0
	flw ft0, K_INV_PI(gp)
	fmul.s fs3, fs3, ft0
	li a0, 0
	fmv.w.x ft0, zero
	feq.s t0, fs0, ft0           # the path ends when all of the throughput is zero...
	feq.s t1, fs1, ft0
	and t0, t0, t1
	feq.s t1, fs2, ft0
	and t0, t0, t1
	bnez t0, 9f
	fle.s t0, fs3, ft0           # ... or the pdf is not positive
	bnez t0, 9f
	flw fs4, V_ORIGIN(s9)        # the new previous vertex, and the bounce ray
	flw fs5, V_ORIGIN+4(s9)
	flw fs6, V_ORIGIN+8(s9)
	rt.orig fs4, fs5, fs6
	rt.dir fa6, fa7, ft10
	fmv.w.x ft0, zero
	flw ft1, K_INF(gp)
	rt.tlim ft0, ft1
	li a0, 1
9:	ret

# ---------------------------------------------------------------------------------------------
# log_hit: when the launch block names a hit log, its slot for pixel s1, segment a3, kind a2
# (0 path, 1 shadow) gets the words (a0, a1). t0-t2.
log_hit:
	lw t0, LB_HIT_LOG(s0)
	beqz t0, 1f
	mul t1, s1, s7               # ((pixel max_depth + segment - 1) 2 + kind) 8
	add t1, t1, a3
	addi t1, t1, -1
	slli t1, t1, 1
	add t1, t1, a2
	slli t1, t1, 3
	add t0, t0, t1
	sw a0, 0(t0)
	sw a1, 4(t0)
1:	ret

# no_scene: thread 0 explains, every thread exits with status 2.
no_scene:
	csrr t0, rt.tid
	bnez t0, 1f
	la a0, no_scene_text
	li a7, SYS_PRINT_STRING
	ecall
1:	li a0, 2
	li a7, SYS_EXIT
	ecall
	.section .rodata
no_scene_text:
	.asciz "error: the launch block holds no scene in the layout this kernel reads (render kernels with machrt render)\n"
	.text

# chip_pixel: a0 = the a0-th pixel of this chip (chips own blocks of PIXEL_BLOCK pixels, dealt
# round-robin: memmap::pixel_owner). a1 = chip, a2 = chips. t0.
chip_pixel:
	srli t0, a0, PIXEL_BLOCK_SHIFT   # block of this chip
	mul t0, t0, a2
	add t0, t0, a1
	slli t0, t0, PIXEL_BLOCK_SHIFT
	andi a0, a0, PIXEL_BLOCK - 1
	add a0, a0, t0
	ret

