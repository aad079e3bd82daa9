//! One chip in time: each TP issues in order, one instruction per cycle at most, held back by
//! a register scoreboard, the TM's shared units, the instruction cache's banks, the memory
//! hierarchy and the stream hardware. Event-driven: threads wait in a heap keyed by the cycle
//! they can next issue (ties by thread), DRAM decisions are events, and a waiting thread costs
//! nothing until it is woken. The functional core executes; this only says when.

use crate::calendar::CalendarSet;
use crate::config::Fidelity;
use crate::link::Outgoing;
use crate::memsys::{Answer, Kind, Level, LineAccess, MemSys, Waiter};
use crate::params::{Params, Pre, SINK, SLOTS, Unit};
use crate::report::{Groups, fill, register};
use crate::stats::Registry;
use crate::streamhw::StreamHwTiming;
use crate::time::{Cycle, Ready};
use machrt_isa::table::Mem;

mod books;
mod latency;
use machrt_core::code::Code;
use machrt_core::hart::Hart;
use machrt_core::memory::Addr;
use machrt_core::stream::StreamUnit;
use machrt_isa::encoding::Inst;
use machrt_isa::table::Opcode as O;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;

/// Why a TP did not issue in a cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Reason {
    /// Waiting for a compute result (blamed on the instruction that produces it).
    Data = 0,
    /// A shared unit of the TM had no free input slot.
    Unit = 1,
    /// The instruction cache bank was taken by another TP.
    ICache = 2,
    /// Waiting for data served by the L1 (bank conflicts included), the L2 or DRAM, or for an
    /// MSHR of that level.
    MemL1 = 3,
    MemL2 = 4,
    MemBoard = 5,
    /// Waiting in rt.fetch or rt.sync for the stream hardware.
    Stream = 6,
}

pub const REASONS: [Reason; 7] =
    [Reason::Data, Reason::Unit, Reason::ICache, Reason::MemL1, Reason::MemL2, Reason::MemBoard, Reason::Stream];

impl Reason {
    #[inline(always)]
    fn from_bits(v: u64) -> Reason {
        match v & 7 {
            0 => Reason::Data,
            1 => Reason::Unit,
            2 => Reason::ICache,
            3 => Reason::MemL1,
            4 => Reason::MemL2,
            5 => Reason::MemBoard,
            _ => Reason::Stream,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Reason::Data => "data",
            Reason::Unit => "unit",
            Reason::ICache => "icache",
            Reason::MemL1 => "mem_l1",
            Reason::MemL2 => "mem_l2",
            Reason::MemBoard => "mem_board",
            Reason::Stream => "stream",
        }
    }

    fn of_level(l: Level) -> Reason {
        match l {
            Level::L1 => Reason::MemL1,
            Level::L2 => Reason::MemL2,
            Level::Board => Reason::MemBoard,
        }
    }
}

/// Per-PC profile counts.
#[derive(Clone, Copy, Debug, Default)]
pub struct PcStat {
    pub executions: u64,
    /// Stall cycles before this instruction could issue, by reason.
    pub stalls: [u64; 7],
    /// Data-dependence and memory stall cycles of later instructions waiting on this one's result.
    pub blamed: u64,
}

/// Scoreboard arrays have a place for every value of a slot number's byte, so that indexing
/// one needs neither a bounds check nor a mask on the hot path.
const SLOT_ROOM: usize = 256;
const _: () = assert!(SLOTS <= SLOT_ROOM && SLOT_ROOM == u8::MAX as usize + 1);

const REASON_BITS: u32 = 3;

/// A scoreboard slot: the cycle a register's value is ready and the reason a wait for it is
/// booked to, in one word that orders by time (`cycle << REASON_BITS | reason`), so that the
/// latest of several operands is a `max` and brings its reason along; or, while the board has
/// not answered, the pending [`Ready`] word, which orders after every stamped cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(transparent)]
struct Stamp(u64);

impl Stamp {
    const ZERO: Stamp = Stamp(0);

    #[inline(always)]
    fn new(t: Cycle, why: Reason) -> Stamp {
        Stamp(t.get() << REASON_BITS | why as u64)
    }

    /// `r` with reason `why`, or `r` itself when it is pending.
    #[inline(always)]
    fn of(r: Ready, why: Reason) -> Stamp {
        match r.cycle() {
            Some(t) => Stamp::new(t, why),
            None => Stamp(r.word()),
        }
    }

    /// The request a pending slot waits for.
    #[inline(always)]
    fn pending(self) -> Option<u32> {
        let r = Ready::from_word(self.0);
        r.is_pending().then(|| r.request())
    }

    /// Whether the slot still waits on the pending word `r`.
    #[inline(always)]
    fn waits_on(self, r: Ready) -> bool {
        self.0 == r.word()
    }

    /// The ready cycle (of a slot not pending).
    #[inline(always)]
    fn cycle(self) -> Cycle {
        Cycle(self.0 >> REASON_BITS)
    }

    #[inline(always)]
    fn reason(self) -> Reason {
        Reason::from_bits(self.0)
    }
}

#[inline(always)]
fn slot(s: u8) -> usize {
    usize::from(s)
}

/// The latest of an instruction's sources and destinations (an in-order pipeline does not
/// overtake a write): a tree of maxima, not a chain, three steps instead of five.
#[inline(always)]
fn latest_operand(rd: &[Stamp; SLOT_ROOM], pre: &Pre) -> Stamp {
    let (s, w) = (pre.srcs, pre.waw);
    rd[slot(s[0])].max(rd[slot(s[1])]).max(rd[slot(s[2])].max(rd[slot(s[3])])).max(rd[slot(w[0])].max(rd[slot(w[1])]))
}

/// One TP's timing state.
#[derive(Clone, Debug)]
struct Tp {
    /// Earliest cycle of the next issue.
    next: Cycle,
    /// Per register: when its value is ready and why it takes that long.
    ready: [Stamp; SLOT_ROOM],
    /// Why the thread waits off the heap (DRAM or the stream hardware), if it does.
    waiting: Option<Reason>,
    issued: u64,
    stalls: [u64; 7],
    done_at: Option<Cycle>,
    /// The timeline bucket of the last issue, and the first cycle past it.
    bucket: usize,
    bucket_end: Cycle,
    /// This TP's TM (kept to spare a division per instruction).
    tm: usize,
    /// The cycle the stream hardware last woke this thread from rt.fetch / rt.sync.
    stream_wake: Cycle,
    /// `issued` when the current timeline bucket began.
    bucket_start_issued: u64,
}

impl Tp {
    /// The cycle the TP can issue `pre` by its operands and the reason it waits until then;
    /// `None` when an operand is pending on the board or the thread is back from a wait (the
    /// full way books those).
    #[inline(always)]
    fn operands_ready(&self, pre: &Pre) -> Option<(Cycle, Reason)> {
        let latest = latest_operand(&self.ready, pre);
        if latest.pending().is_some() || self.waiting.is_some() {
            return None;
        }
        Some(if latest.cycle() > self.next { (latest.cycle(), latest.reason()) } else { (self.next, Reason::Data) })
    }

    /// Books an issue at cycle `t` (its stall cycles since the TP could last issue go to
    /// `why`; returns them), but for the timeline bucket it may begin.
    #[inline(always)]
    fn book_issue(&mut self, t: Cycle, why: Reason) -> u64 {
        let lost = t - self.next;
        if lost > 0 {
            self.stalls[why as usize] += lost;
        }
        self.issued += 1;
        self.next = t + 1;
        lost
    }

    /// The instruction's result `value` in its destination slots.
    #[inline(always)]
    fn write_dsts(&mut self, pre: &Pre, value: Stamp) {
        for d in pre.dsts {
            self.ready[slot(d)] = value;
        }
    }

    /// Asks the host's caches for what the engine reads of this TP when it next runs: the
    /// scoreboard's slots in use and the fields beside them.
    #[inline(always)]
    fn prefetch(&self) {
        use machrt_core::prefetch::prefetch;
        prefetch(&self.ready, SLOTS * std::mem::size_of::<Stamp>());
        prefetch(&self.next, 1);
        prefetch(&self.issued, 1);
        prefetch(&self.bucket_end, 1);
        prefetch(&self.waiting, 1);
    }

    fn new() -> Tp {
        Tp {
            next: Cycle::ZERO,
            ready: [Stamp::ZERO; SLOT_ROOM],
            waiting: None,
            issued: 0,
            stalls: [0; 7],
            done_at: None,
            bucket: 0,
            bucket_end: Cycle::ZERO,
            tm: 0,
            bucket_start_issued: 0,
            stream_wake: Cycle::ZERO,
        }
    }
}

/// What [`ChipTiming::issue`] decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Issue {
    /// Issued; execute it now.
    Go,
    /// Blocked on a DRAM answer; not executed, retry when woken.
    Wait,
}

/// Per-TM counts.
#[derive(Clone, Debug, Default)]
pub struct TmCounts {
    /// Cycles of input slots taken, per shared unit (`Unit` order).
    pub unit_busy: [u64; 4],
    /// Issue cycles lost waiting for each unit.
    pub unit_wait: [u64; 4],
    /// Issues that used each unit.
    pub unit_ops: [u64; 4],
    pub icache_wait: u64,
    /// Accesses served by the TPs' local stores.
    pub local_store: u64,
}

pub struct ChipTiming {
    pub fidelity: Fidelity,
    /// Contention fidelity without a profile: plain instructions may take
    /// [`ChipTiming::issue_plain`].
    short_way: bool,
    /// The instruction-cache bank of a word is `pc / 4 & mask` (`None`: no banks).
    bank_mask: Option<usize>,
    /// The per-PC profile is kept (`Params::profile`, read here without a pointer chase).
    profiling: bool,
    pub p: Arc<Params>,
    /// The program's decoded code and each word's timing facts.
    pub(super) code: Arc<Code>,
    pub(super) pre: Arc<Vec<Pre>>,
    tps: Vec<Tp>,
    /// Per thread and register slot: the instruction that last wrote it (profiles only; empty
    /// otherwise, so that a TP's hot state stays small).
    producers: Vec<[u32; SLOT_ROOM]>,
    /// Per TM (contention fidelity): the instruction-cache banks, then each shared unit's
    /// pipelines, in one calendar set.
    slots: Vec<CalendarSet>,
    /// Each unit's pipelines in `slots` (`Unit` order); the banks are `0..icache_banks`.
    unit_lanes: [(usize, usize); 5],
    pub mem: MemSys,
    /// The stream hardware: scene buffer, staging, ray and hit-record buffers.
    pub shw: StreamHwTiming,
    heap: BinaryHeap<Reverse<u64>>,
    stream_waiting: Vec<u32>,
    pub tm_counts: Vec<TmCounts>,
    /// Per PC from the code base.
    pub profile: Vec<PcStat>,
    pub code_base: u32,
    /// Instructions issued per TM and per thread in each `sample_cycles` bucket.
    pub tm_timeline: Vec<Vec<u32>>,
    pub thread_timeline: Vec<Vec<u16>>,
    forgotten_before: Cycle,
    /// Latest cycle anything finished.
    pub last_cycle: Cycle,
    /// This chip's statistics, registered at construction.
    pub stats: Registry,
    pub groups: Groups,
    /// The board's answers to deliver at the start of the next round: (id, cycle).
    inbox: Vec<(u32, Cycle)>,
    /// Who waited on an answer being delivered (kept to spare an allocation an answer).
    answered: Vec<(Ready, Cycle, Waiter)>,
}

/// A runnable thread in the heap: the cycle it can next issue above its index, in one word,
/// so that ordering by cycle, ties by thread, is one integer comparison. The configuration
/// caps a chip's threads below 2^24 (the stack region); 2^40 cycles is nine minutes at 2 GHz.
const LOCAL_BITS: u32 = 24;
const LOCAL_MASK: u64 = (1 << LOCAL_BITS) - 1;

#[inline(always)]
fn queued(cycle: Cycle, local: u32) -> u64 {
    let cycle = cycle.get();
    debug_assert!(u64::from(local) <= LOCAL_MASK && cycle < 1 << (64 - LOCAL_BITS));
    cycle.min((1 << (64 - LOCAL_BITS)) - 1) << LOCAL_BITS | u64::from(local)
}

/// How far behind the earliest thread the reservation calendars keep their past (cycles): a
/// thread woken by DRAM may issue a little before the others' earliest cycle.
const KEEP_PAST: u64 = 4096;

impl ChipTiming {
    pub fn new(
        p: Arc<Params>,
        fidelity: Fidelity,
        chip: u32,
        tms: usize,
        tps_per_tm: usize,
        code: Arc<Code>,
        pre: Arc<Vec<Pre>>,
    ) -> ChipTiming {
        let mut stats = Registry::default();
        let groups = register(&mut stats, chip, tms);
        let threads = tms * tps_per_tm;
        let counts = [p.unit_counts[0], p.unit_counts[1], p.unit_counts[2], p.unit_counts[3], 0];
        let mut unit_lanes = [(0, 0); 5];
        let mut next = p.icache_banks.max(1);
        for (lanes, n) in unit_lanes.iter_mut().zip(counts) {
            *lanes = (next, next + n as usize);
            next += n as usize;
        }
        let per_tm = if fidelity == Fidelity::Contention { next } else { 0 };
        let producers = if p.profile { vec![[0; SLOT_ROOM]; threads] } else { Vec::new() };
        let slots = (0..tms).map(|_| CalendarSet::new(per_tm)).collect();
        let mem = MemSys::new(tms, &p.l1, &p.l2, &p.link, fidelity);
        let mut shw = StreamHwTiming::new(&p.stream_hw, chip, tms, p.l2.line_bytes, fidelity == Fidelity::Contention);
        shw.set_timeline_bucket(p.sample_cycles);
        // Contention runs pick threads by cycle; latency runs take turns (no heap).
        let mut heap = BinaryHeap::with_capacity(threads);
        if fidelity == Fidelity::Contention {
            for t in 0..threads as u32 {
                heap.push(Reverse(queued(Cycle::ZERO, t)));
            }
        }
        ChipTiming {
            fidelity,
            short_way: fidelity == Fidelity::Contention && !p.profile,
            bank_mask: p.icache_banks.checked_sub(1),
            profiling: p.profile,
            p,
            tps: (0..threads).map(|l| Tp { tm: l / tps_per_tm, ..Tp::new() }).collect(),
            producers,
            pre,
            slots,
            unit_lanes,
            mem,
            shw,
            heap,
            stream_waiting: Vec::new(),
            tm_counts: vec![TmCounts::default(); tms],
            profile: vec![PcStat::default(); code.insts.len()],
            code_base: code.base,
            code,
            tm_timeline: vec![Vec::new(); tms],
            thread_timeline: vec![Vec::new(); threads],
            forgotten_before: Cycle::ZERO,
            last_cycle: Cycle::ZERO,
            stats,
            groups,
            inbox: Vec::new(),
            answered: Vec::new(),
        }
    }

    /// The next thread to run and the cycle its slice ends (`None`: no thread can run before
    /// `until`).
    pub fn next_thread(&mut self, until: Cycle) -> Option<(usize, Cycle)> {
        let tmin = self.heap.peek().map_or(Cycle::NEVER, |Reverse(k)| Cycle(k >> LOCAL_BITS));
        if tmin >= until {
            return None;
        }
        let Reverse(k) = self.heap.pop().expect("peeked");
        let (t, local) = (Cycle(k >> LOCAL_BITS), k & LOCAL_MASK);
        self.keep_up(t);
        let second = self.heap.peek().map_or(t, |Reverse(k)| Cycle(k >> LOCAL_BITS));
        // The thread after this one is most likely the one now first on the heap: its state
        // comes into the host's caches while this one runs.
        if let Some(n) = self.upcoming() {
            self.tps[n].prefetch();
        }
        let end = second.max(t).saturating_add(self.p.lookahead).min(until);
        Some((local as usize, end))
    }

    /// The thread first on the heap (contention fidelity): the likeliest to run next.
    #[inline(always)]
    pub fn upcoming(&self) -> Option<usize> {
        self.heap.peek().map(|Reverse(k)| (k & LOCAL_MASK) as usize)
    }

    /// The board's answers to this chip's reads: (id, cycle the line arrives).
    pub fn deliver(&mut self, answers: &[(u32, Cycle)]) {
        for &(id, d) in answers {
            self.board_answered(id, d);
        }
    }

    // The timed round's exchange with the board: after a round the board takes what each
    // chip's link sent; at contention fidelity it posts its answers, which the chip's own
    // worker delivers at the start of its next round; at latency fidelity it sets the fixed
    // time of a miss beyond the L2.

    /// The line requests this chip's link sent this round, in sending order.
    pub fn take_sent(&mut self) -> Vec<Outgoing> {
        std::mem::take(&mut self.mem.link.out)
    }

    /// The board's answers for the next round (contention fidelity).
    pub fn post_answers(&mut self, answers: Vec<(u32, Cycle)>) {
        self.inbox = answers;
    }

    /// Delivers the answers posted for this round.
    pub fn deliver_posted(&mut self) {
        let inbox = std::mem::take(&mut self.inbox);
        self.deliver(&inbox);
    }

    /// Latency fidelity: the time from an L2 miss to its data, from the board.
    pub fn set_miss_cycles(&mut self, cycles: u64) {
        self.mem.link.expected = cycles;
    }

    /// Records the line accesses reaching TM 0's L1 and the L2 from now on (cache validation).
    pub fn record_line_trace(&mut self) {
        self.mem.trace = Some((Vec::new(), Vec::new()));
    }

    /// The recorded line accesses (TM 0's L1, the L2), if recording.
    pub fn take_line_trace(&mut self) -> Option<(Vec<LineAccess>, Vec<LineAccess>)> {
        self.mem.trace.take()
    }

    /// Nothing will be asked of the calendars before `t` but stragglers within `KEEP_PAST`:
    /// forgets what lies further back, so that the calendars' horizon moves with time.
    fn keep_up(&mut self, t: Cycle) {
        if t >= self.forgotten_before + 2 * KEEP_PAST {
            self.forgotten_before = Cycle(t.get() - KEEP_PAST);
            self.forget(self.forgotten_before);
        }
    }

    fn forget(&mut self, before: Cycle) {
        for s in &mut self.slots {
            s.advance(before);
        }
        self.mem.advance(before);
        self.shw.advance(before);
    }

    fn board_answered(&mut self, id: u32, d: Cycle) {
        // Only answers a thread waits for end the frame: a prefetch the kernel never needed
        // may still be on its way when the last thread exits.
        let mut answered = std::mem::take(&mut self.answered);
        self.mem.resolve(id, d, &mut answered);
        for (pending, d, w) in answered.drain(..) {
            self.last_cycle = self.last_cycle.max(d);
            match w {
                Waiter::Reg { local, reg, at_least, stream } => {
                    let tp = &mut self.tps[local as usize];
                    if tp.ready[slot(reg)].waits_on(pending) {
                        let why = if stream { Reason::Stream } else { Reason::MemBoard };
                        tp.ready[slot(reg)] = Stamp::new(d.max(at_least), why);
                    }
                }
                Waiter::Wake { local } => {
                    let tp = &mut self.tps[local as usize];
                    if tp.done_at.is_none() && tp.waiting.is_some() {
                        self.heap.push(Reverse(queued(tp.next.max(d), local)));
                    }
                }
            }
        }
        self.answered = answered;
        for (group, ready) in std::mem::take(&mut self.mem.groups_done) {
            // A prefetch may start another at `ready` while every thread waits for a treelet
            // (none runs to move the calendars on): the earliest thread still to run bounds
            // what may yet be asked.
            let earliest = self.heap.peek().map_or(ready, |Reverse(k)| Cycle(k >> LOCAL_BITS)).min(ready);
            self.keep_up(earliest);
            self.shw.prefetch_done(group, ready, &mut self.mem);
        }
    }

    /// The cycle thread `local` can next issue.
    pub fn next_cycle(&self, local: usize) -> Cycle {
        self.tps[local].next
    }

    /// Puts a thread that ran to its slice end back on the heap.
    pub fn requeue(&mut self, local: usize) {
        self.heap.push(Reverse(queued(self.tps[local].next, local as u32)));
    }

    /// Whether thread `local` waits in rt.fetch or rt.sync (woken or not: until its
    /// instruction issues).
    pub fn waits_on_stream(&self, local: usize) -> bool {
        self.tps[local].waiting == Some(Reason::Stream)
    }

    /// A thread waits in rt.fetch or rt.sync from its next cycle.
    pub fn wait_stream(&mut self, local: usize) {
        let tp = &mut self.tps[local];
        tp.waiting = Some(Reason::Stream);
        self.stream_waiting.push(local as u32);
    }

    /// The stream state changed at cycle `t`: every waiting thread tries again from then.
    /// Returns them, so the machine can mark them runnable.
    pub fn stream_changed(&mut self, t: Cycle) -> Vec<u32> {
        let woken = std::mem::take(&mut self.stream_waiting);
        for &l in &woken {
            let tp = &mut self.tps[l as usize];
            if tp.done_at.is_none() {
                // The wait is booked when the instruction finally issues.
                tp.stream_wake = tp.stream_wake.max(t);
                if self.fidelity == Fidelity::Contention {
                    self.heap.push(Reverse(queued(tp.next.max(t), l)));
                }
            }
        }
        woken
    }

    /// A thread ended (exit or park).
    pub fn finish(&mut self, local: usize) {
        let tp = &mut self.tps[local];
        tp.done_at = Some(tp.next);
        // The chip is busy until the thread's last results land, read or not (a load whose
        // value nobody uses still takes its DRAM read); results still pending on the board
        // count when it answers.
        let landed = tp.ready.iter().filter(|s| s.pending().is_none()).map(|s| s.cycle()).max();
        self.last_cycle = self.last_cycle.max(tp.next).max(landed.unwrap_or(Cycle::ZERO));
    }

    /// Whether a thread's result still waits for the board (a read issued before the thread
    /// ended counts: the frame ends when it arrives).
    pub fn awaits_reads(&self) -> bool {
        self.tps.iter().any(|t| t.ready.iter().any(|s| s.pending().is_some()))
    }

    /// Whether any thread can still run (now or after `until`), or waits for the board.
    pub fn has_future(&self) -> bool {
        !self.heap.is_empty() || self.mem.outstanding() || !self.inbox.is_empty()
    }

    /// Times the instruction at `h.pc` (not yet executed; its operands are in `h`), reserving
    /// what it uses. `inst` is `None` for a word that is not an instruction (it traps).
    #[inline(always)]
    pub fn issue(&mut self, local: usize, h: &Hart, inst: Option<&Inst>, pre: &Pre) -> Issue {
        if self.short_way {
            if pre.plain {
                if self.issue_plain(local, h.pc, pre) {
                    return Issue::Go;
                }
            } else if matches!(pre.mem, Mem::Load(_) | Mem::Store(_))
                && pre.unit == Unit::Local
                && let Some(inst) = inst
                && self.issue_access_short(local, h, inst, pre)
            {
                return Issue::Go;
            }
        }
        self.issue_in_full(local, h, inst, pre)
    }

    /// The short way for most loads and stores at contention fidelity without a profile: to
    /// the TP's local store, or a load through the caches or from a resident treelet that
    /// hits the most recent line of its L1 set, filled already. Returns false, having changed
    /// nothing, when the access needs the full way.
    #[inline(always)]
    fn issue_access_short(&mut self, local: usize, h: &Hart, inst: &Inst, pre: &Pre) -> bool {
        let tm = self.tps[local].tm;
        let mru = match self.place(pre, inst, h) {
            Some((_, _, _, Place::LocalStore)) => None,
            Some((addr, bytes, Kind::Load, place @ (Place::Caches { .. } | Place::SceneBuffer))) => {
                match self.mem.mru_line(tm, addr, bytes) {
                    Some(line) if !self.mem.mru_pending(tm, line) => Some((line, place == Place::SceneBuffer)),
                    _ => return false,
                }
            }
            _ => return false,
        };
        let Some((t, why)) = self.tps[local].operands_ready(pre) else { return false };
        if let Some(mask) = self.bank_mask
            && !self.slots[tm].try_take_one((h.pc >> 2) as usize & mask, t)
        {
            return false;
        }
        let lat = u64::from(pre.lat);
        let value = match mru {
            Some((line, from_treelet)) => {
                let Answer { ready, level } = self.mem.load_mru(tm, line, t, from_treelet);
                Stamp::of(ready.later(lat), Reason::of_level(level))
            }
            None => {
                self.tm_counts[tm].local_store += 1;
                Stamp::new(t + self.p.local_store.unwrap_or(1) + lat, Reason::MemL1)
            }
        };
        self.tps[local].write_dsts(pre, value);
        self.count_issue(local, t, why);
        true
    }

    /// The short way for a plain instruction at contention fidelity without a profile (most
    /// instructions): its operands, its instruction-cache bank, its result, and the books (no
    /// profile to keep). Returns false, having changed nothing, when the instruction needs the
    /// full way (an operand pending on the board, a thread back from a wait).
    #[inline(always)]
    fn issue_plain(&mut self, local: usize, pc: u32, pre: &Pre) -> bool {
        let tp = &mut self.tps[local];
        let Some((mut t, mut why)) = tp.operands_ready(pre) else { return false };
        if let Some(mask) = self.bank_mask {
            let bank = (pc >> 2) as usize & mask;
            let cal = &mut self.slots[tp.tm];
            if !cal.try_take_one(bank, t) {
                // Another TP has the bank this cycle: the operands' wait is booked to its
                // reason, the rest to the instruction cache.
                let s = cal.earliest(bank, t, 1);
                cal.take(bank, s, 1);
                if s > t {
                    tp.stalls[why as usize] += t - tp.next;
                    tp.next = t;
                    self.tm_counts[tp.tm].icache_wait += s - t;
                    (t, why) = (s, Reason::ICache);
                }
            }
        }
        tp.write_dsts(pre, Stamp::new(t + u64::from(pre.lat), Reason::Data));
        tp.book_issue(t, why);
        if t >= tp.bucket_end {
            self.new_bucket(local, t, 1);
        }
        true
    }

    /// [`ChipTiming::issue`] the full way: every kind of instruction, at any timed fidelity.
    #[inline(never)]
    fn issue_in_full(&mut self, local: usize, h: &Hart, inst: Option<&Inst>, pre: &Pre) -> Issue {
        let Some(inst) = inst else {
            let t = self.tps[local].next;
            self.retire_at(local, h.pc, t, None);
            return Issue::Go;
        };
        let tp = &mut self.tps[local];
        let tm = tp.tm;
        let mut t = tp.next;
        let mut reason = None;
        let mut blame = None;
        // Sources, then the destinations (an in-order pipeline does not overtake a write).
        let slots = [pre.srcs[0], pre.srcs[1], pre.srcs[2], pre.srcs[3], pre.waw[0], pre.waw[1]];
        let rd = &tp.ready;
        let ready = [
            rd[slot(slots[0])],
            rd[slot(slots[1])],
            rd[slot(slots[2])],
            rd[slot(slots[3])],
            rd[slot(slots[4])],
            rd[slot(slots[5])],
        ];
        // A tree, not a chain: three steps instead of five.
        let latest = ready[0].max(ready[1]).max(ready[2].max(ready[3])).max(ready[4].max(ready[5]));
        if let Some(id) = latest.pending() {
            tp.waiting = Some(Reason::MemBoard);
            self.mem.wait(id, Waiter::Wake { local: local as u32 });
            return Issue::Wait;
        }
        if latest.cycle() > t {
            t = latest.cycle();
            reason = Some(latest.reason());
            if self.profiling {
                let k = ready.iter().position(|&r| r == latest).unwrap_or(0);
                blame = Some(self.producers[local][slot(slots[k])]);
            }
        }
        // A thread back from a wait for an MSHR blames that wait.
        if let Some(why) = tp.waiting.take()
            && reason.is_none()
        {
            reason = Some(why);
        }
        // A memory access: where, and (contention) whether its misses find MSHRs, which an
        // in-order TP needs before it can issue the load.
        let mut access = self.place(pre, inst, h);
        if let Some((addr, bytes, Kind::Load, Place::Caches { .. })) = access
            && let Some(line) = self.mem.mru_line(tm, addr, bytes)
        {
            access = Some((addr, bytes, Kind::Load, Place::L1Mru(line)));
        }
        if let Some((addr, bytes, kind, Place::Caches { admit: true })) = access
            && self.fidelity == Fidelity::Contention
        {
            match self.mem.admit(tm, addr, bytes, kind, t) {
                Ok(s) if s > t => {
                    self.book_stall(local, h.pc, t, reason, blame);
                    (t, reason, blame) = (s, Some(Reason::MemBoard), None);
                }
                Ok(_) => {}
                Err(id) => {
                    let tp = &mut self.tps[local];
                    tp.waiting = Some(Reason::MemBoard);
                    self.mem.wait(id, Waiter::Wake { local: local as u32 });
                    return Issue::Wait;
                }
            }
        }
        let unit = pre.unit;
        let interval = self.p.unit_interval[unit as usize];
        if self.fidelity == Fidelity::Contention {
            (t, reason, blame) = self.take_issue_slot(local, h.pc, tm, unit, interval, t, reason, blame);
        }
        let counts = &mut self.tm_counts[tm];
        if unit != Unit::Local {
            counts.unit_ops[unit as usize] += 1;
            counts.unit_busy[unit as usize] += u64::from(interval);
        }
        let l1_hit = u64::from(self.p.l1.hit_cycles);
        let (result, why) = self.result_of(tm, access, pre, inst, h, t);
        self.write_result(local, h.pc, pre.dsts, result, why, t + l1_hit);
        self.retire_at(local, h.pc, t, reason.map(|r| (r, blame)));
        Issue::Go
    }

    /// Where the memory access of `inst` goes, if it makes one: the TP's local store, the
    /// stream hardware's frame buffer or scene buffer, or the caches (and whether its misses
    /// must find MSHRs before it issues).
    #[inline(always)]
    fn place(&self, pre: &Pre, inst: &Inst, h: &Hart) -> Option<(Addr, u32, Kind, Place)> {
        let (addr, bytes, kind, stack) = memory_request(pre.mem, inst, h)?;
        let shw = &self.shw;
        let place = if stack && self.p.local_store.is_some() {
            Place::LocalStore
        } else if shw.in_frame_buffer(addr) {
            Place::FrameBuffer
        } else if shw.in_scene_buffer(addr) {
            if kind == Kind::Load { Place::SceneBuffer } else { Place::Caches { admit: false } }
        } else {
            Place::Caches { admit: true }
        };
        Some((addr, bytes, kind, place))
    }

    /// Contention fidelity: the issue slot at or after `t`, an instruction-cache bank and the
    /// shared unit's input slot in one cycle, reserved; a wait for them is booked to its own
    /// reason. Returns the issue cycle and the reason and blame of what the TP waits for then.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn take_issue_slot(
        &mut self,
        local: usize,
        pc: u32,
        tm: usize,
        unit: Unit,
        interval: u32,
        mut t: Cycle,
        mut reason: Option<Reason>,
        mut blame: Option<u32>,
    ) -> (Cycle, Option<Reason>, Option<u32>) {
        let p = &*self.p;
        // The issue slot: an instruction-cache bank and the shared unit's input slot, in
        // one cycle.
        let banked = p.icache_banks != 0;
        let bank = (pc >> 2) as usize & p.icache_banks.saturating_sub(1);
        let (lo, hi) = self.unit_lanes[unit as usize];
        let cal = &mut self.slots[tm];
        // Most instructions use the TP's own units and find their bank free.
        if lo == hi && (!banked || cal.try_take_one(bank, t)) {
            return (t, reason, blame);
        }
        let t0 = t;
        let (s, lane) = loop {
            let s_i = if banked { cal.earliest(bank, t, 1) } else { t };
            // Most instructions use the TP's own units: no lanes to look at.
            let (s_u, lane) = if lo == hi { (s_i, None) } else { cal.earliest_lane(lo..hi, s_i, interval) };
            if s_u == s_i {
                break (s_i, lane);
            }
            t = s_u;
        };
        let counts = &mut self.tm_counts[tm];
        let mut slot_wait = None;
        if s > t0 {
            if banked && cal.earliest(bank, t0, 1) > t0 {
                counts.icache_wait += s - t0;
                slot_wait = Some(Reason::ICache);
            } else {
                counts.unit_wait[unit as usize] += s - t0;
                slot_wait = Some(Reason::Unit);
            }
        }
        if banked {
            cal.take(bank, s, 1);
        }
        if let Some(lane) = lane {
            cal.take(lane, s, interval);
        }
        if let Some(w) = slot_wait {
            // The wait for operands goes to its own reason; the rest to the slot's.
            self.book_stall(local, pc, t0, reason, blame);
            (reason, blame) = (Some(w), None);
        }
        (s, reason, blame)
    }

    /// When the result of `inst`, issued at `t`, is ready, and the reason a wait for it is
    /// booked to.
    #[inline(always)]
    fn result_of(
        &mut self,
        tm: usize,
        access: Option<(Addr, u32, Kind, Place)>,
        pre: &Pre,
        inst: &Inst,
        h: &Hart,
        t: Cycle,
    ) -> (Ready, Reason) {
        let local_store = self.p.local_store;
        match access {
            None if pre.stream => self.stream_op(inst, h, t, pre.lat),
            None => (Ready::at(t + u64::from(pre.lat)), Reason::Data),
            Some((_, _, _, Place::LocalStore)) => {
                self.tm_counts[tm].local_store += 1;
                (Ready::at(t + local_store.unwrap_or(1) + u64::from(pre.lat)), Reason::MemL1)
            }
            Some((addr, _, _, Place::FrameBuffer)) => {
                (Ready::at(self.shw.frame_buffer_access(addr, t) + u64::from(pre.lat)), Reason::MemL1)
            }
            Some((addr, bytes, _, Place::SceneBuffer)) => {
                let Answer { ready, level } = self.mem.scene_load(tm, addr, bytes, t, &mut self.shw);
                (ready.later(u64::from(pre.lat)), Reason::of_level(level))
            }
            Some((_, _, _, Place::L1Mru(line))) => {
                let Answer { ready, level } = self.mem.load_mru(tm, line, t, false);
                (ready.later(u64::from(pre.lat)), Reason::of_level(level))
            }
            Some((addr, bytes, kind, Place::Caches { .. })) => {
                // Records (rt.box, rt.tri) go on through their unit's pipeline.
                let Answer { ready, level } = self.mem.access(tm, addr, bytes, kind, t);
                let r = ready.later(u64::from(pre.lat));
                (r, Reason::of_level(level))
            }
        }
    }

    /// Writes when an instruction's result is ready into its destination slots, and for
    /// profiles who wrote them; a pending result registers the slots to hear the board's
    /// answer, ready no earlier than `at_least`.
    #[inline(always)]
    fn write_result(&mut self, local: usize, pc: u32, dsts: [u8; 2], result: Ready, why: Reason, at_least: Cycle) {
        let tp = &mut self.tps[local];
        let value = Stamp::of(result, why);
        for d in dsts {
            tp.ready[slot(d)] = value;
        }
        if let Some(p) = self.producers.get_mut(local) {
            for d in dsts {
                p[slot(d)] = pc;
            }
        }
        if result.is_pending() {
            for d in dsts {
                if d as usize != SINK {
                    let w = Waiter::Reg { local: local as u32, reg: d, at_least, stream: why == Reason::Stream };
                    self.mem.wait(result.request(), w);
                }
            }
        }
    }

    /// What the stream hardware adds to a stream instruction other than rt.fetch / rt.sync
    /// (timed before it runs, from its operands): when its result is ready (maybe pending).
    #[inline(never)]
    pub(super) fn stream_op(&mut self, inst: &Inst, h: &Hart, t: Cycle, lat: u16) -> (Ready, Reason) {
        let done = Ready::at(t + u64::from(lat));
        let id = h.ray.ray_id;
        if id < 0 {
            // No ray: the instruction faults.
            return (done, Reason::Stream);
        }
        let id = id as u32;
        let mem = &mut self.mem;
        let ready = match inst.op {
            O::RtEnq => {
                self.shw.enqueue(h.x[(inst.rs1 & 31) as usize], t, mem);
                done
            }
            O::RtCommit => done.merge(self.shw.hit_record(id, true, t, mem)),
            O::RtLdhit => done.merge(self.shw.hit_record(id, false, t, mem)),
            O::RtEmit => {
                self.shw.emit(h.ray.wave, t, mem);
                done
            }
            O::RtAccum => {
                self.shw.accumulate(id, t);
                done
            }
            _ => done,
        };
        (ready, Reason::Stream)
    }

    /// Times a stream instruction that has just executed (rt.fetch / rt.sync did not wait):
    /// the scheduler's answer, and for a ray handed out, the staging buffer, the ray's storage
    /// and its treelet's arrival in the scene buffer.
    pub fn issue_stream(&mut self, local: usize, pc: u32, pre: &Pre, h: &Hart, stream: &StreamUnit) {
        let tp = &mut self.tps[local];
        let mut t = tp.next;
        let mut reason = None;
        for r in pre.srcs.into_iter().chain(pre.waw) {
            let r = slot(r);
            let v = tp.ready[r];
            if v.pending().is_none() && v.cycle() > t {
                t = v.cycle();
                let blame = self.producers.get(local).map(|p| p[r]);
                reason = Some((v.reason(), blame));
            }
        }
        if tp.stream_wake > t {
            t = tp.stream_wake;
            reason = Some((Reason::Stream, None));
        }
        tp.waiting = None;
        let tm = tp.tm;
        let issued = t + u64::from(pre.lat);
        let mut ready = Ready::at(issued);
        let idx = (pc.wrapping_sub(self.code_base) >> 2) as usize;
        if let Some(Some(inst)) = self.code.insts.get(idx)
            && inst.op == O::RtFetch
        {
            self.shw.learn_paths(stream.path_area(), stream.chips());
            self.shw.sync_log(&stream.log, stream.working_set(), &mut self.mem, t);
            let (treelet, id) = (h.ray.treelet, h.ray.ray_id);
            if id >= 0 && treelet >= 0 {
                ready = self.shw.fetch_ray(tm, treelet as u32, id as u32, issued, &mut self.mem);
                self.shw.handed_out(stream.generation(), false, issued, ready);
            } else if id >= 0 {
                ready = self.shw.fetch_for_shading(id as u32, issued, &mut self.mem);
                self.shw.handed_out(stream.generation(), true, issued, ready);
            }
        }
        self.write_result(local, pc, pre.dsts, ready, Reason::Stream, t + 1);
        self.retire_at(local, pc, t, reason);
    }
}

/// Where a memory access goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    /// The TP's local store (the stack region, when one is configured).
    LocalStore,
    /// The stream hardware's frame buffer (hit records, path states).
    FrameBuffer,
    /// A treelet resident in the scene buffer (a load).
    SceneBuffer,
    /// The caches. `admit`: its misses must find MSHRs before it issues (not so for a store
    /// into a resident treelet's range, which only a faulty kernel makes).
    Caches { admit: bool },
    /// A load of the most recent line of its L1 set: a hit, the short way.
    L1Mru(u32),
}

/// A memory instruction's request as the core hands it over, and whether it is in the stack
/// region.
#[inline(always)]
fn memory_request(effect: Mem, inst: &Inst, h: &Hart) -> Option<(Addr, u32, Kind, bool)> {
    let a = machrt_core::exec::access(effect, h, inst)?;
    let stack = (machrt_isa::memmap::STACK_BASE..machrt_isa::memmap::STACK_END).contains(&a.addr.get());
    Some((a.addr, a.bytes, a.kind, stack))
}

fn add_at(line: &mut Vec<u32>, i: usize, n: u32) {
    if line.len() <= i {
        line.resize(i + 1, 0);
    }
    line[i] += n;
}
