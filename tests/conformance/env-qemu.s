# Environment of the conformance programs under qemu-system-riscv32 (-machine virt -bios none):
# characters go to the ns16550 UART, and the SiFive test device powers the machine off.
	.text
	.globl putc
putc:                       # a0: the character
	li t6, 0x10000000
	sb a0, 0(t6)
	ret
	.globl finish
finish:
	li t6, 0x100000
	li t5, 0x5555
	sw t5, 0(t6)
1:	j 1b
