//! FMI 3.0 Co-Simulation entry points.
//!
//! Types, restated from the standard's `fmi3PlatformTypes.h` / `fmi3FunctionTypes.h`:
//! `fmi3Instance` = `void*`, `fmi3Float64` = `double`, `fmi3Int32` = `int32_t`, `fmi3Boolean` =
//! `bool`, `fmi3ValueReference` = `uint32_t`, `fmi3Status` = an `int` enum (OK, Warning,
//! Discard, Error, Fatal); array arguments come with their lengths (`size_t`).
//!
//! # Safety
//! Every function here is called by an FMI importer, which passes the pointers the standard
//! describes: an instance pointer this library returned, arrays of the given lengths, and
//! NUL-terminated strings. Each function checks for null pointers before using them.

use std::ffi::{c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use super::{ERROR, Fmi3LogMessage, Instance, Logger, slice, slice_mut, text, with_instance};
use crate::{FmiVersion, VarType};

/// `fmi3GetVersion`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(instance, "fmi3SetDebugLogging", |i| {
            i.logging_on = logging_on;
            Ok(())
        })
    }
}

fn refuse_instantiate(
    name: *const c_char,
    env: *mut c_void,
    log: Option<Fmi3LogMessage>,
    function: &str,
    what: &str,
) -> *mut c_void {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: null or NUL-terminated (module contract).
        let name = unsafe { text(name) }.map_or_else(|| "?".to_owned(), |n| n.into_owned());
        Logger::V3 { log, env }.send(
            &name,
            ERROR,
            "logStatusError",
            &format!("{function}: {what}"),
        );
    }));
    std::ptr::null_mut()
}

/// `fmi3InstantiateModelExchange`: not offered (NULL, logged).
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
) -> *mut c_void {
    refuse_instantiate(
        instance_name,
        instance_environment,
        log_message,
        "fmi3InstantiateModelExchange",
        "this FMU is Co-Simulation only",
    )
}

/// `fmi3InstantiateScheduledExecution`: not offered (NULL, logged).
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _clock_update: *mut c_void,
    _lock_preemption: *mut c_void,
    _unlock_preemption: *mut c_void,
) -> *mut c_void {
    refuse_instantiate(
        instance_name,
        instance_environment,
        log_message,
        "fmi3InstantiateScheduledExecution",
        "this FMU is Co-Simulation only",
    )
}

/// `fmi3InstantiateCoSimulation`: reads `resources/absbench-fmu.toml` and builds the unit; NULL
/// (with a logged message) on any problem.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let logger = Logger::V3 {
            log: log_message,
            env: instance_environment,
        };
        // SAFETY: null or NUL-terminated strings (module contract).
        let (name, token, path) = unsafe {
            (
                text(instance_name),
                text(instantiation_token),
                text(resource_path),
            )
        };
        let name = name.map_or_else(|| "?".to_owned(), |n| n.into_owned());
        let fail = |msg: &str| {
            logger.send(
                &name,
                ERROR,
                "logStatusError",
                &format!("fmi3InstantiateCoSimulation: {msg}"),
            );
            std::ptr::null_mut()
        };
        if instance_name.is_null() {
            return fail("instanceName is a null pointer");
        }
        if event_mode_used {
            return fail("this FMU has no event mode (hasEventMode = false)");
        }
        let Some(path) = path else {
            return fail("resourcePath is a null pointer: the unit needs its resources/");
        };
        match Instance::new(
            FmiVersion::V3,
            &name,
            &PathBuf::from(path.as_ref()),
            token.as_deref(),
            logger,
            logging_on,
        ) {
            Ok(i) => Box::into_raw(Box::new(i)).cast::<c_void>(),
            Err(e) => fail(&e),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi3FreeInstance`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    if instance.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `instance` came from `Box::into_raw` in `fmi3InstantiateCoSimulation` and is
        // freed once (module contract).
        drop(unsafe { Box::from_raw(instance.cast::<Instance>()) });
    }));
}

/// `fmi3EnterInitializationMode`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(instance, "fmi3EnterInitializationMode", |i| {
            i.enter_initialization(start_time, "fmi3EnterInitializationMode")
        })
    }
}

/// `fmi3ExitInitializationMode`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(instance, "fmi3ExitInitializationMode", |i| {
            i.exit_initialization("fmi3ExitInitializationMode")
        })
    }
}

/// `fmi3EnterEventMode`: the units have no events (hasEventMode = false).
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(instance, "fmi3EnterEventMode", |_| {
            Err("this FMU has no event mode (hasEventMode = false)".to_owned())
        })
    }
}

/// `fmi3Terminate`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { with_instance(instance, "fmi3Terminate", |i| i.terminate("fmi3Terminate")) }
}

/// `fmi3Reset`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(instance, "fmi3Reset", |i| {
            i.reset();
            Ok(())
        })
    }
}

fn same_length(nvr: usize, n_values: usize) -> Result<(), String> {
    if nvr == n_values {
        Ok(())
    } else {
        Err(format!(
            "{nvr} value references but {n_values} values (every variable is a scalar)"
        ))
    }
}

/// `fmi3GetFloat64`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    // SAFETY: module contract; `vr` holds `nvr` and `values` `n_values` elements.
    unsafe {
        with_instance(instance, "fmi3GetFloat64", |i| {
            same_length(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.get_real(vrs, out, "fmi3GetFloat64")
        })
    }
}

/// `fmi3SetFloat64`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    // SAFETY: module contract; `vr` holds `nvr` and `values` `n_values` elements.
    unsafe {
        with_instance(instance, "fmi3SetFloat64", |i| {
            same_length(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let vals = slice(values, n_values, "values")?;
            i.set_real(vrs, vals, "fmi3SetFloat64")
        })
    }
}

/// `fmi3GetInt32`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut i32,
    n_values: usize,
) -> c_int {
    // SAFETY: module contract; `vr` holds `nvr` and `values` `n_values` elements.
    unsafe {
        with_instance(instance, "fmi3GetInt32", |i| {
            same_length(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.get(vrs, out, VarType::Integer, "fmi3GetInt32", |m, r| {
                m.get_integer(r)
            })
        })
    }
}

/// `fmi3SetInt32`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt32(
    instance: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const i32,
    n_values: usize,
) -> c_int {
    // SAFETY: module contract; `vr` holds `nvr` and `values` `n_values` elements.
    unsafe {
        with_instance(instance, "fmi3SetInt32", |i| {
            same_length(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let vals = slice(values, n_values, "values")?;
            i.set(vrs, vals, VarType::Integer, "fmi3SetInt32", |m, r, x| {
                m.set_integer(r, x)
            })
        })
    }
}

/// `fmi3GetBoolean`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut bool,
    n_values: usize,
) -> c_int {
    // SAFETY: module contract; `vr` holds `nvr` and `values` `n_values` elements.
    unsafe {
        with_instance(instance, "fmi3GetBoolean", |i| {
            same_length(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.get(vrs, out, VarType::Boolean, "fmi3GetBoolean", |m, r| {
                m.get_boolean(r)
            })
        })
    }
}

/// `fmi3SetBoolean`.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const bool,
    n_values: usize,
) -> c_int {
    // SAFETY: module contract; `vr` holds `nvr` and `values` `n_values` elements.
    unsafe {
        with_instance(instance, "fmi3SetBoolean", |i| {
            same_length(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let vals = slice(values, n_values, "values")?;
            i.set(vrs, vals, VarType::Boolean, "fmi3SetBoolean", |m, r, x| {
                m.set_boolean(r, x)
            })
        })
    }
}

/// `fmi3DoStep`: one communication step; the unit never ends early, never asks for events or
/// to stop.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    // SAFETY: module contract; each out-argument is null or points to one writable value.
    unsafe {
        with_instance(instance, "fmi3DoStep", |i| {
            let r = i.do_step(
                current_communication_point,
                communication_step_size,
                "fmi3DoStep",
            );
            for (p, v) in [
                (event_handling_needed, false),
                (terminate_simulation, false),
                (early_return, false),
            ] {
                if let Ok(out) = slice_mut(p, 1, "flag") {
                    out[0] = v;
                }
            }
            if let Ok(out) = slice_mut(last_successful_time, 1, "lastSuccessfulTime") {
                out[0] = i.time_s;
            }
            r
        })
    }
}

/// `fmi3EnterStepMode`: without event mode the instance is in step mode after initialisation,
/// so this only confirms it.
///
/// # Safety
/// See the module.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        with_instance(instance, "fmi3EnterStepMode", |i| {
            i.require(&[crate::FmiState::StepMode], "fmi3EnterStepMode")
        })
    }
}

/// The functions of types and capabilities the units do not have: each logs and fails.
macro_rules! unsupported {
    ($($name:ident ( $($arg:ident : $t:ty),* ) => $what:literal;)*) => { $(
        #[doc = concat!("`", stringify!($name), "`: ", $what, " (returns fmi3Error).")]
        ///
        /// # Safety
        /// See the module.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: *mut c_void, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            // SAFETY: module contract.
            unsafe { with_instance(instance, stringify!($name), |_| Err($what.to_owned())) }
        }
    )* };
}

unsupported! {
    fmi3GetFloat32(vr: *const u32, nvr: usize, values: *mut f32, n: usize) => "this unit has no Float32 variables";
    fmi3GetInt8(vr: *const u32, nvr: usize, values: *mut i8, n: usize) => "this unit has no Int8 variables";
    fmi3GetUInt8(vr: *const u32, nvr: usize, values: *mut u8, n: usize) => "this unit has no UInt8 variables";
    fmi3GetInt16(vr: *const u32, nvr: usize, values: *mut i16, n: usize) => "this unit has no Int16 variables";
    fmi3GetUInt16(vr: *const u32, nvr: usize, values: *mut u16, n: usize) => "this unit has no UInt16 variables";
    fmi3GetUInt32(vr: *const u32, nvr: usize, values: *mut u32, n: usize) => "this unit has no UInt32 variables";
    fmi3GetInt64(vr: *const u32, nvr: usize, values: *mut i64, n: usize) => "this unit has no Int64 variables";
    fmi3GetUInt64(vr: *const u32, nvr: usize, values: *mut u64, n: usize) => "this unit has no UInt64 variables";
    fmi3GetString(vr: *const u32, nvr: usize, values: *mut *const c_char, n: usize) => "this unit has no String variables";
    fmi3GetBinary(vr: *const u32, nvr: usize, sizes: *mut usize, values: *mut *const u8, n: usize) => "this unit has no Binary variables";
    fmi3GetClock(vr: *const u32, nvr: usize, values: *mut bool) => "this unit has no clocks";
    fmi3SetFloat32(vr: *const u32, nvr: usize, values: *const f32, n: usize) => "this unit has no Float32 variables";
    fmi3SetInt8(vr: *const u32, nvr: usize, values: *const i8, n: usize) => "this unit has no Int8 variables";
    fmi3SetUInt8(vr: *const u32, nvr: usize, values: *const u8, n: usize) => "this unit has no UInt8 variables";
    fmi3SetInt16(vr: *const u32, nvr: usize, values: *const i16, n: usize) => "this unit has no Int16 variables";
    fmi3SetUInt16(vr: *const u32, nvr: usize, values: *const u16, n: usize) => "this unit has no UInt16 variables";
    fmi3SetUInt32(vr: *const u32, nvr: usize, values: *const u32, n: usize) => "this unit has no UInt32 variables";
    fmi3SetInt64(vr: *const u32, nvr: usize, values: *const i64, n: usize) => "this unit has no Int64 variables";
    fmi3SetUInt64(vr: *const u32, nvr: usize, values: *const u64, n: usize) => "this unit has no UInt64 variables";
    fmi3SetString(vr: *const u32, nvr: usize, values: *const *const c_char, n: usize) => "this unit has no String variables";
    fmi3SetBinary(vr: *const u32, nvr: usize, sizes: *const usize, values: *const *const u8, n: usize) => "this unit has no Binary variables";
    fmi3SetClock(vr: *const u32, nvr: usize, values: *const bool) => "this unit has no clocks";
    fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize) => "variable dependencies are not provided (every output may depend on every input)";
    fmi3GetVariableDependencies(dependent: u32, element_indices: *mut usize, independents: *mut u32, element_indices_independents: *mut usize, kinds: *mut c_int, n: usize) => "variable dependencies are not provided (every output may depend on every input)";
    fmi3GetFMUState(state: *mut *mut c_void) => "FMU states are not supported (canGetAndSetFMUState = false)";
    fmi3SetFMUState(state: *mut c_void) => "FMU states are not supported (canGetAndSetFMUState = false)";
    fmi3FreeFMUState(state: *mut *mut c_void) => "FMU states are not supported (canGetAndSetFMUState = false)";
    fmi3SerializedFMUStateSize(state: *mut c_void, size: *mut usize) => "FMU states are not supported (canSerializeFMUState = false)";
    fmi3SerializeFMUState(state: *mut c_void, bytes: *mut u8, size: usize) => "FMU states are not supported (canSerializeFMUState = false)";
    fmi3DeserializeFMUState(bytes: *const u8, size: usize, state: *mut *mut c_void) => "FMU states are not supported (canSerializeFMUState = false)";
    fmi3GetDirectionalDerivative(unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) => "directional derivatives are not provided";
    fmi3GetAdjointDerivative(unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) => "adjoint derivatives are not provided";
    fmi3EnterConfigurationMode() => "this unit has no structural parameters (no configuration mode)";
    fmi3ExitConfigurationMode() => "this unit has no structural parameters (no configuration mode)";
    fmi3GetIntervalDecimal(vr: *const u32, nvr: usize, intervals: *mut f64, qualifiers: *mut c_int) => "this unit has no clocks";
    fmi3GetIntervalFraction(vr: *const u32, nvr: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut c_int) => "this unit has no clocks";
    fmi3GetShiftDecimal(vr: *const u32, nvr: usize, shifts: *mut f64) => "this unit has no clocks";
    fmi3GetShiftFraction(vr: *const u32, nvr: usize, counters: *mut u64, resolutions: *mut u64) => "this unit has no clocks";
    fmi3SetIntervalDecimal(vr: *const u32, nvr: usize, intervals: *const f64) => "this unit has no clocks";
    fmi3SetIntervalFraction(vr: *const u32, nvr: usize, counters: *const u64, resolutions: *const u64) => "this unit has no clocks";
    fmi3SetShiftDecimal(vr: *const u32, nvr: usize, shifts: *const f64) => "this unit has no clocks";
    fmi3SetShiftFraction(vr: *const u32, nvr: usize, counters: *const u64, resolutions: *const u64) => "this unit has no clocks";
    fmi3EvaluateDiscreteStates() => "this unit has no event mode";
    fmi3UpdateDiscreteStates(update_needed: *mut bool, terminate: *mut bool, nominals_changed: *mut bool, values_changed: *mut bool, next_event_defined: *mut bool, next_event_time: *mut f64) => "this unit has no event mode";
    fmi3EnterContinuousTimeMode() => "this FMU is Co-Simulation only";
    fmi3CompletedIntegratorStep(no_set_state: bool, enter_event_mode: *mut bool, terminate: *mut bool) => "this FMU is Co-Simulation only";
    fmi3SetTime(time: f64) => "this FMU is Co-Simulation only";
    fmi3SetContinuousStates(states: *const f64, n: usize) => "this FMU is Co-Simulation only";
    fmi3GetContinuousStateDerivatives(derivatives: *mut f64, n: usize) => "this FMU is Co-Simulation only";
    fmi3GetEventIndicators(indicators: *mut f64, n: usize) => "this FMU is Co-Simulation only";
    fmi3GetContinuousStates(states: *mut f64, n: usize) => "this FMU is Co-Simulation only";
    fmi3GetNominalsOfContinuousStates(nominals: *mut f64, n: usize) => "this FMU is Co-Simulation only";
    fmi3GetNumberOfEventIndicators(n: *mut usize) => "this FMU is Co-Simulation only";
    fmi3GetNumberOfContinuousStates(n: *mut usize) => "this FMU is Co-Simulation only";
    fmi3GetOutputDerivatives(vr: *const u32, nvr: usize, orders: *const i32, values: *mut f64, n: usize) => "output derivatives are not provided";
    fmi3ActivateModelPartition(clock: u32, time: f64) => "this FMU is Co-Simulation only";
}
