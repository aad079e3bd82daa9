//! Maps keyed by small integer handles (request ids, treelet numbers): std's `HashMap` with
//! a multiplicative hash instead of SipHash, which cost the timed engine about a twentieth of
//! its time on a Dual Streaming frame. The keys come from the simulation, not from an
//! adversary, and no map here is iterated, so neither flooding nor order is at stake.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A map from an integer handle to `V`.
pub type IdMap<K, V> = HashMap<K, V, BuildHasherDefault<IdHasher>>;

/// Fibonacci hashing of an integer: one multiplication. The table takes its bucket from the
/// low bits and its tag from the high ones; an odd multiplier keeps sequential handles in
/// distinct buckets and spreads them over the tags.
#[derive(Clone, Copy, Debug, Default)]
pub struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.write_u64(u64::from(n));
    }

    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }

    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequential_handles_spread_over_buckets_and_tags() {
        let hash = |k: u32| {
            let mut h = IdHasher::default();
            h.write_u32(k);
            h.finish()
        };
        // Low bits (the bucket) of 1024 sequential keys in a 1024-bucket table: all distinct.
        let buckets: std::collections::HashSet<u64> = (0..1024).map(|k| hash(k) & 1023).collect();
        assert_eq!(buckets.len(), 1024);
        // High seven bits (the tag): every value taken.
        let tags: std::collections::HashSet<u64> = (0..1024).map(|k| hash(k) >> 57).collect();
        assert_eq!(tags.len(), 128);
    }

    #[test]
    fn a_map_keeps_what_it_is_given() {
        let mut m: IdMap<u32, u32> = IdMap::default();
        for k in 0..10_000u32 {
            m.insert(k.wrapping_mul(2_654_435_761), k);
        }
        for k in 0..10_000u32 {
            assert_eq!(m.remove(&k.wrapping_mul(2_654_435_761)), Some(k));
        }
        assert!(m.is_empty());
    }
}
