//! `ScaraPlant`: the arm of `scara_models::Plant`, integrated with RK4 between
//! communication points.

use nalgebra::Vector2;
use scara_models::friction::SignRanges;
use scara_models::plant::{state, State};
use scara_models::ranges::{short, ANGLE, VELOCITY};
use scara_models::sim::{integrate, rk4_step};
use scara_models::{
    FrictionModel, FrictionParams, GaussianForm, MassUncertainty, Plant, Range, RobotParams,
    SignFunction, StepSettings,
};
use serde::{Deserialize, Serialize};

use crate::model::FmuModel;
use crate::variables::{
    choice, input, output, parameter, Causality, Unit, Variability, Variable, FRICTION_MODEL,
    GAUSSIAN_FORM, SIGN_FUNCTION,
};

/// Parameters, inputs and states of the plant FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantFmu {
    /// True parameters; `plant.sign` is rebuilt from the two fields below.
    pub plant: Plant,
    /// 1 exact, 2 smooth (items of [`SIGN_FUNCTION`]).
    pub sign_function: i32,
    /// ε of the smooth sign (rad/s).
    pub sign_epsilon: f64,
    /// ε_a of the smooth acceleration sign (rad/s²).
    pub sign_accel_epsilon: f64,
    /// Initial `[q1, q2, dq1, dq2]` (rad, rad/s).
    pub x_start: [f64; 4],
    /// RK4 step inside a communication step (s).
    pub internal_step: f64,
    /// Joint torques held over the step (N·m).
    pub tau: [f64; 2],
    /// Current state `[q1, q2, dq1, dq2, af1, af2]`.
    pub x: State,
}

pub(crate) fn sign_from(kind: i32, epsilon: f64, accel_epsilon: f64) -> SignFunction {
    if kind == 1 {
        SignFunction::Exact
    } else {
        SignFunction::Smooth {
            epsilon,
            accel_epsilon,
        }
    }
}

/// `(sign_function, sign_epsilon, sign_accel_epsilon)` of a sign function; the exact one
/// keeps the default scales for a later switch to smooth.
pub(crate) fn sign_fields(sign: SignFunction) -> (i32, f64, f64) {
    match sign {
        SignFunction::Exact => match SignFunction::default() {
            SignFunction::Smooth {
                epsilon,
                accel_epsilon,
            } => (1, epsilon, accel_epsilon),
            SignFunction::Exact => (1, 1e-3, scara_models::friction::DEFAULT_ACCEL_EPSILON),
        },
        SignFunction::Smooth {
            epsilon,
            accel_epsilon,
        } => (2, epsilon, accel_epsilon),
    }
}

pub(crate) fn gaussian_index(form: GaussianForm) -> i32 {
    GaussianForm::ALL
        .iter()
        .position(|f| *f == form)
        .unwrap_or(0) as i32
        + 1
}

pub(crate) fn gaussian_from(index: i32) -> GaussianForm {
    GaussianForm::ALL[(index.clamp(1, 2) - 1) as usize]
}

pub(crate) fn friction_index(m: FrictionModel) -> i32 {
    FrictionModel::ALL.iter().position(|f| *f == m).unwrap_or(3) as i32 + 1
}

pub(crate) fn friction_from(index: i32) -> FrictionModel {
    FrictionModel::ALL[(index.clamp(1, 4) - 1) as usize]
}

impl Default for PlantFmu {
    fn default() -> Self {
        let plant = Plant::default();
        let (sign_function, sign_epsilon, sign_accel_epsilon) = sign_fields(plant.sign);
        Self {
            plant,
            sign_function,
            sign_epsilon,
            sign_accel_epsilon,
            x_start: [0.0; 4],
            internal_step: 1e-4,
            tau: [0.0; 2],
            x: State::zeros(),
        }
    }
}

macro_rules! robot {
    ($field:ident, $desc:literal) => {
        parameter(
            RobotParams::RANGES.$field.name,
            RobotParams::RANGES.$field,
            $desc,
            |m: &PlantFmu| m.plant.robot.$field,
            |m: &mut PlantFmu, v| m.plant.robot.$field = v,
        )
    };
}

macro_rules! friction {
    ($field:ident, $desc:literal) => {
        parameter(
            FrictionParams::RANGES.$field.name,
            FrictionParams::RANGES.$field,
            $desc,
            |m: &PlantFmu| m.plant.robot.friction.$field,
            |m: &mut PlantFmu, v| m.plant.robot.friction.$field = v,
        )
    };
}

macro_rules! uncertainty {
    ($field:ident, $desc:literal) => {
        parameter(
            MassUncertainty::RANGES.$field.name,
            MassUncertainty::RANGES.$field,
            $desc,
            |m: &PlantFmu| m.plant.uncertainty.$field,
            |m: &mut PlantFmu, v| m.plant.uncertainty.$field = v,
        )
    };
}

const TAU: [Range; 2] = Plant::RANGES.tau;
const X_START: [Range; 4] = [
    ANGLE.named("q1_start"),
    ANGLE.named("q2_start"),
    VELOCITY.named("dq1_start"),
    VELOCITY.named("dq2_start"),
];
const SIGN: SignRanges = SignFunction::RANGES;

/// The range of `internal_step`: the RK4 step of [`StepSettings::RANGES`], whose floor
/// (1e-7 s) with [`MAX_INTERNAL_STEPS`] bounds the work of one `fmi2DoStep`.
pub const INTERNAL_STEP: Range = StepSettings::RANGES.substep.named("internal_step");

/// The most RK4 steps one `fmi2DoStep` may take: a communication step that needs more is
/// refused, so every call returns in bounded time. One RK4 step of the full friction model
/// costs 0.15 to 1.5 µs on the 2-core test machine under load (the most where products of
/// tiny velocities turn subnormal), so a call is at most about 0.15 s of work; the cap
/// allows communication steps of up to 1e5 `internal_step` (10 s at the default 1e-4 s).
pub const MAX_INTERNAL_STEPS: u64 = 100_000;

static VARIABLES: [Variable<PlantFmu>; 45] = [
    input(TAU[0].name, TAU[0], Variability::Continuous, "Joint 1 torque, held over the step", |m| m.tau[0], |m, v| m.tau[0] = v),
    input(TAU[1].name, TAU[1], Variability::Continuous, "Joint 2 torque, held over the step", |m| m.tau[1], |m, v| m.tau[1] = v),
    output("q1", Causality::Output, Unit::Rad, Variability::Continuous, "Joint 1 angle", |m| m.x[0]),
    output("q2", Causality::Output, Unit::Rad, Variability::Continuous, "Joint 2 angle", |m| m.x[1]),
    output("dq1", Causality::Output, Unit::RadPerS, Variability::Continuous, "Joint 1 velocity", |m| m.x[2]),
    output("dq2", Causality::Output, Unit::RadPerS, Variability::Continuous, "Joint 2 velocity", |m| m.x[3]),
    output("af1", Causality::Local, Unit::RadPerS2, Variability::Continuous, "Joint 1 filtered acceleration read by the Gaussian friction term", |m| m.x[4]),
    output("af2", Causality::Local, Unit::RadPerS2, Variability::Continuous, "Joint 2 filtered acceleration read by the Gaussian friction term", |m| m.x[5]),
    robot!(m1, "Nominal mass of link 1, centre of mass at c1 from O"),
    robot!(m2, "Nominal mass of link 2, centre of mass at c2 from A"),
    robot!(m3, "Mass of the joint-2 motor, at l3 from O"),
    robot!(m4, "Nominal mass of the end components (end motor included), at l2 from A"),
    robot!(i1, "Inertia of link 1 about its centre of mass"),
    robot!(i2, "Inertia of link 2 about its centre of mass"),
    robot!(c1, "Distance from O to the centre of mass of link 1"),
    robot!(c2, "Distance from A to the centre of mass of link 2"),
    robot!(l1, "Length of link 1, O to A"),
    robot!(l2, "Length of link 2, A to the end components"),
    robot!(l3, "Distance from O to the joint-2 motor"),
    parameter(Plant::RANGES.payload.name, Plant::RANGES.payload, "Payload added to m4, unknown to the controller", |m| m.plant.payload, |m, v| m.plant.payload = v),
    friction!(fc1, "Coulomb friction of joint 1"),
    friction!(fc2, "Coulomb friction of joint 2"),
    friction!(fs1, "Static friction of joint 1"),
    friction!(fs2, "Static friction of joint 2"),
    friction!(fv1, "Viscous friction of joint 1"),
    friction!(fv2, "Viscous friction of joint 2"),
    friction!(ws, "Stribeck velocity"),
    friction!(d, "Gaussian-width coefficient of the acceleration sign, (17)"),
    friction!(c, "Gaussian-width coefficient of the velocity sign, (17)"),
    friction!(l, "Share of Coulomb friction in the Gaussian amplitude, (17)"),
    choice("friction_model", &FRICTION_MODEL, "Friction law acting on the joints", |m| friction_index(m.plant.friction), |m, v| m.plant.friction = friction_from(v)),
    choice("gaussian", &GAUSSIAN_FORM, "Form of the Gaussian reversal term of the full friction law", |m| gaussian_index(m.plant.robot.friction.gaussian), |m, v| m.plant.robot.friction.gaussian = gaussian_from(v)),
    choice("sign_function", &SIGN_FUNCTION, "Sign function of the friction law (smooth: tanh(v/sign_epsilon), sgn(a) ramped over sign_accel_epsilon)", |m| m.sign_function, |m, v| m.sign_function = v),
    parameter(SIGN.epsilon.name, SIGN.epsilon, "Velocity scale of the smooth sign function", |m| m.sign_epsilon, |m, v| m.sign_epsilon = v),
    parameter(SIGN.accel_epsilon.name, SIGN.accel_epsilon, "Half-width of the smooth acceleration sign's ramp in the Gaussian amplitude", |m| m.sign_accel_epsilon, |m, v| m.sign_accel_epsilon = v),
    uncertainty!(dm1, "Amplitude of the mass uncertainty of link 1, dm1 sin(dm_omega t)"),
    uncertainty!(dm2, "Amplitude of the mass uncertainty of link 2, dm2 sin(dm_omega t)"),
    uncertainty!(dm4, "Amplitude of the mass uncertainty of the end components, dm4 sin(dm_omega t)"),
    uncertainty!(omega, "Angular frequency of the mass uncertainty"),
    parameter(Plant::RANGES.accel_filter_tau.name, Plant::RANGES.accel_filter_tau, "Time constant of the acceleration filter read by the Gaussian friction term", |m| m.plant.accel_filter_tau, |m, v| m.plant.accel_filter_tau = v),
    parameter(X_START[0].name, X_START[0], "Initial joint 1 angle", |m| m.x_start[0], |m, v| m.x_start[0] = v),
    parameter(X_START[1].name, X_START[1], "Initial joint 2 angle", |m| m.x_start[1], |m, v| m.x_start[1] = v),
    parameter(X_START[2].name, X_START[2], "Initial joint 1 velocity", |m| m.x_start[2], |m, v| m.x_start[2] = v),
    parameter(X_START[3].name, X_START[3], "Initial joint 2 velocity", |m| m.x_start[3], |m, v| m.x_start[3] = v),
    parameter(INTERNAL_STEP.name, INTERNAL_STEP, "RK4 step inside a communication step; a step that is not a multiple ends with a shorter substep; at most 1e5 RK4 steps per communication step", |m| m.internal_step, |m, v| m.internal_step = v),
];

impl FmuModel for PlantFmu {
    const MODEL_IDENTIFIER: &'static str = "ScaraPlant";
    const DESCRIPTION: &'static str =
        "Two-joint SCARA arm with modified Stribeck friction and mass uncertainty (RK4 inside)";
    const DIRECT_FEEDTHROUGH: bool = false;

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn with_defaults() -> Self {
        Self::default()
    }

    fn validate(&self) -> Result<(), String> {
        self.true_plant().validate().map_err(|e| e.to_string())?;
        INTERNAL_STEP
            .check(self.internal_step)
            .map_err(|e| e.to_string())
    }

    fn check_state(&self, _time: f64) -> Result<(), String> {
        if self.plant.sign != self.true_plant().sign {
            return Err(
                "the plant's sign function does not match sign_function, sign_epsilon and \
                 sign_accel_epsilon"
                    .into(),
            );
        }
        finite("x", self.x.as_slice())
    }

    fn start(&mut self, _start_time: f64) {
        self.plant.sign = self.true_plant().sign;
        let [q1, q2, dq1, dq2] = self.x_start;
        self.x = state(Vector2::new(q1, q2), Vector2::new(dq1, dq2));
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        let steps = self.internal_steps(h);
        if steps > MAX_INTERNAL_STEPS as f64 {
            let steps = if steps.is_finite() {
                short(steps)
            } else {
                format!("more than {}", short(f64::MAX))
            };
            return Err(format!(
                "communicationStepSize {} s would take {steps} RK4 steps of internal_step {} \
                 s; one step may take at most {MAX_INTERNAL_STEPS} (a communication step of \
                 up to {} s)",
                short(h),
                short(self.internal_step),
                short(MAX_INTERNAL_STEPS as f64 * self.internal_step)
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let tau = Vector2::from(self.tau);
        let ratio = h / self.internal_step;
        let n = ratio.round();
        // A step that is a whole number of internal steps is split evenly, exactly as
        // `scara_models::sim::simulate` splits its control period; any other step takes
        // whole internal steps and a shorter last one. `check_step` has bounded both
        // counts by MAX_INTERNAL_STEPS.
        let x = if n >= 1.0 && (ratio - n).abs() <= 1e-9 * ratio {
            integrate(&self.plant, t, &self.x, &tau, h / n, n as usize)
        } else {
            let whole = ratio.floor();
            let x = integrate(
                &self.plant,
                t,
                &self.x,
                &tau,
                self.internal_step,
                whole as usize,
            );
            let done = whole * self.internal_step;
            if h - done > 0.0 {
                rk4_step(&self.plant, t + done, &x, &tau, h - done)
            } else {
                x
            }
        };
        // A diverged step is not committed: the state stays the last finite one.
        if x.iter().all(|v| v.is_finite()) {
            self.x = x;
            Ok(())
        } else {
            Err(format!(
                "the plant state is no longer finite at t = {} s (tau = [{}, {}] N.m); the \
                 step is not taken",
                short(t + h),
                short(self.tau[0]),
                short(self.tau[1])
            ))
        }
    }
}

impl PlantFmu {
    /// The plant as it runs: `plant` with its sign function built from `sign_function`,
    /// `sign_epsilon` and `sign_accel_epsilon`.
    pub fn true_plant(&self) -> Plant {
        Plant {
            sign: sign_from(
                self.sign_function,
                self.sign_epsilon,
                self.sign_accel_epsilon,
            ),
            ..self.plant
        }
    }

    /// RK4 steps a communication step of `h` takes (the split of
    /// [`FmuModel::do_step`]), as a float so that it cannot overflow.
    fn internal_steps(&self, h: f64) -> f64 {
        let ratio = h / self.internal_step;
        let n = ratio.round();
        if n >= 1.0 && (ratio - n).abs() <= 1e-9 * ratio {
            n
        } else {
            ratio.floor() + 1.0
        }
    }
}

/// `Ok` if every value of `values` (named `name` in the message) is finite.
pub(crate) fn finite(name: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!("{name}[{i}] = {} is not finite", short(values[i]))),
    }
}
