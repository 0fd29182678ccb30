//! Tests through the C entry points, as an importer calls them (in process).
//!
//! FMI 3's `logMessage` is an ordinary C function, so the tests capture its messages; FMI 2's
//! logger is variadic, which stable Rust cannot define, so FMI 2 is tested for its statuses (and
//! its messages by the fmpy suite, whose logger is a C callback).

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::Path;
use std::sync::Mutex;

use absbench_control::{ControllerConfig, ControllerKind};

use super::fmi2::*;
use super::fmi3::*;
use super::{ERROR, OK};
use crate::config::{ResourceSource, UnitConfig, token};
use crate::{FmiVersion, RESOURCE_CONFIG, Variable};

/// Writes a controller unit's resources into `dir`; returns the token.
fn resources(dir: &Path, kind: ControllerKind, v: FmiVersion, with_fis: bool) -> String {
    let cfg = ControllerConfig::default_for(kind);
    let (unit, files) = UnitConfig::controller(&cfg, v).unwrap();
    let text = unit.to_toml().unwrap();
    std::fs::write(dir.join(RESOURCE_CONFIG), &text).unwrap();
    if with_fis {
        for f in files {
            let ResourceSource::Bytes(b) = f.source else {
                panic!("shipped files are bytes")
            };
            std::fs::write(dir.join(f.name), b).unwrap();
        }
    }
    token(&text)
}

fn variables(dir: &Path) -> Vec<Variable> {
    let (c, _) = UnitConfig::read(dir).unwrap();
    c.build(dir).unwrap().variables().to_vec()
}

fn vr(vars: &[Variable], name: &str) -> u32 {
    vars.iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .value_reference
}

type Log = Mutex<Vec<(c_int, String)>>;

/// The tests of this module run one at a time: the RSS measure of the lifecycle test must not
/// see another test's allocations.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

unsafe extern "C" fn capture(
    env: *mut c_void,
    status: c_int,
    _cat: *const c_char,
    msg: *const c_char,
) {
    // SAFETY: the tests pass a `&Log` as the environment and the library a NUL-terminated string.
    let (log, msg) = unsafe { (&*env.cast::<Log>(), CStr::from_ptr(msg)) };
    log.lock()
        .unwrap()
        .push((status, msg.to_string_lossy().into_owned()));
}

fn c(s: &str) -> CString {
    CString::new(s).unwrap()
}

/// An FMI 3 instance whose messages go to `log`.
fn instantiate3(name: &str, dir: &Path, tok: &str, log: &Log) -> *mut c_void {
    let path = c(&format!("{}/", dir.display()));
    let (name, tok) = (c(name), c(tok));
    // SAFETY: valid strings; `log` outlives the instance in every test.
    unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            tok.as_ptr(),
            path.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::from_ref(log).cast_mut().cast(),
            Some(capture),
            std::ptr::null_mut(),
        )
    }
}

fn no_logger() -> Fmi2CallbackFunctions {
    Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn instantiate2(name: &str, dir: &Path, guid: &str, f: &Fmi2CallbackFunctions) -> *mut c_void {
    let uri = c(&format!("file://{}", dir.display()));
    let (name, guid) = (c(name), c(guid));
    // SAFETY: valid strings and callbacks.
    unsafe { fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), f, 0, 0) }
}

fn messages(log: &Log) -> String {
    log.lock()
        .unwrap()
        .iter()
        .map(|(s, m)| format!("[{s}] {m}\n"))
        .collect()
}

#[test]
fn out_of_range_parameter_is_an_error_with_a_logged_message() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::PaperFuzzy, FmiVersion::V3, true);
    let vars = variables(dir.path());
    let log = Log::default();
    let i = instantiate3("ctl", dir.path(), &tok, &log);
    assert!(!i.is_null(), "{}", messages(&log));
    let r = [vr(&vars, "params.slip_ref_gain")];
    // SAFETY: a live instance and one-element arrays.
    unsafe {
        assert_eq!(fmi3SetFloat64(i, r.as_ptr(), 1, [-5.0].as_ptr(), 1), ERROR);
        let m = messages(&log);
        assert!(m.contains("ctl: fmi3SetFloat64"), "{m}");
        assert!(m.contains("params.slip_ref_gain = -5"), "{m}");
        assert!(m.contains("slip_ref_gain"), "{m}");
        // Refused: the parameter keeps its value, and a valid one is taken.
        let mut out = [0.0];
        assert_eq!(fmi3GetFloat64(i, r.as_ptr(), 1, out.as_mut_ptr(), 1), OK);
        assert_eq!(out[0], 0.3);
        assert_eq!(fmi3SetFloat64(i, r.as_ptr(), 1, [0.25].as_ptr(), 1), OK);
        // A model parameter and an integer one.
        let m_vr = [vr(&vars, "model.rolling_radius_m")];
        assert_eq!(
            fmi3SetFloat64(i, m_vr.as_ptr(), 1, [0.0].as_ptr(), 1),
            ERROR
        );
        let n_vr = [vr(&vars, "params.estimator.wheel_notches")];
        assert_eq!(fmi3SetInt32(i, n_vr.as_ptr(), 1, [-3].as_ptr(), 1), ERROR);
        // Through the wrong type: an error too.
        assert_eq!(
            fmi3SetFloat64(i, n_vr.as_ptr(), 1, [4.0].as_ptr(), 1),
            ERROR
        );
        assert!(messages(&log).contains("Integer"), "{}", messages(&log));
        // An output cannot be set; an unknown reference is named.
        let o = [vr(&vars, "pressure_cmd_pa")];
        assert_eq!(fmi3SetFloat64(i, o.as_ptr(), 1, [1.0].as_ptr(), 1), ERROR);
        assert_eq!(
            fmi3SetFloat64(i, [99_999].as_ptr(), 1, [1.0].as_ptr(), 1),
            ERROR
        );
        assert!(messages(&log).contains("99999"));
        // After initialisation a parameter is fixed.
        assert_eq!(
            fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(i), OK);
        assert_eq!(fmi3SetFloat64(i, r.as_ptr(), 1, [0.3].as_ptr(), 1), ERROR);
        assert!(messages(&log).contains("fixed parameter"));
        fmi3FreeInstance(i);
    }
    // FMI 2: the same refusal as a status.
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::Pi, FmiVersion::V2, true);
    let vars = variables(dir.path());
    let f = no_logger();
    let i = instantiate2("ctl2", dir.path(), &tok, &f);
    assert!(!i.is_null());
    let r = [vr(&vars, "params.kp_bar")];
    // SAFETY: a live instance and one-element arrays.
    unsafe {
        assert_eq!(fmi2SetReal(i, r.as_ptr(), 1, [f64::NAN].as_ptr()), ERROR);
        assert_eq!(fmi2SetReal(i, r.as_ptr(), 1, [-1.0].as_ptr()), ERROR);
        assert_eq!(fmi2SetReal(i, r.as_ptr(), 1, [20.0].as_ptr()), OK);
        fmi2FreeInstance(i);
    }
}

#[test]
fn missing_fis_fails_instantiation_and_names_the_file() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(
        dir.path(),
        ControllerKind::PaperFuzzy,
        FmiVersion::V3,
        false,
    );
    let log = Log::default();
    let i = instantiate3("ctl", dir.path(), &tok, &log);
    assert!(i.is_null());
    let m = messages(&log);
    assert!(m.contains("road_type.fis"), "{m}");
    assert!(m.contains("missing"), "{m}");
    assert!(m.contains("[3] ctl: fmi3InstantiateCoSimulation"), "{m}");
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(
        dir.path(),
        ControllerKind::PaperFuzzy,
        FmiVersion::V2,
        false,
    );
    assert!(instantiate2("ctl", dir.path(), &tok, &no_logger()).is_null());
}

#[test]
fn wrong_token_version_or_resources_fail_instantiation() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::Pi, FmiVersion::V3, true);
    let log = Log::default();
    assert!(instantiate3("a", dir.path(), "{not-it}", &log).is_null());
    assert!(
        messages(&log).contains("does not match"),
        "{}",
        messages(&log)
    );
    // An FMI 3 unit through the FMI 2 interface.
    assert!(instantiate2("a", dir.path(), &tok, &no_logger()).is_null());
    // No resources at all.
    let log = Log::default();
    let empty = tempfile::tempdir().unwrap();
    assert!(instantiate3("a", empty.path(), &tok, &log).is_null());
    assert!(
        messages(&log).contains(RESOURCE_CONFIG),
        "{}",
        messages(&log)
    );
    // A damaged configuration names the line.
    std::fs::write(dir.path().join(RESOURCE_CONFIG), "[unit]\nkind = 3\n").unwrap();
    let log = Log::default();
    assert!(instantiate3("a", dir.path(), &tok, &log).is_null());
    assert!(messages(&log).contains("line 2"), "{}", messages(&log));
    // Model exchange and scheduled execution are refused.
    let log = Log::default();
    let n = c("me");
    // SAFETY: valid strings; null where the function ignores the argument.
    let me = unsafe {
        fmi3InstantiateModelExchange(
            n.as_ptr(),
            n.as_ptr(),
            n.as_ptr(),
            false,
            false,
            std::ptr::from_ref(&log).cast_mut().cast(),
            Some(capture),
        )
    };
    assert!(me.is_null());
    assert!(messages(&log).contains("Co-Simulation only"));
}

#[test]
fn null_pointers_are_errors_not_crashes() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::Pi, FmiVersion::V2, true);
    let f = no_logger();
    let i = instantiate2("a", dir.path(), &tok, &f);
    // SAFETY: null where the test says so, else a live instance.
    unsafe {
        assert_eq!(
            fmi2SetReal(std::ptr::null_mut(), [0].as_ptr(), 1, [1.0].as_ptr()),
            ERROR
        );
        assert_eq!(fmi2SetReal(i, std::ptr::null(), 1, [1.0].as_ptr()), ERROR);
        assert_eq!(fmi2GetReal(i, [0].as_ptr(), 1, std::ptr::null_mut()), ERROR);
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 0.01, 1), ERROR);
        assert!(
            fmi2Instantiate(
                std::ptr::null(),
                1,
                std::ptr::null(),
                std::ptr::null(),
                &f,
                0,
                0
            )
            .is_null()
        );
        assert!(
            fmi2Instantiate(
                std::ptr::null(),
                1,
                std::ptr::null(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0
            )
            .is_null()
        );
        fmi2FreeInstance(std::ptr::null_mut());
        fmi2FreeInstance(i);
        assert_eq!(
            fmi3DoStep(
                std::ptr::null_mut(),
                0.0,
                0.01,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        fmi3FreeInstance(std::ptr::null_mut());
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
        assert_eq!(CStr::from_ptr(fmi3GetVersion()).to_str().unwrap(), "3.0");
    }
}

/// Steps an FMI 2 instance through `inputs` (wheel ω, pressure, demand); returns the commands
/// and fault words.
fn run2(i: *mut c_void, vars: &[Variable], inputs: &[[f64; 3]]) -> Vec<(f64, i32)> {
    let ins = [
        vr(vars, "wheel_omega_meas_rad_s"),
        vr(vars, "pressure_meas_pa"),
        vr(vars, "pressure_demand_pa"),
    ];
    let cmd = [vr(vars, "pressure_cmd_pa")];
    let fault = [vr(vars, "fault")];
    let mut out = Vec::new();
    // SAFETY: a live instance, arrays of the lengths given.
    unsafe {
        assert_eq!(fmi2SetupExperiment(i, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(i), OK);
        assert_eq!(fmi2ExitInitializationMode(i), OK);
        for (k, x) in inputs.iter().enumerate() {
            assert_eq!(fmi2SetReal(i, ins.as_ptr(), 3, x.as_ptr()), OK);
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 * 0.01;
            assert_eq!(fmi2DoStep(i, t, 0.01, 1), OK);
            let (mut p, mut f) = ([0.0], [0]);
            assert_eq!(fmi2GetReal(i, cmd.as_ptr(), 1, p.as_mut_ptr()), OK);
            assert_eq!(fmi2GetInteger(i, fault.as_ptr(), 1, f.as_mut_ptr()), OK);
            out.push((p[0], f[0]));
        }
    }
    out
}

fn braking_inputs(n: usize, demand_pa: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 * 0.01;
            let omega = (27.2 - 8.0 * t).max(0.0) / 0.28 * (1.0 - 0.1 * (t * 9.0).sin().abs());
            [omega, (demand_pa * (t * 20.0).min(1.0)) * 0.9, demand_pa]
        })
        .collect()
}

#[test]
fn nan_inputs_give_a_finite_command_and_the_fault_flag() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::PaperFuzzy, FmiVersion::V2, true);
    let vars = variables(dir.path());
    let i = instantiate2("a", dir.path(), &tok, &no_logger());
    let mut inputs = braking_inputs(20, 8e6);
    inputs[10] = [f64::NAN, f64::NAN, f64::NAN];
    inputs[11][0] = f64::INFINITY;
    let out = run2(i, &vars, &inputs);
    assert!(out.iter().all(|(p, _)| p.is_finite()), "{out:?}");
    assert_eq!(out[9].1, 0, "{out:?}");
    assert_ne!(out[10].1, 0, "{out:?}");
    assert_ne!(out[11].1, 0, "{out:?}");
    // SAFETY: the live instance.
    unsafe { fmi2FreeInstance(i) };
}

#[test]
fn two_instances_in_one_process_are_independent() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::PaperFuzzy, FmiVersion::V2, true);
    let vars = variables(dir.path());
    let f = no_logger();
    let a_in = braking_inputs(60, 8e6);
    let b_in = braking_inputs(60, 3e6);
    // Alone.
    let solo = instantiate2("solo", dir.path(), &tok, &f);
    let a_alone = run2(solo, &vars, &a_in);
    // SAFETY: live instances.
    unsafe { fmi2FreeInstance(solo) };
    // Interleaved with another instance that sees other inputs and another parameter.
    let a = instantiate2("a", dir.path(), &tok, &f);
    let b = instantiate2("b", dir.path(), &tok, &f);
    let gain = [vr(&vars, "params.slip_ref_gain")];
    // SAFETY: live instance.
    unsafe { assert_eq!(fmi2SetReal(b, gain.as_ptr(), 1, [0.2].as_ptr()), OK) };
    let b_out = run2(b, &vars, &b_in);
    let a_out = run2(a, &vars, &a_in);
    assert_eq!(a_out, a_alone);
    assert_ne!(b_out, a_out);
    // SAFETY: live instances, freed once.
    unsafe {
        fmi2FreeInstance(a);
        fmi2FreeInstance(b);
    }
}

fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[test]
fn a_thousand_instantiate_reset_free_cycles_do_not_leak() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::PaperFuzzy, FmiVersion::V3, true);
    let vars = variables(dir.path());
    let ins = [
        vr(&vars, "wheel_omega_meas_rad_s"),
        vr(&vars, "pressure_demand_pa"),
    ];
    let cycle = |log: &Log| {
        let i = instantiate3("leak", dir.path(), &tok, log);
        assert!(!i.is_null(), "{}", messages(log));
        // SAFETY: a live instance, freed once.
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0),
                OK
            );
            assert_eq!(fmi3ExitInitializationMode(i), OK);
            assert_eq!(
                fmi3SetFloat64(i, ins.as_ptr(), 2, [90.0, 5e6].as_ptr(), 2),
                OK
            );
            let mut t = 0.0;
            assert_eq!(
                fmi3DoStep(
                    i,
                    0.0,
                    0.01,
                    false,
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    &mut t
                ),
                OK
            );
            assert_eq!(t, 0.01);
            assert_eq!(fmi3Reset(i), OK);
            fmi3FreeInstance(i);
        }
    };
    let log = Log::default();
    for _ in 0..50 {
        cycle(&log);
    }
    let before = rss_bytes();
    for _ in 0..1000 {
        cycle(&log);
    }
    let after = rss_bytes();
    let grown = after.saturating_sub(before);
    eprintln!("RSS before {before} B, after 1000 cycles {after} B (+{grown} B)");
    assert!(grown < 1 << 20, "RSS grew by {grown} B over 1000 cycles");
    assert!(log.lock().unwrap().is_empty(), "{}", messages(&log));
}

#[test]
fn lifecycle_order_is_checked() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::Bosch, FmiVersion::V3, true);
    let log = Log::default();
    let i = instantiate3("order", dir.path(), &tok, &log);
    // SAFETY: a live instance, freed once.
    unsafe {
        // A step before initialisation.
        assert_eq!(
            fmi3DoStep(
                i,
                0.0,
                0.01,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert!(
            messages(&log).contains("not allowed in state Instantiated"),
            "{}",
            messages(&log)
        );
        assert_eq!(
            fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(i), OK);
        assert_eq!(fmi3EnterStepMode(i), OK);
        // Not the control period; not the current time.
        assert_eq!(
            fmi3DoStep(
                i,
                0.0,
                0.02,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert!(
            messages(&log).contains("control period"),
            "{}",
            messages(&log)
        );
        assert_eq!(
            fmi3DoStep(
                i,
                0.5,
                0.01,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert_eq!(
            fmi3DoStep(
                i,
                0.0,
                0.01,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            OK
        );
        // Time is readable as the independent variable.
        let mut t = [0.0];
        let time_vr = [crate::description::TIME_VALUE_REFERENCE];
        assert_eq!(
            fmi3GetFloat64(i, time_vr.as_ptr(), 1, t.as_mut_ptr(), 1),
            OK
        );
        assert_eq!(t[0], 0.01);
        assert_eq!(fmi3Terminate(i), OK);
        assert_eq!(
            fmi3DoStep(
                i,
                0.01,
                0.01,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert_eq!(fmi3Reset(i), OK);
        assert_eq!(
            fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(
            fmi3GetFloat32(i, [0].as_ptr(), 1, [0.0f32].as_mut_ptr(), 1),
            ERROR
        );
        assert_eq!(fmi3GetFMUState(i, std::ptr::null_mut()), ERROR);
        fmi3FreeInstance(i);
    }
}

#[test]
fn resource_uris() {
    let _serial = serial();
    use super::uri_to_path;
    assert_eq!(
        uri_to_path("file:///tmp/x/resources").unwrap(),
        Path::new("/tmp/x/resources")
    );
    assert_eq!(
        uri_to_path("file:/tmp/x%20y/").unwrap(),
        Path::new("/tmp/x y/")
    );
    assert_eq!(
        uri_to_path("file://localhost/tmp/r").unwrap(),
        Path::new("/tmp/r")
    );
    assert!(uri_to_path("http://example.invalid/r").is_err());
    assert!(uri_to_path("file://host/r").is_err());
    assert_eq!(uri_to_path("file:///a%").unwrap(), Path::new("/a%"));
    assert_eq!(uri_to_path("file:///a%é1").unwrap(), Path::new("/a%é1"));
}

#[test]
fn terminate_is_accepted_before_initialisation() {
    let _serial = serial();
    // fmpy and other importers terminate before freeing, whatever the state.
    let dir = tempfile::tempdir().unwrap();
    let tok = resources(dir.path(), ControllerKind::Pi, FmiVersion::V2, true);
    let i = instantiate2("t", dir.path(), &tok, &no_logger());
    // SAFETY: a live instance, freed once.
    unsafe {
        assert_eq!(fmi2Terminate(i), OK);
        assert_eq!(fmi2EnterInitializationMode(i), ERROR);
        assert_eq!(fmi2Reset(i), OK);
        assert_eq!(fmi2EnterInitializationMode(i), OK);
        fmi2FreeInstance(i);
    }
}
