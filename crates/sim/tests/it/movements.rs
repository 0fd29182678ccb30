//! The movement tables (`[load]`, `[camber]`, `[slip_angle]`, `[lateral]`, `[bench.movement]`
//! and the bench's movement limits): parsed into the run's setpoints, every problem at its line.

use absbench_plant::MovementAxis;
use absbench_sim::scenario::movement_keys;

use crate::util::{parse, problems, repo_root};

const BASE: &str = "schema_version = 2\nname = \"t\"\ninitial_speed_mps = 27.2\nduration_s = 3.0\n\
                    [[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n";

/// Asserts exactly one problem, on `line`, whose message contains every needle.
fn one_problem(extra: &str, line: usize, needles: &[&str]) {
    let text = format!("{BASE}{extra}");
    let e = match parse(&text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    };
    let p = problems(&e);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].0, line, "{p:?}");
    for n in needles {
        assert!(p[0].1.contains(n), "{:?} lacks {n:?}", p[0].1);
    }
    assert!(
        e.to_string().starts_with(&format!("test.toml:{line}:")),
        "{e}"
    );
}

#[test]
fn every_movement_table_becomes_a_setpoint_schedule() {
    let text = format!(
        "{BASE}[slip_angle]\nconstant_deg = 4.0\n\
         [camber]\ninterpolation = \"linear\"\npoints_deg = [[0.0, 0.0], [1.0, -2.0]]\n\
         [lateral]\naxis = \"distance\"\npoints_m = [[0.0, 0.0], [10.0, 0.05]]\n\
         [load]\nconstant_n = 3500.0\n\
         [bench.movement]\ncamber_time_constant_s = 0.1\nslip_angle_time_constant_s = 0.0\n\
         normal_load_time_constant_s = 0.03\nlateral_time_constant_s = 0.2\n"
    );
    let s = parse(&text).unwrap();
    let m = &s.movements;
    assert_eq!(m.slip_angle.at(2.0, 0.0), 4.0_f64.to_radians());
    assert_eq!(m.camber.at(0.5, 0.0), -(1.0_f64.to_radians()));
    assert_eq!(m.lateral_position.axis, MovementAxis::Distance);
    assert_eq!(m.lateral_position.at(100.0, 9.9), 0.0);
    assert_eq!(m.lateral_position.at(0.0, 10.0), 0.05);
    assert_eq!(m.normal_load.at(1.0, 1.0), 3500.0);
    assert_eq!(s.movement_params.camber_time_constant_s, 0.1);
    assert_eq!(s.movement_params.slip_angle_time_constant_s, 0.0);
    assert_eq!(s.movement_params.lateral_time_constant_s, 0.2);
    let c = s.bench_config().unwrap();
    assert_eq!(c.initial_setpoints.slip_angle_rad, 4.0_f64.to_radians());
    assert_eq!(c.initial_setpoints.normal_load_n, 3500.0);
    assert_eq!(c.movement, s.movement_params);
    // Without the tables: straight running at the bench's load.
    let plain = parse(BASE).unwrap();
    assert_eq!(
        plain.movements,
        absbench_plant::MovementProgram::constant(absbench_plant::Setpoints::straight(
            plain.bench.normal_load_n
        ))
    );
}

#[test]
fn a_value_outside_the_bench_range_names_field_value_and_range() {
    one_problem(
        "[slip_angle]\nconstant_deg = 20.0\n",
        9,
        &[
            "`slip_angle.constant_deg` = 20 deg",
            "[-15, 15] deg",
            "max_slip_angle_deg",
        ],
    );
    one_problem(
        "[camber]\npoints_deg = [[0.0, 0.0], [1.0, 9.0]]\n",
        9,
        &["`camber.points_deg` = 9 deg", "[-8, 8] deg"],
    );
    one_problem(
        "[lateral]\nconstant_m = -0.2\n",
        9,
        &["`lateral.constant_m` = -0.2 m", "[-0.1, 0.1] m"],
    );
    one_problem(
        "[load]\nconstant_n = 12000.0\n",
        9,
        &[
            "`load.constant_n` = 12000 N",
            "(0, 10000] N",
            "max_normal_load_n",
        ],
    );
    // The range is the bench's: a bigger bench takes the same value.
    let bigger =
        format!("{BASE}[slip_angle]\nconstant_deg = 20.0\n[bench]\nmax_slip_angle_deg = 25.0\n");
    let s = parse(&bigger).unwrap();
    assert_eq!(s.bench.limits.slip_angle_rad.max, 25.0_f64.to_radians());
    // The end of the range itself is allowed (8° survives the trip through radians).
    parse(&format!("{BASE}[camber]\nconstant_deg = 8.0\n")).unwrap();
    parse(&format!("{BASE}[camber]\nconstant_deg = -8.0\n")).unwrap();
}

#[test]
fn a_linear_schedule_faster_than_the_actuator_is_refused_a_step_is_not() {
    // 4° in 0.05 s = 80°/s > 40°/s.
    let fast = "[slip_angle]\ninterpolation = \"linear\"\npoints_deg = [[0.0, 0.0], [1.0, 0.0], [1.05, 4.0]]\n";
    one_problem(
        fast,
        10,
        &[
            "from 1 s to 1.05 s",
            "80 deg/s",
            "slip-angle rate of 40 deg/s",
            "max_slip_angle_rate_deg_per_s",
        ],
    );
    parse(&format!("{BASE}{}", fast.replace("linear", "step"))).unwrap();
    // At the bench's rate exactly: allowed.
    parse(&format!(
        "{BASE}[slip_angle]\ninterpolation = \"linear\"\npoints_deg = [[0.0, 0.0], [0.1, 4.0]]\n"
    ))
    .unwrap();
    // Load: 3200 → 4000 N in 10 ms = 80 kN/s > 50 kN/s.
    one_problem(
        "[load]\ninterpolation = \"linear\"\npoints_n = [[0.0, 3200.0], [0.01, 4000.0]]\n",
        10,
        &["80000 N/s", "50000 N/s"],
    );
    // A faster bench takes it.
    parse(&format!(
        "{BASE}[load]\ninterpolation = \"linear\"\npoints_n = [[0.0, 3200.0], [0.01, 4000.0]]\n\
         [bench]\nmax_normal_load_rate_n_per_s = 1e5\n"
    ))
    .unwrap();
}

#[test]
fn on_a_distance_axis_the_rate_is_taken_at_the_initial_belt_speed() {
    // 4°/m at 27.2 m/s = 108.8°/s.
    one_problem(
        "[slip_angle]\naxis = \"distance\"\ninterpolation = \"linear\"\npoints_deg = [[0.0, 0.0], [1.0, 4.0]]\n",
        11,
        &[
            "from 0 m to 1 m of belt distance",
            "4 deg/m",
            "108.8 deg/s",
            "27.2 m/s",
        ],
    );
    // 0.4°/m: 10.88°/s.
    parse(&format!(
        "{BASE}[slip_angle]\naxis = \"distance\"\ninterpolation = \"linear\"\npoints_deg = [[0.0, 0.0], [10.0, 4.0]]\n"
    ))
    .unwrap();
}

#[test]
fn bad_axis_time_constant_and_limit_are_errors_at_their_lines() {
    one_problem(
        "[camber]\naxis = \"angle\"\nconstant_deg = 1.0\n",
        9,
        &["`camber.axis` = \"angle\" is unknown"],
    );
    one_problem(
        "[bench.movement]\nslip_angle_time_constant_s = 11.0\n",
        9,
        &["`bench.movement.slip_angle_time_constant_s` = 11"],
    );
    one_problem(
        "[bench]\nmax_camber_deg = -1.0\n",
        9,
        &["`bench.max_camber_deg` = -1"],
    );
    one_problem(
        "[bench.movement]\nyaw_time_constant_s = 1.0\n",
        9,
        &["yaw_time_constant_s"],
    );
    one_problem(
        "[lateral]\naxis = \"distance\"\npoints_m = [[-1.0, 0.0]]\n",
        10,
        &["distance -1 must be finite and >= 0"],
    );
}

#[test]
fn the_sim_readme_lists_every_movement_key() {
    let readme = std::fs::read_to_string(repo_root().join("crates/sim/README.md")).unwrap();
    for (table, keys) in movement_keys() {
        let marker = format!("- movement `{table}`:");
        let line = readme
            .lines()
            .find(|l| l.starts_with(&marker))
            .unwrap_or_else(|| panic!("README has no line starting with {marker}"));
        let listed: Vec<&str> = line.split('`').skip(3).step_by(2).collect();
        assert_eq!(listed, keys, "README line: {line}");
    }
    // Every key listed is one the reader takes.
    let mut text = format!("{BASE}[bench]\n");
    for (table, keys) in movement_keys() {
        if table == "bench limits" {
            for k in keys {
                let v = if k.contains("load") {
                    10_000.0
                } else if k.contains("belt") {
                    300.0
                } else {
                    8.0
                };
                text += &format!("{k} = {v:?}\n");
            }
        }
    }
    text += "[bench.movement]\n";
    for k in &movement_keys()[4].1 {
        text += &format!("{k} = 0.05\n");
    }
    parse(&text).unwrap();
    // A load range below the bench's load names the limit's line.
    one_problem(
        "[bench]\nmax_normal_load_n = 3000.0\n",
        9,
        &["normal_load_n", "3200"],
    );
}
