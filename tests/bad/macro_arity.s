# Macro invocations with the wrong number of arguments.
	.macro pair a, b
	add \a, \a, \b
	.endm
	.macro one x=t0
	mv \x, zero
	.endm
	pair a0
	pair a0, a1, a2
	one t1, t2
	pair a0, a1
	.macro unfinished
	nop
