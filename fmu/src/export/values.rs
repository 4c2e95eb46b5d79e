//! The getters and setters `fmi2Get*`/`fmi2Set*`: the slices the importer passes, checked
//! and handed to the instance, which looks every value reference up in the model's
//! variable table. The safety contract is the one of [`crate::export`].
#![allow(clippy::missing_safety_doc)]

use fmi_sys::fmi2::*;

use super::{slice_in, slice_out, with_instance};
use crate::model::FmuModel;

/// `fmi2GetReal`.
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetReal";
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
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
    // SAFETY: `c` is NULL or a live instance of this library (the module's contract), which
    // `with_instance` checks; `vr` and `value` are NULL or hold `nvr` elements, as the
    // standard requires (`slice_in`/`slice_out` refuse NULL unless `nvr` = 0).
    unsafe {
        with_instance::<M>(c, f, |i| {
            slice_in(f, "value", value, nvr)?;
            i.set_none(f, slice_in(f, "vr", vr, nvr)?)
        })
    }
}
