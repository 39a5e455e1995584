//! Counting the heap allocations of a running process: [`CountingAllocator`], the global
//! allocator of the `pfnav` binaries (installed there with `#[global_allocator]`, never by a
//! library), and [`allocation_count`], which every process role reads around its loop to report
//! how many allocations its ticks made (`NodeStatusFrame::loop_allocations`).
//!
//! The cost is one relaxed atomic increment per allocation, always on; freeing is not counted.
//! The count is the whole process's, every thread's: a role's loop runs on the process's main
//! thread, and what another thread allocates meanwhile is counted against the loop too (an
//! upper bound, never an undercount).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

/// Allocations (and reallocations) made so far by this process, through [`CountingAllocator`].
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

/// The system allocator, counting every allocation, zeroed allocation and reallocation.
///
/// ```
/// #[global_allocator]
/// static GLOBAL: ipc::CountingAllocator = ipc::CountingAllocator;
///
/// fn main() {
///     let before = ipc::allocation_count().unwrap();
///     let boxed = std::hint::black_box(Box::new(7_u64));
///     assert!(ipc::allocation_count().unwrap() > before);
///     drop(boxed);
/// }
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to the system allocator; the count has no effect on
// the memory handed out.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller upholds `alloc`'s contract, which System's shares.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as for alloc.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as for alloc; `ptr` came from this allocator, which is System's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, which is System's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// The allocations this process has made so far, or `None` when [`CountingAllocator`] is not
/// its global allocator (a process allocates before any role runs, so a count of 0 means that
/// nothing counts).
pub fn allocation_count() -> Option<u64> {
    let count = ALLOCATIONS.load(Ordering::Relaxed);
    (count > 0).then_some(count)
}
