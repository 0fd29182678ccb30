//! Evaluates a `.fis` file N times on seeded random inputs inside the ranges and prints a
//! checksum and the rate: `cargo run --release -p absbench-fuzzy --example eval_loop -- FILE.fis N`.
//! Handy under `valgrind --tool=callgrind` to count instructions per evaluation.

use std::time::Instant;

use absbench_fuzzy::Fis;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: eval_loop FILE.fis [N]");
    let n: usize = args.next().map_or(1_000_000, |s| s.parse().expect("N"));
    let fis = Fis::from_path(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
    // xorshift64*: deterministic, no dependencies.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let n_in = fis.inputs().len();
    let mut xs = Vec::with_capacity(4096 * n_in);
    for _ in 0..4096 {
        for v in fis.inputs() {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let u = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            xs.push(v.range[0] + u * (v.range[1] - v.range[0]));
        }
    }
    let mut s = fis.scratch();
    let mut y = vec![0.0; fis.outputs().len()];
    let mut sum = 0.0;
    let t0 = Instant::now();
    for i in 0..n {
        let k = i & 4095;
        fis.eval_into(&xs[k * n_in..(k + 1) * n_in], &mut s, &mut y);
        sum += y[0];
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "checksum {sum:.17e}  {n} evals in {dt:.3} s = {:.0} evals/s",
        n as f64 / dt
    );
}
