# Immediates outside what their fields hold: each error says the allowed range.
	addi a0, a0, 2048
	addi a0, a0, -2049
	slli a0, a0, 32
	lui a0, 0x100000
	beq a0, a1, 3
	beq a0, a1, 4096
	jal ra, 0x100000
	csrrwi a0, mstatus, 32
	csrrs a0, 4096, zero
	li a0, 0x100000000
	sw a0, 4096(sp)
