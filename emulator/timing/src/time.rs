//! Time in the models: [`Cycle`], a point on a chip's clock, and [`Ready`], when a line or a
//! result is ready: at a known cycle, or pending on a request (a DRAM read, a board answer, a
//! group of line requests) whose answer will tell. A duration (cycles waited, cycles of
//! latency) is a plain `u64`; a point in time is a `Cycle`, so the two cannot be mixed up.
//!
//! `Ready` is one word, so that the latest of several operands is a `max` (a pending word
//! orders after every cycle) and a scoreboard slot stays eight bytes; the encoding lives here
//! and every model asks these methods instead of testing bits.

use std::fmt;
use std::ops::{Add, AddAssign, Sub};

/// A point on a chip's clock (core cycles since the run began).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(transparent)]
pub struct Cycle(pub u64);

impl Cycle {
    pub const ZERO: Cycle = Cycle(0);
    /// Later than any cycle a run reaches ("never", or "no bound").
    pub const NEVER: Cycle = Cycle(u64::MAX);

    #[inline(always)]
    pub const fn get(self) -> u64 {
        self.0
    }

    /// `cycles` later, or [`Cycle::NEVER`] past the end of the clock.
    #[inline(always)]
    pub const fn saturating_add(self, cycles: u64) -> Cycle {
        Cycle(self.0.saturating_add(cycles))
    }

    /// Cycles from `earlier` to `self`, or 0 if `earlier` is later.
    #[inline(always)]
    pub fn since(self, earlier: Cycle) -> u64 {
        self.0.saturating_sub(earlier.0)
    }
}

impl Add<u64> for Cycle {
    type Output = Cycle;
    #[inline(always)]
    fn add(self, cycles: u64) -> Cycle {
        Cycle(self.0 + cycles)
    }
}

impl AddAssign<u64> for Cycle {
    #[inline(always)]
    fn add_assign(&mut self, cycles: u64) {
        self.0 += cycles;
    }
}

/// The cycles between two points (the later first).
impl Sub for Cycle {
    type Output = u64;
    #[inline(always)]
    fn sub(self, earlier: Cycle) -> u64 {
        self.0 - earlier.0
    }
}

impl fmt::Display for Cycle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// The high bit marks a pending word; the low 32 bits then name the request.
const PENDING_BIT: u64 = 1 << 63;

/// When something is ready: at a cycle, or pending on a request. Orders by time, and a
/// pending word after every cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(transparent)]
pub struct Ready(u64);

/// What a [`Ready`] says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Due {
    /// Ready at this cycle.
    At(Cycle),
    /// Waiting for the answer to this request.
    Pending(u32),
}

impl Ready {
    /// A fill time not known yet, before any request is named (what a cache records for a
    /// line whose fill is on its way until the request's id is known).
    pub const UNKNOWN: Ready = Ready(PENDING_BIT);
    pub const ZERO: Ready = Ready(0);

    /// Ready at cycle `t`.
    #[inline(always)]
    pub const fn at(t: Cycle) -> Ready {
        Ready(t.0)
    }

    /// Waiting for request `id`.
    #[inline(always)]
    pub const fn on(id: u32) -> Ready {
        Ready(PENDING_BIT | id as u64)
    }

    /// Whether it waits for a request (else it is a cycle).
    #[inline(always)]
    pub const fn is_pending(self) -> bool {
        self.0 >= PENDING_BIT
    }

    /// The request a pending word waits for.
    #[inline(always)]
    pub fn request(self) -> u32 {
        debug_assert!(self.is_pending(), "a cycle names no request");
        (self.0 & !PENDING_BIT) as u32
    }

    /// The cycle, if it is one.
    #[inline(always)]
    pub fn cycle(self) -> Option<Cycle> {
        (!self.is_pending()).then_some(Cycle(self.0))
    }

    /// The cycle of a word known not to be pending (latency fidelity, where every time is
    /// known when it is made).
    #[inline(always)]
    pub fn known(self) -> Cycle {
        debug_assert!(!self.is_pending(), "latency fidelity knows every time");
        Cycle(self.0)
    }

    #[inline(always)]
    pub fn due(self) -> Due {
        if self.is_pending() { Due::Pending(self.request()) } else { Due::At(Cycle(self.0)) }
    }

    /// `cycles` later when it is a cycle; a pending word stays as it is.
    #[inline(always)]
    pub fn later(self, cycles: u64) -> Ready {
        if self.is_pending() { self } else { Ready(self.0 + cycles) }
    }

    /// The later of two; a pending one wins (it is later than anything known now), `other`
    /// when both are.
    #[inline(always)]
    pub fn merge(self, other: Ready) -> Ready {
        if other.is_pending() {
            other
        } else if self.is_pending() {
            self
        } else {
            self.max(other)
        }
    }

    /// The raw word, for a packed store that keeps the order (the engine's scoreboard).
    #[inline(always)]
    pub(crate) const fn word(self) -> u64 {
        self.0
    }

    #[inline(always)]
    pub(crate) const fn from_word(w: u64) -> Ready {
        Ready(w)
    }
}

impl From<Cycle> for Ready {
    #[inline(always)]
    fn from(t: Cycle) -> Ready {
        Ready::at(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pending_word_orders_after_every_cycle_and_names_its_request() {
        let p = Ready::on(7);
        assert!(p.is_pending() && !Ready::at(Cycle(u64::MAX >> 1)).is_pending());
        assert_eq!((p.due(), Ready::at(Cycle(42)).due()), (Due::Pending(7), Due::At(Cycle(42))));
        assert_eq!(p.request(), 7);
        assert_eq!(p.max(Ready::at(Cycle(1 << 40))), p);
        assert_eq!((p.later(5), Ready::at(Cycle(10)).later(5)), (p, Ready::at(Cycle(15))));
        assert_eq!(Ready::at(Cycle(3)).merge(Ready::at(Cycle(9))), Ready::at(Cycle(9)));
        assert_eq!(Ready::at(Cycle(3)).merge(p), p);
        assert_eq!(Ready::on(9).merge(p), p, "the later of two pending words is the second");
        assert_eq!(Ready::UNKNOWN.cycle(), None);
    }

    #[test]
    fn durations_are_differences_of_cycles() {
        let t = Cycle(10) + 5;
        assert_eq!(t - Cycle(10), 5);
        assert_eq!(Cycle(3).since(t), 0);
        assert_eq!(t.to_string(), "15");
    }
}

/// Sums per bucket of simulated time (`N` of them a bucket), sparse: a bucket appears once
/// something happens in it, so an event far in the future costs one entry, not the buckets
/// between. The DRAM's lines moved, the board's L3 accesses and hits and its links' busy
/// cycles, the stream hardware's treelets resident and streamed in, for peak bandwidth and
/// the report's timelines.
#[derive(Clone, Debug)]
pub struct Timeline<const N: usize> {
    pub bucket_cycles: u64,
    /// (bucket, sums), in bucket order.
    pub buckets: Vec<(u64, [u64; N])>,
}

impl<const N: usize> Timeline<N> {
    pub fn new(bucket_cycles: u64) -> Timeline<N> {
        Timeline { bucket_cycles: bucket_cycles.max(1), buckets: Vec::new() }
    }

    /// Adds `n` to sum `k` of the bucket holding cycle `at`.
    pub fn add(&mut self, at: u64, k: usize, n: u64) {
        let i = self.bucket(at);
        self.buckets[i].1[k] += n;
    }

    /// The index of the bucket holding cycle `at`, made if there is none. Most events fall in
    /// the last bucket, found by a multiplication: a 64-bit division costs tens of cycles on
    /// some hosts.
    #[inline(always)]
    fn bucket(&mut self, at: u64) -> usize {
        if let Some(&(b, _)) = self.buckets.last() {
            let start = b * self.bucket_cycles;
            if at >= start && at - start < self.bucket_cycles {
                return self.buckets.len() - 1;
            }
        }
        self.bucket_by_division(at)
    }

    /// [`Timeline::bucket`] for a cycle outside the last bucket.
    #[inline(never)]
    fn bucket_by_division(&mut self, at: u64) -> usize {
        let b = at / self.bucket_cycles;
        match self.buckets.last() {
            Some((last, _)) if *last > b => match self.buckets.binary_search_by_key(&b, |e| e.0) {
                Ok(i) => i,
                Err(i) => {
                    self.buckets.insert(i, (b, [0; N]));
                    i
                }
            },
            _ => {
                self.buckets.push((b, [0; N]));
                self.buckets.len() - 1
            }
        }
    }

    /// Adds the `len` cycles from `start` on to sum `k`, each bucket its own share (a busy
    /// span that crosses a bucket's end counts in both).
    pub fn add_span(&mut self, start: u64, k: usize, len: u64) {
        let (mut at, end) = (start, start.saturating_add(len));
        while at < end {
            let i = self.bucket(at);
            let next = (self.buckets[i].0 + 1).saturating_mul(self.bucket_cycles).min(end);
            self.buckets[i].1[k] += next - at;
            at = next;
        }
    }

    /// Raises sum `k` of the bucket holding cycle `at` to at least `n` (a peak, not a sum).
    pub fn max(&mut self, at: u64, k: usize, n: u64) {
        let i = self.bucket(at);
        self.buckets[i].1[k] = self.buckets[i].1[k].max(n);
    }

    /// Sets sum `k` of the bucket holding cycle `at` to `n` (a level at the bucket's end).
    pub fn set(&mut self, at: u64, k: usize, n: u64) {
        let i = self.bucket(at);
        self.buckets[i].1[k] = n;
    }

    /// The cycles bucket `b` spans in a run of `cycles` (the last counts only its cycles
    /// within the run, so its rate is never below the run's average; at least 1).
    pub fn span(&self, b: u64, cycles: u64) -> u64 {
        self.bucket_cycles.min(cycles.saturating_sub(b * self.bucket_cycles)).max(1)
    }

    /// Every bucket of a run of `cycles`, empty ones included.
    pub fn dense(&self, cycles: u64) -> Vec<[u64; N]> {
        let mut out = vec![[0; N]; cycles.div_ceil(self.bucket_cycles) as usize];
        for &(b, v) in &self.buckets {
            if let Some(o) = out.get_mut(b as usize) {
                *o = v;
            }
        }
        out
    }
}

#[cfg(test)]
mod timeline_tests {
    use super::Timeline;

    #[test]
    fn sums_land_in_their_buckets_in_any_order() {
        let mut t = Timeline::<2>::new(10);
        t.add(25, 0, 1);
        t.add(5, 0, 2);
        t.add(27, 1, 3);
        t.add(1_000_000, 0, 1);
        assert_eq!(t.buckets, vec![(0, [2, 0]), (2, [1, 3]), (100_000, [1, 0])]);
        assert_eq!(t.dense(30), vec![[2, 0], [0, 0], [1, 3]]);
        assert_eq!((t.span(0, 30), t.span(2, 25), t.span(5, 30)), (10, 5, 1));
    }

    #[test]
    fn a_span_is_shared_among_the_buckets_it_crosses() {
        let mut t = Timeline::<1>::new(10);
        t.add_span(7, 0, 15);
        t.add_span(30, 0, 10);
        t.add_span(45, 0, 0);
        assert_eq!(t.buckets, vec![(0, [3]), (1, [10]), (2, [2]), (3, [10])]);
    }

    #[test]
    fn sums_and_spans_agree_with_bucketing_each_cycle_by_division() {
        // Events mostly in the last bucket (found without a division), some behind it,
        // some far ahead, spans across bucket edges: against a map from `cycle / width`.
        let mut rng = crate::testrng::Rng::new(0x2545_f491_4f6c_dd1d);
        for width in [1, 7, 64, 20_000] {
            let mut t = Timeline::<2>::new(width);
            let mut want = std::collections::BTreeMap::<u64, [u64; 2]>::new();
            let mut now = 0;
            for _ in 0..5_000 {
                now += rng.below(3 * width);
                let at = match rng.below(10) {
                    0 => now.saturating_sub(rng.below(20 * width)),
                    1 => now + rng.below(1000 * width),
                    _ => now,
                };
                let k = rng.below(2) as usize;
                if rng.below(3) == 0 {
                    let len = rng.below(3 * width);
                    t.add_span(at, k, len);
                    for c in at..at + len {
                        want.entry(c / width).or_default()[k] += 1;
                    }
                } else {
                    let n = 1 + rng.below(5);
                    t.add(at, k, n);
                    want.entry(at / width).or_default()[k] += n;
                }
            }
            let got: Vec<(u64, [u64; 2])> = t.buckets.iter().copied().filter(|(_, v)| *v != [0, 0]).collect();
            let want: Vec<(u64, [u64; 2])> = want.into_iter().filter(|(_, v)| *v != [0, 0]).collect();
            assert_eq!(got, want, "buckets of {width} cycles");
        }
    }

    #[test]
    fn peaks_and_levels_keep_the_highest_and_the_last() {
        let mut t = Timeline::<2>::new(10);
        for (at, n) in [(1, 3), (4, 7), (8, 2)] {
            t.max(at, 0, n);
            t.set(at, 1, n);
        }
        t.max(15, 0, 1);
        assert_eq!(t.buckets, vec![(0, [7, 2]), (1, [1, 0])]);
    }
}
