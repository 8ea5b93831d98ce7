//! Test support: a counting global allocator, to prove that a hot path allocates nothing.
//!
//! # Example
//! In an integration-test file (its own binary, so its own global allocator):
//!
//! ```ignore
//! use phorce_core::testing::{CountingAllocator, allocations};
//!
//! #[global_allocator]
//! static ALLOC: CountingAllocator = CountingAllocator;
//!
//! #[test]
//! fn the_tick_allocates_nothing() {
//!     let mut state = prepare();            // allocations here are fine
//!     let n = allocations(|| tick(&mut state));
//!     assert_eq!(n, 0);
//! }
//! ```
//!
//! Counting is per thread and only while [`allocations`] runs its closure, so tests that run
//! in parallel threads do not disturb each other.

#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the allocator may run while thread-locals are being torn down.
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

/// A global allocator that forwards to [`System`] and counts the allocations (and
/// reallocations) of the current thread while [`allocations`] is running.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

// SAFETY: every method forwards to `System` with the caller's arguments unchanged; `note`
// touches only const-initialised thread-locals (no allocation, no re-entrancy).
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Runs `f` with counting switched on for this thread; returns the number of allocations it
/// made. Meaningful only in a binary whose `#[global_allocator]` is a [`CountingAllocator`]
/// (otherwise it returns 0).
pub fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    COUNT.with(Cell::get)
}
