# Trap and CSR conformance: ecall, ebreak and an illegal instruction taken by a handler (mcause,
# the faulting pc relative to its label, mtval; the handler steps past), mscratch and the
# set/clear forms of the CSR instructions, and the FP control registers.
	.include "common.s"

test_main:
	mv s10, ra
	la t0, handler
	csrw mtvec, t0
	la s5, t_ecall
t_ecall:
	ecall
	la s5, t_ebreak
t_ebreak:
	ebreak
	la s5, t_illegal
t_illegal:
	.word 0x00000000
	la s5, t_csr
t_csr:
	csrw cycleh, zero           # read-only counter: illegal
	li a0, 0x12345678
	csrw mscratch, a0
	csrrsi a1, mscratch, 0x5
	csrrci a2, mscratch, 0x18
	csrrs a3, mscratch, zero
	li a4, 0xf0000000
	csrrc a5, mscratch, a4
	csrr a6, mscratch
	save a1
	save a2
	save a3
	save a5
	save a6
	csrwi fflags, 0x1f
	csrrwi a1, frm, 3
	csrr a2, fcsr
	li a3, 0xffffffff
	csrrw a4, fcsr, a3
	csrr a5, fcsr
	csrr a6, frm
	csrr a7, fflags
	csrwi fcsr, 0
	save a1
	save a2
	save a4
	save a5
	save a6
	save a7
	csrr a0, mhartid
	save a0
	csrr a0, mtvec
	la a1, handler
	sub a0, a0, a1
	save a0
	csrw mtvec, zero
	mv ra, s10
	ret

handler:
	csrr t0, mcause
	save t0
	csrr t1, mepc
	sub t1, t1, s5
	save t1
	csrr t2, mtval
	li t3, 3
	bne t0, t3, 1f
	li t2, 0                    # ebreak: mtval may be the pc or 0; record neither
1:	save t2
	csrr t3, mstatus
	srli t3, t3, 7
	andi t3, t3, 1              # MPIE after the trap
	save t3
	csrr t1, mepc
	addi t1, t1, 4
	csrw mepc, t1
	mret

	.data
	.p2align 4
begin_signature:
	.zero 4 * (4 * 4 + 5 + 6 + 2)
end_signature:
