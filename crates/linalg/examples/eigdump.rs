#![allow(missing_docs)]
fn main() {
    let mut out = String::new();
    for n in [9usize, 12, 16, 23, 24, 25, 31, 40, 64, 65, 100, 130, 160] {
        for seed in 0..6u64 {
            let a = faer::Mat::<f64>::from_fn(n, n, |i, j| {
                let k = (i * 131 + j * 17 + seed as usize * 7919) as f64;
                let v = (k * 0.618).sin() * (1.0 + (k * 0.1).cos());
                if seed % 3 == 0 && i > j + 3 {
                    0.0
                } else if seed % 3 == 1 {
                    v * 10f64.powi((i % 5) as i32 - 2)
                } else {
                    v
                }
            });
            for e in lqg_linalg::eigenvalues(a.as_ref()).unwrap() {
                out.push_str(&format!(
                    "{:016x} {:016x}\n",
                    e.re.to_bits(),
                    e.im.to_bits()
                ));
            }
        }
    }
    print!("{out}");
}
