//! The fixed memory map every program is linked and loaded against, and the ELF constants of
//! machrt executables. Kernels find the scene through the launch block; nothing else in the
//! map is implied twice.
//!
//! | region | start | end (exclusive) | contents |
//! |---|---|---|---|
//! | unmapped | `0x0000_0000` | `0x8000_0000` | faults on access |
//! | program | `0x8000_0000` | `0x9000_0000` | `.text`, then `.rodata`, `.data`, `.bss`, each 4 KiB aligned |
//! | launch block | `0x9000_0000` | `0x9000_1000` | image size, samples, depth, camera, scene pointers |
//! | scene | `0x9000_1000` | `0xC000_0000` | host-placed data: BVH, treelets, triangles, materials, lights, frame buffer |
//! | stacks | `0xC000_0000` | `0xE000_0000` | one stack per thread, growing down from the top of its slot |
//! | stream hardware | `0xE000_0000` | `0xF000_0000` | ray storage, queues and hit records owned by the stream units |
//!
//! The program region starts where QEMU's `virt` machine and the riscv-tests put RAM, so the
//! same executables run there for differential testing.

/// First address of the program region; `.text` starts here.
pub const PROGRAM_BASE: u32 = 0x8000_0000;
/// End (exclusive) of the program region.
pub const PROGRAM_END: u32 = 0x9000_0000;
/// The launch block.
pub const LAUNCH_BLOCK: u32 = 0x9000_0000;
/// Size of the launch block in bytes.
pub const LAUNCH_BLOCK_SIZE: u32 = 0x1000;
/// Host-placed scene data.
pub const SCENE_BASE: u32 = 0x9000_1000;
pub const SCENE_END: u32 = 0xC000_0000;
/// Per-thread stacks.
pub const STACK_BASE: u32 = 0xC000_0000;
pub const STACK_END: u32 = 0xE000_0000;
/// Regions the stream hardware owns.
pub const STREAM_BASE: u32 = 0xE000_0000;
pub const STREAM_END: u32 = 0xF000_0000;
/// Page size: section alignment in executables, and the granule of sparse memory.
pub const PAGE_SIZE: u32 = 0x1000;

/// ELF machine number for RISC-V.
pub const EM_RISCV: u16 = 243;
/// e_flags: the single-precision hard-float ABI (ilp32f), as clang sets it.
pub const EF_RISCV_FLOAT_ABI_SINGLE: u32 = 0x0002;
/// e_flags mask of the float ABI bits.
pub const EF_RISCV_FLOAT_ABI_MASK: u32 = 0x0006;
/// `e_flags`: the double-float ABI (ilp32d), which machrt does not implement.
pub const EF_RISCV_FLOAT_ABI_DOUBLE: u32 = 0x0004;
/// `e_flags`: the RV32E base (16 registers), which machrt does not implement.
pub const EF_RISCV_RVE: u32 = 0x0008;
/// e_flags: the compressed extension (not supported by machrt; rejected by the linker).
pub const EF_RISCV_RVC: u32 = 0x0001;
/// e_flags, machrt's own bit (outside the bits the RISC-V psABI assigns): the file uses Xrt
/// instructions. Informative: the linker ORs it over its inputs.
pub const EF_MACHRT_XRT: u32 = 0x0100_0000;

/// The launch-block fields the hardware itself reads (byte offsets from [`LAUNCH_BLOCK`]); the
/// kernels' layout writes them at these offsets, and everything else in the block is theirs.
pub mod launch {
    /// u32: image width in pixels (bounds `rt.accum`).
    pub const WIDTH: u32 = 0x08;
    /// u32: image height in pixels.
    pub const HEIGHT: u32 = 0x0c;
    /// u32: address of the treelet table the stream scheduler reads.
    pub const TREELET_TABLE: u32 = 0x6c;
    /// u32: number of treelets.
    pub const TREELET_COUNT: u32 = 0x70;
    /// u32: address of the frame buffer (f32[3] per pixel) the pixel accumulators add into.
    pub const FRAMEBUFFER: u32 = 0x8c;
    /// Bytes per treelet table entry: u32 address, u32 size in bytes, u32 parent id, ...
    pub const TREELET_ENTRY_BYTES: u32 = 32;
    /// The fields of a treelet table entry the stream scheduler reads (byte offsets).
    pub mod treelet_entry {
        /// u32: address of the treelet's block.
        pub const ADDR: u32 = 0;
        /// u32: its size in bytes.
        pub const SIZE: u32 = 4;
        /// u32: its parent treelet's id (`0xffff_ffff` for treelet 0).
        pub const PARENT: u32 = 8;
    }
    /// u32: address of the per-pixel path states (`PATH_STATE_BYTES` each, pixel order) that
    /// stream kernels keep between wavefronts; the frame buffer holds them next to the pixels'
    /// colours (0: none).
    pub const PATH_STATE: u32 = 0x98;
    /// Bytes of one pixel's path state.
    pub const PATH_STATE_BYTES: u32 = 80;
}

/// Pixels are dealt to chips in blocks of this many consecutive pixels (row-major order).
pub const PIXEL_BLOCK: u32 = 256;

/// The chip that owns a pixel: blocks of [`PIXEL_BLOCK`] pixels round-robin over the chips, so
/// each chip's pixel set is disjoint from the others' and spread over the image.
pub fn pixel_owner(pixel: u32, nchips: u32) -> u32 {
    (pixel / PIXEL_BLOCK) % nchips.max(1)
}
