# fmath.s: binary32 building blocks of the path tracer: the constant table (at gp) and
# macros for dot and cross products and normalisation, each in the reference renderer's
# operation order (kernels/src/render.rs: `dot`, `cross`, `normalize`).

	.include "machrt.inc"

# Offsets into the float constant table (fconsts, at gp).
	.equ K_ONE, 0
	.equ K_HALF, 4
	.equ K_FOUR, 8
	.equ K_MINUS_ONE, 12
	.equ K_INF, 16
	.equ K_UNIT_24, 20
	.equ K_HALF_PI, 24
	.equ K_INV_SQRT2, 28
	.equ K_INV_PI, 32
	.equ K_SIN3, 36
	.equ K_SIN5, 40
	.equ K_SIN7, 44
	.equ K_SIN9, 48
	.equ K_COS2, 52
	.equ K_COS4, 56
	.equ K_COS6, 60
	.equ K_COS8, 64
	.equ K_SHADOW_REACH, 68
	.equ K_OFFSET_ULP, 72

	.section .rodata
	.p2align 2
fconsts:
	.word F_ONE, F_HALF, F_FOUR, F_MINUS_ONE, F_INF, F_UNIT_24, F_HALF_PI, F_INV_SQRT2
	.word F_INV_PI, F_SIN3, F_SIN5, F_SIN7, F_SIN9, F_COS2, F_COS4, F_COS6, F_COS8
	.word F_SHADOW_REACH, F_OFFSET_ULP
	.text


# d = a . b = ((ax bx) + (ay by)) + (az bz); t is a scratch register; d may not be an input.
.macro DOT d, ax, ay, az, bx, by, bz, t
	fmul.s \d, \ax, \bx
	fmul.s \t, \ay, \by
	fadd.s \d, \d, \t
	fmul.s \t, \az, \bz
	fadd.s \d, \d, \t
.endm

# (x, y, z) *= 1 / sqrt(x x + y y + z z); t1, t2 scratch.
.macro NORMALIZE x, y, z, t1, t2
	DOT \t1, \x, \y, \z, \x, \y, \z, \t2
	fsqrt.s \t1, \t1
	fdiv.s \t1, fs11, \t1
	fmul.s \x, \x, \t1
	fmul.s \y, \y, \t1
	fmul.s \z, \z, \t1
.endm

# (cx, cy, cz) = a x b; no output may be an input.
.macro CROSS cx, cy, cz, ax, ay, az, bx, by, bz, t
	fmul.s \cx, \ay, \bz
	fmul.s \t, \az, \by
	fsub.s \cx, \cx, \t
	fmul.s \cy, \az, \bx
	fmul.s \t, \ax, \bz
	fsub.s \cy, \cy, \t
	fmul.s \cz, \ax, \by
	fmul.s \t, \ay, \bx
	fsub.s \cz, \cz, \t
.endm

# (ft9, ft10, ft11) = normalize((v1 - v0) x (v2 - v0)) of the triangle (or light) record at
# `base`; the edges go through the six registers given. ft0-ft2 scratch.
.macro TRI_NORMAL base, ax, ay, az, bx, by, bz
	flw ft0, 0(\base)
	flw ft1, 4(\base)
	flw ft2, 8(\base)
	flw \ax, 12(\base)
	flw \ay, 16(\base)
	flw \az, 20(\base)
	fsub.s \ax, \ax, ft0
	fsub.s \ay, \ay, ft1
	fsub.s \az, \az, ft2
	flw \bx, 24(\base)
	flw \by, 28(\base)
	flw \bz, 32(\base)
	fsub.s \bx, \bx, ft0
	fsub.s \by, \by, ft1
	fsub.s \bz, \bz, ft2
	CROSS ft9, ft10, ft11, \ax, \ay, \az, \bx, \by, \bz, ft0
	NORMALIZE ft9, ft10, ft11, ft0, ft1
.endm


# (px, py, pz) += d (nx, ny, nz), d = step + ulp_scale ((a0 + a1) + a2), a_i = |n_i| 2^e(p_i):
# a point moved off its surface by the projected bound of its rounding error
# (machrt_isa::intersect::offset_origin). The step is the launch block's (s0), the scale the
# constant table's (gp); mask holds 0x7f800000 (a binary32's exponent field); t, f1-f3 scratch.
.macro OFFSET_ORIGIN px, py, pz, nx, ny, nz, mask, t, f1, f2, f3
	fmv.x.w \t, \px
	and \t, \t, \mask
	fmv.w.x \f1, \t
	fabs.s \f3, \nx
	fmul.s \f1, \f3, \f1
	fmv.x.w \t, \py
	and \t, \t, \mask
	fmv.w.x \f2, \t
	fabs.s \f3, \ny
	fmul.s \f2, \f3, \f2
	fadd.s \f1, \f1, \f2
	fmv.x.w \t, \pz
	and \t, \t, \mask
	fmv.w.x \f2, \t
	fabs.s \f3, \nz
	fmul.s \f2, \f3, \f2
	fadd.s \f1, \f1, \f2
	flw \f2, K_OFFSET_ULP(gp)
	fmul.s \f1, \f2, \f1
	flw \f2, LB_ORIGIN_STEP(s0)
	fadd.s \f1, \f2, \f1
	fmul.s \f2, \f1, \nx
	fadd.s \px, \px, \f2
	fmul.s \f2, \f1, \ny
	fadd.s \py, \py, \f2
	fmul.s \f2, \f1, \nz
	fadd.s \pz, \pz, \f2
.endm
