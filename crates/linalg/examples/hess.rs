#![allow(missing_docs)]
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::hessenberg::{
    HessenbergParams, hessenberg_in_place, hessenberg_in_place_scratch,
};
use faer::{Mat, Par};
fn main() {
    for n in [32usize, 64, 128] {
        let a = Mat::<f64>::from_fn(n, n, |i, j| (((i * 131 + j * 17) as f64) * 0.618).sin());
        let params = faer::Spec::new(<HessenbergParams as faer::Auto<f64>>::auto());
        for bs in [1usize, 8, 16, 32] {
            let mut buf =
                MemBuffer::new(hessenberg_in_place_scratch::<f64>(n, bs, Par::Seq, params));
            let mut h = a.clone();
            let mut hh = Mat::<f64>::zeros(bs, n - 1);
            let mut best = f64::INFINITY;
            for _ in 0..300 {
                h.copy_from(&a);
                let t = std::time::Instant::now();
                hessenberg_in_place(
                    h.as_mut(),
                    hh.as_mut(),
                    Par::Seq,
                    MemStack::new(&mut buf),
                    params,
                );
                best = best.min(t.elapsed().as_secs_f64() * 1e6);
            }
            println!("n={n} bs={bs}: faer hessenberg {best:.1} us");
        }
    }
}
