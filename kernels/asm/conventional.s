# conventional.s: the path tracer on a conventional many-thread ray-tracing processor
# (TRaX / STRaTA style). Teaching notes:
#
# * SPMD: every thread processor runs this program. A thread takes pixels one at a time from
#   its chip's work counter with amoadd.w (the hardware's load balancer is one atomic), and
#   traces each pixel's whole path itself, frame after frame.
# * Traversal is the thread's own: a stack of node addresses in its stack memory, rt.box to
#   test both children of a node at once (it answers which are hit and which is nearer),
#   rt.tri / rt.tria for triangles. The ray lives in the thread's ray state (rt.orig, rt.dir,
#   rt.tlim); rt.tri keeps the closest hit there, and rt.box stops entering boxes beyond it.
# * Treelet boundaries mean nothing here: a child in another treelet is just another node.
# * Chips own disjoint pixel blocks (memmap::pixel_owner), so a pixel's thread, and every
#   count, is the same whatever the host does; the image is the reference renderer's, bit for
#   bit (the arithmetic is path.s, the twin of kernels/src/render.rs).
#
#   machrt asm kernels/asm/conventional.s -o conventional   # assemble it yourself
#   machrt render --arch conventional -o out                 # what `render` runs

	.include "path.s"                # (it includes machrt.inc)

	.text
	.globl _start
_start:
	THREAD_SETUP
	addi sp, sp, -16             # 0(sp): the pixel's sum over frames
	csrr s10, rt.chip
	lw s11, LB_WORK_COUNTERS(s0)
	slli t0, s10, 2
	add s11, s11, t0             # s11 -> this chip's work counter
next_pixel:
	li t0, 1
	amoadd.w a0, t0, (s11)       # the chip's next pixel, by its rank among the chip's pixels
	mv a1, s10
	csrr a2, rt.nchips
	call chip_pixel
	lw t0, LB_WIDTH(s0)
	lw t1, LB_HEIGHT(s0)
	mul t0, t0, t1
	bgeu a0, t0, finished
	mv s1, a0
	# The frames of this pixel, summed in order, then averaged: as the reference does.
	fmv.w.x ft0, zero
	fsw ft0, 0(sp)
	fsw ft0, 4(sp)
	fsw ft0, 8(sp)
	sw zero, V_FRAME(s9)
frame:
	call sample
	flw ft0, 0(sp)
	fadd.s ft0, ft0, fs7
	fsw ft0, 0(sp)
	flw ft0, 4(sp)
	fadd.s ft0, ft0, fs8
	fsw ft0, 4(sp)
	flw ft0, 8(sp)
	fadd.s ft0, ft0, fs9
	fsw ft0, 8(sp)
	lw t0, V_FRAME(s9)
	addi t0, t0, 1
	sw t0, V_FRAME(s9)
	lw t1, LB_SPP(s0)
	bltu t0, t1, frame
	fcvt.s.wu ft0, t1            # pixel = sum * (1 / spp)
	fdiv.s ft0, fs11, ft0
	lw t0, LB_FRAMEBUFFER(s0)
	li t1, 12
	mul t1, s1, t1
	add t0, t0, t1
	flw ft1, 0(sp)
	fmul.s ft1, ft1, ft0
	fsw ft1, 0(t0)
	flw ft1, 4(sp)
	fmul.s ft1, ft1, ft0
	fsw ft1, 4(t0)
	flw ft1, 8(sp)
	fmul.s ft1, ft1, ft0
	fsw ft1, 8(t0)
	j next_pixel
finished:
	li a0, 0
	li a7, SYS_EXIT
	ecall

# sample: the radiance of pixel s1 in frame V_FRAME, into fs7-fs9.
sample:
	sw ra, V_RA_KERNEL(s9)
	mv a0, s1
	lw a1, LB_FIRST_FRAME(s0)
	lw t0, V_FRAME(s9)
	add a1, a1, t0
	call rng_seed
	call camera_ray
	COUNT RC_CAMERA
	fmv.w.x fs7, zero
	fmv.w.x fs8, zero
	fmv.w.x fs9, zero
	li s6, 1
segment:
	call closest                 # a0: triangle record or 0, fa0: t
	mv a4, a0                    # (log_hit keeps a4)
	rt.geti a0, RT_HIT_PRIM
	fmv.x.w a1, fa0
	li a2, 0
	mv a3, s6
	call log_hit
	beqz a4, done
	mv a0, a4
	call surface
	beqz a0, 1f
	fadd.s fs7, fs7, fa1         # radiance += emitted light
	fadd.s fs8, fs8, fa2
	fadd.s fs9, fs9, fa3
1:	call draw5
	beq s6, s7, done
	call vertex_lights
	beqz a0, 2f
	call shadow_ray
	COUNT RC_SHADOW
	call occluded                # a0: 1 when blocked
	mv a4, a0
	li a1, 1
	li a2, 1
	addi a3, s6, 1
	call log_hit
	bnez a4, 2f
	flw ft0, V_NEE(s9)           # radiance += the light's contribution
	fadd.s fs7, fs7, ft0
	flw ft0, V_NEE+4(s9)
	fadd.s fs8, fs8, ft0
	flw ft0, V_NEE+8(s9)
	fadd.s fs9, fs9, ft0
2:	call bounce
	beqz a0, done
	COUNT RC_BOUNCE
	addi s6, s6, 1
	j segment
done:
	lw ra, V_RA_KERNEL(s9)
	ret

# ---------------------------------------------------------------------------------------------
# The walk over the whole BVH (walk.s), for the ray in ray state; treelets mean nothing here.

# closest: a0 = the nearest hit's triangle record (0: none), fa0 = its t.
.macro CLOSEST_TRI
	lw t3, TRI_PRIM(t1)
	rt.tri t4, t1, t3            # keeps the hit if it is the closest so far
	beqz t4, 4f
	mv a0, t1
4:
.endm

closest:
	li a0, 0
	lw t0, LB_ROOT(s0)
	WALK CLOSEST_TRI, AS_INNER
	rt.getf fa0, RT_HIT_T
	ret

# occluded: a0 = 1 when any triangle lies within the ray's (t_min, t_max).
.macro ANY_TRI
	rt.tria t4, t1
	bnez t4, occluded_yes
.endm

occluded:
	lw t0, LB_ROOT(s0)
	WALK ANY_TRI, AS_INNER
	li a0, 0
	ret
occluded_yes:
	mv sp, a6
	li a0, 1
	ret
