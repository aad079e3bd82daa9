# Benchmark kernel: an integer and FP loop (add, shift, xor, multiply, branch; FP add and
# multiply), 20000 iterations per thread; each thread stores its checksum.
	.globl _start
_start:
	csrr s0, rt.tid
	li s1, 20000
	mv a0, s0
	li a1, 0x9e3779b9
	li t0, 0x3f800001
	fmv.w.x fa0, t0
	fmv.w.x fa1, t0
1:	add a0, a0, a1
	slli a2, a0, 3
	xor a0, a0, a2
	mul a3, a0, a1
	srli a3, a3, 7
	add a0, a0, a3
	fmul.s fa2, fa0, fa1
	fadd.s fa0, fa2, fa1
	addi s1, s1, -1
	bnez s1, 1b
	fmv.x.w a4, fa0
	add a0, a0, a4
	la t1, results
	slli t2, s0, 2
	add t1, t1, t2
	sw a0, 0(t1)
	li a0, 0
	li a7, SYS_EXIT
	ecall
	.bss
	.globl results
results: .zero 4 * 16384
