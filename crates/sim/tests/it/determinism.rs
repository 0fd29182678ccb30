//! Same scenario and seed: bit-identical traces.

use absbench_sim::{Channel, Trace};

use crate::util::{parse, run};

fn noisy(seed: u64) -> String {
    format!(
        "name = \"n\"\ninitial_speed_mps = 27.2\nduration_s = 3.0\nseed = {seed}\n\
         [sensors]\npressure_noise_bar = 0.5\nbelt_speed_noise_mps = 0.05\n\
         [controller]\nkind = \"paper-fuzzy\"\n[[surface]]\nfrom_s = 0.0\nroad = \"wet-asphalt\"\n\
         [[surface]]\nfrom_s = 1.0\nroad = \"snow\"\n"
    )
}

fn bits(t: &Trace) -> Vec<Vec<u64>> {
    Channel::ALL
        .iter()
        .map(|&c| t.get(c).iter().map(|x| x.to_bits()).collect())
        .collect()
}

#[test]
fn same_seed_gives_bit_identical_traces() {
    let s = parse(&noisy(7)).unwrap();
    let (a, _) = run(&s);
    let (b, _) = run(&s);
    assert!(a.len() > 1000);
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn another_seed_gives_other_measurements() {
    let (a, _) = run(&parse(&noisy(7)).unwrap());
    let (b, _) = run(&parse(&noisy(8)).unwrap());
    assert_ne!(
        bits(&a)[Channel::PressureMeas as usize],
        bits(&b)[Channel::PressureMeas as usize]
    );
}
