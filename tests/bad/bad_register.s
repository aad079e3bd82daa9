# Registers that do not exist or are of the wrong file.
	add a0, a1, x32
	add a0, a1, fa0
	fadd.s fa0, a0, fa1
	lw a0, 0(t7)
	addi a0, 4, 4
