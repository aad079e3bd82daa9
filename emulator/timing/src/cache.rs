//! A tag-only set-associative cache with LRU replacement: which lines are present, which are
//! dirty, and when each line's fill arrives. Data stays in the functional memory.

use crate::config::{CacheConfig, WritePolicy};

use crate::time::Ready;

/// What an access found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// The line is present; its data is (or will be) there at `ready` (maybe pending).
    Hit { ready: Ready },
    /// The line is absent. If it was allocated, `evicted` is the line it replaced, with
    /// whether that line was dirty.
    Miss { allocated: bool, evicted: Option<(u32, bool)> },
}

/// Hit and miss counts, by access kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct CacheCounts {
    pub load_hits: u64,
    pub load_misses: u64,
    pub store_hits: u64,
    pub store_misses: u64,
    /// Valid lines replaced.
    pub evictions: u64,
    /// Dirty lines replaced (written to the next level).
    pub writebacks: u64,
    /// Hits on a line whose fill was still on its way (merged into the outstanding miss).
    pub hits_in_flight: u64,
}

impl CacheCounts {
    /// Loads and stores, hits and misses.
    pub fn accesses(&self) -> u64 {
        self.load_hits + self.load_misses + self.store_hits + self.store_misses
    }

    /// Hits over accesses (0 for none).
    pub fn hit_rate(&self) -> f64 {
        ratio(self.load_hits + self.store_hits, self.accesses())
    }

    /// Load hits over loads (0 for none).
    pub fn load_hit_rate(&self) -> f64 {
        ratio(self.load_hits, self.load_hits + self.load_misses)
    }
}

/// `a / b`, 0 when `b` is.
pub fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

impl std::ops::AddAssign for CacheCounts {
    fn add_assign(&mut self, b: CacheCounts) {
        self.load_hits += b.load_hits;
        self.load_misses += b.load_misses;
        self.store_hits += b.store_hits;
        self.store_misses += b.store_misses;
        self.evictions += b.evictions;
        self.writebacks += b.writebacks;
        self.hits_in_flight += b.hits_in_flight;
    }
}

#[derive(Clone, Debug)]
pub struct Cache {
    ways: usize,
    set_mask: u32,
    line_shift: u32,
    policy: WritePolicy,
    /// Per set, `ways` slots in recency order (most recent first): line number + 1 (0 =
    /// invalid), shifted left one, with the dirty bit in bit 0.
    tags: Vec<u32>,
    ready: Vec<Ready>,
    pub counts: CacheCounts,
}

impl Cache {
    pub fn new(c: &CacheConfig) -> Cache {
        let sets = c.size_bytes / c.line_bytes / c.ways;
        let n = (sets * c.ways) as usize;
        Cache {
            ways: c.ways as usize,
            set_mask: sets - 1,
            line_shift: c.line_bytes.trailing_zeros(),
            policy: c.write_policy,
            tags: vec![0; n],
            ready: vec![Ready::ZERO; n],
            counts: CacheCounts::default(),
        }
    }

    /// The line number of an address.
    #[inline]
    pub fn line_of(&self, addr: u32) -> u32 {
        addr >> self.line_shift
    }

    /// Whether a store miss allocates the line (write-back).
    pub fn allocates_stores(&self) -> bool {
        self.policy == WritePolicy::WriteBack
    }

    pub fn line_bytes(&self) -> u32 {
        1 << self.line_shift
    }

    /// Looks `line` up; a hit becomes most recent. A load miss allocates; a store miss
    /// allocates (and dirties) under write-back. `fill_ready` is the allocated line's ready time.
    pub fn access(&mut self, line: u32, store: bool, fill_ready: Ready) -> Lookup {
        let set = (line & self.set_mask) as usize * self.ways;
        let key = (line + 1) << 1;
        let slots = &mut self.tags[set..set + self.ways];
        if let Some(w) = slots.iter().position(|&t| t & !1 == key) {
            let ready = self.ready[set + w];
            if store {
                // A store hit updates the line in place (and dirties it under write-back)
                // without refreshing its recency: only loads and fills do (pycachesim's policy,
                // which the validation compares against).
                slots[w] |= u32::from(self.policy == WritePolicy::WriteBack);
                self.counts.store_hits += 1;
                return Lookup::Hit { ready };
            }
            if w > 0 {
                // Most hits are on the most recent line: only the others move.
                let tag = slots[w];
                for k in (0..w).rev() {
                    slots[k + 1] = slots[k];
                    self.ready[set + k + 1] = self.ready[set + k];
                }
                slots[0] = tag;
                self.ready[set] = ready;
            }
            self.counts.load_hits += 1;
            return Lookup::Hit { ready };
        }
        if store {
            self.counts.store_misses += 1;
            if self.policy == WritePolicy::WriteThrough {
                return Lookup::Miss { allocated: false, evicted: None };
            }
        } else {
            self.counts.load_misses += 1;
        }
        let victim = slots[self.ways - 1];
        let evicted = (victim != 0).then(|| ((victim >> 1) - 1, victim & 1 != 0));
        if let Some((_, dirty)) = evicted {
            self.counts.evictions += 1;
            self.counts.writebacks += u64::from(dirty);
        }
        for k in (0..self.ways - 1).rev() {
            slots[k + 1] = slots[k];
            self.ready[set + k + 1] = self.ready[set + k];
        }
        slots[0] = key | u32::from(store);
        self.ready[set] = fill_ready;
        Lookup::Miss { allocated: true, evicted }
    }

    /// Whether `line` is its set's most recent line (a hit that changes no recency).
    #[inline(always)]
    pub fn contains_mru(&self, line: u32) -> bool {
        let set = (line & self.set_mask) as usize * self.ways;
        self.tags[set] & !1 == (line + 1) << 1
    }

    /// The fill time of `line`, its set's most recent line (see [`Cache::contains_mru`]), as a
    /// load hit: counted, no recency to change.
    #[inline(always)]
    pub fn load_hit_mru(&mut self, line: u32) -> Ready {
        self.counts.load_hits += 1;
        self.mru_fill(line)
    }

    /// The fill time of `line`, its set's most recent line, without touching anything.
    #[inline(always)]
    pub fn mru_fill(&self, line: u32) -> Ready {
        debug_assert!(self.contains_mru(line));
        self.ready[(line & self.set_mask) as usize * self.ways]
    }

    /// Whether `line` is present (no change to recency or counts).
    pub fn contains(&self, line: u32) -> bool {
        let set = (line & self.set_mask) as usize * self.ways;
        let key = (line + 1) << 1;
        self.tags[set..set + self.ways].iter().any(|&t| t & !1 == key)
    }

    /// Sets the fill time of `line` if it is still present and still waits on `pending`.
    pub fn resolve(&mut self, line: u32, pending: Ready, ready: Ready) {
        let set = (line & self.set_mask) as usize * self.ways;
        let key = (line + 1) << 1;
        for w in 0..self.ways {
            if self.tags[set + w] & !1 == key && self.ready[set + w] == pending {
                self.ready[set + w] = ready;
            }
        }
    }

    /// Counts a hit on a line still in flight (the caller knows).
    pub fn note_in_flight(&mut self) {
        self.counts.hits_in_flight += 1;
    }

    /// Dirty lines still held (written back at the end of a run in reports).
    pub fn dirty_lines(&self) -> u64 {
        self.tags.iter().filter(|&&t| t != 0 && t & 1 != 0).count() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::Cycle;

    fn r(t: u64) -> Ready {
        Ready::at(Cycle(t))
    }

    fn tiny(policy: WritePolicy) -> Cache {
        // 2 sets x 2 ways of 64 B.
        Cache::new(&CacheConfig {
            size_bytes: 256,
            line_bytes: 64,
            ways: 2,
            banks: 1,
            hit_cycles: 1,
            mshrs: 1,
            write_policy: policy,
        })
    }

    #[test]
    fn lru_replacement_and_write_back() {
        let mut c = tiny(WritePolicy::WriteBack);
        // Lines 0, 2, 4 map to set 0.
        assert!(matches!(c.access(0, false, r(5)), Lookup::Miss { allocated: true, evicted: None }));
        assert!(matches!(c.access(2, true, r(6)), Lookup::Miss { allocated: true, evicted: None }));
        assert_eq!(c.access(0, false, r(0)), Lookup::Hit { ready: r(5) });
        // Line 2 is least recent and dirty.
        assert_eq!(c.access(4, false, r(7)), Lookup::Miss { allocated: true, evicted: Some((2, true)) });
        assert_eq!(c.access(0, false, r(0)), Lookup::Hit { ready: r(5) });
        assert_eq!(c.access(6, false, r(8)), Lookup::Miss { allocated: true, evicted: Some((4, false)) });
        assert_eq!(c.counts.writebacks, 1);
        assert_eq!((c.counts.load_hits, c.counts.load_misses, c.counts.store_misses), (2, 3, 1));
    }

    #[test]
    fn write_through_does_not_allocate_on_a_store_miss() {
        let mut c = tiny(WritePolicy::WriteThrough);
        assert_eq!(c.access(1, true, r(0)), Lookup::Miss { allocated: false, evicted: None });
        assert!(matches!(c.access(1, false, r(3)), Lookup::Miss { allocated: true, .. }));
        assert_eq!(c.access(1, true, r(0)), Lookup::Hit { ready: r(3) });
        assert_eq!(c.dirty_lines(), 0);
        c.resolve(1, r(3), r(9));
        assert_eq!(c.access(1, false, r(0)), Lookup::Hit { ready: r(9) });
    }
}
