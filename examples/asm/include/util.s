# util.s: macros shared by the examples (pulled in with .include).

# exit CODE: end the thread with an exit status.
	.macro exit code=0
	li a0, \code
	li a7, SYS_EXIT
	ecall
	.endm

# print_int REG: print an integer register.
	.macro print_int reg
	mv a0, \reg
	li a7, SYS_PRINT_INT
	ecall
	.endm
