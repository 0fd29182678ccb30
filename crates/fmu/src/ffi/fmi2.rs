//! FMI 2.0 Co-Simulation entry points.
//!
//! Types, restated from the standard's `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`:
//! `fmi2Component` = `void*`, `fmi2Real` = `double`, `fmi2Integer` = `int`, `fmi2Boolean` =
//! `int`, `fmi2String` = `const char*`, `fmi2ValueReference` = `unsigned int`, `fmi2Status` =
//! an `int` enum (OK, Warning, Discard, Error, Fatal, Pending).
//!
//! # Safety
//! Every function here is called by an FMI importer, which passes the pointers the standard
//! describes: an instance pointer this library returned, arrays of the given lengths, and
//! NUL-terminated strings. Each function checks for null pointers before using them.

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::{
    ERROR, Fmi2Logger, Instance, Logger, OK, slice, slice_mut, text, uri_to_path, with_instance,
};
use crate::{FmiVersion, VarType};

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    /// `logger`.
    pub logger: Option<Fmi2Logger>,
    /// `allocateMemory` (unused: the library allocates with Rust's allocator).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (unused: no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// `componentEnvironment`, passed back to the logger.
    pub component_environment: *mut c_void,
}

const FMI2_COSIMULATION: c_int = 1;
const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
const FMI2_TERMINATED: c_int = 3;

/// `fmi2GetTypesPlatform`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> c_int {
    // SAFETY: the importer passes an instance of this library (module contract).
    unsafe {
        with_instance(c, "fmi2SetDebugLogging", |i| {
            i.logging_on = logging_on != 0;
            Ok(())
        })
    }
}

/// `fmi2Instantiate`: reads `resources/absbench-fmu.toml` and builds the unit; NULL (with a
/// logged message) on any problem.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const Fmi2CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null; the importer passes a valid `fmi2CallbackFunctions` (module contract).
        let f = unsafe { &*functions };
        let logger = Logger::V2 {
            log: f.logger,
            env: f.component_environment,
        };
        // SAFETY: null or NUL-terminated strings (module contract).
        let (name, guid, location) =
            unsafe { (text(instance_name), text(guid), text(resource_location)) };
        let name = name.map_or_else(|| "?".to_owned(), |n| n.into_owned());
        let fail = |msg: &str| {
            logger.send(
                &name,
                ERROR,
                "logStatusError",
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        if instance_name.is_null() {
            return fail("instanceName is a null pointer");
        }
        if fmu_type != FMI2_COSIMULATION {
            return fail("this FMU is Co-Simulation only (fmuType must be fmi2CoSimulation)");
        }
        let Some(location) = location else {
            return fail("fmuResourceLocation is a null pointer: the unit needs its resources/");
        };
        let resources = match uri_to_path(&location) {
            Ok(p) => p,
            Err(e) => return fail(&e),
        };
        match Instance::new(
            FmiVersion::V2,
            &name,
            &resources,
            guid.as_deref(),
            logger,
            logging_on != 0,
        ) {
            Ok(i) => Box::into_raw(Box::new(i)).cast::<c_void>(),
            Err(e) => fail(&e),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from `Box::into_raw` in `fmi2Instantiate` and is freed once
        // (module contract).
        drop(unsafe { Box::from_raw(c.cast::<Instance>()) });
    }));
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2SetupExperiment", |i| {
            i.require(&[crate::FmiState::Instantiated], "fmi2SetupExperiment")?;
            if !start_time.is_finite() {
                return Err(format!("startTime {start_time} is not finite"));
            }
            i.start_time_s = start_time;
            Ok(())
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2EnterInitializationMode", |i| {
            let t = i.start_time_s;
            i.enter_initialization(t, "fmi2EnterInitializationMode")
        })
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2ExitInitializationMode", |i| {
            i.exit_initialization("fmi2ExitInitializationMode")
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { with_instance(c, "fmi2Terminate", |i| i.terminate("fmi2Terminate")) }
}

/// `fmi2Reset`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2Reset", |i| {
            i.reset();
            Ok(())
        })
    }
}

/// `fmi2GetReal`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *mut f64,
) -> c_int {
    // SAFETY: module contract; `vr` and `value` hold `nvr` elements.
    unsafe {
        with_instance(c, "fmi2GetReal", |i| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            i.get_real(vrs, out, "fmi2GetReal")
        })
    }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *mut c_int,
) -> c_int {
    // SAFETY: module contract; `vr` and `value` hold `nvr` elements.
    unsafe {
        with_instance(c, "fmi2GetInteger", |i| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            i.get(vrs, out, VarType::Integer, "fmi2GetInteger", |m, r| {
                m.get_integer(r)
            })
        })
    }
}

/// `fmi2GetBoolean`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *mut c_int,
) -> c_int {
    // SAFETY: module contract; `vr` and `value` hold `nvr` elements.
    unsafe {
        with_instance(c, "fmi2GetBoolean", |i| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            i.get(vrs, out, VarType::Boolean, "fmi2GetBoolean", |m, r| {
                m.get_boolean(r).map(c_int::from)
            })
        })
    }
}

/// `fmi2GetString`: the units have no String variables.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *mut *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe { with_instance(c, "fmi2GetString", |_| no_strings(nvr)) }
}

fn no_strings(nvr: usize) -> Result<(), String> {
    if nvr == 0 {
        Ok(())
    } else {
        Err("this unit has no String variables".to_owned())
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *const f64,
) -> c_int {
    // SAFETY: module contract; `vr` and `value` hold `nvr` elements.
    unsafe {
        with_instance(c, "fmi2SetReal", |i| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            i.set_real(vrs, vals, "fmi2SetReal")
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *const c_int,
) -> c_int {
    // SAFETY: module contract; `vr` and `value` hold `nvr` elements.
    unsafe {
        with_instance(c, "fmi2SetInteger", |i| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            i.set(vrs, vals, VarType::Integer, "fmi2SetInteger", |m, r, x| {
                m.set_integer(r, x)
            })
        })
    }
}

/// `fmi2SetBoolean`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    value: *const c_int,
) -> c_int {
    // SAFETY: module contract; `vr` and `value` hold `nvr` elements.
    unsafe {
        with_instance(c, "fmi2SetBoolean", |i| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            i.set(vrs, vals, VarType::Boolean, "fmi2SetBoolean", |m, r, x| {
                m.set_boolean(r, x != 0)
            })
        })
    }
}

/// `fmi2SetString`: the units have no String variables.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *const *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe { with_instance(c, "fmi2SetString", |_| no_strings(nvr)) }
}

/// `fmi2DoStep`: one communication step.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: c_int,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2DoStep", |i| {
            i.do_step(
                current_communication_point,
                communication_step_size,
                "fmi2DoStep",
            )
        })
    }
}

/// `fmi2CancelStep`: steps are synchronous, there is nothing to cancel.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2CancelStep", |_| {
            Err("steps are synchronous: there is no step to cancel".to_owned())
        })
    }
}

/// `fmi2GetStatus`: no asynchronous step, so no status to ask for.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, value: *mut c_int) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2GetStatus", |_| {
            let out = slice_mut(value, 1, "value")?;
            out[0] = OK;
            Ok(())
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the time reached.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2GetRealStatus", |i| {
            let out = slice_mut(value, 1, "value")?;
            if kind != FMI2_LAST_SUCCESSFUL_TIME {
                return Err(format!("status kind {kind} has no Real value"));
            }
            out[0] = i.time_s;
            Ok(())
        })
    }
}

/// `fmi2GetIntegerStatus`: no Integer status.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut c_int,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2GetIntegerStatus", |_| {
            Err(format!("status kind {kind} has no Integer value"))
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is false (the units never ask to stop).
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2GetBooleanStatus", |_| {
            let out = slice_mut(value, 1, "value")?;
            if kind != FMI2_TERMINATED {
                return Err(format!("status kind {kind} has no Boolean value"));
            }
            out[0] = 0;
            Ok(())
        })
    }
}

/// `fmi2GetStringStatus`: no String status.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(c, "fmi2GetStringStatus", |_| {
            Err(format!("status kind {kind} has no String value"))
        })
    }
}

/// The functions of capabilities the model description declares absent: each logs and fails.
macro_rules! unsupported {
    ($($name:ident ( $($arg:ident : $t:ty),* ) => $what:literal;)*) => { $(
        #[doc = concat!("`", stringify!($name), "`: ", $what, " (returns fmi2Error).")]
        ///
        /// # Safety
        /// See the module.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut c_void, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            // SAFETY: module contract.
            unsafe { with_instance(c, stringify!($name), |_| Err($what.to_owned())) }
        }
    )* };
}

unsupported! {
    fmi2GetFMUstate(state: *mut *mut c_void) => "FMU states are not supported (canGetAndSetFMUstate = false)";
    fmi2SetFMUstate(state: *mut c_void) => "FMU states are not supported (canGetAndSetFMUstate = false)";
    fmi2FreeFMUstate(state: *mut *mut c_void) => "FMU states are not supported (canGetAndSetFMUstate = false)";
    fmi2SerializedFMUstateSize(state: *mut c_void, size: *mut usize) => "FMU states are not supported (canSerializeFMUstate = false)";
    fmi2SerializeFMUstate(state: *mut c_void, bytes: *mut c_char, size: usize) => "FMU states are not supported (canSerializeFMUstate = false)";
    fmi2DeSerializeFMUstate(bytes: *const c_char, size: usize, state: *mut *mut c_void) => "FMU states are not supported (canSerializeFMUstate = false)";
    fmi2GetDirectionalDerivative(unknowns: *const c_uint, n_unknowns: usize, knowns: *const c_uint, n_knowns: usize, dv_known: *const f64, dv_unknown: *mut f64) => "directional derivatives are not provided (providesDirectionalDerivative = false)";
    fmi2SetRealInputDerivatives(vr: *const c_uint, nvr: usize, order: *const c_int, value: *const f64) => "input derivatives are not supported (canInterpolateInputs = false)";
    fmi2GetRealOutputDerivatives(vr: *const c_uint, nvr: usize, order: *const c_int, value: *mut f64) => "output derivatives are not provided (maxOutputDerivativeOrder = 0)";
}
