//! Allocation counts of the fixed-size paths (counting global allocator, this thread):
//! `expm_into` allocates nothing up to order 8, `expm` only its result.

use faer::Mat;
use lqg_linalg::{expm, expm_into};
#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{CountingAlloc, allocations};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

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
