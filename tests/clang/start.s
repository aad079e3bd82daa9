# Entry for the clang interoperability test: calls main(tid) and exits with its result.
	.text
	.globl _start
_start:
	csrr a0, mhartid        # equals rt.tid
	call main
	li a7, 93              # exit
	ecall
1:	j 1b

	.globl host_print_int
host_print_int:
	li a7, 1               # print integer
	ecall
	ret
