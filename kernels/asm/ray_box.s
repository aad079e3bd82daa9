# ray_box.s: one ray against one BVH node with the Xrt instructions.
#
# A ray is set from registers (rt.orig, rt.dir, rt.tlim; the hardware precomputes the inverse
# direction and the watertight test's shear), then rt.box tests both child boxes of the node
# whose address it is given. The result says which children were hit, nearer first; the entry
# distances are read back with rt.getf.
	.text
	.globl _start
_start:
	la a0, ray
	flw fa0, 0(a0)
	flw fa1, 4(a0)
	flw fa2, 8(a0)
	rt.orig fa0, fa1, fa2                # origin
	flw fa0, 12(a0)
	flw fa1, 16(a0)
	flw fa2, 20(a0)
	rt.dir fa0, fa1, fa2                 # direction
	flw fa0, 24(a0)
	flw fa1, 28(a0)
	rt.tlim fa0, fa1                     # t_min, t_max
	la a1, node
	rt.box t0, a1                        # t0: bit0 child 0 hit, bit1 child 1 hit, bit2 child 1 first
	rt.getf fa3, RT_BOX_T0               # entry distance of child 0
	rt.getf fa4, RT_BOX_T1               # entry distance of child 1
	andi a0, t0, 3
	li a7, SYS_PRINT_INT
	ecall
	li a0, 0
	li a7, SYS_EXIT
	ecall

	.section .rodata
	.p2align 2
ray:
	.float 0.0, 0.0, -5.0                # origin
	.float 0.0, 0.0, 1.0                 # direction
	.float 0.0, inf                      # t_min, t_max
node:                                    # two child boxes: min xyz, max xyz each
	.float -1.0, -1.0, -1.0, 1.0, 1.0, 1.0
	.float 2.0, 2.0, 2.0, 3.0, 3.0, 3.0
