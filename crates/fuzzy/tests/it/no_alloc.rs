//! `Fis::eval_into` allocates nothing: a counting global allocator (counting per thread, since
//! the other tests of this binary run in parallel) sees zero allocations over many evaluations.

use std::path::Path;

use absbench_fuzzy::Fis;

#[global_allocator]
static GLOBAL: absbench_test_support::CountingAlloc = absbench_test_support::CountingAlloc;

fn allocs() -> u64 {
    absbench_test_support::allocations_on_this_thread()
}

#[test]
fn eval_into_does_not_allocate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/fis/conformance");
    for stem in [
        "bench_35rules",
        "allmf_centroid",
        "prod_probor_sum_bisector",
        "probor_agg_mom",
        "max_agg_som",
        "prod_imp_lom",
        "sugeno_wtaver",
        "sugeno_wtsum",
        "no_rule_fired",
        "or_sum_multi",
        "random_101",
    ] {
        let fis = Fis::from_path(&dir.join(format!("{stem}.fis"))).unwrap();
        // Odd sample counts too: the buffers follow the system's number of points.
        let fis = if stem == "allmf_centroid" {
            fis.with_points(51)
        } else {
            fis
        };
        let mut scratch = fis.scratch();
        let n_in = fis.inputs().len();
        let mut x = vec![0.0; n_in];
        let mut y = vec![0.0; fis.outputs().len()];
        // Warm-up (nothing lazy should exist, but be fair).
        fis.eval_into(&x, &mut scratch, &mut y);
        let before = allocs();
        let mut fired = 0u32;
        for k in 0..10_000u32 {
            for (i, v) in fis.inputs().iter().enumerate() {
                let t = f64::from((k * 7919 + i as u32 * 104_729) % 1000) / 999.0;
                x[i] = v.range[0] + t * 1.4 * (v.range[1] - v.range[0])
                    - 0.2 * (v.range[1] - v.range[0]);
            }
            if k % 1000 == 0 {
                x[0] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][(k / 1000 % 3) as usize];
            }
            fis.eval_into(&x, &mut scratch, &mut y);
            std::hint::black_box(&y);
            // The status path (did any rule fire?) is read after every evaluation too.
            fired += u32::from(scratch.fired());
            std::hint::black_box(scratch.max_firing());
        }
        assert_eq!(allocs() - before, 0, "{stem}: eval_into allocated");
        assert!(
            fired > 0 || stem == "no_rule_fired",
            "{stem}: no rule ever fired"
        );
    }
    // The counter works (so the test can fail).
    let before = allocs();
    let v = std::hint::black_box(vec![1u8; 16]);
    drop(v);
    assert!(allocs() > before);
}
