//! One chip's memory hierarchy in time: an L1 per TM (banks, MSHRs), the chip's L2 (banks,
//! MSHRs) and its link to the board's L3 and DRAM (`board.rs`). An access returns the cycle
//! its data is ready, or a board request it waits on; when the board answers, the lines and
//! registers that waited learn their time.

use crate::cache::{Cache, CacheCounts, Lookup};
use crate::calendar::{Calendar, CalendarSet};
use crate::config::{CacheConfig, Fidelity, Link, WritePolicy};
use crate::dram::ReqId;
use crate::idmap::IdMap;
use crate::link::Uplink;
use crate::time::{Cycle, Ready};
use machrt_core::memory::Addr;

/// Which level answered an access.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    L1,
    L2,
    /// Beyond the chip: the board's L3 or DRAM.
    Board,
}

/// What kind of access, as the core hands it over: an atomic is performed at the L2 (the L1
/// is bypassed).
pub use machrt_core::exec::AccessKind as Kind;

/// The answer to an access: data at `ready` (which may be pending), served by `level`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Answer {
    pub ready: Ready,
    pub level: Level,
}

/// Someone to tell when a DRAM read returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Waiter {
    /// A thread's register: ready at max(DRAM time, `at_least`); `stream` books a wait for it
    /// to the stream hardware rather than to memory.
    Reg { local: u32, reg: u8, at_least: Cycle, stream: bool },
    /// A blocked thread to run again.
    Wake { local: u32 },
}

/// Outstanding misses of one cache: line and fill time (maybe pending).
#[derive(Clone, Debug)]
struct Mshrs {
    cap: usize,
    busy: Vec<Ready>,
    /// The earliest fill among `busy` that is not pending (`u64::MAX`: none): no entry
    /// finishes before it, so an admission before it has nothing to retire.
    first_fill: u64,
}

impl Mshrs {
    fn new(cap: u32) -> Mshrs {
        Mshrs { cap: cap as usize, busy: Vec::new(), first_fill: u64::MAX }
    }

    fn push(&mut self, r: Ready) {
        self.busy.push(r);
        if let Some(c) = r.cycle() {
            self.first_fill = self.first_fill.min(c.get());
        }
    }

    fn recount(&mut self) {
        self.first_fill = self.busy.iter().filter_map(|r| r.cycle()).map(Cycle::get).min().unwrap_or(u64::MAX);
    }

    /// The cycle at or after `t` a new miss may start, or the request to wait for.
    fn admit(&mut self, t: Cycle) -> Result<Cycle, ReqId> {
        if self.first_fill <= t.get() {
            self.busy.retain(|&r| r > Ready::at(t));
            self.recount();
        }
        if self.busy.len() < self.cap {
            return Ok(t);
        }
        match self.busy.iter().enumerate().filter_map(|(i, r)| Some((i, r.cycle()?))).min_by_key(|&(_, r)| r) {
            Some((i, r)) => {
                self.busy.swap_remove(i);
                self.recount();
                Ok(r)
            }
            None => Err(self.busy[0].request()),
        }
    }

    fn resolve(&mut self, pending: Ready, ready: Ready) {
        let mut filled = false;
        for r in &mut self.busy {
            if *r == pending {
                *r = ready;
                filled = true;
            }
        }
        if filled && let Some(c) = ready.cycle() {
            self.first_fill = self.first_fill.min(c.get());
        }
    }
}

/// A line request's line in the L2 when the stream hardware made it (it fills no cache).
const NO_LINE: u32 = u32::MAX;

struct Request {
    l2_line: u32,
    /// The group it belongs to (a treelet's prefetch), if any.
    group: Option<ReqId>,
    /// TMs whose L1 holds the line waiting on this request.
    l1s: Vec<(u16, u32)>,
    waiters: Vec<Waiter>,
}

/// Requests answered together (a treelet streamed into the scene buffer): ready when the last
/// one is.
#[derive(Default)]
struct Group {
    left: u32,
    ready: Cycle,
    waiters: Vec<Waiter>,
}

/// Counts beyond the caches' own.
#[derive(Clone, Debug, Default)]
pub struct MemCounts {
    /// Cycles accesses waited for a busy L1 (per TM) / L2 bank.
    pub l1_bank_wait: Vec<u64>,
    pub l2_bank_wait: u64,
    /// Cycles misses waited for a free MSHR (L1: per TM).
    pub l1_mshr_wait: Vec<u64>,
    pub l2_mshr_wait: u64,
    /// Lines moved between L1s and L2, and between the L2 and the board (its L3).
    pub l1_l2_lines: u64,
    pub l2_l3_lines: u64,
    pub atomics: u64,
}

/// One recorded line access, for the cache validation against pycachesim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineAccess {
    pub line: u32,
    pub store: bool,
}

pub struct MemSys {
    contention: bool,
    l1_hit: u64,
    l2_hit: u64,
    l1_line_shift: u32,
    l2_line_shift: u32,
    l1_through: bool,
    pub l1: Vec<Cache>,
    l1_banks: Vec<CalendarSet>,
    l1_mshrs: Vec<Mshrs>,
    pub l2: Cache,
    l2_banks: Vec<Calendar>,
    l2_mshrs: Mshrs,
    /// The chip's link to the board's L3 and DRAM.
    pub link: Uplink,
    requests: IdMap<ReqId, Request>,
    groups: IdMap<ReqId, Group>,
    /// Emptied lists of answered requests, kept for new ones: a request a line costs no
    /// allocation once the first few are answered.
    spare_l1s: Vec<Vec<(u16, u32)>>,
    spare_waiters: Vec<Vec<Waiter>>,
    /// Groups whose last request was answered: (group, ready cycle).
    pub groups_done: Vec<(ReqId, Cycle)>,
    pub counts: MemCounts,
    /// Line accesses reaching TM 0's L1 and the L2, when recording.
    pub trace: Option<(Vec<LineAccess>, Vec<LineAccess>)>,
}

impl MemSys {
    pub fn new(tms: usize, l1: &CacheConfig, l2: &CacheConfig, link: &Link, fidelity: Fidelity) -> MemSys {
        let contention = fidelity == Fidelity::Contention;
        MemSys {
            contention,
            l1_hit: u64::from(l1.hit_cycles),
            l2_hit: u64::from(l2.hit_cycles),
            l1_line_shift: l1.line_bytes.trailing_zeros(),
            l1_through: l1.write_policy == WritePolicy::WriteThrough,
            l2_line_shift: l2.line_bytes.trailing_zeros(),
            l1: (0..tms).map(|_| Cache::new(l1)).collect(),
            l1_banks: (0..tms).map(|_| CalendarSet::new(if contention { l1.banks as usize } else { 0 })).collect(),
            l1_mshrs: (0..tms).map(|_| Mshrs::new(l1.mshrs)).collect(),
            l2: Cache::new(l2),
            l2_banks: vec![Calendar::default(); l2.banks as usize],
            l2_mshrs: Mshrs::new(l2.mshrs),
            link: Uplink::new(link, l2.line_bytes, fidelity),
            requests: IdMap::default(),
            groups: IdMap::default(),
            spare_l1s: Vec::new(),
            spare_waiters: Vec::new(),
            groups_done: Vec::new(),
            counts: MemCounts { l1_bank_wait: vec![0; tms], l1_mshr_wait: vec![0; tms], ..MemCounts::default() },
            trace: None,
        }
    }

    /// Forgets reservations before `now` (monotone).
    pub fn advance(&mut self, now: Cycle) {
        if !self.contention {
            return;
        }
        for banks in &mut self.l1_banks {
            banks.advance(now);
        }
        for b in &mut self.l2_banks {
            b.advance(now);
        }
        self.link.advance(now);
    }

    #[inline(always)]
    fn l1_bank(&mut self, tm: usize, line: u32, t: Cycle) -> Cycle {
        if !self.contention {
            return t;
        }
        let banks = &mut self.l1_banks[tm];
        // Banks are a power of two (checked with the configuration): a mask, not a division.
        let s = banks.reserve(line as usize & (banks.len() - 1), t, 1);
        self.counts.l1_bank_wait[tm] += s - t;
        s
    }

    fn l2_bank(&mut self, line: u32, t: Cycle) -> Cycle {
        if !self.contention {
            return t;
        }
        let n = self.l2_banks.len();
        let s = self.l2_banks[line as usize & (n - 1)].reserve(t, 1);
        self.counts.l2_bank_wait += s - t;
        s
    }

    /// The lines an access touches (one, or two when it crosses a line).
    fn lines(&self, addr: Addr, bytes: u32) -> (u32, u32) {
        let addr = addr.get();
        let first = addr >> self.l1_line_shift;
        let last = (addr.wrapping_add(bytes.max(1) - 1)) >> self.l1_line_shift;
        (first, if last < first { first } else { last.min(first + 1) })
    }

    /// Contention fidelity: the cycle at or after `t` at which a load's misses find free MSHRs
    /// (the TP cannot issue it before), or the DRAM request to wait for when every one waits on
    /// DRAM. Call before [`MemSys::access`]; it only retires MSHR entries that have finished.
    pub fn admit(&mut self, tm: usize, addr: Addr, bytes: u32, kind: Kind, t: Cycle) -> Result<Cycle, ReqId> {
        let (first, last) = self.lines(addr, bytes);
        let mut t = t;
        if self.contention && kind == Kind::Store && self.l1_through && self.l2.allocates_stores() {
            // A store passes the write-through L1; a miss in the write-back L2 fetches the line,
            // which takes an L2 MSHR like a load's miss.
            for line in first..=last {
                t = self.l2_mshr(line, t)?;
            }
        }
        if self.contention && kind == Kind::Load {
            for line in first..=last {
                if !self.l1[tm].contains(line) {
                    match self.l1_mshrs[tm].admit(t) {
                        Ok(s) => {
                            self.counts.l1_mshr_wait[tm] += s - t;
                            t = s;
                        }
                        Err(r) => return Err(r),
                    }
                    t = self.l2_mshr(line, t)?;
                }
            }
        }
        Ok(t)
    }

    /// When a miss of L1 line `line` may take an L2 MSHR (at once if the L2 holds the line).
    fn l2_mshr(&mut self, line: u32, t: Cycle) -> Result<Cycle, ReqId> {
        if self.l2.contains(self.l2_line(line)) {
            return Ok(t);
        }
        let s = self.l2_mshrs.admit(t)?;
        self.counts.l2_mshr_wait += s - t;
        Ok(s)
    }

    /// [`MemSys::access`] at latency fidelity, with a short way for the common case: a load
    /// within one line that hits the L1 (unless a trace is being recorded).
    #[inline]
    pub fn access_latency(&mut self, tm: usize, addr: Addr, bytes: u32, kind: Kind, t: Cycle) -> Answer {
        let (first, last) = self.lines(addr, bytes);
        if kind == Kind::Load && first == last && self.trace.is_none() && self.l1[tm].contains_mru(first) {
            self.l1[tm].counts.load_hits += 1;
            return Answer { ready: Ready::at(t + self.l1_hit), level: Level::L1 };
        }
        self.access(tm, addr, bytes, kind, t)
    }

    /// The L1 line of a load of `bytes` at `addr` from TM `tm` when it lies in one line that
    /// is its set's most recent (unless a trace is being recorded): a hit that needs no MSHR
    /// (so [`MemSys::admit`] has nothing to say) and moves no line; time it with
    /// [`MemSys::load_mru`].
    #[inline(always)]
    pub fn mru_line(&self, tm: usize, addr: Addr, bytes: u32) -> Option<u32> {
        let (first, last) = self.lines(addr, bytes);
        (first == last && self.trace.is_none() && self.l1[tm].contains_mru(first)).then_some(first)
    }

    /// Whether the line [`MemSys::mru_line`] found is still being filled from the board.
    #[inline(always)]
    pub fn mru_pending(&self, tm: usize, line: u32) -> bool {
        self.l1[tm].mru_fill(line).is_pending()
    }

    /// [`MemSys::access`] for the load [`MemSys::mru_line`] found, issued at `t`; with
    /// `from_treelet`, [`MemSys::scene_load`] for it (a resident treelet's line has its fill
    /// time when it is made, so a hit on one is not counted as in flight).
    #[inline(always)]
    pub fn load_mru(&mut self, tm: usize, line: u32, t: Cycle, from_treelet: bool) -> Answer {
        let at = self.l1_bank(tm, line, t) + self.l1_hit;
        let ready = self.l1[tm].load_hit_mru(line);
        if !from_treelet && ready > Ready::at(at) {
            self.l1[tm].note_in_flight();
        }
        Answer { ready: self.hit_time(at, ready), level: Level::L1 }
    }

    /// An access of `bytes` at `addr` from TM `tm`, issued at cycle `t` (after [`MemSys::admit`]
    /// at contention fidelity). Stores answer when the L1 has taken them (the thread does not
    /// wait for them).
    pub fn access(&mut self, tm: usize, addr: Addr, bytes: u32, kind: Kind, t: Cycle) -> Answer {
        let (first, last) = self.lines(addr, bytes);
        let mut ready = Ready::ZERO;
        let mut level = Level::L1;
        for line in first..=last {
            let (r, l) = match kind {
                Kind::Load => self.load_line(tm, line, t),
                Kind::Store => (Ready::at(self.store_line(tm, line, t)), Level::L1),
                Kind::Atomic => self.atomic_line(tm, line, t),
            };
            level = level.max(l);
            ready = ready.merge(r);
        }
        Answer { ready, level }
    }

    /// A load of treelet data in the scene buffer: through the TM's L1 like any load, but an
    /// L1 miss is answered by the scene buffer instead of the L2 (no MSHR: its time is known).
    pub fn scene_load(
        &mut self,
        tm: usize,
        addr: Addr,
        bytes: u32,
        t: Cycle,
        scene: &mut crate::streamhw::StreamHwTiming,
    ) -> Answer {
        let (first, last) = self.lines(addr, bytes);
        let mut ready = Ready::ZERO;
        let mut level = Level::L1;
        for line in first..=last {
            let s = self.l1_bank(tm, line, t);
            let at = s + self.l1_hit;
            let r = match self.l1[tm].access(line, false, Ready::UNKNOWN) {
                Lookup::Hit { ready } => self.hit_time(at, ready),
                Lookup::Miss { .. } => {
                    let r = Ready::at(scene.scene_access(Addr(line << self.l1_line_shift), at));
                    self.l1[tm].resolve(line, Ready::UNKNOWN, r);
                    level = Level::L2;
                    r
                }
            };
            ready = ready.merge(r);
        }
        Answer { ready, level }
    }

    /// When a hit's data is there: at contention fidelity a line still being filled makes the
    /// hit wait for the fill; at latency fidelity a hit takes the level's fixed latency (threads
    /// run on their own clocks there, so another thread's fill time means nothing here).
    #[inline(always)]
    fn hit_time(&self, at: Cycle, ready: Ready) -> Ready {
        if self.contention { Ready::at(at).merge(ready) } else { Ready::at(at) }
    }

    fn l2_line(&self, l1_line: u32) -> u32 {
        (l1_line << self.l1_line_shift) >> self.l2_line_shift
    }

    fn record(&mut self, l1: Option<(usize, LineAccess)>, l2: Option<LineAccess>) {
        if let Some((a, b)) = &mut self.trace {
            if let Some((0, x)) = l1 {
                a.push(x);
            }
            if let Some(x) = l2 {
                b.push(x);
            }
        }
    }

    fn load_line(&mut self, tm: usize, line: u32, t: Cycle) -> (Ready, Level) {
        self.record(Some((tm, LineAccess { line, store: false })), None);
        let s = self.l1_bank(tm, line, t);
        let at = s + self.l1_hit;
        match self.l1[tm].access(line, false, Ready::UNKNOWN) {
            Lookup::Hit { ready } => {
                if ready > Ready::at(at) {
                    self.l1[tm].note_in_flight();
                }
                (self.hit_time(at, ready), Level::L1)
            }
            Lookup::Miss { .. } => {
                self.counts.l1_l2_lines += 1;
                let (ready, level) = self.l2_read(line, at);
                self.l1[tm].resolve(line, Ready::UNKNOWN, ready);
                if ready.is_pending() {
                    let id = ready.request();
                    if let Some(r) = self.requests.get_mut(&id) {
                        r.l1s.push((tm as u16, line));
                    }
                }
                if self.contention {
                    self.l1_mshrs[tm].push(ready);
                }
                (ready, level)
            }
        }
    }

    /// An L2 read of the line holding L1 line `l1_line`, arriving at `t`.
    fn l2_read(&mut self, l1_line: u32, t: Cycle) -> (Ready, Level) {
        let line = self.l2_line(l1_line);
        self.record(None, Some(LineAccess { line, store: false }));
        let s = self.l2_bank(line, t);
        let at = s + self.l2_hit;
        match self.l2.access(line, false, Ready::UNKNOWN) {
            Lookup::Hit { ready } => {
                if ready > Ready::at(at) {
                    self.l2.note_in_flight();
                }
                (self.hit_time(at, ready), Level::L2)
            }
            Lookup::Miss { evicted, .. } => {
                self.write_back(evicted, at);
                let ready = self.board_read(line, at);
                (ready, Level::Board)
            }
        }
    }

    fn board_read(&mut self, line: u32, at: Cycle) -> Ready {
        self.counts.l2_l3_lines += 1;
        let ready = self.link.read(Addr(line << self.l2_line_shift), at);
        self.l2.resolve(line, Ready::UNKNOWN, ready);
        if !ready.is_pending() {
            // Latency fidelity: the answer is known now, nobody needs to wait for an event.
            return ready;
        }
        let id = ready.request();
        let request = self.new_request(line, None);
        self.requests.insert(id, request);
        if self.contention {
            self.l2_mshrs.push(ready);
        }
        ready
    }

    fn write_back(&mut self, evicted: Option<(u32, bool)>, at: Cycle) {
        if let Some((victim, true)) = evicted {
            self.counts.l2_l3_lines += 1;
            self.link.write(Addr(victim << self.l2_line_shift), at);
        }
    }

    fn store_line(&mut self, tm: usize, line: u32, t: Cycle) -> Cycle {
        self.record(Some((tm, LineAccess { line, store: true })), None);
        let s = self.l1_bank(tm, line, t);
        let at = s + self.l1_hit;
        let through = match self.l1[tm].access(line, true, Ready::at(at)) {
            Lookup::Hit { .. } => self.l1_through,
            Lookup::Miss { allocated, evicted } => {
                if allocated {
                    // A write-back L1: fetch the line; a dirty victim goes down.
                    if let Some((v, true)) = evicted {
                        self.l2_store(v, at);
                    }
                    let (ready, _) = self.l2_read(line, at);
                    self.l1[tm].resolve(line, Ready::at(at), ready);
                    false
                } else {
                    true
                }
            }
        };
        if through {
            self.l2_store(line, at);
        }
        at
    }

    /// A store (or dirty line) from an L1 arriving at the L2 at `t`.
    fn l2_store(&mut self, l1_line: u32, t: Cycle) {
        self.counts.l1_l2_lines += 1;
        let line = self.l2_line(l1_line);
        self.record(None, Some(LineAccess { line, store: true }));
        let s = self.l2_bank(line, t);
        let at = s + self.l2_hit;
        if let Lookup::Miss { allocated, evicted } = self.l2.access(line, true, Ready::UNKNOWN) {
            if allocated {
                self.write_back(evicted, at);
                // (board_read takes the MSHR that `admit` found free.)
                self.board_read(line, at);
            } else {
                self.counts.l2_l3_lines += 1;
                self.link.write(Addr(line << self.l2_line_shift), at);
            }
        }
    }

    fn atomic_line(&mut self, tm: usize, line: u32, t: Cycle) -> (Ready, Level) {
        self.counts.atomics += 1;
        self.record(None, Some(LineAccess { line: self.l2_line(line), store: true }));
        // Through the L1 (whose copy, if any, is updated in place) to the L2's atomic unit.
        let s = self.l1_bank(tm, line, t);
        let at = s + self.l1_hit;
        self.counts.l1_l2_lines += 1;
        let l2_line = self.l2_line(line);
        let s2 = self.l2_bank(l2_line, at);
        let at2 = s2 + self.l2_hit;
        match self.l2.access(l2_line, true, Ready::UNKNOWN) {
            Lookup::Hit { ready } => (self.hit_time(at2, ready), Level::L2),
            Lookup::Miss { evicted, .. } => {
                self.write_back(evicted, at2);
                (self.board_read(l2_line, at2), Level::Board)
            }
        }
    }

    /// Registers a thread's interest in a pending request or group.
    pub fn wait(&mut self, id: ReqId, w: Waiter) {
        if let Some(r) = self.requests.get_mut(&id) {
            r.waiters.push(w);
        } else if let Some(g) = self.groups.get_mut(&id) {
            g.waiters.push(w);
        }
    }

    /// The stream hardware reads a line from the board at `at` (no cache is filled), maybe
    /// as part of `group`: its data time, or pending.
    pub fn stream_read(&mut self, addr: Addr, at: Cycle, group: Option<ReqId>, bypass_l3: bool) -> Ready {
        let ready = self.link.read_via(addr, at, bypass_l3);
        if let Some(t) = ready.cycle() {
            if let Some(g) = group.and_then(|g| self.groups.get_mut(&g)) {
                g.ready = g.ready.max(t);
            }
            return ready;
        }
        let id = ready.request();
        let request = self.new_request(NO_LINE, group);
        self.requests.insert(id, request);
        if let Some(g) = group.and_then(|g| self.groups.get_mut(&g)) {
            g.left += 1;
        }
        ready
    }

    /// The stream hardware writes a line to the board at `at`.
    pub fn stream_write(&mut self, addr: Addr, at: Cycle, bypass_l3: bool) {
        self.link.write_via(addr, at, bypass_l3);
    }

    /// A new group of requests, ready from `at` at the earliest.
    pub fn open_group(&mut self, at: Cycle) -> ReqId {
        let id = self.link.new_id();
        self.groups.insert(id, Group { left: 0, ready: at, waiters: Vec::new() });
        id
    }

    /// Every request of the group is sent: its ready cycle if all are answered, else
    /// pending on the group.
    pub fn close_group(&mut self, id: ReqId) -> Ready {
        match self.groups.get(&id) {
            Some(g) if g.left == 0 => {
                let ready = g.ready;
                self.groups.remove(&id);
                Ready::at(ready)
            }
            Some(_) => Ready::on(id),
            None => Ready::ZERO,
        }
    }

    /// Reservations granted beyond the horizon of the L1s' and the L2's bank calendars and
    /// the link's.
    pub fn beyond_horizon(&self) -> u64 {
        let l1: u64 = self.l1_banks.iter().map(|b| b.beyond_horizon).sum();
        let l2: u64 = self.l2_banks.iter().map(Calendar::beyond_horizon).sum();
        l1 + l2 + self.link.beyond_horizon()
    }

    /// Whether reads are still out on the board.
    pub fn outstanding(&self) -> bool {
        !self.requests.is_empty()
    }

    /// A request in flight for `l2_line` (or `NO_LINE`), with lists from the spares.
    fn new_request(&mut self, l2_line: u32, group: Option<ReqId>) -> Request {
        let l1s = self.spare_l1s.pop().unwrap_or_default();
        let waiters = self.spare_waiters.pop().unwrap_or_default();
        Request { l2_line, group, l1s, waiters }
    }

    /// The board answered request `id`: its line is here at cycle `d`. Fills the lines and
    /// appends to `out` who waited, each with the pending value it waited on and the cycle it
    /// may go on (a group's waiters when its last request is answered).
    pub fn resolve(&mut self, id: ReqId, d: Cycle, out: &mut Vec<(Ready, Cycle, Waiter)>) {
        let Some(mut r) = self.requests.remove(&id) else { return };
        self.link.lines_down += 1;
        let word = Ready::on(id);
        let fill = Ready::at(d);
        if r.l2_line != NO_LINE {
            self.l2.resolve(r.l2_line, word, fill);
            self.l2_mshrs.resolve(word, fill);
        }
        for &(tm, line) in &r.l1s {
            self.l1[tm as usize].resolve(line, word, fill);
            self.l1_mshrs[tm as usize].resolve(word, fill);
        }
        out.extend(r.waiters.drain(..).map(|w| (word, d, w)));
        r.l1s.clear();
        self.spare_l1s.push(r.l1s);
        self.spare_waiters.push(r.waiters);
        if let Some(gid) = r.group
            && let Some(g) = self.groups.get_mut(&gid)
        {
            g.left -= 1;
            g.ready = g.ready.max(d);
            if g.left == 0 {
                let g = self.groups.remove(&gid).expect("present");
                let gp = Ready::on(gid);
                out.extend(g.waiters.into_iter().map(|w| (gp, g.ready, w)));
                self.groups_done.push((gid, g.ready));
            }
        }
    }

    pub fn l1_counts(&self) -> CacheCounts {
        let mut c = CacheCounts::default();
        for l in &self.l1 {
            c += l.counts;
        }
        c
    }
}
