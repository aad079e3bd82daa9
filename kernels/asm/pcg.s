# pcg.s: the per-pixel random streams, PCG32 in 32-bit halves (kernels/src/pcg.rs).
# s2:s3 hold the state (low, high), s4:s5 the increment.

	.include "fmath.s"

# PCG32 (pcg32_random_r): state = state * MULTIPLIER + increment, in 32-bit halves.
.macro PCG_ADVANCE
	li t0, PCG_MUL_LO
	li t1, PCG_MUL_HI
	mul t2, s2, t1               # lo * mul_hi
	mul t3, s3, t0               # hi * mul_lo
	add t2, t2, t3
	mulhu t3, s2, t0             # the carry half of lo * mul_lo
	add t2, t2, t3               # high word of state * MULTIPLIER
	mul t3, s2, t0               # low word
	add s2, t3, s4               # + increment, low word
	sltu t3, s2, t3              # its carry
	add t2, t2, s5
	add s3, t2, t3
.endm

# rng_u32: a0 = the next output (XSH RR of the old state); advances the state. t0-t6.
rng_u32:
	srli t4, s2, 18              # x = state ^ (state >> 18), in halves
	slli t5, s3, 14
	or t4, t4, t5
	xor t4, t4, s2
	srli t5, s3, 18
	xor t5, t5, s3
	srli t4, t4, 27              # xorshifted = low word of x >> 27
	slli t5, t5, 5
	or t4, t4, t5
	srli t6, s3, 27              # rot = state >> 59
	srl a0, t4, t6               # rotate right by rot (a shift by 32 - 0 is a shift by 0)
	neg t5, t6
	sll t5, t4, t5
	or a0, a0, t5
	PCG_ADVANCE
	ret

# rng_float: fa0 = the top 24 bits of the next output times 2^-24, in [0, 1). t0-t6, a0,
# a7, ft0.
rng_float:
	mv a7, ra
	call rng_u32
	srli a0, a0, 8
	fcvt.s.wu fa0, a0
	flw ft0, K_UNIT_24(gp)
	fmul.s fa0, fa0, ft0
	jr a7

# rng_seed: the stream of pixel a0 in frame a1 (pcg32_srandom_r(frame, pixel)). t0-t6, a0.
rng_seed:
	slli s4, a0, 1               # increment = (pixel << 1) | 1, 64 bits
	ori s4, s4, 1
	srli s5, a0, 31
	li s2, 0
	li s3, 0
	PCG_ADVANCE                  # state = 0 * MULTIPLIER + increment
	add s2, s2, a1               # state += frame
	sltu t0, s2, a1
	add s3, s3, t0
	PCG_ADVANCE
	ret

