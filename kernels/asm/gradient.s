# gradient.s: the smallest SPMD kernel, as teaching material for the machrt toolchain.
#
# Every thread processor (TP) runs this same program. A thread learns who it is from the
# Xrt CSRs (rt.tid, rt.nthreads), then takes pixels from a shared counter with amoadd.w, so
# the work spreads over however many threads the board has: the hardware's own load balancer
# in three instructions. Each pixel gets an RGB gradient written as three floats to the frame
# buffer in .bss.
#
#   machrt asm kernels/asm/gradient.s -o gradient      # assemble and link
#   machrt objdump -d gradient                         # look at the code

	.equ WIDTH, 64
	.equ HEIGHT, 64
	.equ PIXELS, WIDTH * HEIGHT
	.equ PIXEL_BYTES, 12                 # three f32: r, g, b

	.text
	.globl _start
_start:
	la s0, next_pixel                    # s0 -> the shared work counter
	la s1, framebuffer                   # s1 -> pixel 0
	li s2, PIXELS
	li t0, WIDTH
	fcvt.s.w fs0, t0                     # fs0 = width as a float
	li t0, HEIGHT
	fcvt.s.w fs1, t0                     # fs1 = height as a float
	li t0, 0x3e800000                    # 0.25f, built from its bit pattern
	fmv.w.x fs2, t0

take_pixel:
	li t0, 1
	amoadd.w s3, t0, (s0)                # s3 = this thread's next pixel index
	bgeu s3, s2, done                    # all pixels taken: stop
	li t1, WIDTH
	remu t2, s3, t1                      # x = index % width
	divu t3, s3, t1                      # y = index / width
	fcvt.s.wu ft0, t2
	fcvt.s.wu ft1, t3
	fdiv.s ft0, ft0, fs0                 # r = x / width
	fdiv.s ft1, ft1, fs1                 # g = y / height
	li t4, PIXEL_BYTES
	mul t4, s3, t4
	add t4, s1, t4                       # t4 -> this pixel
	fsw ft0, 0(t4)
	fsw ft1, 4(t4)
	fsw fs2, 8(t4)                       # b = 0.25
	j take_pixel

done:
	csrr a0, rt.tid
	bnez a0, 1f                          # only thread 0 reports
	la a0, message
	li a7, SYS_PRINT_STRING
	ecall
1:	li a0, 0
	li a7, SYS_EXIT
	ecall

	.section .rodata
message:
	.string "gradient: done\n"

	.data
	.p2align 2
next_pixel:
	.word 0

	.bss
	.p2align 4
	.globl framebuffer
framebuffer:
	.zero PIXELS * PIXEL_BYTES
