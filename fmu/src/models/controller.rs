//! `ScaraController`: the paper's PID, MPD and NRC behind one FMU. The torque outputs are
//! `torque(inputs)` with the controller's current state; a step of `h` advances that
//! state (PID's integral) by `h` with the inputs held, as `scara_models::sim::simulate`
//! does once per control period.

use nalgebra::Vector2;
use scara_models::control::{ControlInputRanges, NrcRanges, PdRanges, PidRanges};
use scara_models::friction::SignRanges;
use scara_models::params::{FrictionRanges, RobotRanges};
use scara_models::{
    ControlInput, ControlLaw, ControlLawKind, Controller, FrictionParams, ModelBasedPd,
    NominalModel, Pid, ReferenceSample, RobotParams, RobustController, SignFunction,
    SignFunctionKind,
};
use serde::{Deserialize, Serialize};

use super::sign_scales;
use crate::enumerations::item_value;
use crate::error::FmuModelError;
use crate::model::FmuModel;
use crate::variables::{
    enumeration, input, output, parameter, Causality, Table, Unit, Variability, Variable,
};

/// Parameters, inputs and state of the controller FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerFmu {
    /// Which law runs (the variable `control_law`).
    #[serde(
        serialize_with = "item_value::serialize",
        deserialize_with = "item_value::deserialize::<ControllerFmu, _, _>"
    )]
    pub law_kind: ControlLawKind,
    /// PID gains (its `integral` is unused here: the running law holds it).
    pub pid: Pid,
    /// MPD gains and the nominal model (also NRC's PD part); `pd.model.sign` is rebuilt
    /// from the three sign fields below.
    pub pd: ModelBasedPd,
    /// NRC's ρ (N·m).
    pub rho: f64,
    /// NRC's γ (s/(N·m·rad)).
    pub gamma: f64,
    /// NRC's ε (N·m·rad/s).
    pub epsilon: f64,
    /// The sign function of the nominal friction, exact or smooth with the scales below.
    #[serde(
        serialize_with = "item_value::serialize",
        deserialize_with = "item_value::deserialize::<ControllerFmu, _, _>"
    )]
    pub sign_function: SignFunctionKind,
    /// ε of the smooth sign (rad/s).
    pub sign_epsilon: f64,
    /// ε_a of the smooth acceleration sign (rad/s²).
    pub sign_accel_epsilon: f64,
    /// The measured state and the reference, held since they were last set.
    pub inputs: ControllerInputs,
    /// The running law, built from the parameters at initialization.
    pub law: ControlLaw,
    /// Torque for the current inputs and state (N·m), `[tau1, tau2]`.
    pub tau: [f64; 2],
}

/// The controller's inputs: measured angles and velocities, and the reference with its
/// first two derivatives. In FMU states they are `[q1, q2, dq1, dq2, qd1, qd2, dqd1, dqd2,
/// ddqd1, ddqd2]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 10]", into = "[f64; 10]")]
pub struct ControllerInputs {
    /// Measured joint 1 angle (rad).
    pub q1: f64,
    /// Measured joint 2 angle (rad).
    pub q2: f64,
    /// Measured joint 1 velocity (rad/s).
    pub dq1: f64,
    /// Measured joint 2 velocity (rad/s).
    pub dq2: f64,
    /// Desired joint 1 angle (rad).
    pub qd1: f64,
    /// Desired joint 2 angle (rad).
    pub qd2: f64,
    /// Desired joint 1 velocity (rad/s).
    pub dqd1: f64,
    /// Desired joint 2 velocity (rad/s).
    pub dqd2: f64,
    /// Desired joint 1 acceleration (rad/s²).
    pub ddqd1: f64,
    /// Desired joint 2 acceleration (rad/s²).
    pub ddqd2: f64,
}

impl ControllerInputs {
    /// What a control law reads.
    #[inline]
    pub fn control_input(&self) -> ControlInput {
        ControlInput {
            q: Vector2::new(self.q1, self.q2),
            dq: Vector2::new(self.dq1, self.dq2),
            reference: ReferenceSample {
                q: Vector2::new(self.qd1, self.qd2),
                dq: Vector2::new(self.dqd1, self.dqd2),
                ddq: Vector2::new(self.ddqd1, self.ddqd2),
            },
        }
    }
}

impl From<[f64; 10]> for ControllerInputs {
    fn from([q1, q2, dq1, dq2, qd1, qd2, dqd1, dqd2, ddqd1, ddqd2]: [f64; 10]) -> Self {
        ControllerInputs {
            q1,
            q2,
            dq1,
            dq2,
            qd1,
            qd2,
            dqd1,
            dqd2,
            ddqd1,
            ddqd2,
        }
    }
}

impl From<ControllerInputs> for [f64; 10] {
    fn from(u: ControllerInputs) -> Self {
        [
            u.q1, u.q2, u.dq1, u.dq2, u.qd1, u.qd2, u.dqd1, u.dqd2, u.ddqd1, u.ddqd2,
        ]
    }
}

impl Default for ControllerFmu {
    fn default() -> Self {
        let nrc = RobustController::default();
        let sign = nrc.pd.model.sign;
        let (sign_epsilon, sign_accel_epsilon) = sign_scales(sign);
        let mut c = Self {
            law_kind: ControlLawKind::Nrc,
            pid: Pid::default(),
            pd: nrc.pd,
            rho: nrc.rho,
            gamma: nrc.gamma,
            epsilon: nrc.epsilon,
            sign_function: sign.kind(),
            sign_epsilon,
            sign_accel_epsilon,
            inputs: ControllerInputs::default(),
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
        pd.model.sign = SignFunction::of_kind(
            self.sign_function,
            self.sign_epsilon,
            self.sign_accel_epsilon,
        );
        match self.law_kind {
            ControlLawKind::Pid => ControlLaw::Pid(Pid {
                integral: Vector2::zeros(),
                ..self.pid
            }),
            ControlLawKind::Mpd => ControlLaw::Mpd(pd),
            ControlLawKind::Nrc => ControlLaw::Nrc(RobustController {
                pd,
                rho: self.rho,
                gamma: self.gamma,
                epsilon: self.epsilon,
            }),
        }
    }

    /// The nominal model, read-only.
    pub fn nominal(&self) -> &NominalModel {
        &self.pd.model
    }
}

macro_rules! signal {
    ($range:expr, $field:ident, $desc:literal) => {
        input(
            $range.name,
            $range,
            Variability::Discrete,
            $desc,
            |m: &ControllerFmu| m.inputs.$field,
            |m: &mut ControllerFmu, v| m.inputs.$field = v,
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

/// The variable table, in value-reference order: adding a variable is adding its row.
static VARIABLES: &[Variable<ControllerFmu>] = &[
    signal!(IN.q[0], q1, "Measured joint 1 angle"),
    signal!(IN.q[1], q2, "Measured joint 2 angle"),
    signal!(IN.dq[0], dq1, "Measured joint 1 velocity"),
    signal!(IN.dq[1], dq2, "Measured joint 2 velocity"),
    signal!(IN.qd[0], qd1, "Desired joint 1 angle"),
    signal!(IN.qd[1], qd2, "Desired joint 2 angle"),
    signal!(IN.dqd[0], dqd1, "Desired joint 1 velocity"),
    signal!(IN.dqd[1], dqd2, "Desired joint 2 velocity"),
    signal!(IN.ddqd[0], ddqd1, "Desired joint 1 acceleration"),
    signal!(IN.ddqd[1], ddqd2, "Desired joint 2 acceleration"),
    output("tau1", Causality::Output, Unit::Nm, Variability::Discrete, "Commanded joint 1 torque for the current inputs", |m| m.tau[0]),
    output("tau2", Causality::Output, Unit::Nm, Variability::Discrete, "Commanded joint 2 torque for the current inputs", |m| m.tau[1]),
    enumeration!("control_law", "Control law (PID, MPD or NRC)", law_kind),
    enumeration!("compensation", "Friction law compensated in the nominal model (MPD, NRC)", pd.model.compensation),
    enumeration!("gaussian", "Form of the Gaussian reversal term in the compensated friction", pd.model.robot.friction.gaussian),
    enumeration!("sign_function", "Sign function of the compensated friction (smooth: tanh(v/sign_epsilon), sgn(a) ramped over sign_accel_epsilon)", sign_function),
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
    output("e1", Causality::Local, Unit::Rad, Variability::Discrete, "Tracking error q1 - qd1 of the current inputs", |m| m.inputs.q1 - m.inputs.qd1),
    output("e2", Causality::Local, Unit::Rad, Variability::Discrete, "Tracking error q2 - qd2 of the current inputs", |m| m.inputs.q2 - m.inputs.qd2),
];

impl FmuModel for ControllerFmu {
    const MODEL_IDENTIFIER: &'static str = "ScaraController";
    const DESCRIPTION: &'static str =
        "PID, model-based PD and the robust controller NRC of the SCARA paper, sampled with a zero-order hold";
    const DIRECT_FEEDTHROUGH: bool = true;

    fn table() -> Table<Self> {
        Table::new(VARIABLES)
    }

    fn with_defaults() -> Self {
        Self::default()
    }

    fn validate(&self) -> Result<(), FmuModelError> {
        Ok(self.build_law().validate()?)
    }

    fn check_state(&self, _time: f64) -> Result<(), FmuModelError> {
        // The running law must be the one the parameters build, up to PID's integral,
        // which must be in range.
        let mut expected = self.build_law();
        if let (ControlLaw::Pid(running), ControlLaw::Pid(built)) = (&self.law, &mut expected) {
            for (range, value) in Pid::RANGES.integral.iter().zip(running.integral.iter()) {
                range.check(*value)?;
            }
            built.integral = running.integral;
        }
        if self.law != expected {
            return Err(FmuModelError::Inconsistent(
                "the running control law does not match the controller's parameters",
            ));
        }
        Ok(())
    }

    fn start(&mut self, _start_time: f64) {
        self.law = self.build_law();
    }

    fn update_outputs(&mut self) {
        let tau = self.law.torque(&self.inputs.control_input());
        self.tau = [tau[0], tau[1]];
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), FmuModelError> {
        // Only PID has a state (MPD and NRC advance nothing); a step that would take its
        // integral out of range is not taken.
        if let ControlLaw::Pid(p) = &mut self.law {
            let before = p.integral;
            p.advance(&self.inputs.control_input(), h);
            if let Err(e) = p.validate() {
                p.integral = before;
                return Err(e.into());
            }
        }
        Ok(())
    }
}
