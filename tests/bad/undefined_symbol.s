# Undefined symbols: numeric and .L labels fail when assembling, other symbols when linking.
	.globl _start
_start:
	j 1f
	call .Lnowhere
	call missing_function
	la a0, missing_data
