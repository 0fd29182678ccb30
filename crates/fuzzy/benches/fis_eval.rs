//! Evaluation speed of the 2-input, 35-rule Mamdani system at 101 points (the fuzzylite
//! comparison system, `fixtures/fis/conformance/bench_35rules.fis`), plus the paper's two blocks.
//!
//! Inputs are seeded uniform random points inside the input ranges, cycled from a table of 4096.

// criterion's macros generate undocumented functions.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;

use absbench_fuzzy::Fis;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn load(rel: &str) -> Fis {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/fis")
        .join(rel);
    Fis::from_path(&p).unwrap_or_else(|e| panic!("{e}"))
}

fn inputs(fis: &Fis, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut v = Vec::with_capacity(n * fis.inputs().len());
    for _ in 0..n {
        for var in fis.inputs() {
            v.push(rng.random_range(var.range[0]..=var.range[1]));
        }
    }
    v
}

fn bench_one(c: &mut Criterion, name: &str, fis: &Fis) {
    let n_in = fis.inputs().len();
    let xs = inputs(fis, 4096);
    let mut scratch = fis.scratch();
    let mut y = vec![0.0; fis.outputs().len()];
    let mut g = c.benchmark_group("fis_eval");
    g.throughput(Throughput::Elements(1));
    let mut i = 0;
    g.bench_function(name, |b| {
        b.iter(|| {
            let x = &xs[i * n_in..(i + 1) * n_in];
            i = (i + 1) & 4095;
            fis.eval_into(black_box(x), &mut scratch, &mut y);
            black_box(y[0])
        });
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_one(
        c,
        "fis_eval_2in_35rules_101pts",
        &load("conformance/bench_35rules.fis"),
    );
    bench_one(
        c,
        "paper_road_type",
        &load("conformance/paper_road_type.fis"),
    );
    bench_one(c, "paper_pressure", &load("conformance/paper_pressure.fis"));
}

criterion_group!(benches_group, benches);
criterion_main!(benches_group);
