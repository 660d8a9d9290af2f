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
    let s = lqg_linalg::dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &lqg_linalg::DareParams::default(),
    )
    .unwrap();
    let acl = &a - &b * &s.k;
    let mut t = Vec::with_capacity(reps);
    for _ in 0..reps {
        let st = std::time::Instant::now();
        std::hint::black_box(lqg_linalg::eigenvalues(std::hint::black_box(acl.as_ref())).unwrap());
        t.push(st.elapsed().as_secs_f64() * 1e6);
    }
    t.sort_by(f64::total_cmp);
    println!(
        "eig n={n} min {:.1} p10 {:.1} median {:.1} us",
        t[0],
        t[reps / 10],
        t[reps / 2]
    );
}
