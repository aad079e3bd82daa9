//! Hints to the host's caches: memory about to be used, asked for ahead (no result depends on
//! them).

/// Asks the host to bring the `bytes` bytes from `p` into its caches, a line at a time; a
/// host without the hint ignores it.
#[inline(always)]
pub fn prefetch<T>(p: *const T, bytes: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = p.cast::<i8>();
        let mut off = 0;
        while off < bytes {
            // SAFETY: SSE, which the hint needs, is part of every x86-64 CPU; a prefetch never
            // faults, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off)) };
            off += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, bytes);
}
