//! `ScaraClosedLoop`: reference → controller ⇄ plant in one co-simulation FMU, stepped at
//! the control period by the same closed-loop step as `scara simulate`
//! ([`scara_models::sim::Sample::at`] and [`scara_models::sim::control_period`]).
//!
//! The three models inside are the three FMUs' own ([`PlantFmu`], [`ControllerFmu`],
//! [`ReferenceFmu`]), and so are their parameters: every parameter of the three FMUs is a
//! parameter of this one under the same name, with the same unit, range and start value
//! ([`table`]). Where the plant and the controller share a name (the robot's masses,
//! lengths and friction coefficients, `gaussian`, `sign_function`, `sign_epsilon`,
//! `sign_accel_epsilon`) it is **one** parameter: it sets the true plant and the
//! controller's nominal model alike, as `scara simulate` does with its one robot
//! description. The mismatch the paper studies stays: `payload` (an input here),
//! `dm1`/`dm2`/`dm4` and `friction_model` against `compensation`. For a nominal model
//! that differs in other parameters, run the three FMUs of the SSP.
//!
//! A communication step must be a whole number of control periods (to 1e-9 relative),
//! varying from step to step as the importer likes; any other step is refused with
//! `fmi2Error` before anything changes (the controller samples only at `k ·
//! control_period`, and the FMU does not split a period).

mod table;

use std::f64::consts::FRAC_PI_6;

use nalgebra::Vector2;
use scara_models::plant::{angles, velocities};
use scara_models::sim::{control_period, Sample};
use scara_models::{
    ControlLaw, ModelError, Plant, Range, Reference, ReferenceSample, StepSettings,
};
use serde::{Deserialize, Serialize};

use super::plant::{StartState, MAX_INTERNAL_STEPS};
use super::{ControllerFmu, PlantFmu, ReferenceFmu};
use crate::error::FmuModelError;
use crate::model::FmuModel;
use crate::variables::Table;

pub use table::{shared_parameters, table};

/// The paper's initial tracking error for the sinusoid, `ê(0) = [0.1, 0.1, 0, 0]` (rad,
/// rad/s): the default start state is the default reference at 0 plus this, as in
/// `scara simulate --reference sine`.
pub const SINE_INITIAL_ERROR: [f64; 2] = [0.1, 0.1];

/// The range of `control_period` ([`StepSettings::RANGES`]).
pub const CONTROL_PERIOD: Range = StepSettings::RANGES.control_period;

/// The disturbance torques' ranges: those of the plant's joint torques.
pub const DISTURBANCE: [Range; 2] = [
    Plant::RANGES.tau[0].named("tau_dist1"),
    Plant::RANGES.tau[1].named("tau_dist2"),
];

/// The closed loop: the three models, the control period, the disturbance, and where in
/// time the loop is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopFmu {
    /// The reference; its `time` follows the closed loop's control instants.
    pub reference: ReferenceFmu,
    /// The controller; its `law` runs, its `inputs` and `tau` are unused.
    pub controller: ControllerFmu,
    /// The plant; its `x` is the loop's state, its `tau` is unused, `plant.payload` is the
    /// input `payload`.
    pub plant: PlantFmu,
    /// Control period (s): the controller samples and holds its torque this long.
    pub control_period: f64,
    /// External torque on each joint (N·m), added to the controller's torque over a step.
    pub disturbance: [f64; 2],
    /// Start time of the run (s).
    pub start_time: f64,
    /// Control periods taken since `start_time`: the current time is
    /// `start_time + periods · control_period`, computed as `scara simulate` does.
    pub periods: u64,
    /// The controller's sample at the current time (refreshed before every get).
    #[serde(skip)]
    pub out: Outputs,
}

/// What the closed loop outputs besides the plant's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Outputs {
    /// Desired angles at the current time (rad).
    pub qd: [f64; 2],
    /// Torque the controller commands for the period that starts now (N·m), without the
    /// disturbance.
    pub tau: [f64; 2],
}

/// [`ReferenceFmu`] as a [`Reference`] of the model crate.
struct Signal<'a>(&'a ReferenceFmu);

impl Reference for Signal<'_> {
    #[inline]
    fn sample(&self, t: f64) -> ReferenceSample {
        self.0.sample(t)
    }
}

impl Default for ClosedLoopFmu {
    /// The three FMUs' defaults (NRC, the paper's sinusoid, Table 1, full friction, the
    /// paper's Δm(t)), a 1 ms control period, and the start state of `scara simulate
    /// --reference sine`: the reference at 0 plus [`SINE_INITIAL_ERROR`].
    fn default() -> Self {
        let reference = ReferenceFmu::default();
        let r = reference.sample(0.0);
        let q = r.q + Vector2::from(SINE_INITIAL_ERROR);
        let plant = PlantFmu {
            start: StartState {
                q1: q[0],
                q2: q[1],
                dq1: r.dq[0],
                dq2: r.dq[1],
            },
            ..PlantFmu::default()
        };
        debug_assert_eq!(r.dq, Vector2::repeat(FRAC_PI_6));
        let mut m = Self {
            reference,
            controller: ControllerFmu::default(),
            plant,
            control_period: StepSettings::default().control_period,
            disturbance: [0.0; 2],
            start_time: 0.0,
            periods: 0,
            out: Outputs::default(),
        };
        m.start(0.0);
        m
    }
}

impl ClosedLoopFmu {
    /// The current time (s): `start_time + periods · control_period`.
    pub fn time(&self) -> f64 {
        self.start_time + self.periods as f64 * self.control_period
    }

    /// RK4 steps per control period; an error naming `internal_step` unless it divides
    /// `control_period`.
    fn substeps(&self) -> Result<usize, FmuModelError> {
        let steps = StepSettings {
            control_period: self.control_period,
            substep: self.plant.internal_step,
        };
        // The model crate names the RK4 step `substep`; here it is the plant's
        // `internal_step`.
        steps.substeps().map_err(|e| {
            FmuModelError::Invalid(match e {
                ModelError::InvalidSetting { name, reason } if name == "substep" => {
                    ModelError::InvalidSetting {
                        name: "internal_step".to_owned(),
                        reason,
                    }
                }
                other => other,
            })
        })
    }

    /// Control periods in a communication step of `h`: an error unless it is a whole
    /// number of them (to 1e-9 relative).
    fn periods_in(&self, h: f64) -> Result<f64, FmuModelError> {
        let ratio = h / self.control_period;
        let n = ratio.round();
        if n >= 1.0 && (ratio - n).abs() <= 1e-9 * ratio {
            Ok(n)
        } else {
            Err(FmuModelError::NotWholePeriods {
                step: h,
                period: self.control_period,
            })
        }
    }

    /// The controller's sample at the current time.
    fn sample_now(&self) -> Sample {
        Sample::at(
            &self.controller.law,
            &Signal(&self.reference),
            self.time(),
            self.plant.x,
        )
    }
}

impl FmuModel for ClosedLoopFmu {
    const MODEL_IDENTIFIER: &'static str = "ScaraClosedLoop";
    const DESCRIPTION: &'static str =
        "SCARA closed loop in one FMU: reference -> controller <-> plant at the control period, \
         with a disturbance torque per joint and the payload as inputs";
    const DIRECT_FEEDTHROUGH: bool = false;
    /// Only whole control periods (see the module documentation): an importer must not
    /// choose arbitrary steps.
    const VARIABLE_COMMUNICATION_STEP: bool = false;

    fn table() -> Table<Self> {
        table()
    }

    fn with_defaults() -> Self {
        Self::default()
    }

    fn validate(&self) -> Result<(), FmuModelError> {
        self.plant.validate()?;
        self.controller.validate()?;
        self.reference.validate()?;
        CONTROL_PERIOD.check(self.control_period)?;
        self.substeps().map(|_| ())
    }

    fn check_state(&self, time: f64) -> Result<(), FmuModelError> {
        // The plant's time is the loop's (checked below against the instance's).
        self.plant.check_state(self.time())?;
        self.controller.check_state(time)?;
        // The reference's own copy of the time is the loop's (checked below), not the
        // instance's bits.
        self.reference.check_state(self.reference.time)?;
        if self.reference.time.to_bits() != self.time().to_bits() {
            return Err(FmuModelError::TimeMismatch {
                own: self.reference.time,
                instance: self.time(),
            });
        }
        if (self.time() - time).abs() > 1e-9 * time.abs().max(1.0) {
            return Err(FmuModelError::TimeMismatch {
                own: self.time(),
                instance: time,
            });
        }
        if !table::shared_values_agree(self) {
            return Err(FmuModelError::Inconsistent(
                "the controller's nominal robot does not match the plant's robot parameters",
            ));
        }
        Ok(())
    }

    fn start(&mut self, start_time: f64) {
        table::share_parameters(self);
        self.start_time = start_time;
        self.periods = 0;
        self.reference.start(start_time);
        self.controller.start(start_time);
        self.plant.start(start_time);
    }

    fn update_outputs(&mut self) {
        let s = self.sample_now();
        self.out = Outputs {
            qd: [s.input.reference.q[0], s.input.reference.q[1]],
            tau: [s.tau[0], s.tau[1]],
        };
    }

    fn check_step(&self, h: f64) -> Result<(), FmuModelError> {
        let periods = self.periods_in(h)?;
        let rk4_steps = periods * self.substeps()? as f64;
        if rk4_steps > MAX_INTERNAL_STEPS as f64 {
            return Err(FmuModelError::TooManySteps {
                step: h,
                rk4_steps,
                internal_step: self.plant.internal_step,
                max: MAX_INTERNAL_STEPS,
            });
        }
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), FmuModelError> {
        // `check_step` has bounded periods × substeps by MAX_INTERNAL_STEPS.
        let n = self.periods_in(h)? as u64;
        let n_sub = self.substeps()?;
        let signal = Signal(&self.reference);
        let disturbance = Vector2::from(self.disturbance);
        let mut law: ControlLaw = self.controller.law;
        let mut x = self.plant.x;
        // Work on copies: a step that fails anywhere is not committed.
        for k in 0..n {
            let t = self.start_time + (self.periods + k) as f64 * self.control_period;
            let sample = Sample::at(&law, &signal, t, x);
            sample.check_finite()?;
            let tau = sample.tau + disturbance;
            x = control_period(
                &self.plant.plant,
                &mut law,
                &sample,
                &tau,
                self.control_period,
                n_sub,
            );
            if !x.iter().all(|v| v.is_finite()) {
                return Err(FmuModelError::Diverged {
                    time: t + self.control_period,
                    tau: [tau[0], tau[1]],
                });
            }
            if let ControlLaw::Pid(p) = &law {
                p.validate()?;
            }
        }
        self.plant.x = x;
        self.controller.law = law;
        self.periods += n;
        self.reference.time = self.time();
        // The plant's own time (what its state belongs to, checked on restore).
        self.plant.time = self.time();
        Ok(())
    }
}

/// `q`, `dq` of the loop's plant state, for the output rows.
fn state_outputs(m: &ClosedLoopFmu) -> ([f64; 2], [f64; 2]) {
    let (q, dq) = (angles(&m.plant.x), velocities(&m.plant.x));
    ([q[0], q[1]], [dq[0], dq[1]])
}

#[cfg(test)]
mod tests;
