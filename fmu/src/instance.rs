//! One FMU instance, in safe Rust: the FMI 2.0 co-simulation state machine, get/set through
//! the variable table, communication steps, and FMU state snapshots. The C boundary
//! (`export`) only checks pointers, builds slices and calls these methods.
//!
//! What the instance guarantees, whatever the calls: every parameter and input stays in
//! its range (`fmi2SetReal`, the start-value file and restored states are checked against
//! the table), the parameters pass the model's validation before the first step (and in
//! every restored state past initialization), a step takes bounded work (the model's
//! [`FmuModel::check_step`], and time within [`TIME`]), and `fmi2GetReal` never returns
//! `fmi2OK` with a value that is not finite: a step or an output that is not finite is
//! `fmi2Error`, and the instance then refuses steps until `fmi2Reset` (or `fmi2SetFMUstate`
//! to a good state).

use std::collections::HashMap;
use std::ffi::c_void;

use scara_models::ranges::{short, TIME};
use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};

use crate::description;
use crate::error::FmuError;
use crate::model::FmuModel;
use crate::variables::{Access, Causality, Variable};

/// The states of the FMI 2.0 co-simulation state machine that this FMU can be in
/// (`fmi2DoStep` is synchronous, so there is no step-in-progress state).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModelState {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Ready for the next `fmi2DoStep`.
    StepComplete,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a step failed: only get, reset, free and state functions remain.
    Error,
}

impl ModelState {
    /// The state's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            ModelState::Instantiated => "Instantiated",
            ModelState::InitializationMode => "InitializationMode",
            ModelState::StepComplete => "StepComplete",
            ModelState::Terminated => "Terminated",
            ModelState::Error => "Error",
        }
    }
}

use ModelState::*;

/// The states in which each group of functions may be called (FMI 2.0 section 4.2.4).
mod allowed {
    use super::ModelState::{self, *};
    pub const SETUP: &[ModelState] = &[Instantiated];
    pub const ENTER_INIT: &[ModelState] = &[Instantiated];
    pub const EXIT_INIT: &[ModelState] = &[InitializationMode];
    pub const TERMINATE: &[ModelState] = &[StepComplete];
    pub const GET: &[ModelState] = &[InitializationMode, StepComplete, Terminated, Error];
    pub const SET: &[ModelState] = &[Instantiated, InitializationMode, StepComplete];
    pub const DO_STEP: &[ModelState] = &[StepComplete];
    pub const STATUS: &[ModelState] = &[StepComplete, Terminated];
    pub const ANY: &[ModelState] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        Terminated,
        Error,
    ];
}

/// Severity of a log message, mapped onto `fmi2Status` by the boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// Trace of a call (`fmi2OK`).
    Info,
    /// `fmi2Warning`.
    Warning,
    /// `fmi2Discard`.
    Discard,
    /// `fmi2Error`.
    Error,
}

/// The log categories declared in `modelDescription.xml`, with whether they are on after
/// instantiation with `loggingOn = false`.
pub const LOG_CATEGORIES: [(&str, &str, bool); 4] = [
    (
        "logStatusError",
        "Why a call returned fmi2Error (on unless switched off)",
        true,
    ),
    ("logStatusWarning", "Why a call returned fmi2Warning", true),
    ("logStatusDiscard", "Why a call returned fmi2Discard", true),
    ("logCalls", "Every FMI call with its arguments", false),
];

fn category_of(level: LogLevel) -> usize {
    match level {
        LogLevel::Error => 0,
        LogLevel::Warning => 1,
        LogLevel::Discard => 2,
        LogLevel::Info => 3,
    }
}

/// Where log messages go: the importer's logger callback, wrapped by the boundary.
pub type LogSink = Box<dyn Fn(LogLevel, &str, &str)>;

/// A non-error outcome of a call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Discard`: the request cannot be answered, nothing went wrong.
    Discard,
}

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

/// One instance of a model.
pub struct Instance<M: FmuModel> {
    name: String,
    guid: String,
    log: Option<LogSink>,
    categories: [bool; LOG_CATEGORIES.len()],
    state: ModelState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// The model as instantiated, for `fmi2Reset`.
    initial: M,
    model: M,
    outputs_stale: bool,
    /// The FMU states handed out and not yet freed, by address. Owning them here means a
    /// handle is only ever a key: one this instance did not hand out (another FMU's, a
    /// freed one, garbage) is not found and refused, and nothing is read through it.
    states: HashMap<usize, Box<Snapshot<M>>>,
}

/// Relative tolerance on communication points and the stop time.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

impl<M: FmuModel> Instance<M> {
    /// A new instance named `name`, its parameters at `model`'s values (the defaults, or
    /// the start values shipped in the FMU's resources).
    pub fn new(name: &str, model: M, log: Option<LogSink>, logging_on: bool) -> Self {
        let mut categories = LOG_CATEGORIES.map(|(_, _, on)| on);
        if logging_on {
            categories = [true; LOG_CATEGORIES.len()];
        }
        let guid = description::guid(&model);
        let mut model = model;
        model.start(0.0);
        Self {
            name: name.to_owned(),
            guid,
            log,
            categories,
            state: Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            initial: model.clone(),
            model,
            outputs_stale: true,
            states: HashMap::new(),
        }
    }

    /// The GUID of this instance's model description.
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The state-machine state.
    pub fn state(&self) -> ModelState {
        self.state
    }

    /// Current time (s): where the last step ended.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The model, read-only (tests, benchmarks).
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Send a message to the logger if its category is on.
    pub fn log(&self, level: LogLevel, message: &str) {
        let (category, _, _) = LOG_CATEGORIES[category_of(level)];
        if let (Some(log), true) = (&self.log, self.categories[category_of(level)]) {
            log(level, category, message);
        }
    }

    /// Whether calls are traced (so the boundary can skip formatting otherwise).
    pub fn traces_calls(&self) -> bool {
        self.log.is_some() && self.categories[category_of(LogLevel::Info)]
    }

    /// Put the instance into the error state (after a failed step or a caught panic).
    pub fn fail(&mut self) {
        self.state = Error;
    }

    fn require(&self, function: &'static str, states: &[ModelState]) -> Result<(), FmuError> {
        if states.contains(&self.state) {
            Ok(())
        } else {
            Err(FmuError::IllegalCall {
                function,
                state: self.state.name(),
            })
        }
    }

    /// `fmi2SetDebugLogging`: switch `categories` (all when empty) on or off.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<Status, FmuError> {
        self.require("fmi2SetDebugLogging", allowed::ANY)?;
        if categories.is_empty() {
            self.categories = [on; LOG_CATEGORIES.len()];
            return Ok(Status::Ok);
        }
        let mut indices = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(name, _, _)| name == c) {
                Some(i) => indices.push(i),
                None => {
                    return Err(FmuError::BadArgument {
                        function: "fmi2SetDebugLogging",
                        message: format!("unknown log category {c:?}"),
                    })
                }
            }
        }
        for i in indices {
            self.categories[i] = on;
        }
        Ok(Status::Ok)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<Status, FmuError> {
        let function = "fmi2SetupExperiment";
        self.require(function, allowed::SETUP)?;
        if !TIME.contains(start) {
            return Err(FmuError::BadArgument {
                function,
                message: format!(
                    "startTime {} s is outside the time range {}",
                    short(start),
                    TIME.describe()
                ),
            });
        }
        if let Some(stop) = stop {
            if !(TIME.contains(stop) && stop >= start) {
                return Err(FmuError::BadArgument {
                    function,
                    message: format!(
                        "stopTime {} s is not a time in {} at or after startTime {} s",
                        short(stop),
                        TIME.describe(),
                        short(start)
                    ),
                });
            }
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        self.model.start(start);
        self.outputs_stale = true;
        Ok(Status::Ok)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<Status, FmuError> {
        self.require("fmi2EnterInitializationMode", allowed::ENTER_INIT)?;
        self.state = InitializationMode;
        Ok(Status::Ok)
    }

    /// `fmi2ExitInitializationMode`: the parameters are checked here, by
    /// [`validate_model`], as in every restored state past initialization.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, FmuError> {
        let function = "fmi2ExitInitializationMode";
        self.require(function, allowed::EXIT_INIT)?;
        validate_model(&self.model).map_err(|message| FmuError::Model { function, message })?;
        self.model.start(self.start_time);
        self.time = self.start_time;
        self.outputs_stale = true;
        self.state = StepComplete;
        Ok(Status::Ok)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<Status, FmuError> {
        self.require("fmi2Terminate", allowed::TERMINATE)?;
        self.state = Terminated;
        Ok(Status::Ok)
    }

    /// `fmi2Reset`: back to the state right after `fmi2Instantiate`, time included.
    pub fn reset(&mut self) -> Result<Status, FmuError> {
        self.require("fmi2Reset", allowed::ANY)?;
        self.model = self.initial.clone();
        self.state = Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.outputs_stale = true;
        Ok(Status::Ok)
    }

    fn variable(
        function: &'static str,
        vr: u32,
        expected: &'static str,
    ) -> Result<&'static Variable<M>, FmuError> {
        let v = M::variables()
            .get(vr as usize)
            .ok_or(FmuError::UnknownReference {
                function,
                vr,
                expected: None,
            })?;
        if v.type_name() != expected {
            return Err(FmuError::UnknownReference {
                function,
                vr,
                expected: Some(expected),
            });
        }
        Ok(v)
    }

    /// Recompute the outputs if inputs or states changed; outputs that are not finite put
    /// the instance into the error state.
    fn refresh(&mut self, function: &'static str) -> Result<(), FmuError> {
        if self.outputs_stale {
            if let Err(message) = self.model.update_outputs() {
                self.state = Error;
                return Err(FmuError::Model { function, message });
            }
            self.outputs_stale = false;
        }
        Ok(())
    }

    /// `fmi2GetReal`. A value that is not finite is never returned with `fmi2OK`: it is
    /// an error, and puts the instance into the error state.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Status, FmuError> {
        let function = "fmi2GetReal";
        self.require(function, allowed::GET)?;
        self.refresh(function)?;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let v = Self::variable(function, *vr, "Real")?;
            match v.access {
                Access::Real { get, .. } => *value = get(&self.model),
                Access::Enumeration { .. } => unreachable!("type checked above"),
            }
            if !value.is_finite() {
                self.state = Error;
                return Err(FmuError::Model {
                    function,
                    message: format!(
                        "{} = {} is not finite; the instance is now in the Error state",
                        v.name,
                        short(*value)
                    ),
                });
            }
        }
        Ok(Status::Ok)
    }

    /// `fmi2GetInteger`: the enumerations.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<Status, FmuError> {
        let function = "fmi2GetInteger";
        self.require(function, allowed::GET)?;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            match Self::variable(function, *vr, "Enumeration")?.access {
                Access::Enumeration { get, .. } => *value = get(&self.model),
                Access::Real { .. } => unreachable!("type checked above"),
            }
        }
        Ok(Status::Ok)
    }

    /// Types this model has no variable of (Boolean, String): only an empty request works.
    pub fn get_none(&self, function: &'static str, vrs: &[u32]) -> Result<Status, FmuError> {
        self.require(function, allowed::GET)?;
        Self::no_variables(function, vrs)
    }

    /// [`Instance::get_none`] for the setters.
    pub fn set_none(&self, function: &'static str, vrs: &[u32]) -> Result<Status, FmuError> {
        self.require(function, allowed::SET)?;
        Self::no_variables(function, vrs)
    }

    fn no_variables(function: &'static str, vrs: &[u32]) -> Result<Status, FmuError> {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => Err(FmuError::UnknownReference {
                function,
                vr,
                expected: None,
            }),
        }
    }

    /// Whether `v` may be set in the current state.
    fn check_settable(&self, function: &'static str, v: &Variable<M>) -> Result<(), FmuError> {
        let reason = match (v.causality, self.state) {
            (Causality::Output | Causality::Local, _) => Some("it is computed by the FMU"),
            (Causality::Parameter, StepComplete) => {
                Some("it is a fixed parameter and initialization has ended")
            }
            _ => None,
        };
        match reason {
            Some(reason) => Err(FmuError::NotSettable {
                function,
                name: v.name,
                reason,
            }),
            None => Ok(()),
        }
    }

    fn after_set(&mut self) {
        if matches!(self.state, Instantiated | InitializationMode) {
            self.model.start(self.start_time);
        }
        self.outputs_stale = true;
    }

    /// `fmi2SetReal`: all values are checked before any is applied.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, FmuError> {
        let function = "fmi2SetReal";
        self.require(function, allowed::SET)?;
        let mut setters = Vec::with_capacity(vrs.len());
        for (vr, value) in vrs.iter().zip(values) {
            let v = Self::variable(function, *vr, "Real")?;
            self.check_settable(function, v)?;
            match &v.access {
                Access::Real {
                    set: Some(set),
                    range: Some(range),
                    ..
                } => {
                    // One comparison pair on the way of a good value (a range refuses NaN).
                    if !range.contains(*value) {
                        return Err(if value.is_finite() {
                            FmuError::Model {
                                function,
                                message: range
                                    .check_as(v.name, *value)
                                    .err()
                                    .map(|e| e.to_string())
                                    .unwrap_or_default(),
                            }
                        } else {
                            FmuError::BadValue {
                                function,
                                name: v.name,
                                value: short(*value),
                                reason: "not finite",
                            }
                        });
                    }
                    setters.push((*set, *value))
                }
                _ => unreachable!("settable Reals have a setter and a range"),
            }
        }
        for (set, value) in setters {
            set(&mut self.model, value);
        }
        self.after_set();
        Ok(Status::Ok)
    }

    /// `fmi2SetInteger`: the enumerations; all values are checked before any is applied.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, FmuError> {
        let function = "fmi2SetInteger";
        self.require(function, allowed::SET)?;
        let mut setters = Vec::with_capacity(vrs.len());
        for (vr, value) in vrs.iter().zip(values) {
            let v = Self::variable(function, *vr, "Enumeration")?;
            self.check_settable(function, v)?;
            match v.access {
                Access::Enumeration { choice, set, .. } => {
                    if !choice.contains(*value) {
                        return Err(FmuError::BadValue {
                            function,
                            name: v.name,
                            value: value.to_string(),
                            reason: "not an item of its enumeration",
                        });
                    }
                    setters.push((set, *value));
                }
                Access::Real { .. } => unreachable!("type checked above"),
            }
        }
        for (set, value) in setters {
            set(&mut self.model, value);
        }
        self.after_set();
        Ok(Status::Ok)
    }

    /// `fmi2DoStep` from `t` over `h`. A step the model refuses before taking it (too
    /// much work) or that would leave [`TIME`] is an error that changes nothing; a step
    /// whose result is not finite is an error that leaves the instance in the error state.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Status, FmuError> {
        let function = "fmi2DoStep";
        self.require(function, allowed::DO_STEP)?;
        let bad = |message: String| Err(FmuError::BadArgument { function, message });
        if !(h.is_finite() && h > 0.0) {
            return bad(format!(
                "communicationStepSize {} must be positive and finite",
                short(h)
            ));
        }
        if !t.is_finite() || (t - self.time).abs() > time_tolerance(self.time) {
            return bad(format!(
                "currentCommunicationPoint {} s is not where the last step ended ({} s)",
                short(t),
                short(self.time)
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + time_tolerance(stop) {
                return bad(format!(
                    "a step to {} s goes past stopTime {} s",
                    short(t + h),
                    short(stop)
                ));
            }
        }
        if let Err(message) = self.model.check_step(h) {
            return bad(message);
        }
        if !TIME.contains(t + h) {
            return bad(format!(
                "a step to {} s leaves the time range {}",
                short(t + h),
                TIME.describe()
            ));
        }
        if let Err(message) = self.model.do_step(t, h) {
            self.state = Error;
            return Err(FmuError::Model {
                function,
                message: format!("{message}; the instance is now in the Error state"),
            });
        }
        self.time = t + h;
        self.outputs_stale = true;
        Ok(Status::Ok)
    }

    /// `fmi2GetRealStatus`: only `fmi2LastSuccessfulTime` has an answer.
    pub fn last_successful_time(&self) -> Result<f64, FmuError> {
        self.require("fmi2GetRealStatus", allowed::STATUS)?;
        Ok(self.time)
    }

    /// The check for the status functions that have nothing to report.
    pub fn require_status(&self, function: &'static str) -> Result<(), FmuError> {
        self.require(function, allowed::STATUS)
    }

    /// The check for functions that are allowed in every state.
    pub fn require_any(&self, function: &'static str) -> Result<(), FmuError> {
        self.require(function, allowed::ANY)
    }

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
        let (_, _, _, snapshot): (IgnoredAny, IgnoredAny, IgnoredAny, Snapshot<M>) =
            serde_json::from_slice(bytes)
                .map_err(|e| bad(format!("not a state of this FMU ({e})")))?;
        check_snapshot(&snapshot).map_err(|e| bad(format!("the state is refused: {e}")))?;
        Ok(self.register(snapshot))
    }
}

/// Check `model` as `fmi2ExitInitializationMode` does: every parameter and input in its
/// range and every enumeration an item of its type (from the variable table), then the
/// model's own validation. The message names the variable.
pub fn validate_model<M: FmuModel>(model: &M) -> Result<(), String> {
    check_table(model)?;
    model.validate()
}

/// What `fmi2SetReal` and `fmi2SetInteger` guarantee of every parameter and input.
fn check_table<M: FmuModel>(model: &M) -> Result<(), String> {
    for v in M::variables() {
        match &v.access {
            Access::Real {
                range: Some(range),
                get,
                ..
            } => range
                .check_as(v.name, get(model))
                .map_err(|e| e.to_string())?,
            Access::Enumeration { choice, get, .. } => {
                let value = get(model);
                if !choice.contains(value) {
                    return Err(format!(
                        "{} = {value}: not an item of its enumeration {}",
                        v.name, choice.type_name
                    ));
                }
            }
            Access::Real { range: None, .. } => {}
        }
    }
    Ok(())
}

/// Whether a deserialized snapshot is one this FMU could have reached: times in [`TIME`]
/// and in order; parameters and inputs in range (what setting them guarantees) and, in a
/// state past initialization, valid by [`validate_model`], the very check of
/// `fmi2ExitInitializationMode`; internal states as [`FmuModel::check_state`] requires.
pub fn check_snapshot<M: FmuModel>(s: &Snapshot<M>) -> Result<(), String> {
    TIME.check_as("time", s.time).map_err(|e| e.to_string())?;
    TIME.check_as("startTime", s.start_time)
        .map_err(|e| e.to_string())?;
    if s.time < s.start_time - time_tolerance(s.start_time) {
        return Err(format!(
            "time {} s is before startTime {} s",
            short(s.time),
            short(s.start_time)
        ));
    }
    if let Some(stop) = s.stop_time {
        TIME.check_as("stopTime", stop).map_err(|e| e.to_string())?;
        if stop < s.start_time || s.time > stop + time_tolerance(stop) {
            return Err(format!(
                "stopTime {} s is before startTime {} s or the time {} s",
                short(stop),
                short(s.start_time),
                short(s.time)
            ));
        }
    }
    match s.state {
        Instantiated | InitializationMode => check_table(&s.model)?,
        StepComplete | Terminated | Error => validate_model(&s.model)?,
    }
    s.model.check_state(s.time)
}
