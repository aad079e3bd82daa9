//! The board's memory: one flat 32-bit physical space, sparse (a 4 KiB page exists once a store
//! touches it; untouched memory reads as zero) and shared by every thread. Words are atomics, so
//! host worker threads may run simulated threads side by side; ordinary accesses are relaxed
//! (plain moves on the host), the A extension's operations are read-modify-writes.
//!
//! The LR/SC reservation set lives here too: `sc.w` succeeds only if no other thread has stored
//! to the reserved word since the thread's `lr.w`.

use crate::hart::ThreadId;
use machrt_isa::memmap::{PAGE_SIZE, PROGRAM_BASE, STREAM_BASE};
use std::sync::Mutex;
use std::sync::atomic::{AtomicPtr, AtomicU32, AtomicUsize, Ordering::Acquire, Ordering::Relaxed, Ordering::SeqCst};

const WORDS_PER_PAGE: usize = (PAGE_SIZE / 4) as usize;
/// Pages in the 32-bit space: the page table is one flat array of them, so a lookup is one
/// load (its untouched parts are never backed by host memory: it is allocated zeroed).
const PAGES: usize = 1 << 20;

struct Page {
    words: [AtomicU32; WORDS_PER_PAGE],
}

/// A byte address in the board's 32-bit physical space, as the core hands an access to the
/// timing models (the interpreter itself computes with register values).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(transparent)]
pub struct Addr(pub u32);

impl Addr {
    #[inline(always)]
    pub const fn get(self) -> u32 {
        self.0
    }
}

impl std::fmt::Display for Addr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#010x}", self.0)
    }
}

/// Why an access failed: the address lies outside the mapped regions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AccessFault(pub u32);

/// An `amo*.w` operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AmoOp {
    Swap,
    Add,
    Xor,
    And,
    Or,
    Min,
    Max,
    MinU,
    MaxU,
}

/// Sparse, shared physical memory.
pub struct Memory {
    pages: Box<[AtomicPtr<Page>; PAGES]>,
    pages_allocated: AtomicUsize,
    /// Reservations of `lr.w`: (word address, thread). Stores consult it only while it is
    /// non-empty, so programs without LR/SC pay one relaxed load per store.
    reservations: Mutex<Vec<(u32, ThreadId)>>,
    reservation_count: AtomicUsize,
}

impl Default for Memory {
    fn default() -> Self {
        Memory::new()
    }
}

/// Whether a program's load or store may touch `addr`: the program, launch block, scene and
/// stack regions. The stream hardware's region is the stream units' own (they keep rays,
/// queues and hit records in their state, reached only through the Xrt stream
/// instructions), so a plain access there faults like one outside the map.
#[inline(always)]
pub fn mapped(addr: u32) -> bool {
    (PROGRAM_BASE..STREAM_BASE).contains(&addr)
}

impl Memory {
    pub fn new() -> Memory {
        // SAFETY: a null `AtomicPtr` is all zero bits.
        let pages: Box<[AtomicPtr<Page>]> = unsafe { Box::new_zeroed_slice(PAGES).assume_init() };
        let Ok(pages) = pages.try_into() else { unreachable!("PAGES entries were allocated") };
        Memory {
            pages,
            pages_allocated: AtomicUsize::new(0),
            reservations: Mutex::new(Vec::new()),
            reservation_count: AtomicUsize::new(0),
        }
    }

    /// Pages allocated so far (each 4 KiB).
    pub fn pages_allocated(&self) -> usize {
        self.pages_allocated.load(Relaxed)
    }

    #[inline(always)]
    fn page(&self, addr: u32) -> Option<&Page> {
        // Acquire pairs with the publishing CAS in `alloc_page` (SeqCst, so a release): a
        // thread that sees the pointer also sees the zeroed page behind it. On x86 an acquire
        // load is a plain load.
        let p = self.pages[(addr >> 12) as usize].load(Acquire);
        // SAFETY: pages are only ever added (never freed before drop), are published with a
        // release CAS after being zero-initialised, and are read here with acquire loads.
        if p.is_null() { None } else { Some(unsafe { &*p }) }
    }

    #[cold]
    fn alloc_page(&self, addr: u32) -> &Page {
        let slot = &self.pages[(addr >> 12) as usize];
        let p = slot.load(SeqCst);
        if !p.is_null() {
            // SAFETY: as in `page`.
            return unsafe { &*p };
        }
        let fresh = Box::into_raw(Box::new(Page { words: std::array::from_fn(|_| AtomicU32::new(0)) }));
        match slot.compare_exchange(std::ptr::null_mut(), fresh, SeqCst, SeqCst) {
            Ok(_) => {
                self.pages_allocated.fetch_add(1, Relaxed);
                // SAFETY: just published; never freed before drop.
                unsafe { &*fresh }
            }
            Err(existing) => {
                // SAFETY: `fresh` was never published; `existing` is as in `page`.
                drop(unsafe { Box::from_raw(fresh) });
                unsafe { &*existing }
            }
        }
    }

    #[inline(always)]
    fn page_mut(&self, addr: u32) -> &Page {
        match self.page(addr) {
            Some(p) => p,
            None => self.alloc_page(addr),
        }
    }

    /// Reads an aligned word without a mapping check (host-side reads, loaders).
    #[inline(always)]
    pub fn peek_word(&self, addr: u32) -> u32 {
        self.page(addr).map_or(0, |p| p.words[((addr >> 2) & 1023) as usize].load(Relaxed))
    }

    #[inline(always)]
    fn poke_word(&self, addr: u32, v: u32) {
        self.page_mut(addr).words[((addr >> 2) & 1023) as usize].store(v, Relaxed);
    }

    /// Loads `size` (1, 2 or 4) bytes, zero-extended; misaligned accesses are performed
    /// byte by byte.
    #[inline(always)]
    pub fn load(&self, addr: u32, size: u32) -> Result<u32, AccessFault> {
        if let Some(v) = self.load_fast(addr, size) {
            return Ok(v);
        }
        let last = addr.wrapping_add(size - 1);
        if !mapped(addr) || !mapped(last) {
            return Err(AccessFault(addr));
        }
        Ok(self.load_misaligned(addr, size))
    }

    /// [`Memory::load`]'s common way: an aligned access to mapped memory. `None` (having
    /// read nothing) for every other, which [`Memory::load`] performs or faults.
    #[inline(always)]
    pub fn load_fast(&self, addr: u32, size: u32) -> Option<u32> {
        // The mapped range's ends are word-aligned: an aligned access inside it at its
        // first byte is inside it at its last.
        const { assert!(PROGRAM_BASE.is_multiple_of(4) && STREAM_BASE.is_multiple_of(4)) };
        if addr & (size - 1) != 0 || !mapped(addr) {
            return None;
        }
        let w = self.peek_word(addr & !3);
        let shift = (addr & 3) * 8;
        Some(match size {
            4 => w,
            2 => (w >> shift) & 0xffff,
            _ => (w >> shift) & 0xff,
        })
    }

    /// [`Memory::store`]'s common way: an aligned word to an allocated page of mapped memory,
    /// with no reservation held anywhere. False (having written nothing) for every other
    /// store, which [`Memory::store`] performs or faults.
    #[inline(always)]
    pub fn store_fast(&self, addr: u32, size: u32, v: u32) -> bool {
        if size != 4 || addr & 3 != 0 || !mapped(addr) || self.reservation_count.load(Relaxed) != 0 {
            return false;
        }
        match self.page(addr) {
            Some(p) => {
                p.words[((addr >> 2) & 1023) as usize].store(v, Relaxed);
                true
            }
            None => false,
        }
    }

    /// [`Memory::load_words`]'s common way: aligned, mapped and within one page. `None`
    /// (having read nothing) for every other.
    #[inline(always)]
    pub fn load_words_fast<const N: usize>(&self, addr: u32) -> Option<[u32; N]> {
        let last = addr.wrapping_add(4 * N as u32 - 4);
        if addr & 3 != 0 || !mapped(addr) || !mapped(last) || addr >> 12 != last >> 12 {
            return None;
        }
        let mut out = [0; N];
        if let Some(p) = self.page(addr) {
            let first = ((addr >> 2) & 1023) as usize;
            for (o, w) in out.iter_mut().zip(&p.words[first..first + N]) {
                *o = w.load(Relaxed);
            }
        }
        Some(out)
    }

    /// Loads `N` consecutive aligned words (an Xrt node or triangle record) with one page
    /// lookup when they share a page; `Err` names the first faulting address.
    #[inline(always)]
    pub fn load_words<const N: usize>(&self, addr: u32) -> Result<[u32; N], AccessFault> {
        if let Some(out) = self.load_words_fast(addr) {
            return Ok(out);
        }
        let mut out = [0; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.load(addr.wrapping_add(4 * i as u32), 4)?;
        }
        Ok(out)
    }

    #[cold]
    fn load_misaligned(&self, addr: u32, size: u32) -> u32 {
        (0..size).fold(0, |acc, i| acc | (self.byte(addr.wrapping_add(i)) << (8 * i)))
    }

    fn byte(&self, addr: u32) -> u32 {
        (self.peek_word(addr & !3) >> ((addr & 3) * 8)) & 0xff
    }

    /// Stores the low `size` bytes of `v`. Breaks other threads' reservations on the word.
    #[inline(always)]
    pub fn store(&self, addr: u32, size: u32, v: u32, thread: ThreadId) -> Result<(), AccessFault> {
        let last = addr.wrapping_add(size - 1);
        if !mapped(addr) || !mapped(last) {
            return Err(AccessFault(addr));
        }
        if self.reservation_count.load(Relaxed) != 0 {
            self.break_reservations(addr, last, thread);
        }
        self.store_unchecked(addr, size, v);
        Ok(())
    }

    #[inline(always)]
    fn store_unchecked(&self, addr: u32, size: u32, v: u32) {
        if size == 4 && addr & 3 == 0 {
            self.poke_word(addr, v);
            return;
        }
        self.store_partial(addr, size, v);
    }

    fn store_partial(&self, addr: u32, size: u32, v: u32) {
        for i in 0..size {
            let a = addr.wrapping_add(i);
            let b = (v >> (8 * i)) & 0xff;
            let shift = (a & 3) * 8;
            let word = &self.page_mut(a).words[((a >> 2) & 1023) as usize];
            // Other bytes of the word may be written by other threads at the same time: update
            // only this byte, atomically.
            let _ = word.fetch_update(Relaxed, Relaxed, |w| Some((w & !(0xff << shift)) | (b << shift)));
        }
    }

    #[cold]
    fn break_reservations(&self, first: u32, last: u32, thread: ThreadId) {
        let mut r = self.reservations.lock().unwrap_or_else(|e| e.into_inner());
        let before = r.len();
        r.retain(|&(a, t)| t == thread || a > last || a + 3 < first);
        let removed = before - r.len();
        self.reservation_count.fetch_sub(removed, Relaxed);
    }

    /// Copies bytes in (loaders, the host placing scene data); no mapping check.
    pub fn write_bytes(&self, addr: u32, bytes: &[u8]) {
        let mut a = addr;
        let mut rest = bytes;
        while !rest.is_empty() {
            if a & 3 == 0 && rest.len() >= 4 {
                self.poke_word(a, u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]));
                a = a.wrapping_add(4);
                rest = &rest[4..];
            } else {
                self.store_partial(a, 1, u32::from(rest[0]));
                a = a.wrapping_add(1);
                rest = &rest[1..];
            }
        }
    }

    /// Copies bytes out; untouched memory reads as zero.
    pub fn read_bytes(&self, addr: u32, len: usize) -> Vec<u8> {
        (0..len as u32).map(|i| self.byte(addr.wrapping_add(i)) as u8).collect()
    }

    /// Atomic read-modify-write of an aligned word; returns the old value.
    pub fn amo(&self, addr: u32, op: AmoOp, v: u32, thread: ThreadId) -> Result<u32, AccessFault> {
        if !mapped(addr) {
            return Err(AccessFault(addr));
        }
        if self.reservation_count.load(Relaxed) != 0 {
            self.break_reservations(addr, addr + 3, thread);
        }
        let w = &self.page_mut(addr).words[((addr >> 2) & 1023) as usize];
        Ok(match op {
            AmoOp::Swap => w.swap(v, SeqCst),
            AmoOp::Add => w.fetch_add(v, SeqCst),
            AmoOp::Xor => w.fetch_xor(v, SeqCst),
            AmoOp::And => w.fetch_and(v, SeqCst),
            AmoOp::Or => w.fetch_or(v, SeqCst),
            AmoOp::Min => w.fetch_update(SeqCst, SeqCst, |o| Some((o as i32).min(v as i32) as u32)).unwrap_or(0),
            AmoOp::Max => w.fetch_update(SeqCst, SeqCst, |o| Some((o as i32).max(v as i32) as u32)).unwrap_or(0),
            AmoOp::MinU => w.fetch_min(v, SeqCst),
            AmoOp::MaxU => w.fetch_max(v, SeqCst),
        })
    }

    /// `lr.w`: loads and registers a reservation of the word for `thread` (replacing the
    /// thread's previous one).
    pub fn load_reserved(&self, addr: u32, thread: ThreadId) -> Result<u32, AccessFault> {
        if !mapped(addr) {
            return Err(AccessFault(addr));
        }
        let mut r = self.reservations.lock().unwrap_or_else(|e| e.into_inner());
        let before = r.len();
        r.retain(|&(_, t)| t != thread);
        r.push((addr, thread));
        let (b, a) = (before, r.len());
        if a > b {
            self.reservation_count.fetch_add(a - b, Relaxed);
        } else {
            self.reservation_count.fetch_sub(b - a, Relaxed);
        }
        Ok(self.peek_word(addr))
    }

    /// `sc.w`: stores if `thread` still holds a reservation of the word; returns whether it
    /// did. Any SC ends the thread's reservation.
    pub fn store_conditional(&self, addr: u32, v: u32, thread: ThreadId) -> Result<bool, AccessFault> {
        if !mapped(addr) {
            return Err(AccessFault(addr));
        }
        let mut r = self.reservations.lock().unwrap_or_else(|e| e.into_inner());
        let held = r.iter().any(|&(a, t)| t == thread && a == addr);
        let before = r.len();
        r.retain(|&(a, t)| t != thread && !(held && a == addr));
        self.reservation_count.fetch_sub(before - r.len(), Relaxed);
        if held {
            self.store_unchecked(addr, 4, v);
        }
        Ok(held)
    }

    /// Drops `thread`'s reservation (taken traps and `mret` end it, as the spec allows).
    pub fn clear_reservation(&self, thread: ThreadId) {
        if self.reservation_count.load(Relaxed) == 0 {
            return;
        }
        let mut r = self.reservations.lock().unwrap_or_else(|e| e.into_inner());
        let before = r.len();
        r.retain(|&(_, t)| t != thread);
        self.reservation_count.fetch_sub(before - r.len(), Relaxed);
    }
}

impl Drop for Memory {
    fn drop(&mut self) {
        for p in self.pages.iter() {
            let p = p.load(SeqCst);
            if !p.is_null() {
                // SAFETY: we own every page; nothing else refers to them at drop.
                drop(unsafe { Box::from_raw(p) });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_loads_stores_and_misaligned_accesses() {
        let m = Memory::new();
        assert_eq!(m.load(0x8000_0000, 4), Ok(0));
        assert_eq!(m.pages_allocated(), 0, "reads do not allocate");
        m.store(0x8000_0ffe, 4, 0xaabb_ccdd, ThreadId(0)).unwrap();
        assert_eq!(m.pages_allocated(), 2, "a store across a page boundary touches two pages");
        assert_eq!(m.load(0x8000_0ffe, 4), Ok(0xaabb_ccdd));
        assert_eq!(m.load(0x8000_0fff, 2), Ok(0xbbcc));
        assert_eq!(m.load(0x8000_1000, 1), Ok(0xbb));
        m.store(0x8000_1001, 1, 0x11, ThreadId(0)).unwrap();
        assert_eq!(m.load(0x8000_1000, 4), Ok(0x0000_11bb));
        assert_eq!(m.load(0x7fff_fffc, 4), Err(AccessFault(0x7fff_fffc)));
        assert_eq!(m.store(0xffff_fffe, 4, 0, ThreadId(0)), Err(AccessFault(0xffff_fffe)));
    }

    #[test]
    fn reservations_break_on_other_threads_stores() {
        let m = Memory::new();
        let a = 0x8000_0100;
        m.load_reserved(a, ThreadId(1)).unwrap();
        assert_eq!(m.store_conditional(a, 5, ThreadId(1)), Ok(true));
        assert_eq!(m.store_conditional(a, 6, ThreadId(1)), Ok(false), "an SC consumes the reservation");
        m.load_reserved(a, ThreadId(1)).unwrap();
        m.store(a + 2, 1, 9, ThreadId(2)).unwrap();
        assert_eq!(m.store_conditional(a, 7, ThreadId(1)), Ok(false), "thread 2 stored into the word");
        m.load_reserved(a, ThreadId(1)).unwrap();
        m.store(a + 4, 4, 9, ThreadId(2)).unwrap();
        assert_eq!(m.store_conditional(a, 8, ThreadId(1)), Ok(true), "a store to the next word does not break it");
        assert_eq!(m.load(a, 4), Ok(8));
        assert_eq!(m.amo(a, AmoOp::Min, (-3i32) as u32, ThreadId(0)), Ok(8));
        assert_eq!(m.amo(a, AmoOp::MaxU, 2, ThreadId(0)), Ok((-3i32) as u32));
        assert_eq!(m.load(a, 4), Ok((-3i32) as u32));
    }
}

#[cfg(test)]
mod record_tests {
    use super::*;

    #[test]
    fn records_load_within_and_across_pages() {
        let m = Memory::new();
        for i in 0..16u32 {
            m.store(0x8000_0ff0 + 4 * i, 4, i + 1, ThreadId(0)).unwrap();
        }
        let within: [u32; 4] = m.load_words(0x8000_0ff0).unwrap();
        assert_eq!(within, [1, 2, 3, 4]);
        let across: [u32; 12] = m.load_words(0x8000_0ff8).unwrap();
        assert_eq!(across, [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]);
        let untouched: [u32; 3] = m.load_words(0x9000_0000).unwrap();
        assert_eq!(untouched, [0; 3]);
        assert_eq!(m.load_words::<3>(0xdfff_fffc), Err(AccessFault(0xe000_0000)), "the stream region faults");
    }
}
