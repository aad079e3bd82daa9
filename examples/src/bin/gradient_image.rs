//! Write a tiny kernel, assemble it, run it on a simulated board and turn what it left in
//! memory into a PNG, all through the library API. The kernel is kernels/asm/gradient.s: every
//! thread takes pixels from a shared counter with amoadd.w and writes an RGB gradient.
//!
//!     cargo run --release -p machrt-examples --bin gradient_image -- gradient.png

use machrt::config::BoardConfig;
use machrt::load::program_from_source;
use machrt::machine::{Machine, Outcome};
use machrt_kernels::render::Frame;

const WIDTH: u32 = 64;
const HEIGHT: u32 = 64;

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "gradient.png".into());
    let kernel = machrt_kernels::asm::source("gradient.s").expect("gradient.s is one of the kernels");
    let program = program_from_source("gradient.s", &kernel).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let framebuffer = program.symbols.iter().find(|(n, _)| n == "framebuffer").map(|s| s.1).expect("framebuffer");
    // One chip of 4 TMs x 8 TPs: 32 threads share the 4096 pixels.
    let config = BoardConfig::default().with_threads(32).expect("a valid board");
    let mut machine = Machine::new(config, &program).expect("the program loads");
    let mut printed = Vec::new();
    let outcome = machine.run(&mut printed);
    print!("{}", String::from_utf8_lossy(&printed));
    if outcome != Outcome::Exited(0) {
        eprintln!("the run ended otherwise: {outcome:?}");
        std::process::exit(1);
    }
    let rgb = (0..WIDTH * HEIGHT * 3).map(|i| f32::from_bits(machine.mem.peek_word(framebuffer + 4 * i))).collect();
    let frame = Frame { width: WIDTH, height: HEIGHT, rgb };
    if let Err(e) = frame.save(std::path::Path::new(&out)) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    let s = machine.stats();
    let per_thread: Vec<u64> = s.per_thread.clone();
    println!(
        "wrote {out}: {}x{} pixels by {} threads, {} instructions (per thread {}..{})",
        WIDTH,
        HEIGHT,
        per_thread.len(),
        s.instructions,
        per_thread.iter().min().unwrap_or(&0),
        per_thread.iter().max().unwrap_or(&0)
    );
}
