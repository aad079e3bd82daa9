# Wrong operand counts and kinds.
	add a0, a1
	fadd.s fa0, fa1, fa2, rxx
	fence wr, r
	lw a0, a1
	lr.w a0, 4(a1)
	csrr a0, notacsr
	ret a0
