//! FMU state snapshots: `fmi2GetFMUstate`/`fmi2SetFMUstate`/`fmi2FreeFMUstate`, their
//! serialization, and the checks a deserialized state must pass.
//!
//! An instance owns its snapshots and hands out their addresses as `fmi2FMUstate`
//! handles; a handle is only ever a key into that map, so a state of another instance or
//! FMU, a freed state or a stray pointer is refused without being read. A serialized
//! state is JSON: a tag, the model identifier, the GUID, then the snapshot, the model's
//! fields as serde writes them (enumerations as their item values, signals as arrays in the
//! order of their value references).

use std::ffi::c_void;

use scara_models::ranges::TIME;
use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};

use super::ModelState::{self, *};
use super::{allowed, check_table, time_tolerance, validate_model, Instance, Interface, Status};
use crate::error::{FmuError, FmuModelError};
use crate::model::FmuModel;
use crate::variables::{Access, Causality};

/// What `fmi2GetFMUstate` saves and `fmi2SetFMUstate` restores: everything that defines
/// the instance's future, nothing that ties it to a process (logger, name).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "M: FmuModel")]
pub struct Snapshot<M> {
    state: ModelState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    model: M,
}

/// The tag a serialized snapshot starts with, before the model identifier and the GUID.
const SNAPSHOT_MAGIC: &str = "scara-fmu-state-2";

/// The `fmi2FMUstate` the importer holds: the address of a snapshot this instance owns.
/// The instance only compares it with the addresses it handed out; it never reads through
/// it.
pub type StateHandle = *mut c_void;

impl<M: FmuModel> Instance<M> {
    fn take_snapshot(&self) -> Snapshot<M> {
        Snapshot {
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            model: self.model.clone(),
        }
    }

    /// Take ownership of `snapshot`; its address is the handle.
    fn register(&mut self, snapshot: Snapshot<M>) -> StateHandle {
        let mut boxed = Box::new(snapshot);
        let handle: StateHandle = (&mut *boxed as *mut Snapshot<M>).cast();
        self.states.insert(handle.addr(), boxed);
        handle
    }

    fn not_ours(function: &'static str, handle: StateHandle) -> FmuError {
        FmuError::BadArgument {
            function,
            message: format!(
                "FMUstate {handle:p} is not a state of this instance (another instance's or \
                 another FMU's, already freed, or never created)"
            ),
        }
    }

    /// The snapshot behind `handle`, if this instance handed it out and it is not freed.
    fn owned(&self, function: &'static str, handle: StateHandle) -> Result<&Snapshot<M>, FmuError> {
        if handle.is_null() {
            return Err(FmuError::BadArgument {
                function,
                message: "FMUstate is NULL".into(),
            });
        }
        self.states
            .get(&handle.addr())
            .map(|b| &**b)
            .ok_or_else(|| Self::not_ours(function, handle))
    }

    /// `fmi2GetFMUstate`: a new state for a NULL `existing`, else `existing` (one of this
    /// instance's states) overwritten in place.
    pub fn get_fmu_state(&mut self, existing: StateHandle) -> Result<StateHandle, FmuError> {
        let function = "fmi2GetFMUstate";
        self.require(function, allowed::ANY)?;
        let snapshot = self.take_snapshot();
        if existing.is_null() {
            return Ok(self.register(snapshot));
        }
        match self.states.get_mut(&existing.addr()) {
            Some(slot) => {
                **slot = snapshot;
                Ok(existing)
            }
            None => Err(Self::not_ours(function, existing)),
        }
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&mut self, handle: StateHandle) -> Result<Status, FmuError> {
        let function = "fmi2SetFMUstate";
        self.require(function, allowed::ANY)?;
        let s = self.owned(function, handle)?.clone();
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.model = s.model;
        self.outputs_stale = true;
        Ok(Status::Ok)
    }

    /// `fmi2FreeFMUstate`: NULL is ignored; a state not of this instance is refused.
    pub fn free_fmu_state(&mut self, handle: StateHandle) -> Result<Status, FmuError> {
        let function = "fmi2FreeFMUstate";
        self.require(function, allowed::ANY)?;
        if !handle.is_null() && self.states.remove(&handle.addr()).is_none() {
            return Err(Self::not_ours(function, handle));
        }
        Ok(Status::Ok)
    }

    /// `fmi2SerializeFMUstate` (and `fmi2SerializedFMUstateSize`): the tag, the model
    /// identifier, the GUID, then the snapshot, as JSON (self-describing, so the models'
    /// tagged enums survive; `f64` round-trips exactly).
    pub fn serialize(
        &self,
        function: &'static str,
        handle: StateHandle,
    ) -> Result<Vec<u8>, FmuError> {
        self.require(function, allowed::ANY)?;
        let s = self.owned(function, handle)?;
        serde_json::to_vec(&(SNAPSHOT_MAGIC, M::MODEL_IDENTIFIER, self.guid.as_str(), s)).map_err(
            |e| FmuError::BadArgument {
                function,
                message: e.to_string(),
            },
        )
    }

    /// `fmi2DeSerializeFMUstate`: only a state of this model and model description whose
    /// contents pass the same checks as the instance's own (see [`check_snapshot`]) is
    /// accepted, as a new state of this instance.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<StateHandle, FmuError> {
        self.require("fmi2DeSerializeFMUstate", allowed::ANY)?;
        let bad = |message: String| FmuError::BadSnapshot(message);
        // The tag first, so that a state of another model is named as such.
        let (magic, model, guid, _): (String, String, String, IgnoredAny) =
            serde_json::from_slice(bytes)
                .map_err(|e| bad(format!("not a serialized scara-fmu state ({e})")))?;
        if magic != SNAPSHOT_MAGIC {
            return Err(bad(format!(
                "not a serialized scara-fmu state (tag {magic:?}, expected {SNAPSHOT_MAGIC:?})"
            )));
        }
        if model != M::MODEL_IDENTIFIER {
            return Err(bad(format!(
                "a state of {model:?} cannot be restored into {}",
                M::MODEL_IDENTIFIER
            )));
        }
        if guid != self.guid {
            return Err(bad(format!(
                "the state was saved by an FMU with guid {guid}, this one is {}",
                self.guid
            )));
        }
        // Past the header the state is this FMU's; what its contents fail is a refusal.
        let (_, _, _, snapshot): (IgnoredAny, IgnoredAny, IgnoredAny, Snapshot<M>) =
            serde_json::from_slice(bytes).map_err(|e| bad(format!("the state is refused: {e}")))?;
        check_snapshot(&snapshot).map_err(FmuError::RefusedSnapshot)?;
        // A state of the other interface's state machine cannot be continued here.
        let foreign = match self.interface {
            Interface::CoSimulation => matches!(snapshot.state, EventMode | ContinuousTimeMode),
            Interface::ModelExchange => snapshot.state == StepComplete,
        };
        if foreign {
            return Err(bad(format!(
                "a state in {} belongs to the other FMI interface than this {:?} instance",
                snapshot.state.name(),
                self.interface
            )));
        }
        Ok(self.register(snapshot))
    }
}

/// Whether a deserialized snapshot is one this FMU could have reached: times in [`TIME`]
/// and in order; parameters and inputs in range (what setting them guarantees) and, in a
/// state past initialization, valid by [`validate_model`], the very check of
/// `fmi2ExitInitializationMode`; outputs and locals finite; internal states as
/// [`FmuModel::check_state`] requires.
pub fn check_snapshot<M: FmuModel>(s: &Snapshot<M>) -> Result<(), FmuModelError> {
    TIME.check_as("time", s.time)?;
    TIME.check_as("startTime", s.start_time)?;
    if s.time < s.start_time - time_tolerance(s.start_time) {
        return Err(FmuModelError::BeforeStart {
            time: s.time,
            start: s.start_time,
        });
    }
    if let Some(stop) = s.stop_time {
        TIME.check_as("stopTime", stop)?;
        if stop < s.start_time || s.time > stop + time_tolerance(stop) {
            return Err(FmuModelError::AfterStop {
                stop,
                start: s.start_time,
                time: s.time,
            });
        }
    }
    match s.state {
        Instantiated | InitializationMode => check_table(&s.model)?,
        StepComplete | EventMode | ContinuousTimeMode | Terminated | Error => {
            validate_model(&s.model)?
        }
    }
    for v in M::table().variables() {
        if let (Causality::Output | Causality::Local, Access::Real(real)) = (v.causality, &v.access)
        {
            let value = (real.get)(&s.model);
            if !value.is_finite() {
                return Err(FmuModelError::NotFinite {
                    name: v.name,
                    value,
                });
            }
        }
    }
    s.model.check_state(s.time)
}
