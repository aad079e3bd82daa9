# Floating-point conformance: add, sub, mul and div on all pairs of special operands in every
# rounding mode (dynamic, through frm), sqrt and the fused forms likewise, some static rounding
# modes, conversions both ways, comparisons, min/max (NaN and signed-zero rules), sign
# injection and classification. Each result is stored with the flags it raised.
	.include "common.s"
	.equ NVALUES, 16
	.equ NFMA, 7
	.equ NCVT, 16
	.equ NINT, 10

	# pairs OP: OP on every (value i, value j), dynamic rounding.
	.macro fbin op
	\op fa2, fa0, fa1
	savef fa2
	.endm
	.macro pairs op
	for_pairs values, NVALUES, flw, fa0, fa1, fbin, \op
	.endm

	# pairsx OP: OP with an integer result (comparisons).
	.macro fcmpx op
	\op a2, fa0, fa1
	save a2
	csrrw t6, fflags, zero
	save t6
	.endm
	.macro pairsx op
	for_pairs values, NVALUES, flw, fa0, fa1, fcmpx, \op
	.endm

	# triples OP: fused OP on every (i, j, k) of the first NFMA values.
	.macro triples op
	la s0, values
	li s2, 0
1:	li s3, 0
2:	li s4, 0
3:	slli t0, s2, 2
	add t0, t0, s0
	flw fa0, 0(t0)
	slli t1, s3, 2
	add t1, t1, s0
	flw fa1, 0(t1)
	slli t1, s4, 2
	add t1, t1, s0
	flw fa3, 0(t1)
	\op fa2, fa0, fa1, fa3
	savef fa2
	li t2, NFMA
	addi s4, s4, 1
	blt s4, t2, 3b
	addi s3, s3, 1
	blt s3, t2, 2b
	addi s2, s2, 1
	blt s2, t2, 1b
	.endm

	# unary OP over the values (FP result) and over the conversion inputs (integer result).
	.macro funary op
	\op fa2, fa0
	savef fa2
	.endm
	.macro singles op
	for_each values, NVALUES, flw, fa0, funary, \op
	.endm

	.macro toi op
	\op a2, fa0
	save a2
	csrrw t6, fflags, zero
	save t6
	.endm
	.macro to_int op
	for_each cvt_in, NCVT, flw, fa0, toi, \op
	.endm

	.macro fromi op
	\op fa2, a0
	savef fa2
	.endm
	.macro from_int op
	for_each int_in, NINT, lw, a0, fromi, \op
	.endm

# Everything that depends on the rounding mode, run once per mode.
rounded:
	mv s9, ra
	pairs fadd.s
	pairs fsub.s
	pairs fmul.s
	pairs fdiv.s
	singles fsqrt.s
	triples fmadd.s
	to_int fcvt.w.s
	to_int fcvt.wu.s
	from_int fcvt.s.w
	from_int fcvt.s.wu
	mv ra, s9
	ret

test_main:
	mv s10, ra
	li s8, 0
1:	csrw frm, s8
	call rounded
	addi s8, s8, 1
	li t0, 5
	blt s8, t0, 1b
	csrwi frm, 0
	triples fmsub.s
	triples fnmsub.s
	triples fnmadd.s
	pairsx feq.s
	pairsx flt.s
	pairsx fle.s
	pairs fmin.s
	pairs fmax.s
	pairs fsgnj.s
	pairs fsgnjn.s
	pairs fsgnjx.s
	la s0, values
	li s2, 0
2:	slli t0, s2, 2
	add t0, t0, s0
	flw fa0, 0(t0)
	fclass.s a2, fa0
	save a2
	fmv.x.w a3, fa0
	save a3
	addi s2, s2, 1
	li t2, NVALUES
	blt s2, t2, 2b
	# static rounding modes override frm (set to rup here)
	csrwi frm, 3
	la s0, values
	flw fa0, 4*4(s0)           # 1/3
	flw fa1, 2*4(s0)           # 1
	fadd.s fa2, fa0, fa1, rne
	savef fa2
	fadd.s fa2, fa0, fa1, rtz
	savef fa2
	fadd.s fa2, fa0, fa1, rdn
	savef fa2
	fadd.s fa2, fa0, fa1, rmm
	savef fa2
	fadd.s fa2, fa0, fa1
	savef fa2
	fcvt.w.s a2, fa0, rup
	save a2
	csrr a2, fcsr
	save a2
	csrwi frm, 0
	mv ra, s10
	ret

	.data
values:
	.word 0x00000000, 0x80000000, 0x3f800000, 0xbf800000, 0x3eaaaaab, 0x40490fdb, 0x00000001
	.word 0x7f7fffff, 0x00800000, 0x807fffff, 0x7f800000, 0xff800000, 0x7fc00000, 0x7f800001
	.word 0x4b800001, 0x3f7fffff
cvt_in:
	.word 0x3f000000, 0x3fc00000, 0x40200000, 0xc0200000, 0xbf000000, 0x4f000000, 0xcf000000, 0x4f800000
	.word 0xcf000001, 0x7fc00000, 0xff800000, 0x7f800000, 0x3f7fffff, 0x80000000, 0x4e800001, 0xbf800000
int_in:
	.word 0, 1, -1, 0x7fffffff, 0x80000000, 0x00ffffff, 0x01000001, 0x7fffffc0, 0xfffffffe, 33554435
	.p2align 4
begin_signature:
	.zero 8 * (5 * (4 * NVALUES * NVALUES + NVALUES + NFMA * NFMA * NFMA + 2 * NCVT + 2 * NINT)) + 8 * 3 * NFMA * NFMA * NFMA + 8 * 3 * NVALUES * NVALUES + 8 * 5 * NVALUES * NVALUES + 8 * NVALUES + 8 * 5 + 8
end_signature:
