//! A second, independent implementation of the arm for writing the evaluation logs.
//!
//! The logs of the evaluation matrix must not come from the code whose model the fit
//! uses (`scara_models::Plant`): a bug shared by the fit's model and the log's generator
//! would cancel and stay hidden. This plant is written again from MODEL.md, by another
//! route where one exists:
//!
//! - `M(q)` is assembled from the Jacobians of the arm's bodies (`M = Σ m Jᵀ J` for the
//!   point masses `m1, m2, m3, m4` and the link inertias `I1, I2` on the link rates), not
//!   from the closed-form `a, b, δ`; `C(q, q̇)` comes from the Christoffel symbols of that
//!   `M`, with `∂M/∂q` from the Jacobians' derivatives. Both then reduce to MODEL.md's
//!   formulas, which the tests check against the model crate.
//! - The friction law is evaluated from (16)–(17) as written, in either Gaussian form,
//!   with the model crate's documented choices reproduced from their definitions: the
//!   velocity sign `tanh(v/ε)`, `ε = 1e-3` rad/s; the acceleration sign in the Gaussian
//!   amplitude ramped over `|a| < ε_a = 0.5` rad/s² by the odd `C³` "smoothstep"
//!   `(35/16)(x − x³ + 3x⁵/5 − x⁷/7)`, `x = a/ε_a` (the integral of `(1 − x²)³`,
//!   normalised); exact signs inside the Gaussian width `v_i`; the Gaussian term reading
//!   a first-order filtered acceleration `a_f`, `ȧ_f = (q̈ − a_f)/τ_a`, `τ_a = 5` ms.
//! - A pre-sliding friction variant (LuGre) whose sliding friction is the project's
//!   Stribeck curve, for a mismatch class.
//! - Its own fixed-step RK4 and its own zero-order-hold closed loop.

use nalgebra::{Matrix2, SVector, Vector2};
use scara_models::{
    ControlInput, Controller, GaussianForm, Reference, ReferenceSample, RobotParams,
};

use crate::error::IdentifyError;

/// State `[θ1, θ2, θ̇1, θ̇2, a_f1, a_f2, z1, z2]`: angles (rad), velocities (rad/s), the
/// filtered accelerations the Gaussian term reads (rad/s²) and the LuGre bristle
/// deflections (rad; constant 0 for the Stribeck law).
pub type PlantState = SVector<f64, 8>;

/// How the plant's friction evaluates `sgn(v)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocitySign {
    /// `sgn(v)`, 0 at 0.
    Exact,
    /// `tanh(v/ε)` with `epsilon` = ε (rad/s).
    Tanh {
        /// Velocity scale of the transition (rad/s).
        epsilon: f64,
    },
}

/// How the plant's Gaussian amplitude evaluates `sgn(a)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AccelerationSign {
    /// `sgn(a)`, 0 at 0.
    Exact,
    /// The odd `C³` ramp over `|a| < half_width`, exact outside it.
    Ramp {
        /// Half-width of the ramp (rad/s²).
        half_width: f64,
    },
}

/// LuGre pre-sliding friction per joint: `ż = v − σ0 |v| z / g(v)`,
/// `F = σ0 z + σ1 ż + fv v`, `g(v) = fc + (fs − fc) exp(−(v/ωs)²)`.
///
/// In steady sliding `ż = 0`, so `z = sgn(v) g(v)/σ0` and `F = g(v) sgn(v) + fv v`: the
/// project's Stribeck curve (16) without the Gaussian reversal term, with the robot's own
/// `fc, fs, fv, ωs`. What differs is the transient: a bristle spring of stiffness σ0 that
/// makes friction build up over a pre-sliding displacement of about `fc/σ0` after each
/// reversal, instead of switching with the (smoothed) sign of the velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre {
    /// Bristle stiffness σ0 per joint (N·m/rad).
    pub sigma0: [f64; 2],
    /// Bristle damping σ1 per joint (N·m·s/rad).
    pub sigma1: [f64; 2],
}

impl Default for LuGre {
    /// `σ0 = 2000` N·m/rad: the pre-sliding displacement `fc/σ0` is 0.16–0.22 mrad, a few
    /// counts of a 2^17 encoder, and with joint 2's inertia (about 0.43 kg·m²) the
    /// bristle mode rings near 11 Hz, inside the band the fit uses. `σ1 = 10` N·m·s/rad:
    /// damps that mode (with the controller's derivative gain) without acting in
    /// sliding, where `ż → 0`.
    fn default() -> Self {
        Self {
            sigma0: [2000.0, 2000.0],
            sigma1: [10.0, 10.0],
        }
    }
}

/// The friction law acting on the joints of the evaluation plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantFriction {
    /// The modified Stribeck model with the Gaussian reversal term (16)–(17).
    StribeckGaussian {
        /// Which Gaussian form acts (the robot's own `friction.gaussian` is ignored).
        form: GaussianForm,
        /// `sgn(v)` in the Stribeck part and the Gaussian amplitude.
        velocity_sign: VelocitySign,
        /// `sgn(a)` in the Gaussian amplitude.
        acceleration_sign: AccelerationSign,
    },
    /// LuGre pre-sliding friction with the robot's Stribeck curve in sliding.
    LuGre(LuGre),
}

impl PlantFriction {
    /// The model crate's default plant friction: odd form, `tanh(v/1e-3)`, ramp of
    /// half-width 0.5 rad/s².
    pub const MODEL_DEFAULT: PlantFriction = PlantFriction::StribeckGaussian {
        form: GaussianForm::Odd,
        velocity_sign: VelocitySign::Tanh { epsilon: 1e-3 },
        acceleration_sign: AccelerationSign::Ramp { half_width: 0.5 },
    };
}

/// The arm of the evaluation logs: rigid-body dynamics from the bodies' Jacobians, a
/// friction law, constant masses (no `Δm(t)`, no payload).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvaluationPlant {
    /// Geometry, masses and friction values (the friction's `gaussian` field is not read:
    /// [`PlantFriction`] says which form acts).
    pub robot: RobotParams,
    /// The friction law.
    pub friction: PlantFriction,
    /// Time constant τ_a of the acceleration filter that the Gaussian term reads (s).
    pub accel_filter_tau: f64,
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl VelocitySign {
    fn of(self, v: f64) -> f64 {
        match self {
            VelocitySign::Exact => sgn(v),
            VelocitySign::Tanh { epsilon } => (v / epsilon).tanh(),
        }
    }
}

impl AccelerationSign {
    fn of(self, a: f64) -> f64 {
        match self {
            AccelerationSign::Exact => sgn(a),
            AccelerationSign::Ramp { half_width } => {
                let x = a / half_width;
                if x.abs() >= 1.0 {
                    sgn(x)
                } else {
                    // ∫₀ˣ (1 − t²)³ dt scaled to 1 at x = 1 (the integral there is 16/35).
                    let x2 = x * x;
                    35.0 / 16.0 * x * (1.0 - x2 + 0.6 * x2 * x2 - x2 * x2 * x2 / 7.0)
                }
            }
        }
    }
}

/// One joint's friction parameters.
#[derive(Debug, Clone, Copy)]
struct JointFriction {
    fc: f64,
    fs: f64,
    fv: f64,
    ws: f64,
    d: f64,
    c: f64,
    l: f64,
}

impl JointFriction {
    fn of(robot: &RobotParams, joint: usize) -> Self {
        let f = &robot.friction;
        let (fc, fs, fv) = if joint == 0 {
            (f.fc1, f.fs1, f.fv1)
        } else {
            (f.fc2, f.fs2, f.fv2)
        };
        Self {
            fc,
            fs,
            fv,
            ws: f.ws,
            d: f.d,
            c: f.c,
            l: f.l,
        }
    }

    /// Stribeck level `g(v) = fc + (fs − fc) exp(−(v/ωs)²)` (N·m).
    fn level(&self, v: f64) -> f64 {
        self.fc + (self.fs - self.fc) * (-(v / self.ws).powi(2)).exp()
    }

    /// (16)–(17) at velocity `v` and (filtered) acceleration `a`.
    fn stribeck_gaussian(
        &self,
        form: GaussianForm,
        vs: VelocitySign,
        as_: AccelerationSign,
        v: f64,
        a: f64,
    ) -> f64 {
        let sv = vs.of(v);
        let stribeck = self.level(v) * sv + self.fv * v;
        // v_i = a ωs [d sgn(a) + c sgn(v)], exact signs: v_i enters squared.
        let vi = a * self.ws * (self.d * sgn(a) + self.c * sgn(v));
        if vi == 0.0 {
            return stribeck;
        }
        let gauss = (-(v / vi).powi(2)).exp();
        // s_i = sgn(v/a) fs + fc l, sgn(v/a) = sgn(v) sgn(a).
        let s = sv * as_.of(a) * self.fs + self.fc * self.l;
        let fg = match form {
            GaussianForm::Printed => s * gauss,
            GaussianForm::Odd => sv * s * gauss,
        };
        stribeck - fg
    }
}

/// `(cos φ, sin φ)` and its normal `(−sin φ, cos φ)`.
fn unit(phi: f64) -> (Vector2<f64>, Vector2<f64>) {
    let (s, c) = phi.sin_cos();
    (Vector2::new(c, s), Vector2::new(-s, c))
}

impl EvaluationPlant {
    /// A plant of `robot` with `friction` and the model crate's τ_a = 5 ms.
    pub fn new(robot: RobotParams, friction: PlantFriction) -> Self {
        Self {
            robot,
            friction,
            accel_filter_tau: 5e-3,
        }
    }

    /// Check the settings; the error names the field.
    pub fn validate(&self) -> Result<(), IdentifyError> {
        self.robot.validate()?;
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(IdentifyError::InvalidSetting {
                    name: name.to_owned(),
                    reason: format!("must be positive, got {v}"),
                })
            }
        };
        positive("acceleration filter τ_a", self.accel_filter_tau)?;
        match self.friction {
            PlantFriction::StribeckGaussian {
                velocity_sign,
                acceleration_sign,
                ..
            } => {
                if let VelocitySign::Tanh { epsilon } = velocity_sign {
                    positive("velocity sign ε", epsilon)?;
                }
                if let AccelerationSign::Ramp { half_width } = acceleration_sign {
                    positive("acceleration sign ε_a", half_width)?;
                }
            }
            PlantFriction::LuGre(p) => {
                for i in 0..2 {
                    positive("LuGre σ0", p.sigma0[i])?;
                    if !(p.sigma1[i].is_finite() && p.sigma1[i] >= 0.0) {
                        return Err(IdentifyError::InvalidSetting {
                            name: "LuGre σ1".to_owned(),
                            reason: "must be zero or positive".to_owned(),
                        });
                    }
                }
                // g(v) ≥ fc must stay positive, or ż divides by zero.
                let f = &self.robot.friction;
                if f.fc1.min(f.fc2) <= 0.0 {
                    return Err(IdentifyError::InvalidSetting {
                        name: "LuGre fc".to_owned(),
                        reason: "Coulomb friction must be positive".to_owned(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Inertia matrix `M(q)` (kg·m²) and `∂M/∂θ1`, `∂M/∂θ2`, from the bodies' Jacobians.
    ///
    /// A point at distance `r` along link 1 moves with `J = [r n1, 0]`; one at `r` along
    /// link 2 with `J = [l1 n1 + r n12, r n12]`, `n` the unit normal of the link's
    /// direction. Link 1 turns at `θ̇1`, link 2 at `θ̇1 + θ̇2`.
    pub fn inertia(&self, q: &Vector2<f64>) -> (Matrix2<f64>, [Matrix2<f64>; 2]) {
        let p = &self.robot;
        let (u1, n1) = unit(q[0]);
        let (u12, n12) = unit(q[0] + q[1]);
        let mut m = Matrix2::new(p.i1 + p.i2, p.i2, p.i2, p.i2);
        let mut dm = [Matrix2::zeros(); 2];
        let mut add = |mass: f64, j: Matrix2<f64>, dj: [Matrix2<f64>; 2]| {
            m += mass * j.transpose() * j;
            for k in 0..2 {
                dm[k] += mass * (dj[k].transpose() * j + j.transpose() * dj[k]);
            }
        };
        for (mass, r) in [(p.m1, p.c1), (p.m3, p.l3)] {
            let j = Matrix2::from_columns(&[r * n1, Vector2::zeros()]);
            let dj1 = Matrix2::from_columns(&[-r * u1, Vector2::zeros()]);
            add(mass, j, [dj1, Matrix2::zeros()]);
        }
        for (mass, r) in [(p.m2, p.c2), (p.m4, p.l2)] {
            let j = Matrix2::from_columns(&[p.l1 * n1 + r * n12, r * n12]);
            let dj1 = Matrix2::from_columns(&[-p.l1 * u1 - r * u12, -r * u12]);
            let dj2 = Matrix2::from_columns(&[-r * u12, -r * u12]);
            add(mass, j, [dj1, dj2]);
        }
        (m, dm)
    }

    /// Coriolis and centrifugal matrix `C(q, q̇)` from the Christoffel symbols of `M`:
    /// `C_kj = Σ_i ½ (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i`.
    pub fn coriolis(dm: &[Matrix2<f64>; 2], dq: &Vector2<f64>) -> Matrix2<f64> {
        Matrix2::from_fn(|k, j| {
            (0..2)
                .map(|i| 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * dq[i])
                .sum()
        })
    }

    /// Friction torques (N·m) and bristle rates `ż` (rad/s) at state `x`.
    pub fn friction(&self, x: &PlantState) -> (Vector2<f64>, Vector2<f64>) {
        let mut f = Vector2::zeros();
        let mut zdot = Vector2::zeros();
        for i in 0..2 {
            let joint = JointFriction::of(&self.robot, i);
            let (v, af, z) = (x[2 + i], x[4 + i], x[6 + i]);
            match self.friction {
                PlantFriction::StribeckGaussian {
                    form,
                    velocity_sign,
                    acceleration_sign,
                } => {
                    f[i] = joint.stribeck_gaussian(form, velocity_sign, acceleration_sign, v, af);
                }
                PlantFriction::LuGre(p) => {
                    let rate = v - p.sigma0[i] * v.abs() * z / joint.level(v);
                    zdot[i] = rate;
                    f[i] = p.sigma0[i] * z + p.sigma1[i] * rate + joint.fv * v;
                }
            }
        }
        (f, zdot)
    }

    /// State derivative under the torque `tau` (N·m).
    pub fn derivative(&self, x: &PlantState, tau: &Vector2<f64>) -> PlantState {
        let q = Vector2::new(x[0], x[1]);
        let dq = Vector2::new(x[2], x[3]);
        let (m, dm) = self.inertia(&q);
        let c = Self::coriolis(&dm, &dq);
        let (f, zdot) = self.friction(x);
        let rhs = tau - c * dq - f;
        // M is symmetric positive definite for a validated robot.
        let ddq = m
            .cholesky()
            .map_or(Vector2::repeat(f64::NAN), |ch| ch.solve(&rhs));
        let k = 1.0 / self.accel_filter_tau;
        PlantState::from([
            dq[0],
            dq[1],
            ddq[0],
            ddq[1],
            (ddq[0] - x[4]) * k,
            (ddq[1] - x[5]) * k,
            zdot[0],
            zdot[1],
        ])
    }

    /// One classic Runge–Kutta step of `h` seconds with the torque held.
    pub fn rk4(&self, x: &PlantState, tau: &Vector2<f64>, h: f64) -> PlantState {
        let k1 = self.derivative(x, tau);
        let k2 = self.derivative(&(x + k1 * (0.5 * h)), tau);
        let k3 = self.derivative(&(x + k2 * (0.5 * h)), tau);
        let k4 = self.derivative(&(x + k3 * h), tau);
        x + (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0)
    }
}

/// A state at angles `q` (rad) and velocities `dq` (rad/s), filtered acceleration and
/// bristles at rest.
pub fn plant_state(q: Vector2<f64>, dq: Vector2<f64>) -> PlantState {
    PlantState::from([q[0], q[1], dq[0], dq[1], 0.0, 0.0, 0.0, 0.0])
}

/// Timing of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopTiming {
    /// The controller samples and holds its torque this long (s).
    pub control_period: f64,
    /// The log records one sample this often (s).
    pub log_period: f64,
    /// RK4 step (s); must divide both periods.
    pub step: f64,
}

impl LoopTiming {
    /// Steps per control period and per log period; an error unless the step divides
    /// both (to 1e-9 relative).
    pub fn steps(&self) -> Result<(usize, usize), IdentifyError> {
        let ratio = |name: &str, period: f64| -> Result<usize, IdentifyError> {
            if !(period.is_finite() && period > 0.0 && self.step.is_finite() && self.step > 0.0) {
                return Err(IdentifyError::InvalidSetting {
                    name: name.to_owned(),
                    reason: "periods and step must be positive".to_owned(),
                });
            }
            let r = period / self.step;
            let n = r.round();
            if n < 1.0 || (r - n).abs() > 1e-9 * r {
                return Err(IdentifyError::InvalidSetting {
                    name: name.to_owned(),
                    reason: format!("the step {} s does not divide {period} s", self.step),
                });
            }
            Ok(n as usize)
        };
        Ok((
            ratio("control period", self.control_period)?,
            ratio("log period", self.log_period)?,
        ))
    }
}

/// One logged instant of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSample {
    /// Time (s).
    pub t: f64,
    /// True plant state.
    pub x: PlantState,
    /// The torque being applied at `t`, the controller's last output (N·m).
    pub tau: Vector2<f64>,
    /// The reference at `t`.
    pub reference: ReferenceSample,
    /// True joint acceleration at `t` under that torque (rad/s²).
    pub acceleration: Vector2<f64>,
}

/// Angle `q` (rad) as an encoder of `counts` per revolution reads it (rounded to the
/// nearest count); `None` reads it exactly.
pub fn quantise(q: f64, counts: Option<u64>) -> f64 {
    match counts {
        Some(n) => {
            let step = std::f64::consts::TAU / n as f64;
            (q / step).round() * step
        }
        None => q,
    }
}

/// Run the closed loop from `x0` for `duration` seconds and return the samples at the log
/// instants `0, T_log, 2 T_log, …`.
///
/// At each control instant the controller reads the encoder's angle (`counts` per
/// revolution; `None`: exact), the exact velocity (a drive's velocity estimate is not
/// modelled, as in `scara synth`) and the reference; its torque is held until the next
/// control instant (zero-order hold); then its state advances by one period. The plant
/// is integrated by RK4 between.
pub fn run_closed_loop<C: Controller + ?Sized, R: Reference + ?Sized>(
    plant: &EvaluationPlant,
    controller: &mut C,
    reference: &R,
    counts: Option<u64>,
    timing: LoopTiming,
    x0: PlantState,
    duration: f64,
) -> Result<Vec<LoopSample>, IdentifyError> {
    plant.validate()?;
    let (per_control, per_log) = timing.steps()?;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(IdentifyError::InvalidSetting {
            name: "duration".to_owned(),
            reason: format!("must be positive, got {duration}"),
        });
    }
    if counts == Some(0) {
        return Err(IdentifyError::InvalidSetting {
            name: "encoder counts".to_owned(),
            reason: "must be positive".to_owned(),
        });
    }
    let h = timing.step;
    let total = (duration / h).round() as usize;
    let mut samples = Vec::with_capacity(total / per_log + 1);
    let mut x = x0;
    let mut tau = Vector2::zeros();
    let mut last_input: Option<ControlInput> = None;
    for step in 0..=total {
        let t = step as f64 * h;
        if step % per_control == 0 {
            if let Some(input) = last_input.take() {
                controller.advance(&input, timing.control_period);
            }
            let input = ControlInput {
                q: Vector2::new(quantise(x[0], counts), quantise(x[1], counts)),
                dq: Vector2::new(x[2], x[3]),
                reference: reference.sample(t),
            };
            tau = controller.torque(&input);
            last_input = Some(input);
        }
        if step % per_log == 0 {
            let d = plant.derivative(&x, &tau);
            samples.push(LoopSample {
                t,
                x,
                tau,
                reference: reference.sample(t),
                acceleration: Vector2::new(d[2], d[3]),
            });
        }
        if step == total {
            break;
        }
        x = plant.rk4(&x, &tau, h);
        if !x.iter().all(|v| v.is_finite()) {
            return Err(IdentifyError::InvalidSetting {
                name: "closed loop".to_owned(),
                reason: format!("the simulation diverged at t = {t:.4} s"),
            });
        }
    }
    Ok(samples)
}
