//! `ScaraPlant`: the arm of `scara_models::Plant`, integrated with RK4 between
//! communication points.

use nalgebra::Vector2;
use scara_models::plant::{state, State};
use scara_models::sim::{integrate, rk4_step};
use scara_models::{FrictionModel, GaussianForm, Plant, SignFunction};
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
    ($name:literal, $field:ident, $unit:expr, $desc:literal) => {
        parameter(
            $name,
            $unit,
            $desc,
            |m: &PlantFmu| m.plant.robot.$field,
            |m: &mut PlantFmu, v| m.plant.robot.$field = v,
        )
    };
}

macro_rules! friction {
    ($name:literal, $field:ident, $unit:expr, $desc:literal) => {
        parameter(
            $name,
            $unit,
            $desc,
            |m: &PlantFmu| m.plant.robot.friction.$field,
            |m: &mut PlantFmu, v| m.plant.robot.friction.$field = v,
        )
    };
}

static VARIABLES: [Variable<PlantFmu>; 45] = [
    input("tau1", Unit::Nm, Variability::Continuous, "Joint 1 torque, held over the step", |m| m.tau[0], |m, v| m.tau[0] = v),
    input("tau2", Unit::Nm, Variability::Continuous, "Joint 2 torque, held over the step", |m| m.tau[1], |m, v| m.tau[1] = v),
    output("q1", Causality::Output, Unit::Rad, Variability::Continuous, "Joint 1 angle", |m| m.x[0]),
    output("q2", Causality::Output, Unit::Rad, Variability::Continuous, "Joint 2 angle", |m| m.x[1]),
    output("dq1", Causality::Output, Unit::RadPerS, Variability::Continuous, "Joint 1 velocity", |m| m.x[2]),
    output("dq2", Causality::Output, Unit::RadPerS, Variability::Continuous, "Joint 2 velocity", |m| m.x[3]),
    output("af1", Causality::Local, Unit::RadPerS2, Variability::Continuous, "Joint 1 filtered acceleration read by the Gaussian friction term", |m| m.x[4]),
    output("af2", Causality::Local, Unit::RadPerS2, Variability::Continuous, "Joint 2 filtered acceleration read by the Gaussian friction term", |m| m.x[5]),
    robot!("m1", m1, Unit::Kg, "Nominal mass of link 1, centre of mass at c1 from O"),
    robot!("m2", m2, Unit::Kg, "Nominal mass of link 2, centre of mass at c2 from A"),
    robot!("m3", m3, Unit::Kg, "Mass of the joint-2 motor, at l3 from O"),
    robot!("m4", m4, Unit::Kg, "Nominal mass of the end components (end motor included), at l2 from A"),
    robot!("I1", i1, Unit::KgM2, "Inertia of link 1 about its centre of mass"),
    robot!("I2", i2, Unit::KgM2, "Inertia of link 2 about its centre of mass"),
    robot!("c1", c1, Unit::M, "Distance from O to the centre of mass of link 1"),
    robot!("c2", c2, Unit::M, "Distance from A to the centre of mass of link 2"),
    robot!("l1", l1, Unit::M, "Length of link 1, O to A"),
    robot!("l2", l2, Unit::M, "Length of link 2, A to the end components"),
    robot!("l3", l3, Unit::M, "Distance from O to the joint-2 motor"),
    parameter("payload", Unit::Kg, "Payload added to m4, unknown to the controller", |m| m.plant.payload, |m, v| m.plant.payload = v),
    friction!("fc1", fc1, Unit::Nm, "Coulomb friction of joint 1"),
    friction!("fc2", fc2, Unit::Nm, "Coulomb friction of joint 2"),
    friction!("fs1", fs1, Unit::Nm, "Static friction of joint 1"),
    friction!("fs2", fs2, Unit::Nm, "Static friction of joint 2"),
    friction!("fv1", fv1, Unit::NmSPerRad, "Viscous friction of joint 1"),
    friction!("fv2", fv2, Unit::NmSPerRad, "Viscous friction of joint 2"),
    friction!("ws", ws, Unit::RadPerS, "Stribeck velocity"),
    friction!("d", d, Unit::One, "Gaussian-width coefficient of the acceleration sign, (17)"),
    friction!("c", c, Unit::One, "Gaussian-width coefficient of the velocity sign, (17)"),
    friction!("l", l, Unit::One, "Share of Coulomb friction in the Gaussian amplitude, (17)"),
    choice("friction_model", &FRICTION_MODEL, "Friction law acting on the joints", |m| friction_index(m.plant.friction), |m, v| m.plant.friction = friction_from(v)),
    choice("gaussian", &GAUSSIAN_FORM, "Form of the Gaussian reversal term of the full friction law", |m| gaussian_index(m.plant.robot.friction.gaussian), |m, v| m.plant.robot.friction.gaussian = gaussian_from(v)),
    choice("sign_function", &SIGN_FUNCTION, "Sign function of the friction law (smooth: tanh(v/sign_epsilon), sgn(a) ramped over sign_accel_epsilon)", |m| m.sign_function, |m, v| m.sign_function = v),
    parameter("sign_epsilon", Unit::RadPerS, "Velocity scale of the smooth sign function", |m| m.sign_epsilon, |m, v| m.sign_epsilon = v),
    parameter("sign_accel_epsilon", Unit::RadPerS2, "Half-width of the smooth acceleration sign's ramp in the Gaussian amplitude", |m| m.sign_accel_epsilon, |m, v| m.sign_accel_epsilon = v),
    parameter("dm1", Unit::Kg, "Amplitude of the mass uncertainty of link 1, dm1 sin(dm_omega t)", |m| m.plant.uncertainty.dm1, |m, v| m.plant.uncertainty.dm1 = v),
    parameter("dm2", Unit::Kg, "Amplitude of the mass uncertainty of link 2, dm2 sin(dm_omega t)", |m| m.plant.uncertainty.dm2, |m, v| m.plant.uncertainty.dm2 = v),
    parameter("dm4", Unit::Kg, "Amplitude of the mass uncertainty of the end components, dm4 sin(dm_omega t)", |m| m.plant.uncertainty.dm4, |m, v| m.plant.uncertainty.dm4 = v),
    parameter("dm_omega", Unit::RadPerS, "Angular frequency of the mass uncertainty", |m| m.plant.uncertainty.omega, |m, v| m.plant.uncertainty.omega = v),
    parameter("accel_filter_tau", Unit::S, "Time constant of the acceleration filter read by the Gaussian friction term", |m| m.plant.accel_filter_tau, |m, v| m.plant.accel_filter_tau = v),
    parameter("q1_start", Unit::Rad, "Initial joint 1 angle", |m| m.x_start[0], |m, v| m.x_start[0] = v),
    parameter("q2_start", Unit::Rad, "Initial joint 2 angle", |m| m.x_start[1], |m, v| m.x_start[1] = v),
    parameter("dq1_start", Unit::RadPerS, "Initial joint 1 velocity", |m| m.x_start[2], |m, v| m.x_start[2] = v),
    parameter("dq2_start", Unit::RadPerS, "Initial joint 2 velocity", |m| m.x_start[3], |m, v| m.x_start[3] = v),
    parameter("internal_step", Unit::S, "RK4 step inside a communication step; a step that is not a multiple ends with a shorter substep", |m| m.internal_step, |m, v| m.internal_step = v),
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
        let mut plant = self.plant;
        plant.sign = sign_from(
            self.sign_function,
            self.sign_epsilon,
            self.sign_accel_epsilon,
        );
        plant.validate().map_err(|e| e.to_string())?;
        if !(self.internal_step.is_finite() && self.internal_step > 0.0) {
            return Err(format!(
                "internal_step = {}: must be positive",
                self.internal_step
            ));
        }
        Ok(())
    }

    fn start(&mut self, _start_time: f64) {
        self.plant.sign = sign_from(
            self.sign_function,
            self.sign_epsilon,
            self.sign_accel_epsilon,
        );
        let [q1, q2, dq1, dq2] = self.x_start;
        self.x = state(Vector2::new(q1, q2), Vector2::new(dq1, dq2));
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let tau = Vector2::from(self.tau);
        let ratio = h / self.internal_step;
        let n = ratio.round();
        // A step that is a whole number of internal steps is split evenly, exactly as
        // `scara_models::sim::simulate` splits its control period; any other step takes
        // whole internal steps and a shorter last one.
        self.x = if n >= 1.0 && (ratio - n).abs() <= 1e-9 * ratio {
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
        if self.x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(format!(
                "the plant state is no longer finite at t = {} s (tau = [{}, {}] N.m)",
                t + h,
                self.tau[0],
                self.tau[1]
            ))
        }
    }
}
