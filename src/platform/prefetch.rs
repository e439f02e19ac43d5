//! Software prefetch: asking the memory system for a record some time
//! before it is read, so that the misses of a whole neighbour list are in
//! flight together instead of one after the other.
//!
//! Owns nothing but the hint: a prefetch never changes a value, only when
//! the memory behind it arrives in the cache. On targets without the
//! instruction it does nothing.

/// Starts loading the cache line that holds the start of `record` into
/// every cache level.
#[inline(always)]
pub fn prefetch_read<T>(record: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch reads nothing and cannot fault; the pointer
        // comes from a live reference anyway.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>((record as *const T).cast::<i8>())
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = record;
}
