# hello_threads.s: every thread prints its id; shows .include, macros with default
# arguments, numeric local labels, .rept and the Xrt thread-identity CSRs.
	.include "include/util.s"

	.text
	.globl _start
_start:
	csrr s0, rt.tid                      # global thread id
	csrr s1, rt.tm                       # which TM this thread is on
	print_int s0
	# Sum 1..4 with an unrolled loop: .rept repeats its body.
	li t0, 0
	.set i, 1
	.rept 4
	addi t0, t0, i
	.set i, i + 1
	.endr
	li t1, 10
	beq t0, t1, 1f                       # 1f: the next label `1`
	exit 1
1:	exit
