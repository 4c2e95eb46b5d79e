//! `ScaraController`: the paper's PID, MPD and NRC behind one FMU. The torque outputs are
//! `torque(inputs)` with the controller's current state; a step of `h` advances that
//! state (PID's integral) by `h` with the inputs held, as `scara_models::sim::simulate`
//! does once per control period.

use nalgebra::Vector2;
use scara_models::{
    ControlInput, ControlLaw, Controller, ModelBasedPd, NominalModel, Pid, RobustController,
};
use serde::{Deserialize, Serialize};

use super::plant::{
    friction_from, friction_index, gaussian_from, gaussian_index, sign_fields, sign_from,
};
use crate::model::FmuModel;
use crate::variables::{
    choice, input, output, parameter, Causality, Unit, Variability, Variable, CONTROL_LAW,
    FRICTION_MODEL, GAUSSIAN_FORM, SIGN_FUNCTION,
};

/// Parameters, inputs and state of the controller FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerFmu {
    /// 1 PID, 2 MPD, 3 NRC (items of [`CONTROL_LAW`]).
    pub law_kind: i32,
    /// PID gains (its `integral` is unused here: the running law holds it).
    pub pid: Pid,
    /// MPD gains and the nominal model (also NRC's PD part); `pd.model.sign` is rebuilt
    /// from the two fields below.
    pub pd: ModelBasedPd,
    /// NRC's ρ.
    pub rho: f64,
    /// NRC's γ.
    pub gamma: f64,
    /// NRC's ε.
    pub epsilon: f64,
    /// 1 exact, 2 smooth sign in the nominal friction.
    pub sign_function: i32,
    /// ε of the smooth sign (rad/s).
    pub sign_epsilon: f64,
    /// ε_a of the smooth acceleration sign (rad/s²).
    pub sign_accel_epsilon: f64,
    /// `[q1, q2, dq1, dq2, qd1, qd2, dqd1, dqd2, ddqd1, ddqd2]`.
    pub inputs: [f64; 10],
    /// The running law, built from the parameters at initialization.
    pub law: ControlLaw,
    /// Torque for the current inputs and state (N·m).
    pub tau: [f64; 2],
}

impl Default for ControllerFmu {
    fn default() -> Self {
        let nrc = RobustController::default();
        let (sign_function, sign_epsilon, sign_accel_epsilon) = sign_fields(nrc.pd.model.sign);
        let mut c = Self {
            law_kind: 3,
            pid: Pid::default(),
            pd: nrc.pd,
            rho: nrc.rho,
            gamma: nrc.gamma,
            epsilon: nrc.epsilon,
            sign_function,
            sign_epsilon,
            sign_accel_epsilon,
            inputs: [0.0; 10],
            law: ControlLaw::Nrc(nrc),
            tau: [0.0; 2],
        };
        c.law = c.build_law();
        c
    }
}

impl ControllerFmu {
    fn build_law(&self) -> ControlLaw {
        let mut pd = self.pd;
        pd.model.sign = sign_from(
            self.sign_function,
            self.sign_epsilon,
            self.sign_accel_epsilon,
        );
        match self.law_kind {
            1 => ControlLaw::Pid(Pid {
                integral: Vector2::zeros(),
                ..self.pid
            }),
            2 => ControlLaw::Mpd(pd),
            _ => ControlLaw::Nrc(RobustController {
                pd,
                rho: self.rho,
                gamma: self.gamma,
                epsilon: self.epsilon,
            }),
        }
    }

    fn input(&self) -> ControlInput {
        ControlInput::from(self.inputs)
    }

    /// The nominal model, read-only.
    pub fn nominal(&self) -> &NominalModel {
        &self.pd.model
    }
}

macro_rules! signal {
    ($name:literal, $i:literal, $unit:expr, $desc:literal) => {
        input(
            $name,
            $unit,
            Variability::Discrete,
            $desc,
            |m: &ControllerFmu| m.inputs[$i],
            |m: &mut ControllerFmu, v| m.inputs[$i] = v,
        )
    };
}

macro_rules! gain {
    ($name:literal, $($path:ident).+ [$i:literal], $unit:expr, $desc:literal) => {
        parameter(
            $name,
            $unit,
            $desc,
            |m: &ControllerFmu| m.$($path).+[$i],
            |m: &mut ControllerFmu, v| m.$($path).+[$i] = v,
        )
    };
    ($name:literal, $($path:ident).+, $unit:expr, $desc:literal) => {
        parameter(
            $name,
            $unit,
            $desc,
            |m: &ControllerFmu| m.$($path).+,
            |m: &mut ControllerFmu, v| m.$($path).+ = v,
        )
    };
}

static VARIABLES: [Variable<ControllerFmu>; 56] = [
    signal!("q1", 0, Unit::Rad, "Measured joint 1 angle"),
    signal!("q2", 1, Unit::Rad, "Measured joint 2 angle"),
    signal!("dq1", 2, Unit::RadPerS, "Measured joint 1 velocity"),
    signal!("dq2", 3, Unit::RadPerS, "Measured joint 2 velocity"),
    signal!("qd1", 4, Unit::Rad, "Desired joint 1 angle"),
    signal!("qd2", 5, Unit::Rad, "Desired joint 2 angle"),
    signal!("dqd1", 6, Unit::RadPerS, "Desired joint 1 velocity"),
    signal!("dqd2", 7, Unit::RadPerS, "Desired joint 2 velocity"),
    signal!("ddqd1", 8, Unit::RadPerS2, "Desired joint 1 acceleration"),
    signal!("ddqd2", 9, Unit::RadPerS2, "Desired joint 2 acceleration"),
    output("tau1", Causality::Output, Unit::Nm, Variability::Discrete, "Commanded joint 1 torque for the current inputs", |m| m.tau[0]),
    output("tau2", Causality::Output, Unit::Nm, Variability::Discrete, "Commanded joint 2 torque for the current inputs", |m| m.tau[1]),
    choice("control_law", &CONTROL_LAW, "Control law (PID, MPD or NRC)", |m| m.law_kind, |m, v| m.law_kind = v),
    choice("compensation", &FRICTION_MODEL, "Friction law compensated in the nominal model (MPD, NRC)", |m| friction_index(m.pd.model.compensation), |m, v| m.pd.model.compensation = friction_from(v)),
    choice("gaussian", &GAUSSIAN_FORM, "Form of the Gaussian reversal term in the compensated friction", |m| gaussian_index(m.pd.model.robot.friction.gaussian), |m, v| m.pd.model.robot.friction.gaussian = gaussian_from(v)),
    choice("sign_function", &SIGN_FUNCTION, "Sign function of the compensated friction (smooth: tanh(v/sign_epsilon), sgn(a) ramped over sign_accel_epsilon)", |m| m.sign_function, |m, v| m.sign_function = v),
    parameter("sign_epsilon", Unit::RadPerS, "Velocity scale of the smooth sign function", |m| m.sign_epsilon, |m, v| m.sign_epsilon = v),
    parameter("sign_accel_epsilon", Unit::RadPerS2, "Half-width of the smooth acceleration sign's ramp in the Gaussian amplitude", |m| m.sign_accel_epsilon, |m, v| m.sign_accel_epsilon = v),
    gain!("Kp1", pid.kp[0], Unit::NmPerRad, "PID proportional gain, joint 1"),
    gain!("Kp2", pid.kp[1], Unit::NmPerRad, "PID proportional gain, joint 2"),
    gain!("Ki1", pid.ki[0], Unit::NmPerRadS, "PID integral gain, joint 1"),
    gain!("Ki2", pid.ki[1], Unit::NmPerRadS, "PID integral gain, joint 2"),
    gain!("Kd1", pid.kd[0], Unit::NmSPerRad, "PID derivative gain, joint 1"),
    gain!("Kd2", pid.kd[1], Unit::NmSPerRad, "PID derivative gain, joint 2"),
    gain!("S1", pd.s[0], Unit::PerS, "Diagonal of S in sigma = de + S e (MPD, NRC), joint 1"),
    gain!("S2", pd.s[1], Unit::PerS, "Diagonal of S in sigma = de + S e (MPD, NRC), joint 2"),
    gain!("P1", pd.p[0], Unit::NmPerRad, "Diagonal of P, position gain (MPD, NRC), joint 1"),
    gain!("P2", pd.p[1], Unit::NmPerRad, "Diagonal of P, position gain (MPD, NRC), joint 2"),
    gain!("D1", pd.d[0], Unit::NmSPerRad, "Diagonal of D, velocity gain (MPD, NRC), joint 1"),
    gain!("D2", pd.d[1], Unit::NmSPerRad, "Diagonal of D, velocity gain (MPD, NRC), joint 2"),
    gain!("rho", rho, Unit::One, "NRC uncertainty bound rho of (27), (29)-(30); the paper's units are not consistent, so none is declared"),
    gain!("gamma", gamma, Unit::One, "NRC design gain gamma of (29)-(30)"),
    gain!("epsilon", epsilon, Unit::One, "NRC design constant epsilon of (28)"),
    gain!("m1", pd.model.robot.m1, Unit::Kg, "Nominal model: mass of link 1"),
    gain!("m2", pd.model.robot.m2, Unit::Kg, "Nominal model: mass of link 2"),
    gain!("m3", pd.model.robot.m3, Unit::Kg, "Nominal model: mass of the joint-2 motor"),
    gain!("m4", pd.model.robot.m4, Unit::Kg, "Nominal model: mass of the end components"),
    gain!("I1", pd.model.robot.i1, Unit::KgM2, "Nominal model: inertia of link 1 about its centre of mass"),
    gain!("I2", pd.model.robot.i2, Unit::KgM2, "Nominal model: inertia of link 2 about its centre of mass"),
    gain!("c1", pd.model.robot.c1, Unit::M, "Nominal model: distance O to the centre of mass of link 1"),
    gain!("c2", pd.model.robot.c2, Unit::M, "Nominal model: distance A to the centre of mass of link 2"),
    gain!("l1", pd.model.robot.l1, Unit::M, "Nominal model: length of link 1"),
    gain!("l2", pd.model.robot.l2, Unit::M, "Nominal model: length of link 2"),
    gain!("l3", pd.model.robot.l3, Unit::M, "Nominal model: distance O to the joint-2 motor"),
    gain!("fc1", pd.model.robot.friction.fc1, Unit::Nm, "Nominal model: Coulomb friction of joint 1"),
    gain!("fc2", pd.model.robot.friction.fc2, Unit::Nm, "Nominal model: Coulomb friction of joint 2"),
    gain!("fs1", pd.model.robot.friction.fs1, Unit::Nm, "Nominal model: static friction of joint 1"),
    gain!("fs2", pd.model.robot.friction.fs2, Unit::Nm, "Nominal model: static friction of joint 2"),
    gain!("fv1", pd.model.robot.friction.fv1, Unit::NmSPerRad, "Nominal model: viscous friction of joint 1"),
    gain!("fv2", pd.model.robot.friction.fv2, Unit::NmSPerRad, "Nominal model: viscous friction of joint 2"),
    gain!("ws", pd.model.robot.friction.ws, Unit::RadPerS, "Nominal model: Stribeck velocity"),
    gain!("d", pd.model.robot.friction.d, Unit::One, "Nominal model: Gaussian-width coefficient of the acceleration sign"),
    gain!("c", pd.model.robot.friction.c, Unit::One, "Nominal model: Gaussian-width coefficient of the velocity sign"),
    gain!("l", pd.model.robot.friction.l, Unit::One, "Nominal model: share of Coulomb friction in the Gaussian amplitude"),
    output("e1", Causality::Local, Unit::Rad, Variability::Discrete, "Tracking error q1 - qd1 of the current inputs", |m| m.inputs[0] - m.inputs[4]),
    output("e2", Causality::Local, Unit::Rad, Variability::Discrete, "Tracking error q2 - qd2 of the current inputs", |m| m.inputs[1] - m.inputs[5]),
];

impl FmuModel for ControllerFmu {
    const MODEL_IDENTIFIER: &'static str = "ScaraController";
    const DESCRIPTION: &'static str =
        "PID, model-based PD and the robust controller NRC of the SCARA paper, sampled with a zero-order hold";
    const DIRECT_FEEDTHROUGH: bool = true;

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn with_defaults() -> Self {
        Self::default()
    }

    fn validate(&self) -> Result<(), String> {
        if self.sign_function == 2 {
            for (name, value) in [
                ("sign_epsilon", self.sign_epsilon),
                ("sign_accel_epsilon", self.sign_accel_epsilon),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(format!("{name} = {value}: must be positive"));
                }
            }
        }
        self.build_law().validate().map_err(|e| e.to_string())
    }

    fn start(&mut self, _start_time: f64) {
        self.law = self.build_law();
    }

    fn update_outputs(&mut self) {
        let tau = self.law.torque(&self.input());
        self.tau = [tau[0], tau[1]];
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        let input = self.input();
        self.law.advance(&input, h);
        Ok(())
    }
}
