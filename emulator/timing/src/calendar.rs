//! Reservation calendars: which cycles of a resource (a unit's input slot, a cache bank, an
//! instruction-cache bank) are taken. A request takes the earliest free cycle at or after the
//! one it asks for, so requests that the engine simulates slightly out of time order (within
//! its lookahead) still see each other exactly.

use crate::time::Cycle;

/// Cycles a calendar remembers past its base (a power of two). Requests further ahead are
/// granted without being recorded, and counted.
const HORIZON: u64 = 1 << 14;
const WORDS: usize = (HORIZON / 64) as usize;

/// Several resources that each serve one request per cycle (a TM's instruction-cache banks
/// and unit pipelines, an L1's banks), their calendars interleaved: the words of every
/// resource for the same 64 cycles lie side by side, so the few cycles around "now" that the
/// engine touches are one or two host cache lines for all of them, not a line each.
#[derive(Clone, Debug, Default)]
pub struct CalendarSet {
    /// Every cycle before `base` is in the past and free to forget.
    base: u64,
    /// Resources in the set.
    n: usize,
    /// Word `w` of resource `k` at `w * n + k`.
    bits: Box<[u64]>,
    /// Requests beyond the horizon (granted unrecorded).
    pub beyond_horizon: u64,
    /// Per resource, a stretch of cycles `[a, b)` known to be all taken (empty when `a == b`),
    /// grown by takes that start where it ends: a burst of requests at one cycle (a treelet's
    /// lines on the link) jumps over the queue ahead of it instead of scanning it each time.
    taken: Box<[(u64, u64)]>,
}

impl CalendarSet {
    pub fn new(n: usize) -> CalendarSet {
        CalendarSet {
            base: 0,
            n,
            bits: vec![0; WORDS * n].into_boxed_slice(),
            beyond_horizon: 0,
            taken: vec![(0, 0); n].into_boxed_slice(),
        }
    }

    /// Resources in the set.
    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    #[inline(always)]
    fn word(&self, k: usize, w: usize) -> u64 {
        self.bits[w * self.n + k]
    }

    /// Forgets cycles before `now` (monotone).
    pub fn advance(&mut self, now: Cycle) {
        let now = now.get();
        if now <= self.base {
            return;
        }
        for r in &mut self.taken {
            *r = if r.1 <= now { (now, now) } else { (r.0.max(now), r.1) };
        }
        if now - self.base >= HORIZON {
            self.bits.fill(0);
            self.base = now;
            return;
        }
        // The cycles forgotten are one stretch of the ring, or two where it wraps.
        let (from, to) = ((self.base % HORIZON) as usize, ((self.base % HORIZON) + (now - self.base)) as usize);
        if to <= HORIZON as usize {
            self.clear_stretch(from, to);
        } else {
            self.clear_stretch(from, HORIZON as usize);
            self.clear_stretch(0, to - HORIZON as usize);
        }
        self.base = now;
    }

    /// Frees cycles `from..to` of the ring (`from < to <= HORIZON`) of every resource: a part
    /// of the first word, whole words (side by side for every resource: one fill), a part of
    /// the last.
    fn clear_stretch(&mut self, from: usize, to: usize) {
        let n = self.n;
        let (w0, w1) = (from / 64, (to - 1) / 64);
        if w0 == w1 {
            clear_part(&mut self.bits[w0 * n..(w0 + 1) * n], from % 64, to - w0 * 64);
            return;
        }
        let mut first_whole = w0;
        if !from.is_multiple_of(64) {
            clear_part(&mut self.bits[w0 * n..(w0 + 1) * n], from % 64, 64);
            first_whole += 1;
        }
        let mut end_whole = w1 + 1;
        if !to.is_multiple_of(64) {
            clear_part(&mut self.bits[w1 * n..(w1 + 1) * n], 0, to % 64);
            end_whole = w1;
        }
        self.bits[first_whole * n..end_whole * n].fill(0);
    }

    /// Bits of cycles `c..c+n` (n <= 64) of resource `k`, bit j for cycle c + j.
    #[inline(always)]
    fn window(&self, k: usize, c: u64, n: u32) -> u64 {
        let i = (c % HORIZON) as usize;
        let (w, b) = (i / 64, i % 64);
        let lo = self.word(k, w) >> b;
        let hi = if b == 0 { 0 } else { self.word(k, (w + 1) % WORDS) << (64 - b) };
        let v = lo | hi;
        if n >= 64 { v } else { v & ((1u64 << n) - 1) }
    }

    /// The earliest cycle `s >= t` at which resource `k` has cycles `s..s+len` all free,
    /// without taking it.
    #[inline(always)]
    pub fn earliest(&self, k: usize, t: Cycle, len: u32) -> Cycle {
        let s = t.get().max(self.base);
        // The common case: the cycles asked for are free and lie in one word.
        let i = (s % HORIZON) as usize;
        if i % 64 + len as usize <= 64
            && s + u64::from(len) <= self.base + HORIZON
            && self.word(k, i / 64) >> (i % 64) & mask(len) == 0
        {
            return Cycle(s);
        }
        Cycle(self.search(k, s, len))
    }

    #[inline(never)]
    fn search(&self, k: usize, t: u64, len: u32) -> u64 {
        let (a, b) = self.taken[k];
        // One cycle (an instruction-cache bank another TP has, a link or an L3 bank with a
        // queue): the first free cycle, looked for 64 at a time (from past the stretch known
        // to be taken) while they lie within the horizon, is the answer the scan below
        // reaches by steps. Past that the scan's answer depends on where it stepped, so it
        // goes the scan's way from the start.
        if len == 1 {
            let mut s = if a <= t && t < b { b } else { t };
            while s + 64 <= self.base + HORIZON {
                let free = !self.window(k, s, 64);
                if free != 0 {
                    return s + u64::from(free.trailing_zeros());
                }
                s += 64;
            }
        }
        let mut s = t;
        'search: loop {
            // (Only where the whole stretch and the request after it lie within the horizon:
            // the scan it stands for never reached the horizon's edge, whose answer depends on
            // where the scan stepped.)
            if a <= s && s < b && b + u64::from(len) <= self.base + HORIZON {
                s = b;
            }
            if s + u64::from(len) > self.base + HORIZON {
                return s;
            }
            let head = self.window(k, s, 64);
            if head & 1 != 0 {
                s += u64::from((!head).trailing_zeros());
                continue;
            }
            // The common case: the request fits in the first word's view.
            if len <= 64 && head & mask(len) == 0 {
                return s;
            }
            let mut j = 0;
            while j < len {
                let n = (len - j).min(64);
                let busy = self.window(k, s + u64::from(j), n);
                if busy != 0 {
                    // Restart just past the last taken cycle of this chunk.
                    s += u64::from(j) + u64::from(64 - busy.leading_zeros());
                    continue 'search;
                }
                j += n;
            }
            return s;
        }
    }

    /// Takes cycles `s..s+len` of resource `k` (found free by [`CalendarSet::earliest`]).
    #[inline]
    pub fn take(&mut self, k: usize, s: Cycle, len: u32) {
        let s = s.get();
        if s + u64::from(len) > self.base + HORIZON {
            self.beyond_horizon += 1;
            return;
        }
        let n = self.n;
        let r = &mut self.taken[k];
        if s == r.1 {
            r.1 = s + u64::from(len);
        } else if s > r.1 {
            *r = (s, s + u64::from(len));
        }
        let i = (s % HORIZON) as usize;
        if i % 64 + len as usize <= 64 {
            // Within one word: most requests.
            self.bits[(i / 64) * n + k] |= mask(len) << (i % 64);
            return;
        }
        let (mut c, end) = (s, s + u64::from(len));
        while c < end {
            let i = (c % HORIZON) as usize;
            let b = i % 64;
            let m = (64 - b).min((end - c) as usize);
            self.bits[(i / 64) * n + k] |= mask(m as u32) << b;
            c += m as u64;
        }
    }

    /// Takes cycle `t` of resource `k` if it is free and within the calendar's memory; else
    /// takes nothing and says so. The one-cycle request at its own cycle is most of the
    /// engine's traffic (an instruction-cache bank per instruction, a cache bank per access):
    /// one word read and written, where `earliest` and `take` would each work out the word.
    #[inline(always)]
    pub fn try_take_one(&mut self, k: usize, t: Cycle) -> bool {
        let s = t.get();
        // (Before the base, the difference wraps past the horizon.)
        if s.wrapping_sub(self.base) >= HORIZON {
            return false;
        }
        let i = (s % HORIZON) as usize;
        let bit = 1u64 << (i % 64);
        let word = &mut self.bits[(i / 64) * self.n + k];
        if *word & bit != 0 {
            return false;
        }
        *word |= bit;
        true
    }

    /// Takes the earliest `len` free cycles of resource `k` at or after `t`; returns the first.
    #[inline]
    pub fn reserve(&mut self, k: usize, t: Cycle, len: u32) -> Cycle {
        if len == 1 && self.try_take_one(k, t) {
            return t;
        }
        let s = self.earliest(k, t, len);
        // A one-cycle request finds the first free cycle: every cycle it passed over is
        // taken, a stretch the next request at its cycle can jump (a treelet's lines sent
        // one after another behind a request that came in between).
        let from = t.get().max(self.base);
        if len == 1 && s.get() > from + 1 && s.get() < self.base + HORIZON {
            self.taken[k] = (from, s.get());
        }
        self.take(k, s, len);
        s
    }

    /// Identical pipelines `lanes` of the set: the earliest start at or after `t` with `len`
    /// free cycles, and the lane that has it (the lowest-numbered on a tie; `None` for no
    /// lanes: a private unit, always free).
    #[inline]
    pub fn earliest_lane(&self, lanes: std::ops::Range<usize>, t: Cycle, len: u32) -> (Cycle, Option<usize>) {
        let mut best = (t, None);
        for k in lanes {
            let s = self.earliest(k, t, len);
            if best.1.is_none() || s < best.0 {
                best = (s, Some(k));
            }
            if s == t {
                break;
            }
        }
        best
    }
}

/// Clears cycles `lo..hi` (within one word, `lo < hi <= 64`) in each resource's word.
fn clear_part(words: &mut [u64], lo: usize, hi: usize) {
    let m = if hi - lo == 64 { !0 } else { ((1u64 << (hi - lo)) - 1) << lo };
    for v in words {
        *v &= !m;
    }
}

#[inline(always)]
fn mask(len: u32) -> u64 {
    if len >= 64 { !0 } else { (1u64 << len) - 1 }
}

/// One resource that serves one request per cycle.
#[derive(Clone, Debug)]
pub struct Calendar(CalendarSet);

impl Default for Calendar {
    fn default() -> Self {
        Calendar(CalendarSet::new(1))
    }
}

impl Calendar {
    /// Forgets cycles before `now` (monotone).
    pub fn advance(&mut self, now: Cycle) {
        self.0.advance(now);
    }

    /// The earliest cycle `s >= t` with cycles `s..s+len` all free, without taking it.
    #[inline]
    pub fn earliest(&self, t: Cycle, len: u32) -> Cycle {
        self.0.earliest(0, t, len)
    }

    /// Takes cycles `s..s+len` (found free by [`Calendar::earliest`]).
    pub fn take(&mut self, s: Cycle, len: u32) {
        self.0.take(0, s, len);
    }

    /// Takes the earliest `len` free cycles at or after `t`; returns the first.
    pub fn reserve(&mut self, t: Cycle, len: u32) -> Cycle {
        self.0.reserve(0, t, len)
    }

    /// Requests beyond the horizon (granted unrecorded).
    pub fn beyond_horizon(&self) -> u64 {
        self.0.beyond_horizon
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_take_the_first_free_cycles_in_any_order() {
        let mut c = Calendar::default();
        assert_eq!(c.reserve(Cycle(10), 1).get(), 10);
        assert_eq!(c.reserve(Cycle(10), 1).get(), 11);
        // An earlier request simulated later still gets its own earlier cycle.
        assert_eq!(c.reserve(Cycle(5), 1).get(), 5);
        assert_eq!(c.reserve(Cycle(9), 3).get(), 12);
        assert_eq!(c.reserve(Cycle(6), 3).get(), 6);
        c.advance(Cycle(100));
        assert_eq!(c.reserve(Cycle(100), 1).get(), 100);
        assert_eq!(c.reserve(Cycle(50), 1).get(), 101);
        // Wrapping around the ring forgets the past.
        c.advance(Cycle(100 + 3 * HORIZON));
        assert_eq!(c.reserve(Cycle(100 + 3 * HORIZON), 1).get(), 100 + 3 * HORIZON);
    }

    #[test]
    fn taking_one_cycle_at_once_agrees_with_the_search() {
        // Against earliest + take on the same requests: taken, free, before the base,
        // beyond the horizon, at word edges.
        let (mut a, mut b) = (CalendarSet::new(3), CalendarSet::new(3));
        a.advance(Cycle(1000));
        b.advance(Cycle(1000));
        for (k, t) in [
            (1, 1000),
            (1, 1000),
            (1, 1063),
            (1, 1064),
            (2, 1063),
            (0, 999),
            (1, 1000 + HORIZON),
            (1, 999 + HORIZON),
            (1, 1001),
        ] {
            let t = Cycle(t);
            let s = b.earliest(k, t, 1);
            let free = s == t && t.get() < 1000 + HORIZON;
            assert_eq!(a.try_take_one(k, t), free, "resource {k} at {t:?}");
            if free {
                b.take(k, s, 1);
            }
            for k in 0..3 {
                for c in (990..1100).chain(HORIZON + 990..HORIZON + 1010) {
                    assert_eq!(a.earliest(k, Cycle(c), 1), b.earliest(k, Cycle(c), 1), "resource {k} at {c}");
                }
            }
        }
        assert_eq!(a.reserve(1, Cycle(1000), 1).get(), 1002, "reserve's short way falls back to the search");
    }

    #[test]
    fn identical_lanes_share_requests() {
        let mut set = CalendarSet::new(3);
        // Resource 0 is something else; lanes 1 and 2 are a pool of two.
        let mut reserve = |t| {
            let (s, lane) = set.earliest_lane(1..3, Cycle(t), 8);
            set.take(lane.expect("two lanes"), s, 8);
            s.get()
        };
        assert_eq!(reserve(0), 0);
        assert_eq!(reserve(0), 0);
        assert_eq!(reserve(0), 8);
        assert_eq!(reserve(3), 8);
        assert_eq!(reserve(3), 16);
        assert_eq!(set.earliest(0, Cycle(0), 1).get(), 0, "the other resource is untouched");
        assert_eq!(set.earliest_lane(0..0, Cycle(7), 8), (Cycle(7), None));
    }

    #[test]
    fn forgetting_clears_every_resource_up_to_now_only() {
        let mut set = CalendarSet::new(2);
        for c in [100, 130, 163, 200] {
            set.take(0, Cycle(c), 1);
            set.take(1, Cycle(c), 1);
        }
        // Before forgetting, the ring's slot of 130 is taken for cycle 130 + HORIZON too.
        set.advance(Cycle(131));
        assert_eq!(set.earliest(0, Cycle(130 + HORIZON), 1).get(), 130 + HORIZON, "130 is forgotten");
        assert_eq!(set.earliest(1, Cycle(163), 1).get(), 164, "163 stays taken");
        assert_eq!(set.earliest(0, Cycle(200), 1).get(), 201);
        set.advance(Cycle(190));
        assert_eq!(set.earliest(1, Cycle(190), 11).get(), 201, "200 is still taken");
        assert_eq!(set.earliest(0, Cycle(163 + HORIZON), 1).get(), 163 + HORIZON, "163 was forgotten");
        assert_eq!(set.earliest(1, Cycle(163 + HORIZON), 1).get(), 163 + HORIZON, "in both resources");
    }

    #[test]
    fn forgetting_any_stretch_frees_exactly_it() {
        // Every cycle of a small window around each edge taken, then forgotten up to many
        // points (word edges, mid-word, wrapping the ring): what is left taken is what lies
        // at or after the new base.
        let mut rng = crate::testrng::Rng::new(0x2545_f491_4f6c_dd1d);
        let mut base = 0u64;
        for _ in 0..300 {
            let mut set = CalendarSet::new(3);
            set.advance(Cycle(base));
            let span = 200 + rng.next() % if rng.below(2) == 0 { 300 } else { HORIZON - 300 };
            for c in base..base + span {
                set.take((c % 3) as usize, Cycle(c), 1);
            }
            let now = base + if rng.below(2) == 0 { rng.next() % (span + 40) } else { rng.next() % HORIZON };
            set.advance(Cycle(now));
            for c in now..base + span + 70 {
                let k = (c % 3) as usize;
                let taken = c < base + span;
                assert_eq!(set.earliest(k, Cycle(c), 1) != Cycle(c), taken, "cycle {c}, base {base} -> {now}");
            }
            // The ring's slots of the forgotten cycles serve their cycles one ring later.
            for c in base..now {
                let later = Cycle(c + HORIZON);
                assert_eq!(set.earliest((c % 3) as usize, later, 1), later, "cycle {c}, base {base} -> {now}");
            }
            base = now + rng.next() % (2 * HORIZON);
        }
    }

    #[test]
    fn reservations_match_a_plain_set_of_taken_cycles() {
        // Bursts at one cycle, scattered requests, long ones, forgetting: against the
        // definition (the earliest start at or after the request with every cycle free).
        let mut rng = crate::testrng::Rng::new(0x9e37_79b9_7f4a_7c15);
        let mut set = CalendarSet::new(2);
        let mut taken = std::collections::BTreeSet::new();
        let mut base = 0u64;
        for step in 0..4000 {
            if rng.below(50) == 0 {
                base += rng.below(300);
                set.advance(Cycle(base));
                taken.retain(|&(_, c)| c >= base);
            }
            let (k, len) = (
                rng.below(2) as usize,
                if rng.below(8) == 0 { 1 + rng.below(150) as u32 } else { 1 + rng.below(4) as u32 },
            );
            let t = if rng.below(3) == 0 { base + 7 } else { base + rng.below(2000) };
            let mut want = t.max(base);
            while want + u64::from(len) <= base + HORIZON
                && (want..want + u64::from(len)).any(|c| taken.contains(&(k, c)))
            {
                want += 1;
            }
            assert_eq!(set.reserve(k, Cycle(t), len).get(), want, "step {step}: resource {k}, {len} cycles at {t}");
            if want + u64::from(len) <= base + HORIZON {
                taken.extend((want..want + u64::from(len)).map(|c| (k, c)));
            }
        }
    }

    #[test]
    fn one_cycle_queues_find_the_first_free_cycle_up_to_the_horizon() {
        // Queues of one-cycle requests hundreds of cycles deep, some close to the horizon's
        // edge: the first free cycle at or after the request while one lies within the
        // horizon, and a grant past the edge (unrecorded) when none does.
        let mut rng = crate::testrng::Rng::new(0x2545_f491_4f6c_dd1d);
        let mut set = CalendarSet::new(3);
        let mut taken = std::collections::BTreeSet::new();
        let mut base = 0u64;
        for step in 0..6000 {
            if rng.below(400) == 0 {
                base += rng.below(3000);
                set.advance(Cycle(base));
                taken.retain(|&(_, c)| c >= base);
            }
            let k = rng.below(3) as usize;
            let t = match rng.below(4) {
                0 => base + 100,
                1 => base + HORIZON - 1 - rng.below(400),
                _ => base + rng.below(HORIZON),
            };
            let want = (t..base + HORIZON).find(|c| !taken.contains(&(k, *c)));
            let got = set.reserve(k, Cycle(t), 1).get();
            match want {
                Some(w) => {
                    assert_eq!(got, w, "step {step}: resource {k} at {t}");
                    taken.insert((k, w));
                }
                None => assert!(got >= base + HORIZON, "step {step}: resource {k} at {t} got {got}"),
            }
        }
    }

    #[test]
    fn long_requests_span_words() {
        let mut c = Calendar::default();
        assert_eq!(c.reserve(Cycle(60), 100).get(), 60);
        assert_eq!(c.reserve(Cycle(0), 61).get(), 160);
        assert_eq!(c.reserve(Cycle(0), 60).get(), 0);
        assert_eq!(c.reserve(Cycle(0), 1).get(), 221);
    }
}
