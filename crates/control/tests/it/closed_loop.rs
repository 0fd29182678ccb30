//! Rough closed-loop checks against the test-only bench of `util.rs` (catches sign errors and
//! gross tuning problems; the real verification runs through absbench-sim with the real plant).

use absbench_control::{ControllerConfig, ControllerKind, build};

use crate::util::{self, Surface};

fn report(kind: ControllerKind, name: &str, surface: &dyn Fn(f64) -> Surface) -> Vec<util::Sample> {
    let mut c = build(&ControllerConfig::default_for(kind)).unwrap();
    let run = util::run(c.as_mut(), surface, 27.2, 100.0, 8.0);
    let t_end = run.last().unwrap().t_s;
    eprintln!(
        "{kind:12} {name:10} stop {t_end:5.2} s lock {:4.2} s slip p50 {:5.3} util {:4.2} v̂ rms {:5.2}",
        util::lock_time_s(&run, 3.0),
        util::median_slip(&run, 3.0, 0.3, 99.0),
        util::utilisation(&run, 3.0, 0.3, 99.0),
        util::speed_rms_error(&run, 3.0),
    );
    run
}

#[test]
fn survey() {
    for kind in ControllerKind::ALL {
        for (name, s) in [
            ("dry", util::DRY),
            ("wet", util::WET),
            ("snow", util::SNOW),
            ("ice", util::ICE),
        ] {
            report(kind, name, &move |_| s);
        }
    }
}
