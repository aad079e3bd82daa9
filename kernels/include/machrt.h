/* machrt.h: the Xrt ray-tracing instructions, ray-state selectors, thread-id CSRs and
 * host services for C kernels built with the stock clang-19:
 *
 *   clang-19 --target=riscv32-unknown-elf -march=rv32imaf_zicsr -mabi=ilp32f -O2 -ffp-contract=off
 *
 * Generated from the instruction table (isa/src/table.rs) by isa/src/cheader.rs; do not
 * edit. Refresh with `MACHRT_BLESS=1 cargo test -p machrt-isa`. isa/ISA.md says the same
 * in more words.
 *
 * Each instruction is a `static inline` function named after it (`rt.box` -> `rt_box`)
 * around one `.insn` line, `volatile` so that the compiler keeps the instructions in
 * program order (they share the thread's hidden ray state), with a memory clobber where
 * the instruction reads memory or changes what the stream hardware holds. `rt_getf` and
 * `rt_geti` are macros: their selector is encoded in the instruction, so it must be a
 * constant (one of the RT_* names below). */
#ifndef MACHRT_H
#define MACHRT_H

/* Ray-state selectors of rt_getf. */
#define RT_ORIGIN_X 0 /* ray origin x */
#define RT_ORIGIN_Y 1 /* ray origin y */
#define RT_ORIGIN_Z 2 /* ray origin z */
#define RT_DIR_X 3 /* ray direction x */
#define RT_DIR_Y 4 /* ray direction y */
#define RT_DIR_Z 5 /* ray direction z */
#define RT_TMIN 6 /* ray t_min */
#define RT_TMAX 7 /* ray t_max as set by rt.tlim (hits lie below it; boxes cull at the hit, see rt.box) */
#define RT_HIT_T 8 /* distance of the current hit */
#define RT_HIT_U 9 /* barycentric u of the current hit */
#define RT_HIT_V 10 /* barycentric v of the current hit */
#define RT_BOX_T0 11 /* entry distance of child 0 from the last rt.box */
#define RT_BOX_T1 12 /* entry distance of child 1 from the last rt.box */

/* Ray-state selectors of rt_geti. */
#define RT_HIT_PRIM 0 /* primitive id of the current hit, -1 if none */
#define RT_RAY_ID 1 /* index of the current ray in the chip's ray storage */
#define RT_TREELET 2 /* treelet the current ray was fetched for */
#define RT_TAG 3 /* tag the ray was emitted with */
#define RT_KIND 4 /* kind the ray was emitted with */

/* rt_fetch's results beside a treelet id. */
#define RT_FETCH_SHADE (-2) /* the ray comes with its hit record, for shading */
#define RT_FETCH_DONE (-1) /* no ray is left in this wavefront */

/* `rt.orig fs1, fs2, fs3`: ray.origin = (f[rs1], f[rs2], f[rs3]).
 * Timing class `ray_state`; reads and writes the ray state. */
static inline void rt_orig(float x, float y, float z) {
    __asm__ volatile(".insn r4 11, 0, 0, zero, %0, %1, %2" :  : "f"(x), "f"(y), "f"(z));
}

/* `rt.dir fs1, fs2, fs3`: ray.dir = (f[rs1], f[rs2], f[rs3]); precompute 1/dir and the watertight shear.
 * Timing class `ray_state`; reads and writes the ray state. */
static inline void rt_dir(float x, float y, float z) {
    __asm__ volatile(".insn r4 11, 1, 0, zero, %0, %1, %2" :  : "f"(x), "f"(y), "f"(z));
}

/* `rt.tlim fs1, fs2`: ray.tmin = f[rs1]; ray.tmax = f[rs2]; clear the hit.
 * Timing class `ray_state`; reads and writes the ray state. */
static inline void rt_tlim(float tmin, float tmax) {
    __asm__ volatile(".insn r 11, 2, 0, zero, %0, %1" :  : "f"(tmin), "f"(tmax));
}

/* `rt.box rd, rs1`: test both child boxes of the node at x[rs1] over [tmin, tmax], or once a hit is recorded over [tmin, cull_distance(hit t)]; x[rd] = hit mask (bit0 child 0, bit1 child 1) | near-first order (bit2: child 1 first); entry distances to ray state.
 * Timing class `ray_box`; reads a 48-byte record, reads and writes the ray state. */
static inline int rt_box(const void *node) {
    int r_;
    __asm__ volatile(".insn r 11, 3, 0, %0, %1, zero" : "=r"(r_) : "r"(node) : "memory");
    return r_;
}

/* `rt.tri rd, rs1, rs2`: watertight test of the triangle at x[rs1] over the ray's (tmin, tmax); if hit and there is no hit yet or (t, x[rs2]) < (hit t, hit prim) (equal t: the lower primitive id wins): hit = (t, u, v, prim x[rs2]), x[rd] = 1; else x[rd] = 0.
 * Timing class `ray_tri`; reads a 36-byte record, reads and writes the ray state. */
static inline int rt_tri(const void *triangle, int prim) {
    int r_;
    __asm__ volatile(".insn r 11, 4, 0, %0, %1, %2" : "=r"(r_) : "r"(triangle), "r"(prim) : "memory");
    return r_;
}

/* `rt.tria rd, rs1`: any-hit: x[rd] = 1 if the triangle at x[rs1] is hit with tmin < t < tmax, else 0.
 * Timing class `ray_tri`; reads a 36-byte record, reads the ray state. */
static inline int rt_tria(const void *triangle) {
    int r_;
    __asm__ volatile(".insn r 11, 5, 0, %0, %1, zero" : "=r"(r_) : "r"(triangle) : "memory");
    return r_;
}

/* `rt.getf fd, imm12`: f[rd] = ray-state float selected by imm12 (origin, dir, tmin, tmax, hit t/u/v, box entry distances).
 * Timing class `ray_state`; reads the ray state. */
#define rt_getf(sel) __extension__({ float r_; __asm__ volatile(".insn i 11, 6, %0, zero, %1" : "=f"(r_) : "i"(sel)); r_; })

/* `rt.geti rd, imm12`: x[rd] = ray-state integer selected by imm12 (hit primitive, ray id, treelet, tag, kind).
 * Timing class `ray_state`; reads the ray state. */
#define rt_geti(sel) __extension__({ int r_; __asm__ volatile(".insn i 11, 7, %0, zero, %1" : "=r"(r_) : "i"(sel)); r_; })

/* `rt.fetch rd`: take the next ray from the chip's stream scheduler into ray state; x[rd] = its treelet id; once traversal is over, -2 with each ray and its hit record handed out once for shading; -1 when none is left (waits while rays are still in flight).
 * Timing class `stream`; reads and writes the ray state, may wait for the stream hardware. */
static inline int rt_fetch(void) {
    int r_;
    __asm__ volatile(".insn r 43, 0, 0, %0, zero, zero" : "=r"(r_) :  : "memory");
    return r_;
}

/* `rt.enq rs1`: enqueue the current ray (its index, not a copy) into the queue of treelet x[rs1].
 * Timing class `stream`; reads the ray state. */
static inline void rt_enq(int treelet) {
    __asm__ volatile(".insn r 43, 1, 0, zero, %0, zero" :  : "r"(treelet) : "memory");
}

/* `rt.commit rd`: commit the current hit to the ray's hit record, keeping the closer (ties: lower primitive id); x[rd] = 1 if it was kept.
 * Timing class `stream`; reads the ray state. */
static inline int rt_commit(void) {
    int r_;
    __asm__ volatile(".insn r 43, 2, 0, %0, zero, zero" : "=r"(r_) :  : "memory");
    return r_;
}

/* `rt.ldhit rd`: if the current ray's hit record holds a hit, it becomes the ray's hit (later rt.box tests cull at it); x[rd] = the record's primitive id, or -1 when it holds none (the ray's hit is then unchanged).
 * Timing class `stream`; reads and writes the ray state. */
static inline int rt_ldhit(void) {
    int r_;
    __asm__ volatile(".insn r 43, 3, 0, %0, zero, zero" : "=r"(r_) :  : "memory");
    return r_;
}

/* `rt.emit rs1, rs2`: emit the current ray into the next wavefront with tag x[rs1] and kind x[rs2].
 * Timing class `stream`; reads the ray state. */
static inline void rt_emit(int tag, int kind) {
    __asm__ volatile(".insn r 43, 4, 0, zero, %0, %1" :  : "r"(tag), "r"(kind) : "memory");
}

/* `rt.accum fs1, fs2, fs3`: add (f[rs1], f[rs2], f[rs3]) to the pixel accumulator of the current ray's tag (a pixel of this chip); applied at the wavefront's end in ray order.
 * Timing class `stream`; reads the ray state. */
static inline void rt_accum(float r, float g, float b) {
    __asm__ volatile(".insn r4 43, 6, 0, zero, %0, %1, %2" :  : "f"(r), "f"(g), "f"(b) : "memory");
}

/* `rt.sync rd`: end-of-wavefront barrier for the chip's live threads; the emitted rays become the new wavefront, queued at treelet 0; x[rd] = its size (0: done).
 * Timing class `stream`; reads the ray state, may wait for the stream hardware. */
static inline int rt_sync(void) {
    int r_;
    __asm__ volatile(".insn r 43, 5, 0, %0, zero, zero" : "=r"(r_) :  : "memory");
    return r_;
}

/* The Xrt CSRs: who and where this thread is. */
/* Xrt: global thread id (0 .. rt.nthreads-1) */
static inline unsigned rt_tid(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc0" : "=r"(v_));
    return v_;
}

/* Xrt: thread index within its TM */
static inline unsigned rt_tp(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc1" : "=r"(v_));
    return v_;
}

/* Xrt: TM index within its chip */
static inline unsigned rt_tm(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc2" : "=r"(v_));
    return v_;
}

/* Xrt: chip index on the board */
static inline unsigned rt_chip(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc3" : "=r"(v_));
    return v_;
}

/* Xrt: threads per TM */
static inline unsigned rt_ntp(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc4" : "=r"(v_));
    return v_;
}

/* Xrt: TMs per chip */
static inline unsigned rt_ntm(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc5" : "=r"(v_));
    return v_;
}

/* Xrt: chips on the board */
static inline unsigned rt_nchips(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc6" : "=r"(v_));
    return v_;
}

/* Xrt: threads on the board */
static inline unsigned rt_nthreads(void) {
    unsigned v_;
    __asm__ volatile("csrr %0, 0xcc7" : "=r"(v_));
    return v_;
}

/* Host services: `ecall` with the service number in a7. */
#define SYS_PRINT_INT 1
/* print a0 as a signed decimal integer. */
static inline void sys_print_int(int value) {
    register int a0_ __asm__("a0") = value;
    register int a7_ __asm__("a7") = 1;
    __asm__ volatile("ecall" : "+r"(a0_) : "r"(a7_) : "memory");
}

#define SYS_PRINT_FLOAT 2
/* print fa0 as a float. */
static inline void sys_print_float(float value) {
    register float fa0_ __asm__("fa0") = value;
    register int a7_ __asm__("a7") = 2;
    __asm__ volatile("ecall" : : "f"(fa0_), "r"(a7_) : "memory");
}

#define SYS_PRINT_STRING 4
/* print the NUL-terminated string at a0. */
static inline void sys_print_string(const char *text) {
    register int a0_ __asm__("a0") = (int)text;
    register int a7_ __asm__("a7") = 4;
    __asm__ volatile("ecall" : "+r"(a0_) : "r"(a7_) : "memory");
}

#define SYS_PRINT_CHAR 11
/* print the character in a0. */
static inline void sys_print_char(int c) {
    register int a0_ __asm__("a0") = c;
    register int a7_ __asm__("a7") = 11;
    __asm__ volatile("ecall" : "+r"(a0_) : "r"(a7_) : "memory");
}

#define SYS_EXIT 93
/* end this thread with exit status a0 (the run's status is the first non-zero one). */
static inline __attribute__((noreturn)) void sys_exit(int status) {
    register int a0_ __asm__("a0") = status;
    register int a7_ __asm__("a7") = 93;
    __asm__ volatile("ecall" : "+r"(a0_) : "r"(a7_) : "memory");
    __builtin_unreachable();
}

#define SYS_STATS_BEGIN 1000
/* start counting statistics region a0. */
static inline void sys_stats_begin(int region) {
    register int a0_ __asm__("a0") = region;
    register int a7_ __asm__("a7") = 1000;
    __asm__ volatile("ecall" : "+r"(a0_) : "r"(a7_) : "memory");
}

#define SYS_STATS_END 1001
/* stop counting statistics region a0. */
static inline void sys_stats_end(int region) {
    register int a0_ __asm__("a0") = region;
    register int a7_ __asm__("a7") = 1001;
    __asm__ volatile("ecall" : "+r"(a0_) : "r"(a7_) : "memory");
}

#endif /* MACHRT_H */
