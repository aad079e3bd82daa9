//! PCG32 (O'Neill, pcg-random.org, `pcg32_random_r`), the per-pixel random streams of the
//! path tracer: 64-bit state, odd increment, XSH RR output. Kernels implement the same steps
//! with `mul`/`mulhu` and 32-bit halves.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pcg32 {
    pub state: u64,
    pub inc: u64,
}

pub const MULTIPLIER: u64 = 6_364_136_223_846_793_005;

impl Pcg32 {
    /// `pcg32_srandom_r(initstate, initseq)`.
    pub fn new(initstate: u64, initseq: u64) -> Pcg32 {
        let mut r = Pcg32 { state: 0, inc: (initseq << 1) | 1 };
        r.next_u32();
        r.state = r.state.wrapping_add(initstate);
        r.next_u32();
        r
    }

    /// The stream of one pixel in one frame: state from the frame, sequence from the pixel.
    pub fn for_pixel(pixel: u32, frame: u32) -> Pcg32 {
        Pcg32::new(u64::from(frame), u64::from(pixel))
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULTIPLIER).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A float in [0, 1): the top 24 bits times 2^-24 (exact).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * crate::render::consts::UNIT_24
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference values printed by pcg32-demo (seed 42, sequence 54) of the PCG paper code.
    #[test]
    fn matches_the_reference_implementation() {
        let mut r = Pcg32::new(42, 54);
        let got: Vec<u32> = (0..6).map(|_| r.next_u32()).collect();
        assert_eq!(got, [0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e]);
    }
}
