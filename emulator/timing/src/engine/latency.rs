//! The issue path at latency fidelity, where nothing is shared or queued: operands' ready
//! times, a fixed latency per class or memory level, and the bookkeeping, with the rare cases
//! (a stall, a profile, a new timeline bucket) off the common path.

use super::*;

impl ChipTiming {
    /// [`ChipTiming::issue`] at latency fidelity.
    #[inline(always)]
    pub fn issue_latency(&mut self, local: usize, h: &Hart, inst: &Inst, pre: &Pre) {
        if !self.profiling {
            if pre.plain {
                self.issue_plain_latency(local, pre);
                return;
            }
            if matches!(pre.mem, Mem::Load(_) | Mem::Store(_)) && pre.unit == Unit::Local {
                // Loads and stores: their level's time.
                let tp = &self.tps[local];
                let latest = latest_operand(&tp.ready, pre);
                let (t, tm) = (latest.cycle().max(tp.next), tp.tm);
                let (result, why) = self.access_latency(tm, h, inst, pre.mem, t, pre.lat);
                self.tps[local].write_dsts(pre, Stamp::new(result, why));
                self.count_issue(local, t, latest.reason());
                return;
            }
        }
        self.issue_latency_in_full(local, h, inst, pre);
    }

    /// A plain instruction at latency fidelity without a profile (most instructions):
    /// operands, result, books.
    #[inline(always)]
    fn issue_plain_latency(&mut self, local: usize, pre: &Pre) {
        let tp = &mut self.tps[local];
        let latest = latest_operand(&tp.ready, pre);
        let t = latest.cycle().max(tp.next);
        tp.write_dsts(pre, Stamp::new(t + u64::from(pre.lat), Reason::Data));
        self.count_issue(local, t, latest.reason());
    }

    /// [`ChipTiming::issue_latency`] for every kind of instruction, with a profile or without.
    #[inline(never)]
    fn issue_latency_in_full(&mut self, local: usize, h: &Hart, inst: &Inst, pre: &Pre) {
        let profile = self.profiling;
        let tp = &mut self.tps[local];
        let rd = &tp.ready;
        let s = [pre.srcs[0], pre.srcs[1], pre.srcs[2], pre.srcs[3], pre.waw[0], pre.waw[1]];
        let ready = [rd[slot(s[0])], rd[slot(s[1])], rd[slot(s[2])], rd[slot(s[3])], rd[slot(s[4])], rd[slot(s[5])]];
        // A tree, not a chain: three steps instead of five.
        let latest = ready[0].max(ready[1]).max(ready[2].max(ready[3])).max(ready[4].max(ready[5]));
        let next = tp.next;
        let t = latest.cycle().max(next);
        let tm = tp.tm;
        // Profiles only: the instruction the wait is blamed on (read before the results land).
        let blame = if profile && t > next {
            let k = ready.iter().position(|&r| r == latest).unwrap_or(0);
            Some(self.producers[local][slot(s[k])])
        } else {
            None
        };
        if pre.unit != Unit::Local {
            let c = &mut self.tm_counts[tm];
            c.unit_ops[pre.unit as usize] += 1;
            c.unit_busy[pre.unit as usize] += u64::from(self.p.unit_interval[pre.unit as usize]);
        }
        let (result, why) = match pre.mem {
            Mem::Nothing if pre.stream => {
                let (r, why) = self.stream_op(inst, h, t, pre.lat);
                (r.known(), why)
            }
            Mem::Nothing => (t + u64::from(pre.lat), Reason::Data),
            op => self.access_latency(tm, h, inst, op, t, pre.lat),
        };
        let tp = &mut self.tps[local];
        let value = Stamp::new(result, why);
        tp.ready[slot(pre.dsts[0])] = value;
        tp.ready[slot(pre.dsts[1])] = value;
        if t > next || profile || t >= tp.bucket_end {
            // Rare: a stall, a profile, a new timeline bucket.
            if profile {
                let p = &mut self.producers[local];
                p[slot(pre.dsts[0])] = h.pc;
                p[slot(pre.dsts[1])] = h.pc;
            }
            let reason = (t > next).then(|| latest.reason());
            self.retire_at(local, h.pc, t, reason.map(|r| (r, blame)));
        } else {
            tp.issued += 1;
            tp.next = t + 1;
        }
    }

    /// A memory access at latency fidelity: the local store, or the level the tags find.
    #[inline(always)]
    fn access_latency(&mut self, tm: usize, h: &Hart, inst: &Inst, op: Mem, t: Cycle, lat: u16) -> (Cycle, Reason) {
        let Some((addr, bytes, kind, stack)) = memory_request(op, inst, h) else {
            return (t + u64::from(lat), Reason::Data);
        };
        if let Some(ls) = self.p.local_store
            && stack
        {
            self.tm_counts[tm].local_store += 1;
            return (t + ls + u64::from(lat), Reason::MemL1);
        }
        if self.shw.in_frame_buffer(addr) {
            return (self.shw.frame_buffer_access(addr, t) + u64::from(lat), Reason::MemL1);
        }
        if kind == Kind::Load && self.shw.in_scene_buffer(addr) {
            let Answer { ready, level } = self.mem.scene_load(tm, addr, bytes, t, &mut self.shw);
            return (ready.known() + u64::from(lat), Reason::of_level(level));
        }
        let Answer { ready, level } = self.mem.access_latency(tm, addr, bytes, kind, t);
        (ready.known() + u64::from(lat), Reason::of_level(level))
    }
}
