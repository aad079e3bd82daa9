# walk.s: the BVH walk both kernels use, as macros. Pop a node, rt.box its two children (bit 2
# of the answer: child 1 is nearer), test hit leaves' triangles at once, near child first, and
# push hit inner children so that the nearer one is popped next: the walk of
# kernels/src/render.rs (`traverse`). a6 keeps the stack's base, a3 the nearer inner child.
# What a child in another treelet means is the kernel's choice (`cross`).

# What the walk does with an inner child (its node address in t1): the nearer one waits in a3
# until the farther one is on the stack, then goes on top.
.macro KEEP_FIRST
	mv a3, t1
.endm
.macro PUSH_NOW
	addi sp, sp, -4
	sw t1, 0(sp)
.endm

# Crossings for a walk over the whole BVH: a child in another treelet is just an inner child.
.macro AS_INNER inner
	\inner
.endm

# VISIT: child `bit` of the node at a1 (rt.box mask in a2). `leaf` tests the triangle at t1
# (it may use label 4); an inner child goes to `inner`; a child in another treelet (t2 = its
# meta) goes to `cross`, which is given `inner`.
.macro VISIT bit, refoff, metaoff, inner, leaf, cross
	andi t0, a2, \bit
	beqz t0, 3f
	lw t1, \refoff(a1)
	lw t2, \metaoff(a1)
	beq t2, a7, 3f               # empty
	beqz t2, 1f                  # inner, this treelet
	bltz t2, 9f                  # inner, another treelet
2:	\leaf
	addi t1, t1, TRI_BYTES
	addi t2, t2, -1
	bnez t2, 2b
	j 3f
9:	\cross \inner
	j 3f
1:	\inner
3:
.endm

# WALK: the walk from the node at t0 until the stack is empty.
.macro WALK leaf, cross
	mv a6, sp
	addi sp, sp, -4
	sw t0, 0(sp)
	li a7, META_EMPTY
5:	beq sp, a6, 8f
	lw a1, 0(sp)
	addi sp, sp, 4
	rt.box a2, a1
	li a3, 0
	andi t0, a2, 4
	bnez t0, 6f
	VISIT 1, NODE_REF0, NODE_META0, KEEP_FIRST, \leaf, \cross
	VISIT 2, NODE_REF1, NODE_META1, PUSH_NOW, \leaf, \cross
	j 7f
6:	VISIT 2, NODE_REF1, NODE_META1, KEEP_FIRST, \leaf, \cross
	VISIT 1, NODE_REF0, NODE_META0, PUSH_NOW, \leaf, \cross
7:	beqz a3, 5b                  # the nearer inner child goes on top
	addi sp, sp, -4
	sw a3, 0(sp)
	j 5b
8:
.endm
