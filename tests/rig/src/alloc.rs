//! The one counting allocator of the suites and the benchmark: counts allocations and
//! reallocations made on a thread while it has counting armed ([`count`]); other threads (the
//! test harness's, a bus's background threads) are not counted. It sits in front of scomberd's
//! own allocator ([`RtAlloc`]), so what it counts is what reached the system allocator: on a
//! thread that [`serve_this_thread`](scomber_daemon::service::rt_alloc::serve_this_thread)
//! opted in, allocations the pool served are not counted (the pool's own counters are
//! [`rt_alloc::stats`](scomber_daemon::service::rt_alloc::stats)); on any other thread, all are.
//!
//! A binary installs it with
//! `#[global_allocator] static ALLOC: scomber_rig::alloc::CountingAlloc = scomber_rig::alloc::CountingAlloc;`.

use std::alloc::{GlobalAlloc, Layout};
use std::cell::Cell;

use scomber_daemon::service::rt_alloc::{RtAlloc, in_pool};

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

/// Counts system-allocator allocations (and reallocations) of threads that armed counting.
pub struct CountingAlloc;

/// Counts `p` if the thread armed counting and `p` is not a pool block.
fn note(p: *mut u8) -> *mut u8 {
    if !in_pool(p) {
        let _ = ARMED.try_with(|a| {
            if a.get() {
                let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            }
        });
    }
    p
}

// SAFETY: forwards to scomberd's allocator (the pool or the system allocator); the bookkeeping
// is a const-initialised thread-local that never allocates.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(unsafe { RtAlloc.alloc(layout) })
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { RtAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(unsafe { RtAlloc.realloc(ptr, layout, new_size) })
    }
}

/// Runs `f` and returns its result with the allocations it made on this thread (0 unless
/// [`CountingAlloc`] is the global allocator: see [`installed`]).
pub fn count<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = COUNT.with(Cell::get);
    ARMED.with(|a| a.set(true));
    let out = f();
    ARMED.with(|a| a.set(false));
    (out, COUNT.with(Cell::get) - before)
}

/// Whether the counting allocator is installed (an allocation is seen).
pub fn installed() -> bool {
    count(|| drop(std::hint::black_box(Box::new(1u8)))).1 > 0
}
