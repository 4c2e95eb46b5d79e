//! The paper's three controllers behind one trait: PID, the model-based PD (MPD, (28)
//! without its robust term) and the robust controller NRC (28)–(30).

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::dynamics::InertiaConstants;
use crate::error::ModelError;
use crate::friction::{friction_torque, FrictionModel, SignFunction};
use crate::params::RobotParams;
use crate::ranges::{Range, Unit, ACCELERATION, ANGLE, TIME, VELOCITY};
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

/// The range of each signal of a [`ControlInput`] ([`ControlInput::RANGES`]), under the
/// controller FMU's input names.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct ControlInputRanges {
    pub q: [Range; 2],
    pub dq: [Range; 2],
    pub qd: [Range; 2],
    pub dqd: [Range; 2],
    pub ddqd: [Range; 2],
}

impl ControlInput {
    /// Angles [`ANGLE`], velocities [`VELOCITY`], accelerations [`ACCELERATION`].
    pub const RANGES: ControlInputRanges = ControlInputRanges {
        q: [ANGLE.named("q1"), ANGLE.named("q2")],
        dq: [VELOCITY.named("dq1"), VELOCITY.named("dq2")],
        qd: [ANGLE.named("qd1"), ANGLE.named("qd2")],
        dqd: [VELOCITY.named("dqd1"), VELOCITY.named("dqd2")],
        ddqd: [ACCELERATION.named("ddqd1"), ACCELERATION.named("ddqd2")],
    };

    /// Check every signal against [`ControlInput::RANGES`]; the error names the signal.
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for i in 0..2 {
            r.q[i].check(self.q[i])?;
            r.dq[i].check(self.dq[i])?;
            r.qd[i].check(self.reference.q[i])?;
            r.dqd[i].check(self.reference.dq[i])?;
            r.ddqd[i].check(self.reference.ddq[i])?;
        }
        Ok(())
    }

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

/// The range of each field of [`Pid`] ([`Pid::RANGES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct PidRanges {
    pub kp: [Range; 2],
    pub ki: [Range; 2],
    pub kd: [Range; 2],
    /// `∫e dt`: at most the widest angle error over the longest time.
    pub integral: [Range; 2],
}

/// `|∫e dt|` can reach the widest error (twice [`ANGLE`]'s bound) held over the whole of
/// [`TIME`] (rad·s).
const INTEGRAL_BOUND: f64 = 2.0 * ANGLE.max * (TIME.max - TIME.min);

impl Pid {
    /// Gains from 0 to 1e6 (the paper's are 0.1 to 120).
    pub const RANGES: PidRanges = PidRanges {
        kp: [
            Range::new("Kp1", 0.0, 1e6, Unit::NmPerRad),
            Range::new("Kp2", 0.0, 1e6, Unit::NmPerRad),
        ],
        ki: [
            Range::new("Ki1", 0.0, 1e6, Unit::NmPerRadS),
            Range::new("Ki2", 0.0, 1e6, Unit::NmPerRadS),
        ],
        kd: [
            Range::new("Kd1", 0.0, 1e6, Unit::NmSPerRad),
            Range::new("Kd2", 0.0, 1e6, Unit::NmSPerRad),
        ],
        integral: [
            Range::new("integral1", -INTEGRAL_BOUND, INTEGRAL_BOUND, Unit::RadS),
            Range::new("integral2", -INTEGRAL_BOUND, INTEGRAL_BOUND, Unit::RadS),
        ],
    };

    /// Check gains and integral against [`Pid::RANGES`].
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for i in 0..2 {
            r.kp[i].check(self.kp[i])?;
            r.ki[i].check(self.ki[i])?;
            r.kd[i].check(self.kd[i])?;
            r.integral[i].check(self.integral[i])?;
        }
        Ok(())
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

/// The range of each gain of [`ModelBasedPd`] ([`ModelBasedPd::RANGES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct PdRanges {
    pub s: [Range; 2],
    pub p: [Range; 2],
    pub d: [Range; 2],
}

impl ModelBasedPd {
    /// `S` from 1e-6 to 1e4 1/s, `P` and `D` from 1e-6 to 1e6 (all positive, as the proof
    /// of (31)–(46) needs).
    pub const RANGES: PdRanges = PdRanges {
        s: [
            Range::new("S1", 1e-6, 1e4, Unit::PerS),
            Range::new("S2", 1e-6, 1e4, Unit::PerS),
        ],
        p: [
            Range::new("P1", 1e-6, 1e6, Unit::NmPerRad),
            Range::new("P2", 1e-6, 1e6, Unit::NmPerRad),
        ],
        d: [
            Range::new("D1", 1e-6, 1e6, Unit::NmSPerRad),
            Range::new("D2", 1e-6, 1e6, Unit::NmSPerRad),
        ],
    };

    /// Check the gains against [`ModelBasedPd::RANGES`] and the nominal model.
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for i in 0..2 {
            r.s[i].check(self.s[i])?;
            r.p[i].check(self.p[i])?;
            r.d[i].check(self.d[i])?;
        }
        self.model.robot.validate()?;
        self.model.sign.validate()
    }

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
///
/// Units: ρ bounds the torque-like uncertainty ‖Φ‖ of (26)–(27), so it is in N·m; the
/// robust term `β/(η + ε) = γ ρ² σ · η/(η + ε)` is a torque, so γ is in s/(N·m·rad); ε
/// is added to η and, in (45), to `1/(4γ)`, so it is in N·m·rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobustController {
    /// The model-based PD part.
    pub pd: ModelBasedPd,
    /// Uncertainty bound ρ (N·m), (27).
    pub rho: f64,
    /// Design gain γ (s/(N·m·rad)).
    pub gamma: f64,
    /// Design constant ε (N·m·rad/s, the unit of η), positive.
    pub epsilon: f64,
}

/// The range of NRC's own gains ([`RobustController::RANGES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct NrcRanges {
    pub rho: Range,
    pub gamma: Range,
    pub epsilon: Range,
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
    /// ρ from 1e-6 to 1e6 N·m, γ from 1e-6 to 1e6 s/(N·m·rad), ε from 1e-9 to 1e6
    /// N·m·rad/s (the paper's: 2, 1.55, 1.5).
    pub const RANGES: NrcRanges = NrcRanges {
        rho: Range::new("rho", 1e-6, 1e6, Unit::Nm),
        gamma: Range::new("gamma", 1e-6, 1e6, Unit::SPerNmRad),
        epsilon: Range::new("epsilon", 1e-9, 1e6, Unit::NmRadPerS),
    };

    /// Check the PD part and ρ, γ, ε against [`RobustController::RANGES`].
    pub fn validate(&self) -> Result<(), ModelError> {
        self.pd.validate()?;
        let r = &Self::RANGES;
        r.rho.check(self.rho)?;
        r.gamma.check(self.gamma)?;
        r.epsilon.check(self.epsilon)
    }

    /// The robust term `−β/(η + ε)` alone (N·m).
    ///
    /// Evaluated as `−γ ρ² σ · η/(η + ε)`, which (29)–(30) equals: `η/(η + ε)` lies in
    /// `[0, 1)` and no intermediate exceeds `γ ρ² ‖σ‖`, whereas `β` alone, a cube in σ,
    /// overflows for ‖σ‖ above 1e77 at the paper's gains and turns the torque into NaN.
    pub fn robust_term(&self, x: &ControlInput) -> Vector2<f64> {
        let sigma = self.pd.sigma(x);
        let g_rho2 = self.gamma * self.rho * self.rho;
        let eta = g_rho2 * sigma.norm_squared(); // (30)
        let share = if eta.is_finite() {
            eta / (eta + self.epsilon)
        } else {
            1.0
        };
        -sigma * (g_rho2 * share) // (29)/(η + ε) = γρ²σ η/(η + ε)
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

    /// Check gains and nominal model against their ranges ([`Pid::RANGES`],
    /// [`ModelBasedPd::RANGES`], [`RobustController::RANGES`], [`RobotParams::RANGES`]);
    /// the error names the offending gain.
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            ControlLaw::Pid(c) => c.validate(),
            ControlLaw::Mpd(c) => c.validate(),
            ControlLaw::Nrc(c) => c.validate(),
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

    /// One end of `r`, or (one time in five) a value inside it.
    pub(crate) fn corner(rng: &mut crate::test_support::Lcg, r: Range) -> f64 {
        let u = rng.uniform(0.0, 1.0);
        if u < 0.4 {
            r.min
        } else if u < 0.8 {
            r.max
        } else {
            rng.uniform(r.min, r.max)
        }
    }

    /// A signal at an end of `r`, at zero, at the smallest magnitudes (where products
    /// underflow), or inside.
    pub(crate) fn signal(rng: &mut crate::test_support::Lcg, r: Range) -> f64 {
        let k = (rng.uniform(0.0, 8.0)) as usize;
        [
            r.min,
            r.max,
            0.0,
            5e-324,
            -5e-324,
            1e-300,
            -1e-160,
            rng.uniform(r.min, r.max),
        ][k]
    }

    /// A robot at the corners of [`RobotParams::RANGES`] that still passes `validate`.
    pub(crate) fn corner_robot(rng: &mut crate::test_support::Lcg) -> RobotParams {
        loop {
            let r = RobotParams::RANGES;
            let f = r.friction;
            let mut p = RobotParams {
                m1: corner(rng, r.m1),
                m2: corner(rng, r.m2),
                m3: corner(rng, r.m3),
                m4: corner(rng, r.m4),
                i1: corner(rng, r.i1),
                i2: corner(rng, r.i2),
                c1: corner(rng, r.c1),
                c2: corner(rng, r.c2),
                l1: corner(rng, r.l1),
                l2: corner(rng, r.l2),
                l3: corner(rng, r.l3),
                ..RobotParams::default()
            };
            let fp = &mut p.friction;
            for (slot, range) in [
                (&mut fp.fc1, f.fc1),
                (&mut fp.fc2, f.fc2),
                (&mut fp.fs1, f.fs1),
                (&mut fp.fs2, f.fs2),
                (&mut fp.fv1, f.fv1),
                (&mut fp.fv2, f.fv2),
                (&mut fp.ws, f.ws),
                (&mut fp.d, f.d),
                (&mut fp.c, f.c),
                (&mut fp.l, f.l),
            ] {
                *slot = corner(rng, range);
            }
            fp.gaussian = crate::GaussianForm::ALL[(rng.uniform(0.0, 2.0)) as usize];
            if p.validate().is_ok() {
                return p;
            }
        }
    }

    /// A sign function with its scales at the corners of [`SignFunction::RANGES`].
    pub(crate) fn corner_sign(rng: &mut crate::test_support::Lcg) -> SignFunction {
        if rng.uniform(0.0, 1.0) < 0.3 {
            SignFunction::Exact
        } else {
            SignFunction::Smooth {
                epsilon: corner(rng, SignFunction::RANGES.epsilon),
                accel_epsilon: corner(rng, SignFunction::RANGES.accel_epsilon),
            }
        }
    }

    #[test]
    fn every_law_is_finite_at_the_corners_of_the_ranges() {
        let mut rng = crate::test_support::Lcg(2024);
        let ir = ControlInput::RANGES;
        for k in 0..30_000 {
            let model = NominalModel {
                robot: corner_robot(&mut rng),
                compensation: FrictionModel::ALL[k % 4],
                sign: corner_sign(&mut rng),
            };
            let (pr, dr, nr) = (Pid::RANGES, ModelBasedPd::RANGES, RobustController::RANGES);
            let mut pd = ModelBasedPd {
                model,
                ..ModelBasedPd::default()
            };
            let mut pid = Pid::default();
            for i in 0..2 {
                pd.s[i] = corner(&mut rng, dr.s[i]);
                pd.p[i] = corner(&mut rng, dr.p[i]);
                pd.d[i] = corner(&mut rng, dr.d[i]);
                pid.kp[i] = corner(&mut rng, pr.kp[i]);
                pid.ki[i] = corner(&mut rng, pr.ki[i]);
                pid.kd[i] = corner(&mut rng, pr.kd[i]);
                pid.integral[i] = corner(&mut rng, pr.integral[i]);
            }
            let nrc = RobustController {
                pd,
                rho: corner(&mut rng, nr.rho),
                gamma: corner(&mut rng, nr.gamma),
                epsilon: corner(&mut rng, nr.epsilon),
            };
            let mut x = ControlInput::default();
            for i in 0..2 {
                x.q[i] = signal(&mut rng, ir.q[i]);
                x.dq[i] = signal(&mut rng, ir.dq[i]);
                x.reference.q[i] = signal(&mut rng, ir.qd[i]);
                x.reference.dq[i] = signal(&mut rng, ir.dqd[i]);
                x.reference.ddq[i] = signal(&mut rng, ir.ddqd[i]);
            }
            x.validate().unwrap();
            for law in [
                ControlLaw::Pid(pid),
                ControlLaw::Mpd(pd),
                ControlLaw::Nrc(nrc),
            ] {
                law.validate().unwrap();
                let tau = law.torque(&x);
                assert!(
                    tau.iter().all(|t| t.is_finite()),
                    "{law:?} at {x:?}: {tau:?}"
                );
            }
        }
    }

    #[test]
    fn the_robust_term_stays_finite_where_beta_alone_overflows() {
        // ‖σ‖ = 1e100: β = γ²ρ⁴‖σ‖²σ is 1e300 times the paper's gains, past f64.
        let nrc = RobustController::default();
        let x = input([1e100, 0.0], [0.0, 0.0]);
        let r = nrc.robust_term(&x);
        let g_rho2 = nrc.gamma * nrc.rho * nrc.rho;
        assert!(r.iter().all(|v| v.is_finite()));
        assert!((r[0] / (-g_rho2 * 1e100) - 1.0).abs() < 1e-15, "{r:?}");
    }

    #[test]
    fn out_of_range_gains_and_signals_are_named_with_the_range() {
        let mut law = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default());
        if let ControlLaw::Nrc(c) = &mut law {
            c.rho = 1e200;
        }
        assert_eq!(
            law.validate().unwrap_err().to_string(),
            "rho = 1e200 N.m is outside its range [1e-6, 1e6] N.m"
        );
        let x = ControlInput {
            q: Vector2::new(1e154, 0.0),
            ..ControlInput::default()
        };
        assert!(x
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("q1 = 1e154 rad"));
        let pid = Pid {
            ki: Vector2::new(0.1, -1.0),
            ..Pid::default()
        };
        assert!(pid
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("Ki2 = -1"));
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
