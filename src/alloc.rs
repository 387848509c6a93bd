//! A global allocator that asks Linux for transparent huge pages on large blocks.
//!
//! Where the kernel's transparent huge pages are set to `madvise` (as on this project's
//! machines: `/sys/kernel/mm/transparent_hugepage/enabled`), a block gets 2 MiB pages only when
//! the program asks with `madvise(MADV_HUGEPAGE)`. [`HugePages`] is the system allocator, plus
//! that request for every block of at least [`HUGE_FROM`] bytes (after `alloc`, `alloc_zeroed`
//! and `realloc`): the DEM's grain arrays and pair list at 10⁵–10⁶ disks, the exact
//! elimination's rows. Fewer TLB misses on the scattered reads of a large pair loop; the
//! arithmetic, and so every result, is unchanged (the DEM's hashes are tested). The request
//! is advice: when the kernel refuses it, the block keeps 4 KiB pages.
//!
//! Written here rather than taken from a crate: the allocators that offer huge pages (mimalloc,
//! jemalloc) bring a C build for a one-call change. The binary, the benchmarks and the examples
//! install it with `#[global_allocator]`; the library never does (a caller such as the Python
//! package keeps its own allocator).

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of at least this many bytes are advised to use huge pages (4 MiB: two huge pages).
pub const HUGE_FROM: usize = 4 << 20;

/// The system allocator with huge-page advice for large blocks (module docs).
pub struct HugePages;

/// The page-aligned part [start, end) of a block of `size` bytes at `ptr` that the advice
/// covers; `None` for small or null blocks.
pub fn advised_range(ptr: usize, size: usize) -> Option<(usize, usize)> {
    const PAGE: usize = 4096;
    if ptr == 0 || size < HUGE_FROM {
        return None;
    }
    let start = ptr.div_ceil(PAGE) * PAGE;
    let end = (ptr + size) / PAGE * PAGE;
    (end > start).then_some((start, end))
}

#[cfg(target_os = "linux")]
fn advise(ptr: *mut u8, size: usize) {
    if let Some((start, end)) = advised_range(ptr as usize, size) {
        // SAFETY: [start, end) lies inside the block just handed out; MADV_HUGEPAGE changes
        // only how the kernel backs those pages, never their contents, and its failure is
        // harmless (ignored).
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_: *mut u8, _: usize) {}

// SAFETY: every call is forwarded to `System` with the caller's arguments; `advise` only
// hints on memory of a block that `System` returned.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The advised range is page-aligned and inside the block; small blocks get none.
    #[test]
    fn advice_stays_inside_the_block() {
        for (ptr, size) in [
            (16usize, HUGE_FROM),
            (4096, HUGE_FROM + 5),
            (12345, 9 << 20),
        ] {
            let (a, b) = advised_range(ptr, size).unwrap();
            assert!(a >= ptr && b <= ptr + size && a % 4096 == 0 && b % 4096 == 0);
            assert!(b - a + 8192 > size);
        }
        assert_eq!(advised_range(4096, HUGE_FROM - 1), None);
        assert_eq!(advised_range(0, HUGE_FROM), None);
    }

    /// Blocks from the allocator keep their contents through a growing realloc, and zeroed
    /// blocks are zero (large blocks, where the advice is given).
    #[test]
    fn large_blocks_keep_their_contents() {
        let a = HugePages;
        let n = 6 << 20;
        unsafe {
            let l = Layout::from_size_align(n, 8).unwrap();
            let p = a.alloc(l);
            assert!(!p.is_null());
            for i in (0..n).step_by(4093) {
                *p.add(i) = (i % 251) as u8;
            }
            let q = a.realloc(p, l, 2 * n);
            assert!(!q.is_null());
            for i in (0..n).step_by(4093) {
                assert_eq!(*q.add(i), (i % 251) as u8);
            }
            a.dealloc(q, Layout::from_size_align(2 * n, 8).unwrap());
            let z = a.alloc_zeroed(l);
            assert!((0..n).step_by(997).all(|i| *z.add(i) == 0));
            a.dealloc(z, l);
        }
    }
}
