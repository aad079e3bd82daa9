# Symbols nothing defines: the linker names each and the objects that refer to it.
	.globl _start
_start:
	call missing_function
	la a0, missing_data
	j missing_function
