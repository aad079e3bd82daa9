# Directives with bad arguments.
	.word "text"
	.align 99
	.section .data2, "q"
	.string 5
	.equ N
	.byte 256
	.zero -1
	.float abc
	.option rvc
	.sectoin .text
