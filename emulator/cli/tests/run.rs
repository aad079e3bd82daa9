//! End-to-end runs of small programs on the board: host services, SPMD identity, atomics
//! across threads, traps, limits, deadlock reports, the Xrt instructions with analytic
//! answers, and a streaming program whose queues, hit records and pixels are checked.

use machrt::config::BoardConfig;
use machrt::load::program_from_source;
use machrt::machine::{Machine, Outcome};
use machrt::stream::Order;
use machrt::timing::Fidelity;
use machrt_isa::memmap::{LAUNCH_BLOCK, launch};

fn machine(src: &str, threads: u32) -> Machine {
    let program = program_from_source("test.s", src).unwrap_or_else(|e| panic!("{e}"));
    let config = BoardConfig::default().with_threads(threads).unwrap();
    Machine::new(config, &program).unwrap()
}

fn run(m: &mut Machine) -> (Outcome, String) {
    let mut out = Vec::new();
    let o = m.run(&mut out);
    (o, String::from_utf8_lossy(&out).into_owned())
}

fn word(m: &Machine, addr: u32) -> u32 {
    m.mem.peek_word(addr)
}

fn symbol(src: &str, name: &str) -> u32 {
    let p = program_from_source("test.s", src).unwrap();
    p.symbols.iter().find(|(n, _)| n == name).map(|s| s.1).unwrap()
}

#[test]
fn host_services_print_and_exit() {
    let src = r#"
        .globl _start
    _start:
        li a0, -42
        li a7, SYS_PRINT_INT
        ecall
        la a0, msg
        li a7, SYS_PRINT_STRING
        ecall
        li a0, 0x3fc00000
        fmv.w.x fa0, a0
        li a7, SYS_PRINT_FLOAT
        ecall
        li a0, 'Z'
        li a7, SYS_PRINT_CHAR
        ecall
        li a0, 7
        li a7, SYS_EXIT
        ecall
        .data
    msg: .asciz "hello\n"
    "#;
    let mut m = machine(src, 1);
    let (o, out) = run(&mut m);
    assert_eq!(o, Outcome::Exited(7));
    assert_eq!(out, "-42\nhello\n1.5\nZ");
}

/// Every thread writes f(tid) into its slot and adds into a shared counter with amoadd.w;
/// a lock built from lr.w/sc.w protects a plain read-modify-write.
const SPMD: &str = r#"
    .globl _start
_start:
    csrr t0, rt.tid
    csrr t1, rt.nthreads
    la t2, slots
    slli t3, t0, 2
    add t2, t2, t3
    mul t4, t0, t0
    addi t4, t4, 3
    sw t4, 0(t2)
    la t5, counter
    li t6, 1
    amoadd.w zero, t6, (t5)
    # spin lock: lr/sc on `lock`, then an unprotected increment of `plain`
    la a1, lock
1:  lr.w a2, (a1)
    bnez a2, 1b
    li a3, 1
    sc.w a4, a3, (a1)
    bnez a4, 1b
    la a5, plain
    lw a6, 0(a5)
    addi a6, a6, 1
    sw a6, 0(a5)
    sw zero, 0(a1)
    # stack is private: write and read back
    sw t0, -4(sp)
    lw a0, -4(sp)
    sub a0, a0, t0
    li a7, SYS_EXIT
    ecall
    .data
counter: .word 0
lock: .word 0
plain: .word 0
    .bss
slots: .zero 4 * 4096
"#;

#[test]
fn spmd_threads_have_their_own_ids_and_share_memory() {
    let slots = symbol(SPMD, "slots");
    let counter = symbol(SPMD, "counter");
    let plain = symbol(SPMD, "plain");
    let mut reference: Option<(Vec<u32>, Vec<u64>)> = None;
    for (quantum, hosts) in [(1000, 1), (1, 1), (3, 2), (7, 2)] {
        let mut m = machine(SPMD, 256);
        m.config.run.quantum = quantum;
        m.config.run.host_threads = hosts;
        let (o, _) = run(&mut m);
        assert_eq!(o, Outcome::Exited(0), "quantum {quantum}");
        assert_eq!(word(&m, counter), 256);
        assert_eq!(word(&m, plain), 256, "the lr/sc lock serialises the increments");
        let image: Vec<u32> = (0..256).map(|t| word(&m, slots + 4 * t)).collect();
        for (t, v) in image.iter().enumerate() {
            assert_eq!(*v, (t * t + 3) as u32);
        }
        // Instruction counts may differ (spinning on the lock), the memory image may not.
        let per_thread = m.stats().per_thread;
        match &reference {
            None => reference = Some((image, per_thread)),
            Some((img, _)) => assert_eq!(img, &image, "quantum {quantum}"),
        }
    }
}

#[test]
fn multi_chip_boards_give_the_same_memory_on_any_number_of_host_workers() {
    let slots = symbol(SPMD, "slots");
    let program = program_from_source("spmd.s", SPMD).unwrap();
    let mut images = Vec::new();
    for (hosts, quantum) in [(1, 1000), (2, 1000), (3, 7), (4, 1)] {
        let mut config = BoardConfig::default();
        config.board.chips = 4;
        config.board.tms_per_chip = 2;
        config.board.tps_per_tm = 8;
        config.run.host_threads = hosts;
        config.run.quantum = quantum;
        let mut m = Machine::new(config, &program).unwrap();
        let (o, _) = run(&mut m);
        assert_eq!(o, Outcome::Exited(0), "{hosts} host workers");
        assert_eq!(word(&m, symbol(SPMD, "counter")), 64);
        assert_eq!(word(&m, symbol(SPMD, "plain")), 64, "the lock holds across chips on different workers");
        images.push((0..64).map(|t| word(&m, slots + 4 * t)).collect::<Vec<_>>());
    }
    assert!(images.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn unhandled_traps_report_thread_pc_and_instruction() {
    let src = r#"
        .globl _start
    _start:
        csrr t0, rt.tid
        li t1, 2
        bne t0, t1, 1f
        .word 0xffffffff
    1:  li a7, SYS_EXIT
        li a0, 0
        ecall
    "#;
    let mut m = machine(src, 4);
    let (o, _) = run(&mut m);
    let Outcome::Fault(r) = o else { panic!("{o:?}") };
    assert_eq!(r.tid.0, 2);
    assert_eq!(r.pc, 0x8000_000c);
    assert!(r.message.contains("illegal instruction"), "{}", r.message);
    assert!(r.instruction.contains("0xffffffff"), "{}", r.instruction);
    // A load from unmapped memory names the address.
    let mut m = machine(".globl _start\n_start:\n lw a0, 0(zero)\n", 1);
    let Outcome::Fault(r) = run(&mut m).0 else { panic!() };
    assert!(r.message.contains("load access fault") && r.message.contains("0x00000000"), "{}", r.message);
    assert!(r.instruction.contains("lw a0, 0x0(zero)"), "{}", r.instruction);
    // The stream hardware's region is the stream units' own: a plain store or load there
    // faults, as does an atomic; the top of the stack region below it is ordinary memory.
    for (op, want) in [
        ("sw a0, 0(t0)", "store/AMO access fault"),
        ("lw a0, 8(t0)", "load access fault"),
        ("amoadd.w a0, a0, (t0)", "store/AMO access fault"),
    ] {
        let src = format!(".globl _start\n_start:\n li t0, 0xe0000000\n sw a0, -4(t0)\n {op}\n");
        let mut m = machine(&src, 1);
        let Outcome::Fault(r) = run(&mut m).0 else { panic!("{op}") };
        assert!(r.message.contains(want) && r.pc == 0x8000_0008, "{op}: {r}");
    }
}

#[test]
fn installed_handlers_see_mcause_mepc_and_mtval() {
    let src = r#"
        .globl _start
    _start:
        la t0, handler
        csrw mtvec, t0
    faulting:
        ebreak
        li a0, 1
        li a7, SYS_EXIT
        ecall
    handler:
        csrr a0, mcause
        csrr a1, mepc
        la a2, faulting
        bne a1, a2, bad
        li a3, 3
        bne a0, a3, bad
        csrw mtvec, zero
        li a0, 0
        li a7, SYS_EXIT
        ecall
    bad:
        csrw mtvec, zero
        li a0, 2
        li a7, SYS_EXIT
        ecall
    "#;
    let mut m = machine(src, 1);
    assert_eq!(run(&mut m).0, Outcome::Exited(0));
}

#[test]
fn instruction_limit_and_parking() {
    let mut m = machine(".globl _start\n_start:\n1: addi a0, a0, 1\n j 1b\n", 2);
    m.config.run.max_instructions = 10_000;
    assert_eq!(run(&mut m).0, Outcome::InstructionLimit(10_000), "the limit is dealt among the threads' turns");
    // A handler address with no code behind it traps again at every fetch: the limit ends it.
    let src = ".globl _start\n_start:\n li t0, 0x10\n csrw mtvec, t0\n .word 0\n";
    for fidelity in [Fidelity::Functional, Fidelity::Latency, Fidelity::Contention] {
        let program = program_from_source("test.s", src).unwrap_or_else(|e| panic!("{e}"));
        let mut config = BoardConfig::default().with_threads(3).unwrap();
        config.run.max_instructions = 1000;
        config.run.fidelity = fidelity;
        let mut m = Machine::new(config, &program).unwrap();
        assert_eq!(run(&mut m).0, Outcome::InstructionLimit(1000), "{fidelity:?}");
        let detail = m.limit_detail(&Outcome::InstructionLimit(1000));
        assert!(detail.contains("thread 0 at pc 0x00000010 (0x00000000: not an instruction)"), "{detail}");
    }
    // A jump to itself parks the thread: the run ends when the others have exited.
    let src = ".globl _start\n_start:\n csrr t0, rt.tid\n beqz t0, 1f\n li a7, SYS_EXIT\n li a0, 0\n ecall\n1: j 1b\n";
    let mut m = machine(src, 16);
    assert_eq!(run(&mut m).0, Outcome::Exited(0));
}

#[test]
fn tohost_ends_the_run_with_the_riscv_tests_status() {
    let src = ".globl _start\n_start:\n li a0, 7\n la t0, tohost\n sw a0, 0(t0)\n1: j 1b\n .data\n .globl tohost\ntohost: .word 0\n";
    let mut m = machine(src, 1);
    let o = run(&mut m).0;
    assert_eq!(o, Outcome::Tohost(7));
    assert_eq!(o.exit_status(), 3);
}

/// The scene memory for Xrt tests: a node whose child 0 is the box [-1,1]^3 and child 1 the
/// box [10,11]^3, then triangles in the plane z = 0.
const XRT: &str = r#"
    .globl _start
_start:
    la s0, consts
    flw fa0, 0(s0)     # 0
    flw fa1, 4(s0)     # -5
    flw fa2, 8(s0)     # 1
    flw fa3, 12(s0)    # inf
    rt.orig fa0, fa0, fa1
    rt.dir fa0, fa0, fa2
    rt.tlim fa0, fa3
    la s1, node
    rt.box a0, s1
    rt.getf fs0, RT_BOX_T0
    la s2, tri
    li t0, 7
    rt.tri a1, s2, t0        # hit at t = 5, prim 7
    li t0, 9
    rt.tri a2, s2, t0        # same t, higher id: not kept
    li t0, 3
    rt.tri a3, s2, t0        # same t, lower id: kept
    rt.getf fs1, RT_HIT_T
    rt.geti a4, RT_HIT_PRIM
    flw fa4, 16(s0)    # 6
    rt.tlim fa0, fa4   # a shadow-ray interval (0, 6); clears the hit
    la s3, far
    rt.tria a5, s3           # t = 14, beyond tmax: 0
    rt.tria a6, s2           # t = 5: 1
    la s4, results
    sw a0, 0(s4)
    fsw fs0, 4(s4)
    sw a1, 8(s4)
    sw a2, 12(s4)
    sw a3, 16(s4)
    fsw fs1, 20(s4)
    sw a4, 24(s4)
    sw a5, 28(s4)
    sw a6, 32(s4)
    li a0, 0
    li a7, SYS_EXIT
    ecall
    .data
    .p2align 6
node: .float -1, -1, -1, 1, 1, 1, 10, 10, 10, 11, 11, 11
    .word 0, 0, 0, 0
tri: .float -1, -1, 0, 1, -1, 0, 0, 1, 0
far: .float -1, -1, 9, 1, -1, 9, 0, 1, 9
consts: .float 0, -5, 1
    .word 0x7f800000
    .float 6
results: .zero 36
"#;

#[test]
fn xrt_box_and_triangle_tests_have_analytic_answers() {
    let results = symbol(XRT, "results");
    let mut m = machine(XRT, 1);
    assert_eq!(run(&mut m).0, Outcome::Exited(0));
    let r = |k: u32| word(&m, results + 4 * k);
    assert_eq!(r(0), 0b001, "child 0 hit, child 1 missed");
    assert_eq!(f32::from_bits(r(1)), 4.0, "entry distance to z = -1 from z = -5");
    assert_eq!((r(2), r(3), r(4)), (1, 0, 1), "first hit kept; equal t: the lower id wins");
    assert_eq!(f32::from_bits(r(5)), 5.0);
    assert_eq!(r(6), 3);
    assert_eq!((r(7), r(8)), (0, 1), "any-hit within (0, 6): the triangle at t = 14 is beyond, t = 5 within");
}

/// A wavefront by hand on one chip of 4 threads: thread 0 emits 3 rays (tags 0..2, pixel
/// ids); after rt.sync every thread fetches; rays are enqueued from treelet 0 into treelet 1,
/// where each commits a hit at t = tag + 1; in the shading phase each ray accumulates its hit
/// t into its pixel; then the wavefront ends and the next (empty) one stops the loop.
const STREAM: &str = r#"
    .globl _start
_start:
    csrr s0, rt.tid
    la s1, consts
    flw fs0, 0(s1)       # 0
    flw fs1, 4(s1)       # 1
    flw fs2, 8(s1)       # 100
    bnez s0, wave
    li s2, 0
1:  fcvt.s.w fa0, s2
    rt.orig fa0, fs0, fs0
    rt.dir fs0, fs0, fs1
    rt.tlim fs0, fs2
    li t1, 5
    rt.emit s2, t1
    addi s2, s2, 1
    li t2, 3
    blt s2, t2, 1b
wave:
    rt.sync a0
    beqz a0, done
    la t0, sizes
    sw a0, 0(t0)
next:
    rt.fetch a1
    li t0, -1
    beq a1, t0, wave
    li t0, -2
    beq a1, t0, shade
    bnez a1, child
    li t1, 1
    rt.enq t1            # from the root into treelet 1
    j next
child:
    rt.geti t2, RT_TAG
    addi t2, t2, 1
    fcvt.s.w fa1, t2
    rt.ldhit t3          # no hit yet: -1
    la t4, ldhits
    slli t5, t2, 2
    add t4, t4, t5
    sw t3, 0(t4)
    # fake a hit at t = tag + 1 through a triangle-free path: set tmax, then commit via rt.tri
    # is not possible without geometry, so use a triangle at z = tag + 1
    rt.geti t2, RT_TAG
    la t4, tris
    li t5, 48
    mul t5, t5, t2
    add t4, t4, t5
    rt.tri t6, t4, t2
    rt.commit t6
    j next
shade:
    rt.ldhit t0
    rt.getf fa0, RT_HIT_T
    rt.accum fa0, fs1, fs0
    j next
done:
    li a0, 0
    li a7, SYS_EXIT
    ecall
    .data
consts: .float 0, 1, 100
sizes: .word 0
ldhits: .zero 16
    .p2align 4
tris:
    .float -1, -1, 1,   2, -1, 1,   -1, 2, 1
    .word 0, 0, 0
    .float 0, -1, 2,    3, -1, 2,   0, 2, 2
    .word 0, 0, 0
    .float 1, -1, 3,    4, -1, 3,   1, 2, 3
    .word 0, 0, 0
"#;

fn stream_machine(order: Order, quantum: u64) -> Machine {
    let mut m = machine(STREAM, 4);
    m.config.run.quantum = quantum;
    m.config.stream.order = order;
    // The launch block fields the stream hardware reads: a 3x1 image, two treelets (1 is the
    // child of 0) of 1000 and 500 bytes, and a frame buffer.
    let table = 0x9000_1000u32;
    let fb = 0x9000_2000u32;
    let put = |m: &Machine, a: u32, v: u32| m.mem.write_bytes(a, &v.to_le_bytes());
    put(&m, LAUNCH_BLOCK + launch::WIDTH, 3);
    put(&m, LAUNCH_BLOCK + launch::HEIGHT, 1);
    put(&m, LAUNCH_BLOCK + launch::TREELET_TABLE, table);
    put(&m, LAUNCH_BLOCK + launch::TREELET_COUNT, 2);
    put(&m, LAUNCH_BLOCK + launch::FRAMEBUFFER, fb);
    put(&m, table + 4, 1000);
    put(&m, table + 8, u32::MAX);
    put(&m, table + 32 + 4, 500);
    put(&m, table + 32 + 8, 0);
    m
}

#[test]
fn a_streaming_program_queues_commits_and_accumulates() {
    let ldhits = symbol(STREAM, "ldhits");
    let sizes = symbol(STREAM, "sizes");
    let mut first: Option<Vec<u32>> = None;
    for (order, quantum) in [(Order::BreadthFirst, 1000), (Order::DepthFirst, 1), (Order::BreadthFirst, 5)] {
        let mut m = stream_machine(order, quantum);
        let (o, _) = run(&mut m);
        assert_eq!(o, Outcome::Exited(0), "{order:?} quantum {quantum}");
        assert_eq!(word(&m, sizes), 3, "one wavefront of 3 rays");
        for k in 1..=3 {
            assert_eq!(word(&m, ldhits + 4 * k) as i32, -1, "no hit before the first commit");
        }
        let fb = 0x9000_2000u32;
        let pixels: Vec<u32> = (0..9).map(|i| word(&m, fb + 4 * i)).collect();
        for p in 0..3 {
            assert_eq!(f32::from_bits(pixels[3 * p as usize]), (p + 1) as f32, "pixel {p} gets its hit distance");
            assert_eq!(f32::from_bits(pixels[3 * p as usize + 1]), 1.0);
        }
        let s = &m.stats().stream[0];
        assert_eq!((s.wavefronts, s.rays, s.enqueues), (1, 3, 3));
        assert_eq!((s.treelet_loads, s.bytes_streamed), (2, 1500), "each treelet streamed once");
        assert_eq!((s.commits, s.commits_kept, s.pixel_contributions), (3, 3, 3));
        match &first {
            None => first = Some(pixels),
            Some(f) => assert_eq!(f, &pixels),
        }
    }
}

#[test]
fn a_stream_deadlock_names_every_waiting_thread() {
    // Whichever thread fetches the only ray goes to rt.sync still holding it; the other waits
    // in rt.fetch for a ray that can never come back.
    let src = r#"
        .globl _start
    _start:
        csrr s0, rt.tid
        bnez s0, 1f
        rt.emit zero, zero
    1:  rt.sync a0
        rt.fetch a1
        rt.sync a0
        li a7, SYS_EXIT
        ecall
    "#;
    let mut m = machine(src, 2);
    let o = run(&mut m).0;
    let Outcome::Deadlock(threads) = o else { panic!("{o:?}") };
    assert_eq!(threads.len(), 2);
    let mut what: Vec<&str> = threads.iter().map(|t| t.message.split(' ').nth(2).unwrap_or("")).collect();
    what.sort();
    assert_eq!(what, ["rt.fetch", "rt.sync"], "{threads:?}");
    assert!(threads.iter().any(|t| t.instruction.contains("rt.fetch")), "{threads:?}");
}

#[test]
fn fence_i_makes_modified_code_visible() {
    // Patch `target` from `li a0, 1` to `li a0, 0`, then fence.i and run it.
    let src = r#"
        .globl _start
    _start:
        la t0, target
        li t1, 0x00000513      # li a0, 0
        sw t1, 0(t0)
        fence.i
    target:
        li a0, 1
        li a7, SYS_EXIT
        ecall
    "#;
    let mut m = machine(src, 1);
    assert_eq!(run(&mut m).0, Outcome::Exited(0));
}

#[test]
fn misused_stream_instructions_stop_with_a_reason() {
    // rt.enq before any ray was fetched.
    let mut m = machine(".globl _start\n_start:\n li t0, 0\n rt.enq t0\n", 1);
    let Outcome::Fault(r) = run(&mut m).0 else { panic!() };
    assert!(r.message.contains("rt.enq") && r.message.contains("fetch one first"), "{}", r.message);
    assert!(r.instruction.contains("rt.enq t0"), "{}", r.instruction);
    // rt.accum into a pixel another chip owns: chip 1's thread takes the one ray of its
    // wavefront (tag 0, a pixel of chip 0).
    let src = r#"
        .globl _start
    _start:
        csrr s0, rt.tid
        csrr s1, rt.chip
        beqz s1, 2f
        csrr t0, rt.tp
        bnez t0, 2f
        csrr t1, rt.tm
        bnez t1, 2f
        rt.emit zero, zero
    2:  rt.sync a0
        rt.fetch a1
        bltz a1, 3f
        rt.fetch a1
        rt.accum ft0, ft0, ft0
    3:  li a7, SYS_EXIT
        li a0, 0
        ecall
    "#;
    let program = program_from_source("accum.s", src).unwrap();
    let mut m = Machine::new(BoardConfig::default().with_threads(1024).unwrap(), &program).unwrap();
    m.mem.write_bytes(LAUNCH_BLOCK + launch::WIDTH, &16u32.to_le_bytes());
    m.mem.write_bytes(LAUNCH_BLOCK + launch::HEIGHT, &16u32.to_le_bytes());
    let Outcome::Fault(r) = run(&mut m).0 else { panic!() };
    assert!(r.message.contains("belongs to chip 0, not chip 1"), "{}", r.message);
    assert!(r.tid.0 >= 512, "{r}");
}
