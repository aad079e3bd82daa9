//! When a line or a result is ready: a known cycle, or pending on a request (a DRAM read, a
//! board answer, a group of line requests) whose answer will tell. It is one word, so that the
//! latest of several operands is a `max` (a pending word orders after every cycle) and a
//! scoreboard slot stays eight bytes; the encoding lives here and every model asks these
//! functions instead of testing bits.

/// The high bit marks a pending word; the low 32 bits then name the request.
const PENDING_BIT: u64 = 1 << 63;

/// A fill time not known yet, before any request is named (what a cache records for a line
/// whose fill is on its way until the request's id is known).
pub const PENDING: u64 = PENDING_BIT;

/// What a ready word says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Due {
    /// Ready at this cycle.
    At(u64),
    /// Waiting for the answer to this request.
    Pending(u32),
}

/// The word for "waiting for request `id`".
#[inline(always)]
pub fn pending(id: u32) -> u64 {
    PENDING_BIT | u64::from(id)
}

/// Whether `w` waits for a request (else it is a cycle).
#[inline(always)]
pub fn is_pending(w: u64) -> bool {
    w >= PENDING_BIT
}

/// The request a pending word waits for.
#[inline(always)]
pub fn request(w: u64) -> u32 {
    debug_assert!(is_pending(w), "a cycle names no request");
    (w & !PENDING_BIT) as u32
}

/// What `w` says.
#[inline(always)]
pub fn due(w: u64) -> Due {
    if is_pending(w) { Due::Pending(request(w)) } else { Due::At(w) }
}

/// `w` plus `cycles` when it is a cycle; a pending word stays as it is.
#[inline(always)]
pub fn later(w: u64, cycles: u64) -> u64 {
    if is_pending(w) { w } else { w + cycles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pending_word_orders_after_every_cycle_and_names_its_request() {
        let p = pending(7);
        assert!(is_pending(p) && !is_pending(u64::MAX >> 1));
        assert_eq!((due(p), due(42)), (Due::Pending(7), Due::At(42)));
        assert_eq!(request(p), 7);
        assert!(p.max(1 << 40) == p);
        assert_eq!((later(p, 5), later(10, 5)), (p, 15));
    }
}
