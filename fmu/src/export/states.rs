//! The FMU-state functions. A `fmi2FMUstate` is the address of a snapshot the instance
//! owns (see `Instance::get_fmu_state`); these functions pass the importer's pointer to
//! the instance as a value to look up and never dereference it, so a state of another
//! instance or another FMU, a freed state or garbage is refused without being read. The
//! only pointers read or written here are the out-parameters and buffers the standard
//! gives. The safety contract is the one of [`crate::export`].
#![allow(clippy::missing_safety_doc)]

use std::ptr;

use fmi_sys::fmi2::*;

use super::{null_argument, slice_in, slice_out, with_instance};
use crate::error::FmuError;
use crate::instance::Status;
use crate::model::FmuModel;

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
