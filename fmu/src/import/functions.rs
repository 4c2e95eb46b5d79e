//! The FMI 2.0 functions an importer calls, as one table of function pointers: resolved by
//! name in an FMU's shared library ([`Fmi2Functions::load`], for
//! [`FmuArchive`](super::FmuArchive)), or filled from a crate that exports them in process
//! (the FMU crates' boundary tests, `fmu/testing/harness.rs`). Each field's type is the one
//! of the standard's header (bindgen's `fmi2…TYPE`, without its `Option`), so either way
//! every signature is checked by the compiler.

use crate::sys::*;

/// The function type inside a bindgen `Option<unsafe extern "C" fn …>` alias.
pub trait FunctionType {
    /// The function pointer type.
    type Fn;
}

impl<F> FunctionType for Option<F> {
    type Fn = F;
}

/// The function pointer of the bindgen alias `T`.
pub type Function<T> = <T as FunctionType>::Fn;

/// The `fmi2*` functions of one FMU that this crate's importer and tests call.
#[derive(Clone, Copy)]
pub struct Fmi2Functions {
    /// `fmi2Instantiate`.
    pub instantiate: Function<fmi2InstantiateTYPE>,
    /// `fmi2FreeInstance`.
    pub free: Function<fmi2FreeInstanceTYPE>,
    /// `fmi2SetDebugLogging`.
    pub set_debug_logging: Function<fmi2SetDebugLoggingTYPE>,
    /// `fmi2SetupExperiment`.
    pub setup: Function<fmi2SetupExperimentTYPE>,
    /// `fmi2EnterInitializationMode`.
    pub enter: Function<fmi2EnterInitializationModeTYPE>,
    /// `fmi2ExitInitializationMode`.
    pub exit: Function<fmi2ExitInitializationModeTYPE>,
    /// `fmi2Terminate`.
    pub terminate: Function<fmi2TerminateTYPE>,
    /// `fmi2Reset`.
    pub reset: Function<fmi2ResetTYPE>,
    /// `fmi2GetReal`.
    pub get_real: Function<fmi2GetRealTYPE>,
    /// `fmi2SetReal`.
    pub set_real: Function<fmi2SetRealTYPE>,
    /// `fmi2GetInteger`.
    pub get_integer: Function<fmi2GetIntegerTYPE>,
    /// `fmi2SetInteger`.
    pub set_integer: Function<fmi2SetIntegerTYPE>,
    /// `fmi2GetBoolean`.
    pub get_boolean: Function<fmi2GetBooleanTYPE>,
    /// `fmi2DoStep`.
    pub do_step: Function<fmi2DoStepTYPE>,
    /// `fmi2GetFMUstate`.
    pub get_state: Function<fmi2GetFMUstateTYPE>,
    /// `fmi2SetFMUstate`.
    pub set_state: Function<fmi2SetFMUstateTYPE>,
    /// `fmi2FreeFMUstate`.
    pub free_state: Function<fmi2FreeFMUstateTYPE>,
    /// `fmi2SerializedFMUstateSize`.
    pub state_size: Function<fmi2SerializedFMUstateSizeTYPE>,
    /// `fmi2SerializeFMUstate`.
    pub serialize: Function<fmi2SerializeFMUstateTYPE>,
    /// `fmi2DeSerializeFMUstate`.
    pub deserialize: Function<fmi2DeSerializeFMUstateTYPE>,
    /// `fmi2GetRealStatus`.
    pub get_real_status: Function<fmi2GetRealStatusTYPE>,
    /// `fmi2GetDirectionalDerivative`.
    pub directional: Function<fmi2GetDirectionalDerivativeTYPE>,
    /// `fmi2CancelStep`.
    pub cancel_step: Function<fmi2CancelStepTYPE>,
}

impl Fmi2Functions {
    /// Resolve every function in `library` by its standard name; the error names the
    /// first one missing.
    pub fn load(library: &libloading::Library) -> Result<Self, String> {
        macro_rules! symbol {
            ($ty:ty, $name:literal) => {{
                let name = concat!($name, "\0").as_bytes();
                // SAFETY: a library that exports this FMI 2.0 name exports it with the
                // type of the standard's header, which `$ty` is.
                let f = unsafe { library.get::<$ty>(name) };
                let f = f.map_err(|e| format!("{}: {e}", $name))?;
                (*f).ok_or_else(|| format!("{} is null", $name))?
            }};
        }
        Ok(Self {
            instantiate: symbol!(fmi2InstantiateTYPE, "fmi2Instantiate"),
            free: symbol!(fmi2FreeInstanceTYPE, "fmi2FreeInstance"),
            set_debug_logging: symbol!(fmi2SetDebugLoggingTYPE, "fmi2SetDebugLogging"),
            setup: symbol!(fmi2SetupExperimentTYPE, "fmi2SetupExperiment"),
            enter: symbol!(
                fmi2EnterInitializationModeTYPE,
                "fmi2EnterInitializationMode"
            ),
            exit: symbol!(fmi2ExitInitializationModeTYPE, "fmi2ExitInitializationMode"),
            terminate: symbol!(fmi2TerminateTYPE, "fmi2Terminate"),
            reset: symbol!(fmi2ResetTYPE, "fmi2Reset"),
            get_real: symbol!(fmi2GetRealTYPE, "fmi2GetReal"),
            set_real: symbol!(fmi2SetRealTYPE, "fmi2SetReal"),
            get_integer: symbol!(fmi2GetIntegerTYPE, "fmi2GetInteger"),
            set_integer: symbol!(fmi2SetIntegerTYPE, "fmi2SetInteger"),
            get_boolean: symbol!(fmi2GetBooleanTYPE, "fmi2GetBoolean"),
            do_step: symbol!(fmi2DoStepTYPE, "fmi2DoStep"),
            get_state: symbol!(fmi2GetFMUstateTYPE, "fmi2GetFMUstate"),
            set_state: symbol!(fmi2SetFMUstateTYPE, "fmi2SetFMUstate"),
            free_state: symbol!(fmi2FreeFMUstateTYPE, "fmi2FreeFMUstate"),
            state_size: symbol!(fmi2SerializedFMUstateSizeTYPE, "fmi2SerializedFMUstateSize"),
            serialize: symbol!(fmi2SerializeFMUstateTYPE, "fmi2SerializeFMUstate"),
            deserialize: symbol!(fmi2DeSerializeFMUstateTYPE, "fmi2DeSerializeFMUstate"),
            get_real_status: symbol!(fmi2GetRealStatusTYPE, "fmi2GetRealStatus"),
            directional: symbol!(
                fmi2GetDirectionalDerivativeTYPE,
                "fmi2GetDirectionalDerivative"
            ),
            cancel_step: symbol!(fmi2CancelStepTYPE, "fmi2CancelStep"),
        })
    }
}

/// The [`Fmi2Functions`] of a crate that exports them with
/// [`export_fmi2!`](crate::export_fmi2), linked in process: `fmi2_functions!(ScaraPlant)`.
#[macro_export]
macro_rules! fmi2_functions {
    ($krate:ident) => {
        $crate::import::Fmi2Functions {
            instantiate: $krate::fmi2Instantiate,
            free: $krate::fmi2FreeInstance,
            set_debug_logging: $krate::fmi2SetDebugLogging,
            setup: $krate::fmi2SetupExperiment,
            enter: $krate::fmi2EnterInitializationMode,
            exit: $krate::fmi2ExitInitializationMode,
            terminate: $krate::fmi2Terminate,
            reset: $krate::fmi2Reset,
            get_real: $krate::fmi2GetReal,
            set_real: $krate::fmi2SetReal,
            get_integer: $krate::fmi2GetInteger,
            set_integer: $krate::fmi2SetInteger,
            get_boolean: $krate::fmi2GetBoolean,
            do_step: $krate::fmi2DoStep,
            get_state: $krate::fmi2GetFMUstate,
            set_state: $krate::fmi2SetFMUstate,
            free_state: $krate::fmi2FreeFMUstate,
            state_size: $krate::fmi2SerializedFMUstateSize,
            serialize: $krate::fmi2SerializeFMUstate,
            deserialize: $krate::fmi2DeSerializeFMUstate,
            get_real_status: $krate::fmi2GetRealStatus,
            directional: $krate::fmi2GetDirectionalDerivative,
            cancel_step: $krate::fmi2CancelStep,
        }
    };
}
