# Atomics conformance: every amo*.w on all pairs of edge-case values (the old value returned
# and the value left in memory), lr.w/sc.w success, failure after another sc, and failure
# without a reservation.
	.include "common.s"
	.equ NVALUES, 8

	.macro amo_body op
	sw a0, 0(s1)
	\op a2, a1, (s1)
	lw a3, 0(s1)
	save a2
	save a3
	.endm
	.macro amos op
	la s1, cell
	for_pairs values, NVALUES, lw, a0, a1, amo_body, \op
	.endm

test_main:
	mv s10, ra
	amos amoswap.w
	amos amoadd.w
	amos amoxor.w
	amos amoand.w
	amos amoor.w
	amos amomin.w
	amos amomax.w
	amos amominu.w
	amos amomaxu.w
	amos amoadd.w.aq
	amos amoor.w.aqrl
	la s1, cell
	li a0, 41
	sw a0, 0(s1)
	lr.w a1, (s1)
	addi a1, a1, 1
	sc.w a2, a1, (s1)         # succeeds: 0
	lw a3, 0(s1)
	save a1
	save a2
	save a3
	sc.w a2, a1, (s1)         # no reservation left: 1
	save a2
	lr.w.aq a1, (s1)
	sc.w.rl a2, zero, (s1)
	lw a3, 0(s1)
	save a2
	save a3
	mv ra, s10
	ret

	.data
values:
	.word 0, 1, -1, 0x80000000, 0x7fffffff, 0xaaaaaaaa, 5, -5
cell:
	.word 0
	.p2align 4
begin_signature:
	.zero 4 * (11 * 2 * NVALUES * NVALUES + 6)
end_signature:
