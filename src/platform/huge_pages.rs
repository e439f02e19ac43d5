//! Large tables on transparent huge pages.
//!
//! At 10^5-10^6 grains an event reads a few dozen records at random places
//! of tables of tens to hundreds of megabytes (grains, neighbour lists,
//! calendar). With 4 KiB pages nearly every such read also misses the TLB;
//! with 2 MiB pages the page walk mostly disappears. Linux backs memory
//! with huge pages only where asked (`transparent_hugepage = madvise`, the
//! common default), so this module owns the one global allocator of the
//! crate: allocations of 4 MiB or more are aligned to 2 MiB and advised
//! `MADV_HUGEPAGE`; everything smaller goes to the system allocator
//! untouched. It changes where memory lies, never what it holds, so no
//! result depends on it. It may not touch anything but allocation.

use std::alloc::{GlobalAlloc, Layout, System};

/// Size of a transparent huge page on x86-64 and aarch64 Linux, bytes.
const HUGE_PAGE: usize = 2 << 20;

/// Allocations from this size on are placed on huge pages: two pages, so
/// that at least one whole aligned page is covered.
const LARGE_FROM: usize = 2 * HUGE_PAGE;

/// The system allocator, with large allocations advised onto huge pages.
pub struct HugePageAllocator;

/// The layout a large request is served with (aligned to a huge page), or
/// `None` for a small request, served as asked.
fn large_layout(layout: Layout) -> Option<Layout> {
    if layout.size() < LARGE_FROM {
        return None;
    }
    Layout::from_size_align(layout.size(), layout.align().max(HUGE_PAGE)).ok()
}

/// Asks the kernel to back `[start, start + len)` with huge pages. A
/// refusal (huge pages off) is harmless, so the result is ignored.
#[cfg(target_os = "linux")]
fn advise_huge_pages(start: *mut u8, len: usize) {
    // SAFETY: advice on memory this allocator has just obtained; it
    // changes no contents.
    unsafe {
        libc::madvise(start.cast(), len, libc::MADV_HUGEPAGE);
    }
}

/// Huge pages are advised on Linux only.
#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_start: *mut u8, _len: usize) {}

/// A block from the system allocator, zeroed or not; large blocks aligned
/// to a huge page and advised onto huge pages.
///
/// # Safety
/// `layout` has a non-zero size (the contract of `GlobalAlloc::alloc`).
unsafe fn allocate(layout: Layout, zeroed: bool) -> *mut u8 {
    let large = large_layout(layout);
    let served = large.unwrap_or(layout);
    // SAFETY: `served` has the caller's non-zero size.
    let block = unsafe {
        if zeroed {
            System.alloc_zeroed(served)
        } else {
            System.alloc(served)
        }
    };
    if large.is_some() && !block.is_null() {
        advise_huge_pages(block, served.size());
    }
    block
}

// SAFETY: every block is obtained from and returned to `System` with the
// same layout (`large_layout` is a pure function of the caller's layout).
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`.
        unsafe { allocate(layout, false) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc_zeroed`.
        unsafe { allocate(layout, true) }
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        // SAFETY: `block` came from `alloc` with this same adjusted layout.
        unsafe { System.dealloc(block, large_layout(layout).unwrap_or(layout)) }
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let new_layout = match Layout::from_size_align(new_size, layout.align()) {
            Ok(l) => l,
            Err(_) => return std::ptr::null_mut(),
        };
        if large_layout(layout).is_none() && large_layout(new_layout).is_none() {
            // SAFETY: small before and after: the system allocator's own
            // realloc with the caller's layout.
            return unsafe { System.realloc(block, layout, new_size) };
        }
        // Growing into, or shrinking out of, the large class: move.
        // SAFETY: `new_layout` is valid and non-zero (`new_size` > 0 by
        // the trait's contract); the copy covers the smaller of the two
        // live sizes, and the old block is freed with its own layout.
        unsafe {
            let moved = self.alloc(new_layout);
            if !moved.is_null() {
                std::ptr::copy_nonoverlapping(block, moved, layout.size().min(new_size));
                self.dealloc(block, layout);
            }
            moved
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_blocks_are_aligned_to_a_huge_page_and_small_ones_untouched() {
        let big: Vec<u64> = vec![7; LARGE_FROM / 8];
        assert_eq!(big.as_ptr() as usize % HUGE_PAGE, 0);
        assert!(big.iter().all(|&x| x == 7));
        let small = Layout::from_size_align(64, 8).unwrap();
        assert_eq!(large_layout(small), None);
    }

    #[test]
    fn growing_a_vector_across_the_threshold_keeps_its_contents() {
        let mut grown: Vec<u32> = Vec::new();
        for k in 0..(3 * LARGE_FROM / 4) as u32 {
            grown.push(k);
        }
        assert!(grown.iter().enumerate().all(|(k, &x)| x == k as u32));
        grown.truncate(10);
        grown.shrink_to_fit();
        assert_eq!(grown, (0..10).collect::<Vec<u32>>());
    }
}
