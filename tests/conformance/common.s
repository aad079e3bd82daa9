# Shared by every conformance program: the entry point turns the FPU on, runs `test_main`,
# then prints the signature (the words from begin_signature to end_signature, one hex word a
# line) through the environment's `putc` and ends with its `finish`. Programs store their
# results at s11, which starts at begin_signature.
	.text
	.globl _start
_start:
	li t0, 0x6000              # mstatus.FS = dirty: FP on (QEMU resets it to off)
	csrs mstatus, t0
	csrwi fcsr, 0
	la s11, begin_signature
	call test_main
	la s0, begin_signature
	la s1, end_signature
1:	bgeu s0, s1, 4f
	lw s2, 0(s0)
	li s3, 28
2:	srl a0, s2, s3
	andi a0, a0, 15
	li t0, 10
	blt a0, t0, 3f
	addi a0, a0, 'a' - '0' - 10
3:	addi a0, a0, '0'
	call putc
	addi s3, s3, -4
	bgez s3, 2b
	li a0, '\n'
	call putc
	addi s0, s0, 4
	j 1b
4:	j finish

# save REG: append a register's value to the signature.
	.macro save reg
	sw \reg, 0(s11)
	addi s11, s11, 4
	.endm
# savef FREG: append an FP register's bits and the accrued flags (then cleared).
	.macro savef freg
	fmv.x.w t6, \freg
	sw t6, 0(s11)
	csrrw t6, fflags, zero
	sw t6, 4(s11)
	addi s11, s11, 8
	.endm

# for_pairs TABLE, N, LOAD, R0, R1, BODY, ARG: for every (i, j) of TABLE x TABLE (N words each),
# LOAD word i into R0 and word j into R1 (with lw or flw), then expand `BODY ARG`. BODY may use
# the t registers; s0, s2 and s3 hold the loop state.
	.macro for_pairs table, n, load, r0, r1, body, arg
	la s0, \table
	li s2, 0
1:	li s3, 0
2:	slli t0, s2, 2
	add t0, t0, s0
	\load \r0, 0(t0)
	slli t1, s3, 2
	add t1, t1, s0
	\load \r1, 0(t1)
	\body \arg
	addi s3, s3, 1
	li t2, \n
	blt s3, t2, 2b
	addi s2, s2, 1
	blt s2, t2, 1b
	.endm

# for_each TABLE, N, LOAD, R0, BODY, ARG: the same over the N words of TABLE one at a time.
	.macro for_each table, n, load, r0, body, arg
	la s0, \table
	li s2, 0
1:	slli t0, s2, 2
	add t0, t0, s0
	\load \r0, 0(t0)
	\body \arg
	addi s2, s2, 1
	li t2, \n
	blt s2, t2, 1b
	.endm
