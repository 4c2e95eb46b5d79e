//! The paper's three controllers behind one trait: PID, the model-based PD (MPD, (28)
//! without its robust term) and the robust controller NRC (28)–(30).

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::dynamics::InertiaConstants;
use crate::error::ModelError;
use crate::friction::{friction_torque, FrictionModel, SignFunction};
use crate::params::RobotParams;
use crate::reference::ReferenceSample;

/// What a controller sees at a control instant: the measured joint state and the reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlInput {
    /// Measured angles `θ` (rad).
    pub q: Vector2<f64>,
    /// Measured velocities `θ̇` (rad/s).
    pub dq: Vector2<f64>,
    /// Reference `θd`, `θ̇d`, `θ̈d`.
    pub reference: ReferenceSample,
}

impl From<[f64; 10]> for ControlInput {
    /// From `[q1, q2, dq1, dq2, qd1, qd2, dqd1, dqd2, ddqd1, ddqd2]`, the order of the
    /// controller FMU's inputs.
    fn from(u: [f64; 10]) -> Self {
        ControlInput {
            q: Vector2::new(u[0], u[1]),
            dq: Vector2::new(u[2], u[3]),
            reference: ReferenceSample {
                q: Vector2::new(u[4], u[5]),
                dq: Vector2::new(u[6], u[7]),
                ddq: Vector2::new(u[8], u[9]),
            },
        }
    }
}

impl ControlInput {
    /// Tracking error `e = θ − θd` (19).
    pub fn error(&self) -> Vector2<f64> {
        self.q - self.reference.q
    }
    /// Velocity error `ė = θ̇ − θ̇d` (20).
    pub fn error_rate(&self) -> Vector2<f64> {
        self.dq - self.reference.dq
    }
}

/// A joint-torque control law, sampled with a zero-order hold.
///
/// `torque` is the output for the current input and the controller's current state;
/// `advance` moves that state (PID's integral) on by one control period.
pub trait Controller {
    /// Commanded torque (N·m).
    fn torque(&self, x: &ControlInput) -> Vector2<f64>;
    /// Advance the internal state over `dt` seconds after `x` was applied.
    fn advance(&mut self, _x: &ControlInput, _dt: f64) {}
    /// Return to the initial state.
    fn reset(&mut self) {}
}

/// `τ = −(Kp e + Ki ∫e dt + Kd ė)`, with the integral as a left Riemann sum over control
/// periods (so the torque at `t_k` uses the errors up to `t_{k−1}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pid {
    /// Proportional gains (N·m/rad).
    pub kp: Vector2<f64>,
    /// Integral gains (N·m/(rad·s)).
    pub ki: Vector2<f64>,
    /// Derivative gains (N·m·s/rad).
    pub kd: Vector2<f64>,
    /// `∫e dt` so far (rad·s).
    pub integral: Vector2<f64>,
}

impl Default for Pid {
    /// The paper's gains: `Kp = [120, 95]`, `Ki = [0.1, 0.1]`, `Kd = [20, 22]`.
    fn default() -> Self {
        Self {
            kp: Vector2::new(120.0, 95.0),
            ki: Vector2::new(0.1, 0.1),
            kd: Vector2::new(20.0, 22.0),
            integral: Vector2::zeros(),
        }
    }
}

impl Controller for Pid {
    fn torque(&self, x: &ControlInput) -> Vector2<f64> {
        -(self.kp.component_mul(&x.error())
            + self.ki.component_mul(&self.integral)
            + self.kd.component_mul(&x.error_rate()))
    }
    fn advance(&mut self, x: &ControlInput, dt: f64) {
        self.integral += x.error() * dt;
    }
    fn reset(&mut self) {
        self.integral = Vector2::zeros();
    }
}

/// The controller's nominal model `M̄, C̄, F̄`: the robot it believes it drives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NominalModel {
    /// Nominal geometry, masses and friction.
    pub robot: RobotParams,
    /// Friction law compensated in `F̄`.
    pub compensation: FrictionModel,
    /// Sign function used by `F̄`.
    pub sign: SignFunction,
}

impl Default for NominalModel {
    fn default() -> Self {
        Self {
            robot: RobotParams::default(),
            compensation: FrictionModel::StribeckGaussian,
            sign: SignFunction::default(),
        }
    }
}

impl NominalModel {
    /// `M̄(q)`, `C̄(q, q̇)` at the measured state.
    pub fn matrices(&self, q: &Vector2<f64>, dq: &Vector2<f64>) -> (Matrix2<f64>, Matrix2<f64>) {
        let k = InertiaConstants::nominal(&self.robot);
        (k.inertia_matrix(q[1]), k.coriolis_matrix(q[1], dq))
    }

    /// `F̄`, evaluated at the measured velocity and the desired acceleration `θ̈d`.
    pub fn friction(&self, x: &ControlInput) -> Vector2<f64> {
        friction_torque(
            self.compensation,
            &self.robot.friction,
            self.sign,
            &x.dq,
            &x.reference.ddq,
        )
    }
}

/// Model-based PD (MPD): (28) without the robust term,
/// `τ = M̄(θ̈d − S ė) + C̄(θ̇d − S e) + F̄ − P e − D ė`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelBasedPd {
    /// Diagonal of `S` (1/s).
    pub s: Vector2<f64>,
    /// Diagonal of `P` (N·m/rad).
    pub p: Vector2<f64>,
    /// Diagonal of `D` (N·m·s/rad).
    pub d: Vector2<f64>,
    /// Nominal model.
    pub model: NominalModel,
}

impl Default for ModelBasedPd {
    /// The paper's gains: `S = diag(1, 1)`, `P = diag(260, 195)`, `D = diag(37, 25)`.
    fn default() -> Self {
        Self {
            s: Vector2::new(1.0, 1.0),
            p: Vector2::new(260.0, 195.0),
            d: Vector2::new(37.0, 25.0),
            model: NominalModel::default(),
        }
    }
}

impl ModelBasedPd {
    /// `σ = ė + S e` (the sliding variable of (29)–(31)).
    pub fn sigma(&self, x: &ControlInput) -> Vector2<f64> {
        x.error_rate() + self.s.component_mul(&x.error())
    }
}

impl Controller for ModelBasedPd {
    fn torque(&self, x: &ControlInput) -> Vector2<f64> {
        let (e, de) = (x.error(), x.error_rate());
        let (m, c) = self.model.matrices(&x.q, &x.dq);
        let r = &x.reference;
        m * (r.ddq - self.s.component_mul(&de))
            + c * (r.dq - self.s.component_mul(&e))
            + self.model.friction(x)
            - self.p.component_mul(&e)
            - self.d.component_mul(&de)
    }
}

/// The robust controller NRC, (28)–(30): the model-based PD plus
/// `−β/(η + ε)` with `β = γ² ρ⁴ ‖σ‖² σ` and `η = γ ρ² ‖σ‖²`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobustController {
    /// The model-based PD part.
    pub pd: ModelBasedPd,
    /// Uncertainty bound ρ (N·m), (27).
    pub rho: f64,
    /// Design gain γ (1/N·m).
    pub gamma: f64,
    /// Design constant ε (N·m²·s/rad, the units of η).
    pub epsilon: f64,
}

impl Default for RobustController {
    /// The paper's: `ρ = 2`, `γ = 1.55`, `ε = 1.5`, with the MPD gains.
    fn default() -> Self {
        Self {
            pd: ModelBasedPd::default(),
            rho: 2.0,
            gamma: 1.55,
            epsilon: 1.5,
        }
    }
}

impl RobustController {
    /// The robust term `−β/(η + ε)` alone (N·m).
    pub fn robust_term(&self, x: &ControlInput) -> Vector2<f64> {
        let sigma = self.pd.sigma(x);
        let n2 = sigma.norm_squared();
        let eta = self.gamma * self.rho * self.rho * n2; // (30)
        let beta = sigma * (self.gamma * eta * self.rho * self.rho); // (29): γ²ρ⁴‖σ‖²σ
        -beta / (eta + self.epsilon)
    }
}

impl Controller for RobustController {
    fn torque(&self, x: &ControlInput) -> Vector2<f64> {
        self.pd.torque(x) + self.robust_term(x)
    }
}

/// The name of a control law on the command line and in files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControlLawKind {
    /// PID.
    Pid,
    /// Model-based PD.
    Mpd,
    /// The paper's robust controller.
    Nrc,
}

impl ControlLawKind {
    /// All three, in the paper's order.
    pub const ALL: [ControlLawKind; 3] = [
        ControlLawKind::Pid,
        ControlLawKind::Mpd,
        ControlLawKind::Nrc,
    ];

    /// Lower-case name: `pid`, `mpd`, `nrc`.
    pub fn name(self) -> &'static str {
        match self {
            ControlLawKind::Pid => "pid",
            ControlLawKind::Mpd => "mpd",
            ControlLawKind::Nrc => "nrc",
        }
    }

    /// Upper-case label as the paper writes it.
    pub fn label(self) -> &'static str {
        match self {
            ControlLawKind::Pid => "PID",
            ControlLawKind::Mpd => "MPD",
            ControlLawKind::Nrc => "NRC",
        }
    }
}

/// Any of the three controllers, for code that picks one at run time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "law")]
pub enum ControlLaw {
    /// PID.
    Pid(Pid),
    /// Model-based PD.
    Mpd(ModelBasedPd),
    /// The paper's robust controller.
    Nrc(RobustController),
}

impl ControlLaw {
    /// The paper's controller of that kind, with `model` as its nominal model (ignored by
    /// PID, which has none).
    pub fn paper(kind: ControlLawKind, model: NominalModel) -> Self {
        let pd = ModelBasedPd {
            model,
            ..ModelBasedPd::default()
        };
        match kind {
            ControlLawKind::Pid => ControlLaw::Pid(Pid::default()),
            ControlLawKind::Mpd => ControlLaw::Mpd(pd),
            ControlLawKind::Nrc => ControlLaw::Nrc(RobustController {
                pd,
                ..RobustController::default()
            }),
        }
    }

    /// Which law this is.
    pub fn kind(&self) -> ControlLawKind {
        match self {
            ControlLaw::Pid(_) => ControlLawKind::Pid,
            ControlLaw::Mpd(_) => ControlLawKind::Mpd,
            ControlLaw::Nrc(_) => ControlLawKind::Nrc,
        }
    }

    /// The nominal model, for the model-based laws.
    pub fn nominal_model(&self) -> Option<&NominalModel> {
        match self {
            ControlLaw::Pid(_) => None,
            ControlLaw::Mpd(c) => Some(&c.model),
            ControlLaw::Nrc(c) => Some(&c.pd.model),
        }
    }

    /// Check gains and nominal model; the error names the offending gain.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ModelError::InvalidParameter {
                    name: name.to_owned(),
                    value: v,
                    reason: "must be positive".to_owned(),
                })
            }
        };
        let non_negative = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ModelError::InvalidParameter {
                    name: name.to_owned(),
                    value: v,
                    reason: "must be zero or positive".to_owned(),
                })
            }
        };
        let pd_gains = |pd: &ModelBasedPd| -> Result<(), ModelError> {
            for i in 0..2 {
                positive(&format!("S{}", i + 1), pd.s[i])?;
                positive(&format!("P{}", i + 1), pd.p[i])?;
                positive(&format!("D{}", i + 1), pd.d[i])?;
            }
            pd.model.robot.validate()
        };
        match self {
            ControlLaw::Pid(c) => {
                for i in 0..2 {
                    non_negative(&format!("Kp{}", i + 1), c.kp[i])?;
                    non_negative(&format!("Ki{}", i + 1), c.ki[i])?;
                    non_negative(&format!("Kd{}", i + 1), c.kd[i])?;
                }
                Ok(())
            }
            ControlLaw::Mpd(c) => pd_gains(c),
            ControlLaw::Nrc(c) => {
                pd_gains(&c.pd)?;
                positive("rho", c.rho)?;
                positive("gamma", c.gamma)?;
                positive("epsilon", c.epsilon)
            }
        }
    }
}

impl Controller for ControlLaw {
    fn torque(&self, x: &ControlInput) -> Vector2<f64> {
        match self {
            ControlLaw::Pid(c) => c.torque(x),
            ControlLaw::Mpd(c) => c.torque(x),
            ControlLaw::Nrc(c) => c.torque(x),
        }
    }
    fn advance(&mut self, x: &ControlInput, dt: f64) {
        match self {
            ControlLaw::Pid(c) => c.advance(x, dt),
            ControlLaw::Mpd(c) => c.advance(x, dt),
            ControlLaw::Nrc(c) => c.advance(x, dt),
        }
    }
    fn reset(&mut self) {
        match self {
            ControlLaw::Pid(c) => c.reset(),
            ControlLaw::Mpd(c) => c.reset(),
            ControlLaw::Nrc(c) => c.reset(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(e: [f64; 2], de: [f64; 2]) -> ControlInput {
        ControlInput {
            q: Vector2::new(0.2 + e[0], -0.1 + e[1]),
            dq: Vector2::new(0.3 + de[0], 0.1 + de[1]),
            reference: ReferenceSample {
                q: Vector2::new(0.2, -0.1),
                dq: Vector2::new(0.3, 0.1),
                ddq: Vector2::new(-0.4, 0.2),
            },
        }
    }

    #[test]
    fn pid_integrates_the_error() {
        let mut pid = Pid::default();
        let x = input([0.01, -0.02], [0.0, 0.0]);
        let before = pid.torque(&x);
        assert!((before[0] + 1.2).abs() < 1e-12 && (before[1] - 1.9).abs() < 1e-12);
        pid.advance(&x, 0.5);
        assert!((pid.integral[0] - 0.005).abs() < 1e-15);
        pid.reset();
        assert_eq!(pid.integral, Vector2::zeros());
    }

    #[test]
    fn nrc_equals_mpd_at_zero_error_and_opposes_sigma() {
        let nrc = RobustController::default();
        let x0 = input([0.0, 0.0], [0.0, 0.0]);
        assert_eq!(nrc.torque(&x0), nrc.pd.torque(&x0));
        let x = input([0.05, -0.03], [0.1, 0.02]);
        let r = nrc.robust_term(&x);
        let sigma = nrc.pd.sigma(&x);
        assert!(r.dot(&sigma) < 0.0);
        // (43): σᵀβ/(η+ε) = η²/(η+ε).
        let eta = nrc.gamma * nrc.rho.powi(2) * sigma.norm_squared();
        assert!((-sigma.dot(&r) - eta * eta / (eta + nrc.epsilon)).abs() < 1e-12);
    }

    #[test]
    fn mpd_with_exact_model_cancels_the_dynamics() {
        // With e = ė = 0 the MPD torque is the nominal inverse dynamics M̄θ̈d + C̄θ̇d + F̄.
        let mpd = ModelBasedPd::default();
        let x = input([0.0, 0.0], [0.0, 0.0]);
        let (m, c) = mpd.model.matrices(&x.q, &x.dq);
        let expected = m * x.reference.ddq + c * x.reference.dq + mpd.model.friction(&x);
        assert!((mpd.torque(&x) - expected).norm() < 1e-12);
    }

    #[test]
    fn negative_gain_is_named() {
        let mut law = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default());
        if let ControlLaw::Nrc(c) = &mut law {
            c.gamma = -1.0;
        }
        assert!(law.validate().unwrap_err().to_string().contains("gamma"));
    }
}
