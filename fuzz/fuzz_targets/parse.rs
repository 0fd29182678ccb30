//! Feeds arbitrary bytes to the `.fis` reader (`Fis::parse_bytes`: UTF-8, Latin-1 or binary); whatever parses is evaluated (finite, infinite and
//! NaN inputs; when no rule fires every output must be its midpoint) and must survive a
//! write/parse round trip unchanged.
#![no_main]

use absbench_fuzzy::Fis;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(fis) = Fis::parse_bytes(data) else {
        return;
    };
    let n = fis.inputs().len();
    let mut scratch = fis.scratch();
    let mut y = vec![0.0; fis.outputs().len()];
    for v in [
        0.0,
        0.5,
        -1.0,
        1e6,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ] {
        let x: Vec<f64> = fis
            .inputs()
            .iter()
            .map(|var| if v == 0.5 { var.midpoint() } else { v })
            .collect();
        assert_eq!(x.len(), n);
        fis.eval_into(&x, &mut scratch, &mut y);
        // No rule fired: every output is its range's midpoint (MATLAB's convention).
        if !v.is_nan() && !scratch.fired() {
            assert_eq!(scratch.max_firing(), 0.0);
            for (o, var) in y.iter().zip(fis.outputs()) {
                assert_eq!(o.to_bits(), var.midpoint().to_bits(), "no rule fired");
            }
        }
        if fis.kind() == absbench_fuzzy::FisType::Mamdani && !v.is_nan() {
            for (o, var) in y.iter().zip(fis.outputs()) {
                // A weighted mean of grid points: inside the range up to rounding.
                let slack = 1e-9 * (var.range[0].abs() + var.range[1].abs() + 1.0);
                assert!(
                    *o >= var.range[0] - slack && *o <= var.range[1] + slack,
                    "{o} outside {:?}",
                    var.range
                );
            }
        }
    }
    let text2 = fis.to_fis_string();
    let back = Fis::parse(&text2).expect("written text parses");
    assert_eq!(back, fis);
    assert_eq!(back.to_fis_string(), text2);
});
