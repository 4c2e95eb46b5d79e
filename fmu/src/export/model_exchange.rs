//! The model-exchange functions of the FMI 2.0 API, for a model that implements
//! [`ModelExchange`]; exported by [`export_fmi2_model_exchange!`](crate::export_fmi2_model_exchange)
//! beside the common and co-simulation functions. The safety contract is the one of
//! [`crate::export`].
#![allow(clippy::missing_safety_doc)]

use fmi_sys::fmi2::*;

use super::{null_argument, slice_in, slice_out, with_instance};
use crate::instance::Status;
use crate::model::ModelExchange;

fn boolean(b: bool) -> fmi2Boolean {
    if b {
        fmi2True as fmi2Boolean
    } else {
        fmi2False as fmi2Boolean
    }
}

/// `fmi2SetTime`.
pub unsafe fn set_time<M: ModelExchange>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; no other pointer is passed.
    unsafe { with_instance::<M>(c, "fmi2SetTime", |i| i.set_time(time)) }
}

/// `fmi2SetContinuousStates`.
pub unsafe fn set_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = "fmi2SetContinuousStates";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // `x` is NULL (refused unless `nx` is 0) or holds `nx` values.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let x = slice_in(f, "x", x, nx)?;
            i.set_continuous_states(x)
        })
    }
}

/// `fmi2GetContinuousStates`.
pub unsafe fn get_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = "fmi2GetContinuousStates";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // `x` is NULL (refused unless `nx` is 0) or holds `nx` writable values.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let x = slice_out(f, "x", x, nx)?;
            i.get_continuous_states(x)
        })
    }
}

/// `fmi2GetDerivatives`.
pub unsafe fn get_derivatives<M: ModelExchange>(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = "fmi2GetDerivatives";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // `derivatives` is NULL (refused unless `nx` is 0) or holds `nx` writable values.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let dx = slice_out(f, "derivatives", derivatives, nx)?;
            i.get_derivatives(dx)
        })
    }
}

/// `fmi2GetNominalsOfContinuousStates`.
pub unsafe fn get_nominals_of_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = "fmi2GetNominalsOfContinuousStates";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // `x_nominal` is NULL (refused unless `nx` is 0) or holds `nx` writable values.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let out = slice_out(f, "x_nominal", x_nominal, nx)?;
            i.get_nominals(out)
        })
    }
}

/// `fmi2GetEventIndicators`.
pub unsafe fn get_event_indicators<M: ModelExchange>(
    c: fmi2Component,
    event_indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    let f = "fmi2GetEventIndicators";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // `event_indicators` is NULL (refused unless `ni` is 0) or holds `ni` writable values.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let z = slice_out(f, "eventIndicators", event_indicators, ni)?;
            i.get_event_indicators(z)
        })
    }
}

/// `fmi2EnterEventMode`.
pub unsafe fn enter_event_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`.
    unsafe { with_instance::<M>(c, "fmi2EnterEventMode", |i| i.enter_event_mode()) }
}

/// `fmi2NewDiscreteStates`: fills the importer's `fmi2EventInfo`.
pub unsafe fn new_discrete_states<M: ModelExchange>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let f = "fmi2NewDiscreteStates";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // `event_info` is NULL (refused) or the importer's writable struct.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let out = event_info
                .as_mut()
                .ok_or_else(|| null_argument(f, "fmi2eventInfo"))?;
            let e = i.new_discrete_states()?;
            out.newDiscreteStatesNeeded = boolean(e.new_discrete_states_needed);
            out.terminateSimulation = boolean(e.terminate_simulation);
            out.nominalsOfContinuousStatesChanged = boolean(e.nominals_changed);
            out.valuesOfContinuousStatesChanged = boolean(e.values_changed);
            out.nextEventTimeDefined = boolean(e.next_event_time.is_some());
            out.nextEventTime = e.next_event_time.unwrap_or(0.0);
            Ok(Status::Ok)
        })
    }
}

/// `fmi2EnterContinuousTimeMode`.
pub unsafe fn enter_continuous_time_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`.
    unsafe {
        with_instance::<M>(c, "fmi2EnterContinuousTimeMode", |i| {
            i.enter_continuous_time_mode()
        })
    }
}

/// `fmi2CompletedIntegratorStep`.
pub unsafe fn completed_integrator_step<M: ModelExchange>(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2CompletedIntegratorStep";
    // SAFETY: `c` is NULL or a live instance of this library, checked by `with_instance`;
    // the two flags are NULL (refused) or the importer's writable variables.
    unsafe {
        with_instance::<M>(c, f, |i| {
            let event = enter_event_mode
                .as_mut()
                .ok_or_else(|| null_argument(f, "enterEventMode"))?;
            let terminate = terminate_simulation
                .as_mut()
                .ok_or_else(|| null_argument(f, "terminateSimulation"))?;
            let (e, t) = i.completed_integrator_step()?;
            *event = boolean(e);
            *terminate = boolean(t);
            Ok(Status::Ok)
        })
    }
}
