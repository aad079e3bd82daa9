//! Reservation calendars: which cycles of a resource (a unit's input slot, a cache bank, an
//! instruction-cache bank) are taken. A request takes the earliest free cycle at or after the
//! one it asks for, so requests that the engine simulates slightly out of time order (within
//! its lookahead) still see each other exactly.

/// Cycles a calendar remembers past its base (a power of two). Requests further ahead are
/// granted without being recorded, and counted.
const HORIZON: u64 = 1 << 14;
const WORDS: usize = (HORIZON / 64) as usize;

/// One resource that serves one request per cycle.
#[derive(Clone, Debug)]
pub struct Calendar {
    /// Every cycle before `base` is in the past and free to forget.
    base: u64,
    bits: Box<[u64; WORDS]>,
    /// Requests beyond the horizon (granted unrecorded).
    pub beyond_horizon: u64,
}

impl Default for Calendar {
    fn default() -> Self {
        Calendar { base: 0, bits: Box::new([0; WORDS]), beyond_horizon: 0 }
    }
}

impl Calendar {
    #[inline]
    fn set(&mut self, c: u64) {
        let i = (c % HORIZON) as usize;
        self.bits[i / 64] |= 1 << (i % 64);
    }

    /// Forgets cycles before `now` (monotone).
    pub fn advance(&mut self, now: u64) {
        if now <= self.base {
            return;
        }
        if now - self.base >= HORIZON {
            self.bits.fill(0);
        } else {
            let mut c = self.base;
            while c < now {
                let i = (c % HORIZON) as usize;
                if i.is_multiple_of(64) && now - c >= 64 {
                    self.bits[i / 64] = 0;
                    c += 64;
                } else {
                    self.bits[i / 64] &= !(1 << (i % 64));
                    c += 1;
                }
            }
        }
        self.base = now;
    }

    /// Bits of cycles `c..c+n` (n <= 64), bit k for cycle c + k.
    #[inline]
    fn window(&self, c: u64, n: u32) -> u64 {
        let i = (c % HORIZON) as usize;
        let (w, b) = (i / 64, i % 64);
        let lo = self.bits[w] >> b;
        let hi = if b == 0 { 0 } else { self.bits[(w + 1) % WORDS] << (64 - b) };
        let v = lo | hi;
        if n >= 64 { v } else { v & ((1u64 << n) - 1) }
    }

    /// The earliest cycle `s >= t` with cycles `s..s+len` all free, without taking it.
    #[inline]
    pub fn earliest(&self, t: u64, len: u32) -> u64 {
        let mut s = t.max(self.base);
        'search: loop {
            if s + u64::from(len) > self.base + HORIZON {
                return s;
            }
            let head = self.window(s, 64);
            if head & 1 != 0 {
                s += u64::from((!head).trailing_zeros());
                continue;
            }
            let mut k = 0;
            while k < len {
                let n = (len - k).min(64);
                let busy = self.window(s + u64::from(k), n);
                if busy != 0 {
                    // Restart just past the last taken cycle of this chunk.
                    s += u64::from(k) + u64::from(64 - busy.leading_zeros());
                    continue 'search;
                }
                k += n;
            }
            return s;
        }
    }

    /// Takes cycles `s..s+len` (found free by [`Calendar::earliest`]).
    pub fn take(&mut self, s: u64, len: u32) {
        if s + u64::from(len) > self.base + HORIZON {
            self.beyond_horizon += 1;
            return;
        }
        for k in 0..u64::from(len) {
            self.set(s + k);
        }
    }

    /// Takes the earliest `len` free cycles at or after `t`; returns the first.
    pub fn reserve(&mut self, t: u64, len: u32) -> u64 {
        let s = self.earliest(t, len);
        self.take(s, len);
        s
    }
}

/// `count` identical pipelines: a request goes to whichever can take it first (the
/// lowest-numbered on a tie).
#[derive(Clone, Debug, Default)]
pub struct Pool {
    pub lanes: Vec<Calendar>,
}

impl Pool {
    pub fn new(count: u32) -> Pool {
        Pool { lanes: (0..count).map(|_| Calendar::default()).collect() }
    }

    pub fn advance(&mut self, now: u64) {
        for l in &mut self.lanes {
            l.advance(now);
        }
    }

    /// The earliest start at or after `t` with `len` free cycles, and the lane that has it
    /// (`None` for an empty pool: a private unit, always free).
    pub fn earliest(&self, t: u64, len: u32) -> (u64, Option<usize>) {
        let mut best = (u64::MAX, None);
        for (i, l) in self.lanes.iter().enumerate() {
            let s = l.earliest(t, len);
            if s < best.0 {
                best = (s, Some(i));
            }
            if s == t {
                break;
            }
        }
        if best.1.is_none() { (t, None) } else { best }
    }

    /// Takes `len` cycles at the earliest start at or after `t`; returns the start.
    pub fn reserve(&mut self, t: u64, len: u32) -> u64 {
        let (s, lane) = self.earliest(t, len);
        if let Some(l) = lane {
            self.lanes[l].take(s, len);
        }
        s
    }

    pub fn beyond_horizon(&self) -> u64 {
        self.lanes.iter().map(|l| l.beyond_horizon).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_take_the_first_free_cycles_in_any_order() {
        let mut c = Calendar::default();
        assert_eq!(c.reserve(10, 1), 10);
        assert_eq!(c.reserve(10, 1), 11);
        // An earlier request simulated later still gets its own earlier cycle.
        assert_eq!(c.reserve(5, 1), 5);
        assert_eq!(c.reserve(9, 3), 12);
        assert_eq!(c.reserve(6, 3), 6);
        c.advance(100);
        assert_eq!(c.reserve(100, 1), 100);
        assert_eq!(c.reserve(50, 1), 101);
        // Wrapping around the ring forgets the past.
        c.advance(100 + 3 * HORIZON);
        assert_eq!(c.reserve(100 + 3 * HORIZON, 1), 100 + 3 * HORIZON);
    }

    #[test]
    fn a_pool_spreads_requests_over_its_lanes() {
        let mut p = Pool::new(2);
        assert_eq!(p.reserve(0, 8), 0);
        assert_eq!(p.reserve(0, 8), 0);
        assert_eq!(p.reserve(0, 8), 8);
        assert_eq!(p.reserve(3, 8), 8);
        assert_eq!(p.reserve(3, 8), 16);
    }
}
