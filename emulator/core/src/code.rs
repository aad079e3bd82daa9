//! Decoded code: the executable segments decoded once into the compact [`Inst`] form, so the
//! interpreter indexes an array instead of decoding every fetch. `fence.i` builds a fresh copy
//! from memory for the thread that executes it (other threads keep theirs until their own
//! `fence.i`, as the ISA allows).

use crate::memory::Memory;
use machrt_isa::encoding::{Inst, decode};

/// A decoded code range; `None` marks words that are not instructions.
#[derive(Clone)]
pub struct Code {
    pub base: u32,
    pub insts: Vec<Option<Inst>>,
}

impl Code {
    /// Decodes `[base, base + len)` from memory.
    pub fn decode_from(mem: &Memory, base: u32, len: u32) -> Code {
        let insts = (0..len / 4).map(|i| decode(mem.peek_word(base + 4 * i))).collect();
        Code { base, insts }
    }

    /// The decoded instruction at `pc`, if `pc` lies in this range.
    #[inline(always)]
    pub fn get(&self, pc: u32) -> Option<&Option<Inst>> {
        self.insts.get((pc.wrapping_sub(self.base) >> 2) as usize)
    }
}
