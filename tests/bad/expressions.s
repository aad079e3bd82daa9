# Expressions that cannot be evaluated.
	addi a0, a0, 1 / 0
	addi a0, a0, (1 + 2
	addi a0, a0, %foo(x)
	addi a0, a0, label
	lui a0, %lo(label)
	.word label * 2
label:
	label:
	.include "does_not_exist.s"
