# Benchmark kernel: BVH traversal. Each thread traces RAYS camera rays (pixels tid,
# tid + nthreads, ...) through the scene's BVH with a per-thread stack, testing boxes with
# rt.box and triangles with rt.tri, and stores the sum of the hit primitive ids.
	.equ RAYS, 64
	.equ LB, 0x90000000
	.globl _start
_start:
	csrr s0, rt.tid
	csrr s1, rt.nthreads
	li s2, LB
	lw s3, 0x08(s2)              # width
	lw t0, 0x0c(s2)
	mul s4, s3, t0               # pixels
	lw s6, 0x60(s2)              # root node
	flw fs0, 0x20(s2)            # camera position
	flw fs1, 0x24(s2)
	flw fs2, 0x28(s2)
	flw fs3, 0x30(s2)            # corner direction
	flw fs4, 0x34(s2)
	flw fs5, 0x38(s2)
	flw fs6, 0x40(s2)            # du
	flw fs7, 0x44(s2)
	flw fs8, 0x48(s2)
	flw fs9, 0x50(s2)            # dv
	flw fs10, 0x54(s2)
	flw fs11, 0x58(s2)
	li t0, 0x7f800000
	fmv.w.x ft11, t0             # +inf
	fmv.w.x ft10, zero           # 0
	li s7, 0                     # checksum
	li s8, RAYS
	mv s9, s0                    # pixel
ray:
	remu a0, s9, s4
	remu a1, a0, s3              # x
	divu a2, a0, s3              # y
	fcvt.s.w ft0, a1
	fcvt.s.w ft1, a2
	fmul.s ft2, fs6, ft0
	fadd.s ft2, fs3, ft2
	fmul.s ft3, fs9, ft1
	fadd.s ft2, ft2, ft3
	fmul.s ft4, fs7, ft0
	fadd.s ft4, fs4, ft4
	fmul.s ft3, fs10, ft1
	fadd.s ft4, ft4, ft3
	fmul.s ft5, fs8, ft0
	fadd.s ft5, fs5, ft5
	fmul.s ft3, fs11, ft1
	fadd.s ft5, ft5, ft3
	rt.orig fs0, fs1, fs2
	rt.dir ft2, ft4, ft5
	rt.tlim ft10, ft11
	mv s5, sp                    # stack base
	addi sp, sp, -4
	sw s6, 0(sp)
pop:
	beq sp, s5, traced
	lw a1, 0(sp)
	addi sp, sp, 4
	rt.box a2, a1
	andi t0, a2, 1
	beqz t0, 1f
	lw t2, 48(a1)
	lw t3, 56(a1)
	call child
1:	andi t0, a2, 2
	beqz t0, pop
	lw t2, 52(a1)
	lw t3, 60(a1)
	call child
	j pop
traced:
	rt.geti t0, RT_HIT_PRIM
	add s7, s7, t0
	add s9, s9, s1
	addi s8, s8, -1
	bnez s8, ray
	la t1, results
	slli t2, s0, 2
	add t1, t1, t2
	sw s7, 0(t1)
	li a0, 0
	li a7, SYS_EXIT
	ecall

# child: t2 = ref, t3 = meta. Inner children (meta 0, or a treelet crossing) are pushed; a
# leaf's triangles are tested at once; empty children are skipped.
child:
	li t4, 0x40000000
	beq t3, t4, 3f
	bltz t3, 1f
	bnez t3, 2f
1:	addi sp, sp, -4
	sw t2, 0(sp)
	ret
2:	lw t5, 36(t2)                # primitive id
	rt.tri t6, t2, t5
	addi t2, t2, 48
	addi t3, t3, -1
	bnez t3, 2b
3:	ret
	.bss
	.globl results
results: .zero 4 * 16384
