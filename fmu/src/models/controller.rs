//! `ScaraController`: the paper's PID, MPD and NRC behind one FMU. The torque outputs are
//! `torque(inputs)` with the controller's current state; a step of `h` advances that
//! state (PID's integral) by `h` with the inputs held, as `scara_models::sim::simulate`
//! does once per control period.

use nalgebra::Vector2;
use scara_models::control::{ControlInputRanges, NrcRanges, PdRanges, PidRanges};
use scara_models::friction::SignRanges;
use scara_models::params::{FrictionRanges, RobotRanges};
use scara_models::{
    ControlInput, ControlLaw, Controller, FrictionParams, ModelBasedPd, NominalModel, Pid,
    RobotParams, RobustController, SignFunction,
};
use serde::{Deserialize, Serialize};

use super::plant::{
    finite, friction_from, friction_index, gaussian_from, gaussian_index, sign_fields, sign_from,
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
    /// NRC's ρ (N·m).
    pub rho: f64,
    /// NRC's γ (s/(N·m·rad)).
    pub gamma: f64,
    /// NRC's ε (N·m·rad/s).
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
    ($range:expr, $i:literal, $desc:literal) => {
        input(
            $range.name,
            $range,
            Variability::Discrete,
            $desc,
            |m: &ControllerFmu| m.inputs[$i],
            |m: &mut ControllerFmu, v| m.inputs[$i] = v,
        )
    };
}

macro_rules! gain {
    ($range:expr, $($path:ident).+ [$i:literal], $desc:literal) => {
        parameter(
            $range.name,
            $range,
            $desc,
            |m: &ControllerFmu| m.$($path).+[$i],
            |m: &mut ControllerFmu, v| m.$($path).+[$i] = v,
        )
    };
    ($range:expr, $($path:ident).+, $desc:literal) => {
        parameter(
            $range.name,
            $range,
            $desc,
            |m: &ControllerFmu| m.$($path).+,
            |m: &mut ControllerFmu, v| m.$($path).+ = v,
        )
    };
}

const IN: ControlInputRanges = ControlInput::RANGES;
const PID: PidRanges = Pid::RANGES;
const PD: PdRanges = ModelBasedPd::RANGES;
const NRC: NrcRanges = RobustController::RANGES;
const ROBOT: RobotRanges = RobotParams::RANGES;
const FRICTION: FrictionRanges = FrictionParams::RANGES;
const SIGN: SignRanges = SignFunction::RANGES;

static VARIABLES: [Variable<ControllerFmu>; 56] = [
    signal!(IN.q[0], 0, "Measured joint 1 angle"),
    signal!(IN.q[1], 1, "Measured joint 2 angle"),
    signal!(IN.dq[0], 2, "Measured joint 1 velocity"),
    signal!(IN.dq[1], 3, "Measured joint 2 velocity"),
    signal!(IN.qd[0], 4, "Desired joint 1 angle"),
    signal!(IN.qd[1], 5, "Desired joint 2 angle"),
    signal!(IN.dqd[0], 6, "Desired joint 1 velocity"),
    signal!(IN.dqd[1], 7, "Desired joint 2 velocity"),
    signal!(IN.ddqd[0], 8, "Desired joint 1 acceleration"),
    signal!(IN.ddqd[1], 9, "Desired joint 2 acceleration"),
    output("tau1", Causality::Output, Unit::Nm, Variability::Discrete, "Commanded joint 1 torque for the current inputs", |m| m.tau[0]),
    output("tau2", Causality::Output, Unit::Nm, Variability::Discrete, "Commanded joint 2 torque for the current inputs", |m| m.tau[1]),
    choice("control_law", &CONTROL_LAW, "Control law (PID, MPD or NRC)", |m| m.law_kind, |m, v| m.law_kind = v),
    choice("compensation", &FRICTION_MODEL, "Friction law compensated in the nominal model (MPD, NRC)", |m| friction_index(m.pd.model.compensation), |m, v| m.pd.model.compensation = friction_from(v)),
    choice("gaussian", &GAUSSIAN_FORM, "Form of the Gaussian reversal term in the compensated friction", |m| gaussian_index(m.pd.model.robot.friction.gaussian), |m, v| m.pd.model.robot.friction.gaussian = gaussian_from(v)),
    choice("sign_function", &SIGN_FUNCTION, "Sign function of the compensated friction (smooth: tanh(v/sign_epsilon), sgn(a) ramped over sign_accel_epsilon)", |m| m.sign_function, |m, v| m.sign_function = v),
    gain!(SIGN.epsilon, sign_epsilon, "Velocity scale of the smooth sign function"),
    gain!(SIGN.accel_epsilon, sign_accel_epsilon, "Half-width of the smooth acceleration sign's ramp in the Gaussian amplitude"),
    gain!(PID.kp[0], pid.kp[0], "PID proportional gain, joint 1"),
    gain!(PID.kp[1], pid.kp[1], "PID proportional gain, joint 2"),
    gain!(PID.ki[0], pid.ki[0], "PID integral gain, joint 1"),
    gain!(PID.ki[1], pid.ki[1], "PID integral gain, joint 2"),
    gain!(PID.kd[0], pid.kd[0], "PID derivative gain, joint 1"),
    gain!(PID.kd[1], pid.kd[1], "PID derivative gain, joint 2"),
    gain!(PD.s[0], pd.s[0], "Diagonal of S in sigma = de + S e (MPD, NRC), joint 1"),
    gain!(PD.s[1], pd.s[1], "Diagonal of S in sigma = de + S e (MPD, NRC), joint 2"),
    gain!(PD.p[0], pd.p[0], "Diagonal of P, position gain (MPD, NRC), joint 1"),
    gain!(PD.p[1], pd.p[1], "Diagonal of P, position gain (MPD, NRC), joint 2"),
    gain!(PD.d[0], pd.d[0], "Diagonal of D, velocity gain (MPD, NRC), joint 1"),
    gain!(PD.d[1], pd.d[1], "Diagonal of D, velocity gain (MPD, NRC), joint 2"),
    gain!(NRC.rho, rho, "NRC uncertainty bound rho of (27), (29)-(30): bounds the torque-like uncertainty |Phi| of (26)"),
    gain!(NRC.gamma, gamma, "NRC design gain gamma of (29)-(30); gamma rho^2 sigma is a torque"),
    gain!(NRC.epsilon, epsilon, "NRC design constant epsilon of (28), positive; in the unit of eta = gamma rho^2 |sigma|^2"),
    gain!(ROBOT.m1, pd.model.robot.m1, "Nominal model: mass of link 1"),
    gain!(ROBOT.m2, pd.model.robot.m2, "Nominal model: mass of link 2"),
    gain!(ROBOT.m3, pd.model.robot.m3, "Nominal model: mass of the joint-2 motor"),
    gain!(ROBOT.m4, pd.model.robot.m4, "Nominal model: mass of the end components"),
    gain!(ROBOT.i1, pd.model.robot.i1, "Nominal model: inertia of link 1 about its centre of mass"),
    gain!(ROBOT.i2, pd.model.robot.i2, "Nominal model: inertia of link 2 about its centre of mass"),
    gain!(ROBOT.c1, pd.model.robot.c1, "Nominal model: distance O to the centre of mass of link 1"),
    gain!(ROBOT.c2, pd.model.robot.c2, "Nominal model: distance A to the centre of mass of link 2"),
    gain!(ROBOT.l1, pd.model.robot.l1, "Nominal model: length of link 1"),
    gain!(ROBOT.l2, pd.model.robot.l2, "Nominal model: length of link 2"),
    gain!(ROBOT.l3, pd.model.robot.l3, "Nominal model: distance O to the joint-2 motor"),
    gain!(FRICTION.fc1, pd.model.robot.friction.fc1, "Nominal model: Coulomb friction of joint 1"),
    gain!(FRICTION.fc2, pd.model.robot.friction.fc2, "Nominal model: Coulomb friction of joint 2"),
    gain!(FRICTION.fs1, pd.model.robot.friction.fs1, "Nominal model: static friction of joint 1"),
    gain!(FRICTION.fs2, pd.model.robot.friction.fs2, "Nominal model: static friction of joint 2"),
    gain!(FRICTION.fv1, pd.model.robot.friction.fv1, "Nominal model: viscous friction of joint 1"),
    gain!(FRICTION.fv2, pd.model.robot.friction.fv2, "Nominal model: viscous friction of joint 2"),
    gain!(FRICTION.ws, pd.model.robot.friction.ws, "Nominal model: Stribeck velocity"),
    gain!(FRICTION.d, pd.model.robot.friction.d, "Nominal model: Gaussian-width coefficient of the acceleration sign"),
    gain!(FRICTION.c, pd.model.robot.friction.c, "Nominal model: Gaussian-width coefficient of the velocity sign"),
    gain!(FRICTION.l, pd.model.robot.friction.l, "Nominal model: share of Coulomb friction in the Gaussian amplitude"),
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
        self.build_law().validate().map_err(|e| e.to_string())
    }

    fn check_state(&self, _time: f64) -> Result<(), String> {
        // The running law must be the one the parameters build, up to PID's integral,
        // which must be in range.
        let mut expected = self.build_law();
        if let (ControlLaw::Pid(running), ControlLaw::Pid(built)) = (&self.law, &mut expected) {
            for (range, value) in Pid::RANGES.integral.iter().zip(running.integral.iter()) {
                range.check(*value).map_err(|e| e.to_string())?;
            }
            built.integral = running.integral;
        }
        if self.law != expected {
            return Err(
                "the running control law does not match the controller's parameters".into(),
            );
        }
        finite("tau", &self.tau)
    }

    fn start(&mut self, _start_time: f64) {
        self.law = self.build_law();
    }

    fn update_outputs(&mut self) -> Result<(), String> {
        let tau = self.law.torque(&self.input());
        self.tau = [tau[0], tau[1]];
        finite("tau", &self.tau).map_err(|e| format!("the commanded torque is not finite ({e})"))
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        // Only PID has a state (MPD and NRC advance nothing); a step that would take its
        // integral out of range is not taken.
        if let ControlLaw::Pid(p) = &mut self.law {
            let before = p.integral;
            p.advance(&ControlInput::from(self.inputs), h);
            if let Err(e) = p.validate() {
                p.integral = before;
                return Err(e.to_string());
            }
        }
        Ok(())
    }
}
