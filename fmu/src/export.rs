//! The C boundary: every `fmi2*` function of the FMI 2.0 common and co-simulation API.
//!
//! This is the only module with `unsafe` code. Each function here checks its pointers,
//! builds slices, calls one safe [`Instance`] method inside `catch_unwind`, and maps the
//! result to an `fmi2Status`; an error's message goes to the importer's logger. The
//! [`export_fmi2!`](crate::export_fmi2) macro, expanded once in each cdylib crate, exports
//! them under their standard names and checks every signature against the bindgen type
//! from the FMI 2.0 headers (`const _: fmi2DoStepTYPE = Some(fmi2DoStep);`).
//!
//! Safety contract of every function: the pointers are those the FMI 2.0 standard
//! describes — `c` is NULL or a component returned by `fmi2Instantiate` of this library
//! and not yet freed, arrays hold at least the given number of elements, strings are
//! NUL-terminated. NULL pointers are detected and rejected with `fmi2Error`. An
//! `fmi2FMUstate` need not be valid at all: it is looked up among the instance's own
//! states by its address and never dereferenced, so a state of another FMU, a freed state
//! or a stray pointer is refused with `fmi2Error`.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use fmi_sys::fmi2::*;

use crate::error::FmuError;
use crate::instance::{Instance, LogLevel, LogSink, Status};
use crate::model::FmuModel;
use crate::start_values;

const OK: fmi2Status = fmi2Status_fmi2OK;
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

fn status_of(level: LogLevel) -> fmi2Status {
    match level {
        LogLevel::Info => OK,
        LogLevel::Warning => fmi2Status_fmi2Warning,
        LogLevel::Discard => DISCARD,
        LogLevel::Error => ERROR,
    }
}

/// A C string, or `None` for NULL or invalid UTF-8.
unsafe fn str_arg<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// `n` elements at `p`; NULL is accepted only for `n = 0`.
unsafe fn slice_in<'a, T>(
    function: &'static str,
    what: &str,
    p: *const T,
    n: usize,
) -> Result<&'a [T], FmuError> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(null_argument(function, what))
    } else {
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// `n` writable elements at `p`; NULL is accepted only for `n = 0`.
unsafe fn slice_out<'a, T>(
    function: &'static str,
    what: &str,
    p: *mut T,
    n: usize,
) -> Result<&'a mut [T], FmuError> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(null_argument(function, what))
    } else {
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn null_argument(function: &'static str, what: &str) -> FmuError {
    FmuError::BadArgument {
        function,
        message: format!("{what} is NULL"),
    }
}

/// The message as an FMI logger format string: `%` doubled, NUL removed.
fn c_message(message: &str) -> CString {
    CString::new(message.replace('%', "%%").replace('\0', " ")).unwrap_or_default()
}

/// Send one message through an importer's logger callback.
unsafe fn call_logger(
    logger: unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
    env: fmi2ComponentEnvironment,
    name: &CStr,
    level: LogLevel,
    category: &str,
    message: &str,
) {
    let category = CString::new(category).unwrap_or_default();
    let message = c_message(message);
    unsafe {
        logger(
            env,
            name.as_ptr(),
            status_of(level),
            category.as_ptr(),
            message.as_ptr(),
        )
    };
}

/// Run `body` on the instance behind `c`, catching panics; errors are logged.
unsafe fn with_instance<M: FmuModel>(
    c: fmi2Component,
    function: &'static str,
    body: impl FnOnce(&mut Instance<M>) -> Result<Status, FmuError>,
) -> fmi2Status {
    let Some(instance) = (unsafe { (c as *mut Instance<M>).as_mut() }) else {
        return ERROR;
    };
    if instance.traces_calls() {
        instance.log(LogLevel::Info, function);
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *instance))) {
        Ok(Ok(Status::Ok)) => OK,
        Ok(Ok(Status::Discard)) => DISCARD,
        Ok(Err(e)) => {
            instance.log(LogLevel::Error, &e.one_line());
            ERROR
        }
        Err(_) => {
            instance.fail();
            instance.log(
                LogLevel::Error,
                &format!(
                    "{function}: internal error (panic); the instance is now in the Error state"
                ),
            );
            ERROR
        }
    }
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr().cast()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    fmi2Version.as_ptr().cast()
}

/// `fmi2Instantiate`: NULL on an empty name, a wrong GUID, a type other than
/// co-simulation or an unusable start-value file, each with a logged reason.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let callbacks = unsafe { functions.as_ref() };
        let logger = callbacks.and_then(|f| f.logger.map(|l| (l, f.componentEnvironment)));
        let name = unsafe { str_arg(instance_name) }.unwrap_or("");
        let c_name = CString::new(name).unwrap_or_default();
        let refuse = |message: String| {
            if let Some((log, env)) = logger {
                let message = format!("fmi2Instantiate: {message}");
                unsafe {
                    call_logger(
                        log,
                        env,
                        &c_name,
                        LogLevel::Error,
                        "logStatusError",
                        &message,
                    )
                };
            }
            ptr::null_mut()
        };
        if name.is_empty() {
            return refuse("instanceName must be a non-empty string".into());
        }
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return refuse(format!(
                "{} supports co-simulation only (fmuType = {fmu_type})",
                M::MODEL_IDENTIFIER
            ));
        }
        let model = match start_values::load::<M>(unsafe { str_arg(resource_location) }) {
            Ok(model) => model,
            Err(e) => return refuse(e.one_line()),
        };
        let sink: Option<LogSink> = logger.map(|(log, env)| {
            let c_name = c_name.clone();
            Box::new(
                move |level: LogLevel, category: &str, message: &str| unsafe {
                    call_logger(log, env, &c_name, level, category, message)
                },
            ) as LogSink
        });
        let instance = Instance::new(name, model, sink, logging_on != 0);
        let given = unsafe { str_arg(guid) }.unwrap_or("");
        if given != instance.guid() {
            return refuse(format!(
                "GUID {given:?} does not match this binary's model description {}",
                instance.guid()
            ));
        }
        Box::into_raw(Box::new(instance)).cast()
    }));
    result.unwrap_or(ptr::null_mut())
}

/// `fmi2FreeInstance`.
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(c as *mut Instance<M>) })
        }));
    }
}

/// `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let function = "fmi2SetDebugLogging";
    unsafe {
        with_instance::<M>(c, function, |inst| {
            let pointers = slice_in(function, "categories", categories, n_categories)?;
            let mut names = Vec::with_capacity(pointers.len());
            for p in pointers {
                names.push(str_arg(*p).ok_or_else(|| null_argument(function, "a category"))?);
            }
            inst.set_debug_logging(logging_on != 0, &names)
        })
    }
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode()
        })
    }
}

/// `fmi2ExitInitializationMode`.
pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2ExitInitializationMode", |i| {
            i.exit_initialization_mode()
        })
    }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2Terminate", |i| i.terminate()) }
}

/// `fmi2Reset`.
pub unsafe fn reset<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2Reset", |i| i.reset()) }
}

/// `fmi2GetReal`.
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetReal";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.get_real(
                slice_in(f, "vr", vr, nvr)?,
                slice_out(f, "value", value, nvr)?,
            )
        })
    }
}

/// `fmi2GetInteger`.
pub unsafe fn get_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = "fmi2GetInteger";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.get_integer(
                slice_in(f, "vr", vr, nvr)?,
                slice_out(f, "value", value, nvr)?,
            )
        })
    }
}

/// `fmi2GetBoolean`: this FMU has no Boolean variables.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2GetBoolean";
    unsafe {
        with_instance::<M>(c, f, |i| {
            slice_out(f, "value", value, nvr)?;
            i.get_none(f, slice_in(f, "vr", vr, nvr)?)
        })
    }
}

/// `fmi2GetString`: this FMU has no String variables.
pub unsafe fn get_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = "fmi2GetString";
    unsafe {
        with_instance::<M>(c, f, |i| {
            slice_out(f, "value", value, nvr)?;
            i.get_none(f, slice_in(f, "vr", vr, nvr)?)
        })
    }
}

/// `fmi2SetReal`.
pub unsafe fn set_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetReal";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.set_real(
                slice_in(f, "vr", vr, nvr)?,
                slice_in(f, "value", value, nvr)?,
            )
        })
    }
}

/// `fmi2SetInteger`.
pub unsafe fn set_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let f = "fmi2SetInteger";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.set_integer(
                slice_in(f, "vr", vr, nvr)?,
                slice_in(f, "value", value, nvr)?,
            )
        })
    }
}

/// `fmi2SetBoolean`: this FMU has no Boolean variables.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2SetBoolean";
    unsafe {
        with_instance::<M>(c, f, |i| {
            slice_in(f, "value", value, nvr)?;
            i.set_none(f, slice_in(f, "vr", vr, nvr)?)
        })
    }
}

/// `fmi2SetString`: this FMU has no String variables.
pub unsafe fn set_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetString";
    unsafe {
        with_instance::<M>(c, f, |i| {
            slice_in(f, "value", value, nvr)?;
            i.set_none(f, slice_in(f, "vr", vr, nvr)?)
        })
    }
}

// FMU states. A `fmi2FMUstate` is the address of a snapshot the instance owns (see
// `Instance::get_fmu_state`); these functions pass the importer's pointer to the instance
// as a value to look up and never dereference it, so a state of another instance or
// another FMU, a freed state or garbage is refused without being read. The only pointers
// read or written here are the out-parameters and buffers the standard gives.

/// `fmi2GetFMUstate`: a new state for `*state == NULL`, else `*state` (a state of this
/// instance) overwritten in place.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let f = "fmi2GetFMUstate";
    // SAFETY: `c` is NULL or this library's live instance (the contract above), checked by
    // `with_instance`; the pointers read inside are documented where they are read.
    unsafe {
        with_instance::<M>(c, f, |i| {
            // SAFETY: `state` is NULL (refused) or points to the importer's FMUstate
            // variable, which the standard requires to be valid for reading and writing.
            let slot = state.as_mut().ok_or_else(|| null_argument(f, "FMUstate"))?;
            *slot = i.get_fmu_state(*slot)?;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SetFMUstate`: only a state of this instance is accepted.
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is NULL or this library's live instance, checked by `with_instance`;
    // `state` is only compared with the instance's own states, never read through.
    unsafe { with_instance::<M>(c, "fmi2SetFMUstate", |i| i.set_fmu_state(state)) }
}

/// `fmi2FreeFMUstate`: frees a state of this instance and sets `*state` to NULL.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2FreeFMUstate";
    // SAFETY: as in `get_fmu_state`; `*state` is only compared, never read through.
    unsafe {
        with_instance::<M>(c, f, |i| {
            // SAFETY: `state` is NULL (ignored, as the standard says) or points to the
            // importer's FMUstate variable, valid for reading and writing.
            if let Some(slot) = state.as_mut() {
                i.free_fmu_state(*slot)?;
                *slot = ptr::null_mut();
            } else {
                i.require_any(f)?;
            }
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = "fmi2SerializedFMUstateSize";
    // SAFETY: as in `get_fmu_state`; `state` is only compared, never read through.
    unsafe {
        with_instance::<M>(c, f, |i| {
            // SAFETY: `size` is NULL (refused) or the importer's writable size_t.
            let out = size.as_mut().ok_or_else(|| null_argument(f, "size"))?;
            *out = i.serialize(f, state)?.len();
            Ok(Status::Ok)
        })
    }
}

/// `fmi2SerializeFMUstate`.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = "fmi2SerializeFMUstate";
    // SAFETY: as in `get_fmu_state`; `state` is only compared, never read through.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let data = i.serialize(f, state)?;
            if data.len() > size {
                return Err(FmuError::BadArgument {
                    function: f,
                    message: format!(
                        "size {size} is smaller than the serialized state ({} bytes)",
                        data.len()
                    ),
                });
            }
            // SAFETY: the importer's buffer holds `size` bytes, at least `data.len()`.
            let out = slice_out(f, "serializedState", bytes.cast::<u8>(), data.len())?;
            out.copy_from_slice(&data);
            Ok(Status::Ok)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: a new state of this instance, from bytes that
/// `fmi2SerializeFMUstate` of the same model description wrote and that pass the checks of
/// initialization.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2DeSerializeFMUstate";
    // SAFETY: as in `get_fmu_state`.
    unsafe {
        with_instance::<M>(c, f, |i| {
            // SAFETY: the importer's buffer holds `size` bytes.
            let data = slice_in(f, "serializedState", bytes.cast::<u8>(), size)?;
            // SAFETY: `state` is NULL (refused) or the importer's writable FMUstate.
            let slot = state.as_mut().ok_or_else(|| null_argument(f, "FMUstate"))?;
            *slot = i.deserialize(data)?;
            Ok(Status::Ok)
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided.
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi2Component,
    _unknowns: *const fmi2ValueReference,
    _n_unknown: usize,
    _knowns: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let function = "fmi2GetDirectionalDerivative";
    unsafe {
        with_instance::<M>(c, function, |i| {
            i.require_any(function)?;
            Err(FmuError::Unsupported {
                function,
                capability: "providesDirectionalDerivative",
            })
        })
    }
}

/// `fmi2SetRealInputDerivatives`: not provided.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let function = "fmi2SetRealInputDerivatives";
    unsafe {
        with_instance::<M>(c, function, |i| {
            i.require_any(function)?;
            Err(FmuError::Unsupported {
                function,
                capability: "canInterpolateInputs",
            })
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not provided.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let function = "fmi2GetRealOutputDerivatives";
    unsafe {
        with_instance::<M>(c, function, |i| {
            i.require_any(function)?;
            Err(FmuError::Unsupported {
                function,
                capability: "maxOutputDerivativeOrder > 0",
            })
        })
    }
}

/// `fmi2DoStep`.
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2DoStep", |i| i.do_step(t, h)) }
}

/// `fmi2CancelStep`: steps are synchronous, so there is never one to cancel.
pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    let function = "fmi2CancelStep";
    unsafe {
        with_instance::<M>(c, function, |i| {
            i.require_any(function)?;
            Err(FmuError::Unsupported {
                function,
                capability: "canRunAsynchronuously",
            })
        })
    }
}

fn discard(inst: &Instance<impl FmuModel>, function: &'static str, kind: fmi2StatusKind) -> Status {
    inst.log(
        LogLevel::Discard,
        &format!("{function}: no status of kind {kind} (fmi2DoStep never returns fmi2Pending)"),
    );
    Status::Discard
}

/// `fmi2GetStatus`: nothing to report (no asynchronous steps).
pub unsafe fn get_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let f = "fmi2GetStatus";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.require_status(f)?;
            value.as_mut().ok_or_else(|| null_argument(f, "value"))?;
            Ok(discard(i, f, kind))
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
pub unsafe fn get_real_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetRealStatus";
    unsafe {
        with_instance::<M>(c, f, |i| {
            let out = value.as_mut().ok_or_else(|| null_argument(f, "value"))?;
            if kind == fmi2StatusKind_fmi2LastSuccessfulTime {
                *out = i.last_successful_time()?;
                Ok(Status::Ok)
            } else {
                i.require_status(f)?;
                Ok(discard(i, f, kind))
            }
        })
    }
}

/// `fmi2GetIntegerStatus`: nothing to report.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = "fmi2GetIntegerStatus";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.require_status(f)?;
            value.as_mut().ok_or_else(|| null_argument(f, "value"))?;
            Ok(discard(i, f, kind))
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is always false (the FMU never asks to stop).
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2GetBooleanStatus";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.require_status(f)?;
            let out = value.as_mut().ok_or_else(|| null_argument(f, "value"))?;
            if kind == fmi2StatusKind_fmi2Terminated {
                *out = fmi2False as fmi2Boolean;
                Ok(Status::Ok)
            } else {
                Ok(discard(i, f, kind))
            }
        })
    }
}

/// `fmi2GetStringStatus`: nothing to report.
pub unsafe fn get_string_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = "fmi2GetStringStatus";
    unsafe {
        with_instance::<M>(c, f, |i| {
            i.require_status(f)?;
            value.as_mut().ok_or_else(|| null_argument(f, "value"))?;
            Ok(discard(i, f, kind))
        })
    }
}

/// One exported function: `#[no_mangle]`, forwarding to its generic implementation, with
/// its signature checked against the bindgen type.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_export {
    ($name:ident : $ty:ident ( $($arg:ident : $argty:ty),* ) -> $ret:ty = $imp:expr) => {
        #[doc = concat!("`", stringify!($name), "` of the FMI 2.0 standard; see `scara_fmu::export`.")]
        #[allow(unsafe_code, clippy::missing_safety_doc)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name($($arg: $argty),*) -> $ret {
            // SAFETY: the importer passes pointers as the FMI 2.0 standard requires
            // (see the safety contract in `scara_fmu::export`).
            #[allow(unsafe_code)]
            unsafe {
                $imp($($arg),*)
            }
        }
        const _: $crate::sys::$ty = Some($name);
    };
}

/// Export every `fmi2*` function of the FMI 2.0 common and co-simulation API for the model
/// type `$model` (an [`FmuModel`]). Expand it once, at the root of a cdylib crate whose
/// library is named after the model's identifier.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        use $crate::sys::{
            fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate,
            fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, fmi2Type,
            fmi2ValueReference,
        };
        use $crate::export as imp;

        $crate::__fmi2_export!(fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE() -> *const ::std::os::raw::c_char = imp::get_types_platform);
        $crate::__fmi2_export!(fmi2GetVersion: fmi2GetVersionTYPE() -> *const ::std::os::raw::c_char = imp::get_version);
        $crate::__fmi2_export!(fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE(c: fmi2Component, logging_on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status = imp::set_debug_logging::<$model>);
        $crate::__fmi2_export!(fmi2Instantiate: fmi2InstantiateTYPE(name: fmi2String, kind: fmi2Type, guid: fmi2String, resources: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging_on: fmi2Boolean) -> fmi2Component = imp::instantiate::<$model>);

        /// `fmi2FreeInstance` of the FMI 2.0 standard; see `scara_fmu::export`.
        #[allow(unsafe_code, clippy::missing_safety_doc)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
            // SAFETY: `c` is NULL or came from this library's fmi2Instantiate.
            #[allow(unsafe_code)]
            unsafe {
                imp::free_instance::<$model>(c)
            }
        }
        const _: $crate::sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);

        $crate::__fmi2_export!(fmi2SetupExperiment: fmi2SetupExperimentTYPE(c: fmi2Component, tolerance_defined: fmi2Boolean, tolerance: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status = imp::setup_experiment::<$model>);
        $crate::__fmi2_export!(fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE(c: fmi2Component) -> fmi2Status = imp::enter_initialization_mode::<$model>);
        $crate::__fmi2_export!(fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE(c: fmi2Component) -> fmi2Status = imp::exit_initialization_mode::<$model>);
        $crate::__fmi2_export!(fmi2Terminate: fmi2TerminateTYPE(c: fmi2Component) -> fmi2Status = imp::terminate::<$model>);
        $crate::__fmi2_export!(fmi2Reset: fmi2ResetTYPE(c: fmi2Component) -> fmi2Status = imp::reset::<$model>);
        $crate::__fmi2_export!(fmi2GetReal: fmi2GetRealTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status = imp::get_real::<$model>);
        $crate::__fmi2_export!(fmi2GetInteger: fmi2GetIntegerTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status = imp::get_integer::<$model>);
        $crate::__fmi2_export!(fmi2GetBoolean: fmi2GetBooleanTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status = imp::get_boolean::<$model>);
        $crate::__fmi2_export!(fmi2GetString: fmi2GetStringTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status = imp::get_string::<$model>);
        $crate::__fmi2_export!(fmi2SetReal: fmi2SetRealTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status = imp::set_real::<$model>);
        $crate::__fmi2_export!(fmi2SetInteger: fmi2SetIntegerTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status = imp::set_integer::<$model>);
        $crate::__fmi2_export!(fmi2SetBoolean: fmi2SetBooleanTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status = imp::set_boolean::<$model>);
        $crate::__fmi2_export!(fmi2SetString: fmi2SetStringTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status = imp::set_string::<$model>);
        $crate::__fmi2_export!(fmi2GetFMUstate: fmi2GetFMUstateTYPE(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status = imp::get_fmu_state::<$model>);
        $crate::__fmi2_export!(fmi2SetFMUstate: fmi2SetFMUstateTYPE(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status = imp::set_fmu_state::<$model>);
        $crate::__fmi2_export!(fmi2FreeFMUstate: fmi2FreeFMUstateTYPE(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status = imp::free_fmu_state::<$model>);
        $crate::__fmi2_export!(fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status = imp::serialized_fmu_state_size::<$model>);
        $crate::__fmi2_export!(fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE(c: fmi2Component, state: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) -> fmi2Status = imp::serialize_fmu_state::<$model>);
        $crate::__fmi2_export!(fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE(c: fmi2Component, bytes: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate) -> fmi2Status = imp::deserialize_fmu_state::<$model>);
        $crate::__fmi2_export!(fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE(c: fmi2Component, unknowns: *const fmi2ValueReference, n_unknown: usize, knowns: *const fmi2ValueReference, n_known: usize, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status = imp::get_directional_derivative::<$model>);
        $crate::__fmi2_export!(fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) -> fmi2Status = imp::set_real_input_derivatives::<$model>);
        $crate::__fmi2_export!(fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) -> fmi2Status = imp::get_real_output_derivatives::<$model>);
        $crate::__fmi2_export!(fmi2DoStep: fmi2DoStepTYPE(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_set_prior: fmi2Boolean) -> fmi2Status = imp::do_step::<$model>);
        $crate::__fmi2_export!(fmi2CancelStep: fmi2CancelStepTYPE(c: fmi2Component) -> fmi2Status = imp::cancel_step::<$model>);
        $crate::__fmi2_export!(fmi2GetStatus: fmi2GetStatusTYPE(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status = imp::get_status::<$model>);
        $crate::__fmi2_export!(fmi2GetRealStatus: fmi2GetRealStatusTYPE(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status = imp::get_real_status::<$model>);
        $crate::__fmi2_export!(fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status = imp::get_integer_status::<$model>);
        $crate::__fmi2_export!(fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status = imp::get_boolean_status::<$model>);
        $crate::__fmi2_export!(fmi2GetStringStatus: fmi2GetStringStatusTYPE(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status = imp::get_string_status::<$model>);
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model whose step panics, to show that the panic stays inside the FMU.
    #[derive(Clone, serde::Serialize, serde::Deserialize)]
    struct Panicky {
        x: f64,
    }

    static PANICKY: [crate::variables::Variable<Panicky>; 1] = [crate::variables::output(
        "x",
        crate::variables::Causality::Output,
        crate::variables::Unit::One,
        crate::variables::Variability::Discrete,
        "A value",
        |m| m.x,
    )];

    impl FmuModel for Panicky {
        const MODEL_IDENTIFIER: &'static str = "Panicky";
        const DESCRIPTION: &'static str = "Panics in its step";
        const DIRECT_FEEDTHROUGH: bool = false;
        fn table() -> crate::variables::Table<Self> {
            crate::variables::Table::new(&PANICKY)
        }
        fn with_defaults() -> Self {
            Panicky { x: 1.0 }
        }
        fn validate(&self) -> Result<(), crate::FmuModelError> {
            Ok(())
        }
        fn start(&mut self, _: f64) {}
        fn do_step(&mut self, _: f64, _: f64) -> Result<(), crate::FmuModelError> {
            panic!("a bug in the model");
        }
    }

    #[test]
    fn a_panic_in_the_model_is_an_error_and_the_instance_is_in_the_error_state() {
        let guid = CString::new(crate::description::guid(&Panicky::with_defaults())).unwrap();
        let name = CString::new("panicky").unwrap();
        unsafe {
            let c = instantiate::<Panicky>(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                ptr::null(),
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!(setup_experiment::<Panicky>(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(enter_initialization_mode::<Panicky>(c), OK);
            assert_eq!(exit_initialization_mode::<Panicky>(c), OK);
            assert_eq!(do_step::<Panicky>(c, 0.0, 1e-3, 0), ERROR);
            assert_eq!(
                (*(c as *mut Instance<Panicky>)).state(),
                crate::instance::ModelState::Error
            );
            // In the error state only inspection, reset and free remain.
            assert_eq!(do_step::<Panicky>(c, 0.0, 1e-3, 0), ERROR);
            let (vr, mut x) = (0u32, 0.0);
            assert_eq!(get_real::<Panicky>(c, &vr, 1, &mut x), OK);
            assert_eq!(x, 1.0);
            assert_eq!(reset::<Panicky>(c), OK);
            free_instance::<Panicky>(c);
        }
    }

    #[test]
    fn log_messages_cannot_inject_formats() {
        assert_eq!(c_message("100% done\0").to_str().unwrap(), "100%% done ");
    }
}
