//! Allocation counts of the fixed-size paths (counting global allocator, this thread):
//! `expm_into` allocates nothing up to order 8, `expm` only its result.

use faer::Mat;
use lqg_linalg::{expm, expm_into};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// Test-only: a GlobalAlloc impl is necessarily unsafe; it only delegates to `System`.
#[allow(unsafe_code)]
// SAFETY: every method forwards to `System`, which upholds the GlobalAlloc contract; the
// counter is a thread-local Cell touched with `try_with`, which never allocates.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwards the caller's layout unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this `layout` (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

/// Orders 1 to 8, with norms from 0.01 to 50 (every Padé degree, with and without
/// squarings): `expm_into` makes no allocation, `expm` exactly one (the returned matrix).
#[test]
fn expm_into_does_not_allocate_up_to_order_8() {
    for n in 1..=8 {
        for norm in [0.01, 0.5, 2.0, 50.0] {
            let a = Mat::<f64>::from_fn(n, n, |i, j| {
                norm * (0.7 + 1.3 * (i * n + j) as f64).sin() / n as f64
            });
            let mut out = Mat::<f64>::zeros(n, n);
            // Warm-up: run-time CPU feature detection may allocate on its first call.
            expm_into(a.as_ref(), out.as_mut()).unwrap();
            let before = allocations();
            let info = expm_into(a.as_ref(), out.as_mut()).unwrap();
            let into = allocations() - before;
            let before = allocations();
            let value = expm(a.as_ref()).unwrap();
            let owned = allocations() - before;
            assert_eq!(value, out, "n = {n}, norm {norm} ({info:?})");
            assert_eq!((into, owned), (0, 1), "n = {n}, norm {norm} ({info:?})");
        }
    }
}
