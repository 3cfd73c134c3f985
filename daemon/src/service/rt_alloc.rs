//! scomberd's global allocator: small allocations made by the real-time control thread come
//! from a fixed, pre-faulted, lock-free pool; everything else goes to the system allocator.
//!
//! Why: the control thread publishes the vehicle state itself, and iceoryx2 0.10 allocates one
//! 48-byte shared state per loaned sample (`ChunkMutSharedState::new`, an `Rc`; README
//! "Real-time evidence"), freed when the sample is sent. Served from this pool, the tick makes
//! no system-allocator call (no lock, no page fault, no `brk`/`mmap`), so there is no need for a
//! publisher thread and its hop.
//!
//! The pool: [`BLOCKS`] blocks of [`BLOCK_BYTES`] bytes, aligned to [`BLOCK_BYTES`], in one
//! static array, and a 64-bit bitmap of the blocks in use. Allocating is a compare-and-swap
//! that sets the lowest clear bit; freeing checks whether the address lies in the array (then
//! clears its bit, from whatever thread frees it) or else hands it to the system allocator. A
//! thread opts in with [`serve_this_thread`]; its allocations that do not fit (too large, over-
//! aligned, or the pool full) go to the system allocator and are counted ([`stats`]): the
//! control loop logs them, and tests assert there are none.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, UnsafeCell};
use std::sync::atomic::{AtomicU64, Ordering};

/// Bytes per block: the largest size (and alignment) the pool serves.
pub const BLOCK_BYTES: usize = 64;
/// Blocks in the pool (one bit each in a `u64`).
pub const BLOCKS: usize = 64;

#[repr(C, align(64))]
struct Block(UnsafeCell<[u8; BLOCK_BYTES]>);

struct Pool {
    blocks: [Block; BLOCKS],
    used: AtomicU64,
}

// SAFETY: a block's bytes are only reached through the pointer handed out while its bit is
// set, by one owner at a time (the bitmap's compare-and-swap makes the hand-out exclusive).
unsafe impl Sync for Pool {}

static POOL: Pool = Pool {
    blocks: [const { Block(UnsafeCell::new([0; BLOCK_BYTES])) }; BLOCKS],
    used: AtomicU64::new(0),
};

static POOL_ALLOCS: AtomicU64 = AtomicU64::new(0);
static FALLBACKS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static SERVED: Cell<bool> = const { Cell::new(false) };
}

/// What the pool has done since the process started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoolStats {
    /// Allocations served from the pool.
    pub pool_allocs: u64,
    /// Allocations of a served thread that went to the system allocator (too large,
    /// over-aligned, or the pool full).
    pub fallbacks: u64,
    /// Blocks in use now.
    pub blocks_in_use: u32,
}

/// The pool's counters.
pub fn stats() -> PoolStats {
    PoolStats {
        pool_allocs: POOL_ALLOCS.load(Ordering::Relaxed),
        fallbacks: FALLBACKS.load(Ordering::Relaxed),
        blocks_in_use: POOL.used.load(Ordering::Relaxed).count_ones(),
    }
}

/// From now on, this thread's small allocations come from the pool (when [`RtAlloc`] is the
/// global allocator). Writes every free block first (claimed through the bitmap, so no owner
/// is disturbed), so none faults in later.
pub fn serve_this_thread() {
    for (i, block) in POOL.blocks.iter().enumerate() {
        let bit = 1u64 << i;
        if POOL.used.fetch_or(bit, Ordering::Acquire) & bit == 0 {
            // SAFETY: the block is ours until its bit is cleared below.
            unsafe { std::ptr::write_volatile(block.0.get().cast::<u8>(), 0) };
            POOL.used.fetch_and(!bit, Ordering::Release);
        }
    }
    let _ = SERVED.try_with(|s| s.set(true));
}

/// This thread's allocations go to the system allocator again (blocks it holds stay valid).
pub fn stop_serving_this_thread() {
    let _ = SERVED.try_with(|s| s.set(false));
}

fn served() -> bool {
    SERVED.try_with(Cell::get).unwrap_or(false)
}

/// Whether `ptr` is a pool block (a counting allocator in front of [`RtAlloc`] uses it to
/// count only what reached the system allocator).
pub fn in_pool(ptr: *const u8) -> bool {
    pool_index(ptr).is_some()
}

fn pool_alloc() -> Option<*mut u8> {
    let mut used = POOL.used.load(Ordering::Relaxed);
    loop {
        let free = (!used).trailing_zeros() as usize;
        if free >= BLOCKS {
            return None;
        }
        match POOL.used.compare_exchange_weak(
            used,
            used | (1u64 << free),
            Ordering::Acquire,
            Ordering::Relaxed,
        ) {
            Ok(_) => return Some(POOL.blocks[free].0.get().cast::<u8>()),
            Err(now) => used = now,
        }
    }
}

/// The block index of `ptr` if it points into the pool.
fn pool_index(ptr: *const u8) -> Option<usize> {
    let start = POOL.blocks.as_ptr() as usize;
    let offset = (ptr as usize).checked_sub(start)?;
    (offset < BLOCKS * BLOCK_BYTES).then_some(offset / BLOCK_BYTES)
}

/// The global allocator of scomberd (`#[global_allocator]` in its `main`).
pub struct RtAlloc;

// SAFETY: pool blocks are 64-byte aligned and 64 bytes long, handed out only for layouts that
// fit (size <= 64, align <= 64), each to one owner until freed; everything else is the system
// allocator's, and `dealloc` tells the two apart by address.
unsafe impl GlobalAlloc for RtAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if served() {
            if layout.size() <= BLOCK_BYTES
                && layout.align() <= BLOCK_BYTES
                && let Some(p) = pool_alloc()
            {
                POOL_ALLOCS.fetch_add(1, Ordering::Relaxed);
                return p;
            }
            FALLBACKS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        match pool_index(ptr) {
            Some(i) => {
                POOL.used.fetch_and(!(1u64 << i), Ordering::Release);
            }
            // SAFETY: not a pool block, so the system allocator handed it out with `layout`.
            None => unsafe { System.dealloc(ptr, layout) },
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if !in_pool(ptr) {
            if served() {
                FALLBACKS.fetch_add(1, Ordering::Relaxed);
            }
            // SAFETY: the system allocator handed `ptr` out with `layout`.
            return unsafe { System.realloc(ptr, layout, new_size) };
        }
        if new_size <= BLOCK_BYTES {
            return ptr;
        }
        // SAFETY: `new_size` is non-zero (it exceeds the block) and, rounded up to the
        // alignment, fits `isize` as the caller guarantees.
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        // SAFETY: a valid layout; the old block is copied (its `layout.size()` bytes, less than
        // the new size) and freed only if the new allocation succeeded.
        unsafe {
            let new_ptr = self.alloc(new_layout);
            if !new_ptr.is_null() {
                std::ptr::copy_nonoverlapping(ptr, new_ptr, layout.size());
                self.dealloc(ptr, layout);
            }
            new_ptr
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_are_handed_out_once_freed_by_address_and_fallbacks_counted() {
        // Not the global allocator here: the pool and the bitmap are exercised directly.
        let a = RtAlloc;
        let small = Layout::from_size_align(48, 8).unwrap();
        let big = Layout::from_size_align(65, 8).unwrap();
        serve_this_thread();
        let before = stats();
        let mut ptrs = Vec::with_capacity(BLOCKS + 1);
        for _ in 0..BLOCKS {
            // SAFETY: a valid non-zero layout; freed below with the same layout.
            let p = unsafe { a.alloc(small) };
            assert!(pool_index(p).is_some(), "a pool block");
            assert_eq!(p as usize % BLOCK_BYTES, 0);
            ptrs.push(p);
        }
        let mut distinct = ptrs.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), BLOCKS, "each block once");
        // Full: the next one is the system's, and counted.
        // SAFETY: as above.
        let overflow = unsafe { a.alloc(small) };
        assert!(pool_index(overflow).is_none());
        // SAFETY: as above.
        let large = unsafe { a.alloc(big) };
        assert!(pool_index(large).is_none());
        let after = stats();
        assert_eq!(after.pool_allocs - before.pool_allocs, BLOCKS as u64);
        assert_eq!(after.fallbacks - before.fallbacks, 2);
        // Freed from another thread, a block is free again.
        let first = ptrs[0] as usize;
        std::thread::spawn(move || {
            // SAFETY: `first` came from `a.alloc(small)` and is freed once.
            unsafe { RtAlloc.dealloc(first as *mut u8, small) }
        })
        .join()
        .unwrap();
        // SAFETY: as above.
        let again = unsafe { a.alloc(small) };
        assert_eq!(again as usize, first, "the freed block is reused");
        // SAFETY: every pointer once, with its layout.
        unsafe {
            a.dealloc(again, small);
            for p in &ptrs[1..] {
                a.dealloc(*p, small);
            }
            a.dealloc(overflow, small);
            a.dealloc(large, big);
        }
        assert_eq!(stats().blocks_in_use, 0);
        // A block grows in place up to its size, then moves out with its bytes.
        // SAFETY: as above; each pointer is used with the layout it has at that point.
        unsafe {
            let p = a.alloc(small);
            assert!(in_pool(p));
            p.write_bytes(7, 48);
            let q = a.realloc(p, small, 64);
            assert_eq!(q, p);
            let r = a.realloc(q, Layout::from_size_align(64, 8).unwrap(), 200);
            assert!(!in_pool(r));
            assert_eq!(std::slice::from_raw_parts(r, 48), &[7u8; 48][..]);
            a.dealloc(r, Layout::from_size_align(200, 8).unwrap());
        }
        assert_eq!(stats().blocks_in_use, 0);
        stop_serving_this_thread();
        // A thread that did not opt in never touches the pool.
        let foreign = std::thread::spawn(move || {
            let before = stats();
            // SAFETY: as above.
            let p = unsafe { RtAlloc.alloc(small) } as usize;
            let in_pool = pool_index(p as *mut u8).is_some();
            // SAFETY: as above.
            unsafe { RtAlloc.dealloc(p as *mut u8, small) };
            (in_pool, stats().fallbacks - before.fallbacks)
        })
        .join()
        .unwrap();
        assert_eq!(foreign, (false, 0));
    }
}
