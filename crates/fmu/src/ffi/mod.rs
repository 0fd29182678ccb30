//! The FMI C interface (FMI 2.0 and FMI 3.0 Co-Simulation): the crate's one module with `unsafe`.
//!
//! Written by hand from the standard's published C headers (the types below restate them):
//! the library is one generic binary that becomes a controller or a bench from its
//! `resources/`, which the struct-per-model FMU crates do not offer.
//!
//! Every entry point checks its pointers, runs its body inside `catch_unwind`, and reports any
//! problem through the importer's logger (FMI 2: the callbacks' `logger`; FMI 3: `logMessage`)
//! with the instance name and a message, then returns an error status. Each instance owns its
//! model: there is no global state.
#![allow(unsafe_code)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use crate::config::load_unit;
use crate::description::TIME_VALUE_REFERENCE;
use crate::{Causality, FmiState, FmiVersion, Model, VarType, Variable};

pub mod fmi2;
pub mod fmi3;
#[cfg(test)]
mod tests;

/// `fmi2OK` / `fmi3OK`.
pub const OK: c_int = 0;
/// `fmi2Error` / `fmi3Error`.
pub const ERROR: c_int = 3;

/// FMI 2's logger: `(componentEnvironment, instanceName, status, category, message, ...)`,
/// the message a printf format.
pub type Fmi2Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// FMI 3's `logMessage`: `(instanceEnvironment, status, category, message)`.
pub type Fmi3LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// Where an instance's messages go.
#[derive(Clone, Copy)]
pub enum Logger {
    /// FMI 2.
    V2 {
        /// The callback, if the importer gave one.
        log: Option<Fmi2Logger>,
        /// Its `componentEnvironment`.
        env: *mut c_void,
    },
    /// FMI 3.
    V3 {
        /// The callback, if the importer gave one.
        log: Option<Fmi3LogMessage>,
        /// Its `instanceEnvironment`.
        env: *mut c_void,
    },
}

fn c_text(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Logger {
    /// Sends one message.
    pub fn send(&self, instance: &str, status: c_int, category: &str, message: &str) {
        match *self {
            Logger::V2 { log: Some(f), env } => {
                let name = c_text(instance);
                let cat = c_text(category);
                // The message is a printf format: a literal `%` is written `%%`.
                let msg = c_text(&message.replace('%', "%%"));
                // SAFETY: `f` is the importer's logger from `fmi2CallbackFunctions`; every
                // pointer is a NUL-terminated string alive for the call; no variadic argument
                // is passed and the format has no conversion (every `%` is doubled).
                unsafe { f(env, name.as_ptr(), status, cat.as_ptr(), msg.as_ptr()) };
            }
            Logger::V3 { log: Some(f), env } => {
                let cat = c_text(category);
                let msg = c_text(&format!("{instance}: {message}"));
                // SAFETY: `f` is the importer's `logMessage`; both strings are NUL-terminated
                // and alive for the call.
                unsafe { f(env, status, cat.as_ptr(), msg.as_ptr()) };
            }
            _ => {}
        }
    }
}

/// One FMU instance: what `fmi2Component` / `fmi3Instance` points to.
pub struct Instance {
    name: String,
    version: FmiVersion,
    logger: Logger,
    logging_on: bool,
    model: Box<dyn Model>,
    state: FmiState,
    start_time_s: f64,
    time_s: f64,
    step_s: f64,
}

impl Instance {
    /// Reads the resources, checks the token and builds the unit.
    ///
    /// # Errors
    /// The message to log.
    pub fn new(
        version: FmiVersion,
        name: &str,
        resources: &Path,
        token: Option<&str>,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Self, String> {
        let (config, model) = load_unit(resources, version, token)?;
        let me = Self {
            name: name.to_owned(),
            version,
            logger,
            logging_on,
            model,
            state: FmiState::Instantiated,
            start_time_s: 0.0,
            time_s: 0.0,
            step_s: config.unit.step_s,
        };
        me.info(&format!(
            "instantiated a {} unit from {}",
            config
                .controller
                .as_ref()
                .map_or("bench".to_owned(), |c| format!("{} controller", c.kind)),
            resources.display()
        ));
        Ok(me)
    }

    fn info(&self, message: &str) {
        if self.logging_on {
            self.logger.send(&self.name, OK, "logAll", message);
        }
    }

    fn error(&self, function: &str, message: &str) {
        self.logger.send(
            &self.name,
            ERROR,
            "logStatusError",
            &format!("{function}: {message}"),
        );
    }

    fn variable(&self, vr: u32, wanted: VarType, function: &str) -> Result<&Variable, String> {
        let vars = self.model.variables();
        let v = vars
            .get(vr as usize)
            .filter(|v| v.value_reference == vr)
            .or_else(|| vars.iter().find(|v| v.value_reference == vr))
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        if v.var_type != wanted {
            return Err(format!(
                "{} (value reference {vr}) is of type {:?}: {function} cannot access it",
                v.name, v.var_type
            ));
        }
        Ok(v)
    }

    fn check_settable(&self, v: &Variable) -> Result<(), String> {
        match (v.causality, self.state) {
            (Causality::Output, _) => Err(format!("{} is an output: it cannot be set", v.name)),
            (_, FmiState::Terminated | FmiState::Error) => Err(format!(
                "{} cannot be set after terminate or an error (reset the instance)",
                v.name
            )),
            (Causality::Parameter, FmiState::StepMode) => Err(format!(
                "{} is a fixed parameter: it can be set only before the end of initialisation",
                v.name
            )),
            _ => Ok(()),
        }
    }

    fn set<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        ty: VarType,
        function: &str,
        mut put: impl FnMut(&mut dyn Model, u32, T) -> Result<(), String>,
    ) -> Result<(), String> {
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.variable(vr, ty, function)?;
            self.check_settable(v)?;
            put(self.model.as_mut(), vr, x)?;
        }
        Ok(())
    }

    fn get<T>(
        &self,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        function: &str,
        take: impl Fn(&dyn Model, u32) -> Result<T, String>,
    ) -> Result<(), String> {
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            self.variable(vr, ty, function)?;
            *slot = take(self.model.as_ref(), vr)?;
        }
        Ok(())
    }

    fn get_real(&self, vrs: &[u32], out: &mut [f64], function: &str) -> Result<(), String> {
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            if self.version == FmiVersion::V3 && vr == TIME_VALUE_REFERENCE {
                *slot = self.time_s;
                continue;
            }
            self.variable(vr, VarType::Real, function)?;
            *slot = self.model.get_real(vr)?;
        }
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64], function: &str) -> Result<(), String> {
        if self.version == FmiVersion::V3 && vrs.contains(&TIME_VALUE_REFERENCE) {
            return Err("time is the independent variable: it cannot be set".to_owned());
        }
        self.set(vrs, values, VarType::Real, function, |m, vr, x| {
            m.set_real(vr, x)
        })
    }

    fn require(&self, states: &[FmiState], function: &str) -> Result<(), String> {
        if states.contains(&self.state) {
            Ok(())
        } else {
            Err(format!(
                "{function} is not allowed in state {:?}",
                self.state
            ))
        }
    }

    fn enter_initialization(&mut self, start_time_s: f64, function: &str) -> Result<(), String> {
        self.require(&[FmiState::Instantiated], function)?;
        if !start_time_s.is_finite() {
            return Err(format!("start time {start_time_s} s is not finite"));
        }
        self.start_time_s = start_time_s;
        self.model.enter_initialization(start_time_s)?;
        self.state = FmiState::Initialization;
        Ok(())
    }

    fn exit_initialization(&mut self, function: &str) -> Result<(), String> {
        self.require(&[FmiState::Initialization], function)?;
        self.model.exit_initialization()?;
        self.time_s = self.start_time_s;
        self.state = FmiState::StepMode;
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64, function: &str) -> Result<(), String> {
        self.require(&[FmiState::StepMode], function)?;
        if !(t_s.is_finite() && h_s.is_finite() && h_s > 0.0) {
            return Err(format!(
                "step from {t_s} s by {h_s} s: both must be finite, the step positive"
            ));
        }
        if (t_s - self.time_s).abs() > 1e-6 * self.step_s {
            return Err(format!(
                "step from {t_s} s, but the instance is at {} s",
                self.time_s
            ));
        }
        self.model.do_step(t_s, h_s)?;
        self.time_s = t_s + h_s;
        Ok(())
    }

    /// Terminate is accepted in every state (importers call it before freeing, whatever the
    /// state); afterwards only reset or free.
    fn terminate(&mut self, function: &str) -> Result<(), String> {
        let _ = function;
        if self.state != FmiState::Error {
            self.state = FmiState::Terminated;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.model.reset();
        self.state = FmiState::Instantiated;
        self.start_time_s = 0.0;
        self.time_s = 0.0;
    }
}

/// Runs `body` on the instance behind `ptr`: a null pointer is an error; an `Err` is logged and
/// becomes `fmiError`; a panic is caught, logged, and leaves the instance in the error state.
///
/// # Safety
/// `ptr` is null or a pointer this library returned from an instantiate function and that has
/// not been freed (the FMI standard's rule for every call on an instance).
pub unsafe fn with_instance(
    ptr: *mut c_void,
    function: &str,
    body: impl FnOnce(&mut Instance) -> Result<(), String>,
) -> c_int {
    if ptr.is_null() {
        return ERROR;
    }
    // SAFETY: per this function's contract `ptr` came from `Box::<Instance>::into_raw` and is
    // alive; the importer does not call one instance from two threads at once (FMI's rule), so
    // the reference is unique for the call.
    let inst = unsafe { &mut *ptr.cast::<Instance>() };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(())) => OK,
        Ok(Err(msg)) => {
            let _ = catch_unwind(AssertUnwindSafe(|| inst.error(function, &msg)));
            ERROR
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_owned());
            inst.state = FmiState::Error;
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.error(
                    function,
                    &format!("internal error ({what}): the instance must be reset or freed"),
                );
            }));
            ERROR
        }
    }
}

/// The array behind `(ptr, n)`, or an error for a null pointer with `n > 0`.
///
/// # Safety
/// A non-null `ptr` points to `n` valid, initialised `T` alive for `'a`.
pub unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(format!("{what} is a null pointer"));
    }
    // SAFETY: non-null, and per this function's contract `n` valid elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// The mutable array behind `(ptr, n)`, or an error for a null pointer with `n > 0`.
///
/// # Safety
/// A non-null `ptr` points to `n` writable `T` alive for `'a`, not aliased during the call.
pub unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(format!("{what} is a null pointer"));
    }
    // SAFETY: non-null, and per this function's contract `n` writable, unaliased elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A C string argument, `None` for null.
///
/// # Safety
/// A non-null `ptr` points to a NUL-terminated string alive for `'a`.
pub unsafe fn text<'a>(ptr: *const c_char) -> Option<std::borrow::Cow<'a, str>> {
    if ptr.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated per this function's contract.
        Some(unsafe { CStr::from_ptr(ptr) }.to_string_lossy())
    }
}

/// FMI 2's resource location (a `file:` URI) as a folder.
///
/// # Errors
/// Not a `file:` URI, or a host other than `localhost`.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        if r.starts_with('/') {
            r
        } else if let Some(r) = r.strip_prefix("localhost") {
            r
        } else {
            return Err(format!(
                "resource location {uri}: only local file: URIs are supported"
            ));
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else {
        return Err(format!(
            "resource location {uri}: expected a file: URI (file:///path/to/resources)"
        ));
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |c: u8| char::from(c).to_digit(16);
        if bytes[i] == b'%'
            && i + 2 < bytes.len()
            && let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2]))
        {
            out.push(u8::try_from(h * 16 + l).unwrap_or(b'?'));
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out)
        .map_err(|_| format!("resource location {uri}: not UTF-8 after decoding"))?;
    // `file:///C:/x` on Windows.
    let s = if s.len() > 2 && s.as_bytes()[0] == b'/' && s.as_bytes()[2] == b':' {
        s[1..].to_owned()
    } else {
        s
    };
    Ok(PathBuf::from(s))
}
