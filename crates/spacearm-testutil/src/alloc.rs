//! [`CountingAllocator`]: the system allocator, counting this thread's allocations and live heap
//! bytes, so a test can check that a call allocates nothing ([`count`]) or measure what a value
//! holds ([`heap_bytes_of`]). Per thread, so the other tests running in parallel do not disturb
//! the count.
//!
//! Each test binary that counts declares the global allocator itself:
//!
//! ```ignore
//! use spacearm_testutil::{CountingAllocator, count};
//!
//! #[global_allocator]
//! static GLOBAL: CountingAllocator = CountingAllocator;
//!
//! #[test]
//! fn the_hot_path_does_not_allocate() {
//!     let mut out = [0.0; 3];
//!     assert_eq!(count(|| out.fill(1.0)), 0);
//! }
//! ```
//!
//! Without it the counters stay at zero.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    /// Allocations made on this thread (`alloc`, `alloc_zeroed`, `realloc`: one each).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    /// Bytes allocated minus bytes freed on this thread.
    static LIVE_BYTES: Cell<isize> = const { Cell::new(0) };
}

/// A global allocator that forwards to [`System`] and counts, per thread, every allocation
/// (`alloc`, `alloc_zeroed` and `realloc` count one each) and the live heap bytes. Declare it in
/// the test binary: `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator;`.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAllocator;

/// Records one allocation of `bytes` and frees of `freed` bytes on this thread. The counters
/// are constant-initialized cells without destructors: touching them never allocates, and during
/// thread teardown the update is skipped.
fn note(allocations: usize, bytes: usize, freed: usize) {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + allocations));
    let _ = LIVE_BYTES.try_with(|c| c.set(c.get() + bytes as isize - freed as isize));
}

// SAFETY: every method forwards to the system allocator with the same arguments; the counters
// neither allocate nor unwind.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(1, layout.size(), 0);
        // SAFETY: forwarded, with the caller's guarantees on `layout`.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(1, layout.size(), 0);
        // SAFETY: forwarded, with the caller's guarantees on `layout`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(1, new_size, layout.size());
        // SAFETY: forwarded, with the caller's guarantees on `ptr`, `layout` and `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note(0, 0, layout.size());
        // SAFETY: forwarded, with the caller's guarantees on `ptr` and `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// The number of allocations this thread has made so far (with [`CountingAllocator`] as the
/// global allocator; zero otherwise).
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// The number of allocations `f` makes on this thread.
pub fn count(f: impl FnOnce()) -> usize {
    let before = allocations();
    f();
    allocations() - before
}

/// What `make` returns, and the heap bytes allocated on this thread during it and still held
/// when it returns (negative if it freed more than it kept).
pub fn heap_bytes_of<T>(make: impl FnOnce() -> T) -> (T, isize) {
    let before = LIVE_BYTES.with(Cell::get);
    let value = make();
    (value, LIVE_BYTES.with(Cell::get) - before)
}
