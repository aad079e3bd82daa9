# Integer conformance: every register-register ALU, multiply and divide operation on all pairs
# of edge-case operands, the immediate forms on each operand, and the loads and stores of
# every width, signed and unsigned.
	.include "common.s"
	.equ NVALUES, 12

	.macro rr op
	\op a2, a0, a1
	save a2
	.endm
	.macro pairs op
	for_pairs values, NVALUES, lw, a0, a1, rr, \op
	.endm

	.macro imms op, i1, i2, i3
	la s0, values
	li s2, 0
1:	slli t0, s2, 2
	add t0, t0, s0
	lw a0, 0(t0)
	\op a2, a0, \i1
	save a2
	\op a2, a0, \i2
	save a2
	\op a2, a0, \i3
	save a2
	addi s2, s2, 1
	li t2, NVALUES
	blt s2, t2, 1b
	.endm

test_main:
	mv s10, ra
	pairs add
	pairs sub
	pairs sll
	pairs slt
	pairs sltu
	pairs xor
	pairs srl
	pairs sra
	pairs or
	pairs and
	pairs mul
	pairs mulh
	pairs mulhsu
	pairs mulhu
	pairs div
	pairs divu
	pairs rem
	pairs remu
	imms addi, 0, -1, 2047
	imms slti, 0, -1, -2048
	imms sltiu, 0, -1, 1
	imms xori, -1, 0x555, -2048
	imms ori, 1, -2, 0x7ff
	imms andi, -1, 0xf0, -16
	imms slli, 0, 1, 31
	imms srli, 0, 1, 31
	imms srai, 0, 7, 31
	# loads of every width and sign at every byte offset of a word
	la s0, bytes
	li s2, 0
3:	add t0, s0, s2
	lb a0, 0(t0)
	save a0
	lbu a0, 0(t0)
	save a0
	andi t1, s2, 1
	bnez t1, 4f
	lh a0, 0(t0)
	save a0
	lhu a0, 0(t0)
	save a0
4:	addi s2, s2, 1
	li t2, 8
	blt s2, t2, 3b
	# stores of each width into a scratch word
	la s0, scratch
	li a0, -1
	sw a0, 0(s0)
	li a1, 0x12
	sb a1, 1(s0)
	lw a2, 0(s0)
	save a2
	li a1, 0x3456
	sh a1, 2(s0)
	lw a2, 0(s0)
	save a2
	lui a3, 0xfedcb
	auipc a4, 0
	la a5, 4b
	sub a4, a4, a5          # position-independent: auipc relative to a label
	save a3
	save a4
	mv ra, s10
	ret

	.data
values:
	.word 0, 1, -1, 0x80000000, 0x7fffffff, 0x80000001, 0x7ffffffe, 0xaaaaaaaa, 0x55555555, 31, 32, -33
bytes:
	.word 0x8081fe7f, 0x00ff7f80
scratch:
	.word 0
	.p2align 4
begin_signature:
	.zero 4 * (18 * NVALUES * NVALUES + 9 * 3 * NVALUES + 24 + 4)
end_signature:
