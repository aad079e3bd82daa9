# Every base instruction and every pseudo-instruction form, checked byte for byte against
# llvm-mc (see regen-llvm-mc.sh). Branch and jump operands that are plain numbers are byte
# offsets, as llvm-mc reads them; symbols here are external so both assemblers leave
# relocations.
	.text
	.globl _start
_start:
# ---- RV32I ----
	lui a0, 0x12345
	lui t6, 0xfffff
	auipc a1, 0
	auipc s11, 0x80000
	jal ra, 2048
	jal zero, -4
	jal a5, 0xffffe
	jalr ra, 0(a0)
	jalr t0, -2048(t1)
	jalr zero, 2047(ra)
	beq a0, a1, 16
	bne s0, s1, -16
	blt t0, t1, 4094
	bge a2, a3, -4096
	bltu a4, a5, 8
	bgeu a6, a7, -8
	lb a0, 0(a1)
	lh a0, -1(a1)
	lw a0, 2047(sp)
	lbu s2, -2048(s3)
	lhu t3, 100(t4)
	sb a0, 0(a1)
	sh a0, -2(sp)
	sw ra, 2044(sp)
	addi a0, a1, -2048
	slti a0, a1, 2047
	sltiu a0, a1, -1
	xori a0, a1, 0x55
	ori a0, a1, -0x100
	andi a0, a1, 0x7ff
	slli a0, a1, 31
	srli a0, a1, 1
	srai a0, a1, 17
	add a0, a1, a2
	sub s0, s1, s2
	sll t0, t1, t2
	slt a3, a4, a5
	sltu a6, a7, s3
	xor s4, s5, s6
	srl s7, s8, s9
	sra s10, s11, t3
	or t4, t5, t6
	and x1, x2, x3
	fence iorw, iorw
	fence rw, w
	fence i, o
	fence.tso
	ecall
	ebreak
	fence.i
	mret
	wfi
# ---- Zicsr ----
	csrrw a0, mstatus, a1
	csrrs a0, mepc, zero
	csrrc t0, mtvec, t1
	csrrwi a0, mscratch, 31
	csrrsi zero, mie, 8
	csrrci a1, mip, 1
	csrrs a0, 0x7c0, zero
	csrrs a0, cycle, zero
	csrrs a0, mhartid, zero
	csrrw a0, fcsr, a1
# ---- M ----
	mul a0, a1, a2
	mulh a0, a1, a2
	mulhsu a0, a1, a2
	mulhu a0, a1, a2
	div a0, a1, a2
	divu a0, a1, a2
	rem a0, a1, a2
	remu a0, a1, a2
# ---- A ----
	lr.w a0, (a1)
	lr.w.aq a0, (a1)
	lr.w.aqrl t0, (t1)
	sc.w a0, a2, (a1)
	sc.w.rl a0, a2, (a1)
	amoswap.w a0, a2, (a1)
	amoadd.w a0, a2, (a1)
	amoxor.w.aq a0, a2, (a1)
	amoand.w.rl a0, a2, (a1)
	amoor.w.aqrl a0, a2, (a1)
	amoxor.w a0, a2, (a1)
	amoand.w a0, a2, (a1)
	amoor.w a0, a2, (a1)
	amomin.w a0, a2, (a1)
	amomax.w a0, a2, (a1)
	amominu.w a0, a2, (a1)
	amomaxu.w a0, a2, (a1)
# ---- F ----
	flw fa0, 4(a0)
	flw ft11, -2048(sp)
	fsw fs0, 8(sp)
	fmadd.s fa0, fa1, fa2, fa3
	fmadd.s fa0, fa1, fa2, fa3, rne
	fmsub.s ft0, ft1, ft2, ft3, rtz
	fnmsub.s fs0, fs1, fs2, fs3, rdn
	fnmadd.s fa4, fa5, fa6, fa7, rup
	fadd.s fa0, fa1, fa2
	fadd.s fa0, fa1, fa2, rmm
	fsub.s fa0, fa1, fa2, dyn
	fmul.s ft8, ft9, ft10
	fdiv.s fs10, fs11, ft0
	fsqrt.s fa0, fa1
	fsqrt.s fa0, fa1, rtz
	fsgnj.s fa0, fa1, fa2
	fsgnjn.s fa0, fa1, fa2
	fsgnjx.s fa0, fa1, fa2
	fmin.s fa0, fa1, fa2
	fmax.s fa0, fa1, fa2
	fcvt.w.s a0, fa0
	fcvt.w.s a0, fa0, rtz
	fcvt.wu.s a0, fa0, rne
	fmv.x.w a0, fa0
	feq.s a0, fa0, fa1
	flt.s a0, fa0, fa1
	fle.s a0, fa0, fa1
	fclass.s a0, fa0
	fcvt.s.w fa0, a0
	fcvt.s.w fa0, a0, rup
	fcvt.s.wu fa0, a0
	fmv.w.x fa0, a0
# ---- single-instruction pseudo-instructions ----
	nop
	li a0, 0
	li a0, 2047
	li a0, -2048
	mv a0, a1
	not a0, a1
	neg a0, a1
	seqz a0, a1
	snez a0, a1
	sltz a0, a1
	sgtz a0, a1
	zext.b a0, a1
	beqz a0, 32
	bnez a0, -32
	blez a0, 64
	bgez a0, 64
	bltz a0, 64
	bgtz a0, 64
	bgt a0, a1, 128
	ble a0, a1, 128
	bgtu a0, a1, 128
	bleu a0, a1, 128
	j 256
	jal 256
	jr a0
	jalr a0
	ret
	fence
	unimp
	rdcycle a0
	rdtime a0
	rdinstret a0
	rdcycleh a0
	rdtimeh a0
	rdinstreth a0
	frflags a0
	fsflags a0, a1
	fsflags a1
	frrm a0
	fsrm a0, a1
	fsrm a1
	fsrmi a0, 3
	fsrmi 1
	fsflagsi a0, 5
	fsflagsi 0
	frcsr a0
	fscsr a0, a1
	fscsr a1
	csrr a0, mcause
	csrw mtval, a0
	csrs mstatus, a0
	csrc mstatus, a0
	csrwi mstatus, 3
	csrsi mstatus, 8
	csrci mstatus, 8
	fmv.s fa0, fa1
	fneg.s fa0, fa1
	fabs.s fa0, fa1
	fmv.x.s a0, fa0
	fmv.s.x fa0, a0
# ---- li: any 32-bit constant (values where GNU as and llvm-mc agree) ----
	li a0, 0x12345678
	li a1, -1
	li a2, 0x7ffff000
	li a3, 0x80000000
	li a4, 0xfffff800
	li a5, 0xffffffff
	li a6, 0x00001fff
	li a7, 1234567
	li t0, -1234567
# ---- multi-instruction pseudo-instructions (external symbols: relocations) ----
	la a0, ext_data
	lla a1, ext_data
	lb a0, ext_data
	lh a0, ext_data
	lw a0, ext_data
	lbu a0, ext_data
	lhu a0, ext_data
	flw fa0, ext_data, t0
	sb a0, ext_data, t0
	sh a0, ext_data, t0
	sw a0, ext_data, t0
	fsw fa0, ext_data, t0
	call ext_func
	call t1, ext_func
	tail ext_func
	jump ext_func, t2
# ---- relocation operators ----
	lui a0, %hi(ext_data)
	addi a0, a0, %lo(ext_data)
	lw a1, %lo(ext_data)(a0)
	sw a1, %lo(ext_data+4)(a0)
1:	auipc a0, %pcrel_hi(ext_data)
	addi a0, a0, %pcrel_lo(1b)
	beq a0, a1, ext_func
	jal ext_func
	# .insn, every 32-bit format (the form C kernels' inline assembly takes)
	.insn r OP, 0, 0, a0, a1, a2
	.insn r 0x33, 0, 32, a0, a1, a2
	.insn r CUSTOM_0, 3, 0, a0, a1, zero
	.insn r4 MADD, 7, 0, fa0, fa1, fa2, fa3
	.insn r 0x43, 7, 0, fa0, fa1, fa2, fa3
	.insn r4 CUSTOM_1, 6, 0, zero, fa1, fa2, fa3
	.insn i OP_IMM, 0, a0, a1, -1
	.insn i CUSTOM_0, 6, fa0, zero, 4
	.insn i LOAD, 2, a0, 8(sp)
	.insn i LOAD, 2, a0, %lo(ext_data)(a0)
	.insn s STORE, 2, a0, -4(sp)
	.insn s STORE_FP, 2, fa0, %lo(ext_data)(a1)
	.insn u LUI, a0, 0x12345
	.insn u LUI, a0, %hi(ext_data)
	.insn 0x00000013
	.insn 4, 0x00100073
	.insn b BRANCH, 0, a0, a1, ext_func
	.insn j JAL, ra, ext_func
