# Environment of the conformance programs under machrt: characters through the host service,
# then exit.
	.text
	.globl putc
putc:                       # a0: the character
	li a7, SYS_PRINT_CHAR
	ecall
	ret
	.globl finish
finish:
	li a0, 0
	li a7, SYS_EXIT
	ecall
