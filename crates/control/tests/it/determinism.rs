//! Same inputs, same results, bit for bit (also after `reset`).

use absbench_control::{ControllerConfig, ControllerKind, build};

use crate::util::{self, Sample};

fn bits(run: &[Sample]) -> Vec<u64> {
    run.iter()
        .flat_map(|s| {
            let g = &s.signals;
            [
                s.command_pa,
                s.slip,
                g.mu_est,
                g.belt_speed_est_mps,
                g.slip_est,
                g.road_type,
                g.slip_ref,
                g.slip_error,
                g.slip_error_delta,
                g.pressure_block_pa,
                g.abs_active,
                f64::from(g.fault),
            ]
        })
        .map(f64::to_bits)
        .collect()
}

#[test]
fn closed_loop_is_bit_identical() {
    let surface = |t: f64| if t < 1.0 { util::WET } else { util::SNOW };
    for kind in ControllerKind::ALL {
        let cfg = ControllerConfig::default_for(kind);
        let mut a = build(&cfg).unwrap();
        let mut b = build(&cfg).unwrap();
        let ra = util::run(a.as_mut(), &surface, 27.2, 100.0, 3.0);
        let rb = util::run(b.as_mut(), &surface, 27.2, 100.0, 3.0);
        assert!(ra.len() > 100);
        assert_eq!(bits(&ra), bits(&rb), "{kind}");
        a.reset();
        let rc = util::run(a.as_mut(), &surface, 27.2, 100.0, 3.0);
        assert_eq!(bits(&ra), bits(&rc), "{kind} after reset");
    }
}
