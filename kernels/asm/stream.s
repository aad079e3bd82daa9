# stream.s: the path tracer on stream hardware (Dual Streaming, Mach-RT). Teaching notes:
#
# * Rays, not threads, carry the work. Each chip owns blocks of pixels (memmap::pixel_owner);
#   its threads generate one camera ray per pixel with rt.emit (tag = the pixel, kind = what
#   the ray is for) and meet at rt.sync, where the emitted rays become a wavefront, all queued
#   at the root treelet.
# * Then every thread loops on rt.fetch. The stream scheduler hands out a ray together with
#   the treelet it waits in (only treelets in the scene buffer, the working set). The thread
#   reads the ray's hit record (rt.ldhit: a closer hit found elsewhere culls boxes here),
#   walks that treelet alone with a small local stack, and where the walk would cross into a
#   child treelet it queues the ray there instead (rt.enq: an index, not a copy). At the
#   end it commits its hit (rt.commit keeps the closer one; equal t: the lower primitive id).
# * When no ray is left in any treelet, rt.fetch hands out each ray once more (-2) with its
#   final hit record, for shading: emitted light and next-event light go to the pixel
#   accumulators (rt.accum, added at the wavefront's end in ray order), and the vertex emits
#   the next wavefront's shadow ray and bounce ray. A path's state between wavefronts is in
#   memory, per pixel (layout.rs: path state). -1 means the wavefront is done: rt.sync again.
# * A ray's kind is segment * 2 + KIND_PATH (path rays) or segment * 2 (shadow rays): the next
#   wavefront is sorted by (tag, kind, ...), so a pixel's shadow ray adds its light before the
#   path ray of the same wavefront adds its own: the order the reference renderer adds them.
# * Frames: after a frame's last wavefront each thread adds its pixels' frame into their sums.
#
#   machrt asm kernels/asm/stream.s -o stream     # assemble it yourself
#   machrt render --arch mach-rt -o out            # what `render` runs

	.include "path.s"                # (it includes machrt.inc)

# rd = this thread's rank among its chip's threads (tm * ntp + tp).
.macro CHIP_RANK rd
	csrr \rd, rt.tp
	csrr t0, rt.tm
	csrr t1, rt.ntp
	mul t0, t0, t1
	add \rd, \rd, t0
.endm

# rd += the chip's thread count: the thread's next share of the chip's pixels.
.macro NEXT_RANK rd
	csrr t0, rt.ntp
	csrr t1, rt.ntm
	mul t0, t0, t1
	add \rd, \rd, t0
.endm

	.text
	.globl _start
_start:
	THREAD_SETUP
	lw s10, LB_PATHS(s0)         # s10 -> path states
	sw zero, V_FRAME(s9)
frame:
	# Ray generation: this thread's share of the chip's pixels, one camera ray each.
	CHIP_RANK a4                 # a4: the thread's rank in its chip
camera:
	mv a0, a4
	csrr a1, rt.chip
	csrr a2, rt.nchips
	call chip_pixel
	lw t0, LB_WIDTH(s0)
	lw t1, LB_HEIGHT(s0)
	mul t0, t0, t1
	bgeu a0, t0, wave
	mv s1, a0
	lw a1, LB_FIRST_FRAME(s0)
	lw t0, V_FRAME(s9)
	add a1, a1, t0
	mv s11, a4
	call rng_seed
	call camera_ray
	mv a4, s11
	call path_state
	call save_path
	li t0, 1 * 2 + KIND_PATH
	rt.emit s1, t0
	COUNT RC_CAMERA
	NEXT_RANK a4
	j camera

wave:
	rt.sync a0                   # the emitted rays become the wavefront
	beqz a0, frame_done
fetch:
	rt.fetch a0
	bgez a0, traverse
	li t0, -2
	beq a0, t0, shade
	j wave                       # -1: this wavefront is over

# ---------------------------------------------------------------------------------------------

# A path ray keeps the closest hit; a shadow ray (a5 = 0) stops at its first.
.macro STREAM_TRI
	lw t3, TRI_PRIM(t1)
	rt.tri t4, t1, t3
	beqz t4, 4f
	beqz a5, blocked
4:
.endm

# A child in another treelet: queue the ray there (the id is meta without META_CROSS).
.macro ENQUEUE inner
	slli t2, t2, 1
	srli t2, t2, 1
	rt.enq t2
.endm

# traverse: the fetched ray in treelet a0, walked within that treelet only (walk.s).
traverse:
	rt.geti a5, RT_KIND
	andi a5, a5, KIND_PATH       # a5: 1 closest hit, 0 any hit
	rt.ldhit t0
	bnez a5, 1f
	bgez t0, fetch               # a shadow ray already blocked elsewhere: nothing to do
1:	lw t1, LB_TREELETS(s0)
	slli t0, a0, 5               # * TREELET_ENTRY
	add t1, t1, t0
	lw t0, TREELET_ROOT(t1)
	WALK STREAM_TRI, ENQUEUE
walk_done:
	rt.commit t0                 # keep the closer of this hit and the record's
	j fetch
blocked:
	mv sp, a6                    # a shadow ray hit something: stop
	j walk_done

# ---------------------------------------------------------------------------------------------
# shade: a ray handed out with its final hit record.
shade:
	rt.geti s1, RT_TAG
	rt.geti t0, RT_KIND
	srli s6, t0, 1               # the wavefront's segment
	andi t0, t0, KIND_PATH
	rt.geti s11, RT_HIT_PRIM     # (s11: the primitive, until path_state)
	bnez t0, shade_path
	# A shadow ray: unoccluded, it brings the light its vertex computed.
	slti a0, s11, 0
	xori a0, a0, 1               # 1: occluded
	li a1, 1
	li a2, 1
	mv a3, s6
	call log_hit
	bgez s11, fetch
	call path_state
	andi t0, s6, 1
	li t1, 12
	mul t0, t0, t1
	add t0, t0, a0
	flw fa1, PATH_NEE(t0)
	flw fa2, PATH_NEE+4(t0)
	flw fa3, PATH_NEE+8(t0)
	rt.accum fa1, fa2, fa3
	j fetch

shade_path:
	rt.getf fa0, RT_HIT_T
	mv a0, s11
	fmv.x.w a1, fa0
	li a2, 0
	mv a3, s6
	call log_hit
	bltz s11, fetch              # a miss ends the path
	lw t0, LB_PRIMITIVES(s0)
	slli t1, s11, 2
	add t0, t0, t1
	lw a4, 0(t0)                 # the hit triangle's record (path_state, load_path keep a4, fa0)
	call path_state
	call load_path
	mv a0, a4
	call surface
	beqz a0, 1f
	rt.accum fa1, fa2, fa3       # emitted light
1:	call draw5
	beq s6, s7, fetch            # the last segment: the path ends here
	call vertex_lights
	beqz a0, 2f
	call shadow_ray
	addi t0, s6, 1
	slli t0, t0, 1               # kind: segment + 1, shadow
	rt.emit s1, t0
	COUNT RC_SHADOW
	call path_state              # its light waits in the path state, by segment parity
	addi t0, s6, 1
	andi t0, t0, 1
	li t1, 12
	mul t0, t0, t1
	add t0, t0, a0
	flw ft0, V_NEE(s9)
	fsw ft0, PATH_NEE(t0)
	flw ft0, V_NEE+4(s9)
	fsw ft0, PATH_NEE+4(t0)
	flw ft0, V_NEE+8(s9)
	fsw ft0, PATH_NEE+8(t0)
2:	call bounce
	beqz a0, fetch
	addi t0, s6, 1
	slli t0, t0, 1
	addi t0, t0, KIND_PATH       # kind: segment + 1, path
	rt.emit s1, t0
	COUNT RC_BOUNCE
	call path_state
	call save_path
	j fetch

# path_state: a0 = the path state of pixel s1. t0.
path_state:
	li t0, PATH_BYTES
	mul a0, s1, t0
	add a0, a0, s10
	ret

# save_path / load_path: throughput, pdf, previous vertex and PCG32 state to / from the path
# state at a0 (the increment follows from the pixel).
save_path:
	fsw fs0, PATH_TP(a0)
	fsw fs1, PATH_TP+4(a0)
	fsw fs2, PATH_TP+8(a0)
	fsw fs3, PATH_PDF(a0)
	fsw fs4, PATH_PREV(a0)
	fsw fs5, PATH_PREV+4(a0)
	fsw fs6, PATH_PREV+8(a0)
	sw s2, PATH_RNG(a0)
	sw s3, PATH_RNG+4(a0)
	ret
load_path:
	flw fs0, PATH_TP(a0)
	flw fs1, PATH_TP+4(a0)
	flw fs2, PATH_TP+8(a0)
	flw fs3, PATH_PDF(a0)
	flw fs4, PATH_PREV(a0)
	flw fs5, PATH_PREV+4(a0)
	flw fs6, PATH_PREV+8(a0)
	lw s2, PATH_RNG(a0)
	lw s3, PATH_RNG+4(a0)
	slli s4, s1, 1
	ori s4, s4, 1
	srli s5, s1, 31
	ret

# ---------------------------------------------------------------------------------------------
# frame_done: every wavefront of the frame is over and its light is in the frame buffer. Add
# this thread's pixels into their sums (the first frame's sum is 0 + frame, as the reference's
# is), clear them for the next frame, or after the last frame write sum * (1 / spp).
frame_done:
	lw t0, V_FRAME(s9)
	addi t0, t0, 1
	sw t0, V_FRAME(s9)
	lw t1, LB_SPP(s0)
	fcvt.s.wu fa5, t1
	fdiv.s fa5, fs11, fa5        # 1 / spp
	sltu a5, t0, t1              # a5: another frame follows
	CHIP_RANK a4
1:	mv a0, a4
	csrr a1, rt.chip
	csrr a2, rt.nchips
	call chip_pixel
	lw t0, LB_WIDTH(s0)
	lw t1, LB_HEIGHT(s0)
	mul t0, t0, t1
	bgeu a0, t0, 4f
	mv s1, a0
	call path_state
	mv t2, a0                    # t2 -> the path state
	lw t0, LB_FRAMEBUFFER(s0)
	li t1, 12
	mul t1, s1, t1
	add t0, t0, t1               # t0 -> the pixel
	fmv.w.x ft3, zero
	li t3, 0
2:	add t4, t0, t3
	add t5, t2, t3
	flw ft0, 0(t4)
	flw ft1, PATH_SUM(t5)
	fadd.s ft1, ft1, ft0         # sum += frame
	beqz a5, 3f
	fsw ft1, PATH_SUM(t5)
	fsw ft3, 0(t4)
	j 5f
3:	fmul.s ft1, ft1, fa5
	fsw ft1, 0(t4)
5:	addi t3, t3, 4
	li t6, 12
	bne t3, t6, 2b
	NEXT_RANK a4
	j 1b
4:	bnez a5, frame
	li a0, 0
	li a7, SYS_EXIT
	ecall
