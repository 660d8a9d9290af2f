#![allow(missing_docs)]
#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;
fn main() {
    let n: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let reps: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let v = &problem_file::load(&format!("random_n{n}"));
    let (a, b, q, r) = (
        problem_file::mat(v, "a"),
        problem_file::mat(v, "b"),
        problem_file::mat(v, "q"),
        problem_file::mat(v, "r"),
    );
    let params = lqg_linalg::DareParams::default();
    let mut t = Vec::with_capacity(reps);
    for _ in 0..reps {
        let s = std::time::Instant::now();
        std::hint::black_box(
            lqg_linalg::dare(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
            )
            .unwrap(),
        );
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(f64::total_cmp);
    println!(
        "n={n} min {:.3} p10 {:.3} median {:.3} ms",
        t[0],
        t[reps / 10],
        t[reps / 2]
    );
}
