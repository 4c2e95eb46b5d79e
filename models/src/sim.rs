//! Fixed-step integration of the plant (classic RK4) under a zero-order-hold controller, and
//! the recorded trajectory.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::control::{ControlInput, Controller};
use crate::dynamics::InertiaConstants;
use crate::error::ModelError;
use crate::plant::{angles, velocities, Plant, State};
use crate::ranges::{Range, Unit};
use crate::reference::Reference;

/// Step sizes of a closed-loop simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepSettings {
    /// Control period: the controller samples and holds its torque this long (s).
    pub control_period: f64,
    /// RK4 step inside a control period (s); must divide the control period.
    pub substep: f64,
}

impl Default for StepSettings {
    /// 1 ms control period, 0.1 ms RK4 steps.
    fn default() -> Self {
        Self {
            control_period: 1e-3,
            substep: 1e-4,
        }
    }
}

/// The most RK4 steps in one control period.
pub const MAX_SUBSTEPS_PER_PERIOD: usize = 100_000;

/// The most samples (control periods) one [`simulate`] records: 10⁷ samples take 1.5 GB
/// (10⁴ s at the default 1 ms period).
pub const MAX_SAMPLES: usize = 10_000_000;

/// The most RK4 steps one [`simulate`] takes: about three minutes on one core.
pub const MAX_RK4_STEPS: f64 = 1e9;

/// The range of each field of [`StepSettings`] ([`StepSettings::RANGES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct StepSettingsRanges {
    pub control_period: Range,
    pub substep: Range,
}

impl StepSettings {
    /// Control period from 0.1 µs to 10 s; RK4 step from 0.1 µs to 1 s. The floor is a
    /// thousandth of the 1e-4 s default (halving which moves the angles by 8.4e-8 rad),
    /// and it bounds the work: with the plant FMU's cap of 1e6 RK4 steps per
    /// communication step, a step of 0.1 s still fits at the floor.
    pub const RANGES: StepSettingsRanges = StepSettingsRanges {
        control_period: Range::new("control_period", 1e-7, 10.0, Unit::S),
        substep: Range::new("substep", 1e-7, 1.0, Unit::S),
    };

    /// Number of RK4 steps per control period; an error unless both are in
    /// [`StepSettings::RANGES`] and the substep divides the control period (to 1e-9
    /// relative).
    pub fn substeps(&self) -> Result<usize, ModelError> {
        Self::RANGES.control_period.check(self.control_period)?;
        Self::RANGES.substep.check(self.substep)?;
        let ratio = self.control_period / self.substep;
        if ratio > MAX_SUBSTEPS_PER_PERIOD as f64 * (1.0 + 1e-9) {
            return Err(ModelError::setting(
                "substep",
                format!(
                    "{} s makes {} steps per control period of {} s; at most {}",
                    crate::short(self.substep),
                    crate::short(ratio.round()),
                    crate::short(self.control_period),
                    MAX_SUBSTEPS_PER_PERIOD
                ),
            ));
        }
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
            return Err(ModelError::setting(
                "substep",
                format!(
                    "{} s does not divide the control period {} s",
                    self.substep, self.control_period
                ),
            ));
        }
        Ok(n as usize)
    }
}

/// One classic fourth-order Runge–Kutta step of `h` seconds with the torque held.
#[inline]
pub fn rk4_step(plant: &Plant, t: f64, x: &State, tau: &Vector2<f64>, h: f64) -> State {
    let [at_start, mid, end] = [t, t + 0.5 * h, t + h].map(|s| plant.inertia_constants(s));
    flush_subnormal(rk4_stages(plant, [&at_start, &mid, &end], x, tau, h))
}

/// An RK4 step given the arm's constants at its start, middle and end. The masses depend
/// on time only, so each stage time's constants are computed once; `sin θ2` and `cos θ2`
/// are computed once per step and turned to each stage's angle ([`rotated`]).
#[inline]
fn rk4_stages(
    plant: &Plant,
    [at_start, mid, end]: [&InertiaConstants; 3],
    x: &State,
    tau: &Vector2<f64>,
    h: f64,
) -> State {
    let trig = x[1].sin_cos();
    let stage =
        |k: &InertiaConstants, y: &State| plant.derivative_at(k, y, rotated(trig, x[1], y[1]), tau);
    let k1 = plant.derivative_at(at_start, x, trig, tau);
    let k2 = stage(mid, &(x + k1 * (0.5 * h)));
    let k3 = stage(mid, &(x + k2 * (0.5 * h)));
    let k4 = stage(end, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// How many RK4 steps [`integrate`] takes between two [`flush_subnormal`]s: often enough
/// that subnormal values cost nothing noticeable, rarely enough that the flush costs
/// nothing either.
const FLUSH_EVERY: usize = 64;

/// `x` with every component smaller in magnitude than the smallest normal `f64`
/// (2.2e-308) set to 0. An arm that comes to rest under friction decays towards 0 and
/// would otherwise settle at subnormal velocities and filtered accelerations, where every
/// floating-point operation is many times slower (measured: 8 µs instead of 0.3 µs per
/// RK4 step, so that one communication step of a resting plant took seconds); the change
/// is some 300 orders of magnitude below any physical resolution. Applied after every
/// [`FLUSH_EVERY`] steps of [`integrate`] and after every [`rk4_step`].
#[inline]
fn flush_subnormal(mut x: State) -> State {
    for v in x.iter_mut() {
        *v = if v.abs() < f64::MIN_POSITIVE { 0.0 } else { *v };
    }
    x
}

/// `(sin θ, cos θ)` given `(sin θ0, cos θ0)`: by the angle-addition formula with a series
/// for the small angle `δ = θ − θ0` (within an RK4 step `|δ| ≤ h |θ̇|`; the series'
/// first neglected terms, `δ⁷/5040` and `δ⁸/40320`, are below 2e-25 for `|δ| < 1e-3`),
/// `sin_cos` itself otherwise. Three of the four `sin_cos` per step are saved.
#[inline]
fn rotated((s0, c0): (f64, f64), theta0: f64, theta: f64) -> (f64, f64) {
    let d = theta - theta0;
    if d.abs() >= 1e-3 {
        return theta.sin_cos();
    }
    let d2 = d * d;
    let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
    let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
    (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
}

/// Integrate the plant from `t` over `n` RK4 steps of `h` with the torque held; returns
/// the final state.
///
/// The uncertainty's `sin(ω t)` is evaluated once, at `t`, and carried to each stage time by
/// exact rotation through `ω h/2` (the angle-addition formula); over one control period the
/// rounding this adds stays near 1e-16, and it saves two `sin` calls per step.
pub fn integrate(plant: &Plant, t: f64, x: &State, tau: &Vector2<f64>, h: f64, n: usize) -> State {
    let w = plant.uncertainty.omega;
    let (mut s, mut c) = (w * t).sin_cos();
    let (sh, ch) = (0.5 * w * h).sin_cos();
    let rotate = |s: f64, c: f64| (s * ch + c * sh, c * ch - s * sh);
    let mut x = *x;
    let mut at_start = plant.inertia_constants_at_phase(s);
    let mut left = n;
    while left > 0 {
        let chunk = left.min(FLUSH_EVERY);
        for _ in 0..chunk {
            let (sm, cm) = rotate(s, c);
            (s, c) = rotate(sm, cm);
            let mid = plant.inertia_constants_at_phase(sm);
            let end = plant.inertia_constants_at_phase(s);
            x = rk4_stages(plant, [&at_start, &mid, &end], &x, tau, h);
            at_start = end;
        }
        x = flush_subnormal(x);
        left -= chunk;
    }
    x
}

/// One recorded control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Plant state at `t`.
    pub x: State,
    /// What the controller saw.
    pub input: ControlInput,
    /// Torque applied from `t` to the next sample (N·m).
    pub tau: Vector2<f64>,
}

impl Sample {
    /// The controller's sample at control instant `t` with the plant at `x`: the exact
    /// state and the reference it reads, and the torque it commands for the period that
    /// starts at `t`. [`simulate`] and the closed-loop FMU both sample this way.
    #[inline]
    pub fn at<C: Controller + ?Sized, R: Reference + ?Sized>(
        controller: &C,
        reference: &R,
        t: f64,
        x: State,
    ) -> Sample {
        let input = ControlInput {
            q: angles(&x),
            dq: velocities(&x),
            reference: reference.sample(t),
        };
        let tau = controller.torque(&input);
        Sample { t, x, input, tau }
    }

    /// An error naming the first quantity of this sample that is not finite.
    pub fn check_finite(&self) -> Result<(), ModelError> {
        let r = &self.input.reference;
        let named = [
            ("q1", self.x[0]),
            ("q2", self.x[1]),
            ("dq1", self.x[2]),
            ("dq2", self.x[3]),
            ("af1", self.x[4]),
            ("af2", self.x[5]),
            ("qd1", r.q[0]),
            ("qd2", r.q[1]),
            ("dqd1", r.dq[0]),
            ("dqd2", r.dq[1]),
            ("ddqd1", r.ddq[0]),
            ("ddqd2", r.ddq[1]),
            ("tau1", self.tau[0]),
            ("tau2", self.tau[1]),
        ];
        match named.iter().find(|(_, v)| !v.is_finite()) {
            None => Ok(()),
            Some((what, value)) => Err(ModelError::NotFinite {
                time: self.t,
                what: (*what).to_owned(),
                value: *value,
            }),
        }
    }

    /// Tracking error `e = θ − θd` (rad).
    pub fn error(&self) -> Vector2<f64> {
        self.input.error()
    }
}

/// A closed-loop run, one sample per control period.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// The samples, from `t = 0` to the end time inclusive.
    pub samples: Vec<Sample>,
}

/// The CSV header of a trajectory file.
pub const TRAJECTORY_HEADER: [&str; 9] = [
    "time", "q1", "q2", "dq1", "dq2", "qd1", "qd2", "tau1", "tau2",
];

impl Trajectory {
    /// Write as CSV with [`TRAJECTORY_HEADER`], SI units, one row per control period, each
    /// number in its shortest form that reads back exactly (`ryu`: this is most of the
    /// cost of writing a long run).
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> Result<(), csv::Error> {
        use std::io::Write as _;
        let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
        out.write_all(TRAJECTORY_HEADER.join(",").as_bytes())?;
        out.write_all(b"\n")?;
        let mut number = ryu::Buffer::new();
        for s in &self.samples {
            let q = angles(&s.x);
            let dq = velocities(&s.x);
            let r = s.input.reference.q;
            let row = [
                s.t, q[0], q[1], dq[0], dq[1], r[0], r[1], s.tau[0], s.tau[1],
            ];
            for (k, v) in row.iter().enumerate() {
                if k > 0 {
                    out.write_all(b",")?;
                }
                out.write_all(number.format(*v).as_bytes())?;
            }
            out.write_all(b"\n")?;
        }
        out.flush()?;
        Ok(())
    }

    /// Times of the samples (s).
    pub fn times(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.t).collect()
    }

    /// Tracking errors of joint `i` (rad).
    pub fn errors(&self, i: usize) -> Vec<f64> {
        self.samples.iter().map(|s| s.error()[i]).collect()
    }
}

/// Run the closed loop for `duration` seconds from state `x0`.
///
/// At each control instant `t_k = k T` the controller reads the exact plant state and the
/// reference, its torque is held over `[t_k, t_k + T)` while RK4 integrates the plant, and
/// then the controller's state advances by `T`. The last sample, at the end time, records
/// the torque the controller would apply next.
pub fn simulate<C: Controller + ?Sized, R: Reference + ?Sized>(
    plant: &Plant,
    controller: &mut C,
    reference: &R,
    steps: StepSettings,
    x0: State,
    duration: f64,
) -> Result<Trajectory, ModelError> {
    plant.validate()?;
    let n_sub = steps.substeps()?;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(ModelError::setting(
            "duration",
            format!("must be positive, got {duration}"),
        ));
    }
    let period = steps.control_period;
    let h = period / n_sub as f64;
    let periods = (duration / period).round();
    if periods >= MAX_SAMPLES as f64 {
        return Err(ModelError::setting(
            "duration",
            format!(
                "{} s at a control period of {} s is {} samples; at most {MAX_SAMPLES}",
                crate::short(duration),
                crate::short(period),
                crate::short(periods + 1.0)
            ),
        ));
    }
    if periods * n_sub as f64 > MAX_RK4_STEPS {
        return Err(ModelError::setting(
            "duration",
            format!(
                "{} s in RK4 steps of {} s is {} RK4 steps; at most {}",
                crate::short(duration),
                crate::short(h),
                crate::short(periods * n_sub as f64),
                crate::short(MAX_RK4_STEPS)
            ),
        ));
    }
    let n = periods as usize;
    let mut samples = Vec::with_capacity(n + 1);
    let mut x = x0;
    for k in 0..=n {
        let t = k as f64 * period;
        let sample = Sample::at(controller, reference, t, x);
        sample.check_finite()?;
        samples.push(sample);
        if k == n {
            break;
        }
        x = control_period(plant, controller, &sample, &sample.tau, period, n_sub);
    }
    Ok(Trajectory { samples })
}

/// One control period of the closed loop after `sample` (taken at `sample.t` with
/// [`Sample::at`]): the plant integrated from `sample.x` over `n_sub` RK4 steps of
/// `period / n_sub` with the torque `tau` held (the sample's torque, plus whatever
/// disturbance acts on the joints), then the controller's state advanced by `period`.
/// Returns the plant state at `sample.t + period`. This is the step [`simulate`] takes
/// and the closed-loop FMU repeats, so the two cannot drift apart.
#[inline]
pub fn control_period<C: Controller + ?Sized>(
    plant: &Plant,
    controller: &mut C,
    sample: &Sample,
    tau: &Vector2<f64>,
    period: f64,
    n_sub: usize,
) -> State {
    let h = period / n_sub as f64;
    let x = integrate(plant, sample.t, &sample.x, tau, h, n_sub);
    controller.advance(&sample.input, period);
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControlLaw, ControlLawKind, NominalModel};
    use crate::dynamics::kinetic_energy;
    use crate::friction::{FrictionModel, GaussianForm, SignFunction};
    use crate::params::{FrictionParams, RobotParams};
    use crate::plant::{state, MassUncertainty};
    use crate::reference::{Sinusoid, Step};

    #[test]
    fn substep_must_divide_the_period() {
        let bad = StepSettings {
            control_period: 1e-3,
            substep: 3e-4,
        };
        assert!(bad.substeps().unwrap_err().to_string().contains("substep"));
        assert_eq!(StepSettings::default().substeps().unwrap(), 10);
    }

    #[test]
    fn integrate_matches_single_steps_with_exact_sines() {
        // The rotated sin(ωt) of `integrate` against `rk4_step`, which evaluates it anew.
        let plant = Plant {
            payload: 0.5,
            ..Plant::default()
        };
        let x0 = state(Vector2::new(0.3, -0.2), Vector2::new(0.5, -0.4));
        let tau = Vector2::new(0.8, -0.3);
        let (t0, h, n) = (12.345, 1e-4, 50);
        let mut x = x0;
        for k in 0..n {
            x = rk4_step(&plant, t0 + k as f64 * h, &x, &tau, h);
        }
        let y = integrate(&plant, t0, &x0, &tau, h, n);
        assert!((x - y).amax() < 1e-13, "{}", (x - y).amax());
    }

    #[test]
    fn energy_is_conserved_without_friction_and_torque() {
        let plant = Plant {
            friction: FrictionModel::None,
            uncertainty: MassUncertainty::NONE,
            ..Plant::default()
        };
        let k = plant.inertia_constants(0.0);
        let mut x = state(Vector2::new(0.1, 0.4), Vector2::new(2.0, -3.0));
        let e0 = kinetic_energy(&k, &angles(&x), &velocities(&x));
        let mut drift: f64 = 0.0;
        for step in 0..10_000 {
            x = rk4_step(&plant, step as f64 * 1e-4, &x, &Vector2::zeros(), 1e-4);
            let e = kinetic_energy(&k, &angles(&x), &velocities(&x));
            drift = drift.max((e - e0).abs() / e0);
        }
        assert!(drift < 1e-9, "relative energy drift {drift}");
        // The arm did move: θ2 went through several radians.
        assert!((x[1] - 0.4).abs() > 1.0);
    }

    fn sine_run(substep: f64, kind: ControlLawKind) -> Trajectory {
        let plant = Plant::default();
        let mut c = ControlLaw::paper(kind, NominalModel::default());
        let r = Sinusoid::default();
        let x0 = state(
            Vector2::new(0.1, 0.1),
            Vector2::repeat(std::f64::consts::FRAC_PI_6),
        );
        let steps = StepSettings {
            control_period: 1e-3,
            substep,
        };
        simulate(&plant, &mut c, &r, steps, x0, 4.0).unwrap()
    }

    #[test]
    fn halving_the_substep_changes_the_trajectory_by_integration_error_only() {
        // Full friction model on, across several velocity reversals (t = π/2, 3π/2).
        let coarse = sine_run(2e-4, ControlLawKind::Nrc);
        let fine = sine_run(1e-4, ControlLawKind::Nrc);
        let finer = sine_run(5e-5, ControlLawKind::Nrc);
        let diff = |a: &Trajectory, b: &Trajectory| {
            a.samples
                .iter()
                .zip(&b.samples)
                .map(|(s, r)| (angles(&s.x) - angles(&r.x)).amax())
                .fold(0.0, f64::max)
        };
        let d1 = diff(&coarse, &fine);
        let d2 = diff(&fine, &finer);
        // The differences are small against the tracking error (~1e-3 rad) and shrink at
        // least at second order (measured: 3.0e-7 and 4.5e-8 rad, about 7× per halving).
        assert!(d1 < 2e-6, "coarse vs fine {d1}");
        assert!(d2 < 0.25 * d1, "fine vs finer {d2}, coarse vs fine {d1}");
    }

    /// Angles every millisecond of the plant driven open loop by a constant torque from
    /// rest at `q0`, with RK4 steps of `h`.
    fn open_loop(plant: &Plant, q0: Vector2<f64>, tau: Vector2<f64>, h: f64) -> Vec<Vector2<f64>> {
        let mut x = state(q0, Vector2::zeros());
        let n = (1e-3 / h).round() as usize;
        (0..2000)
            .map(|k| {
                x = integrate(plant, k as f64 * 1e-3, &x, &tau, h, n);
                angles(&x)
            })
            .collect()
    }

    #[test]
    fn a_driven_or_held_joint_converges_at_the_default_step() {
        // Driven hard: τ = [2, 0] N·m for 2 s (joint 2 is thrown about by the coupling and
        // crosses zero velocity and acceleration); held: torques below Coulomb friction.
        // Halving the default 1e-4 s step must move the angles by at most 1e-6 rad.
        let plant = Plant::default();
        let h = StepSettings::default().substep;
        for (tau, q20) in [
            ([2.0, 0.0], 0.0),
            ([-2.0, 0.0], 0.7),
            ([0.3, 0.0], 0.0),
            ([0.2, -0.3], 0.0),
            ([-0.25, 0.35], 1.2),
        ] {
            let (tau, q0) = (Vector2::from(tau), Vector2::new(0.0, q20));
            let coarse = open_loop(&plant, q0, tau, h);
            let fine = open_loop(&plant, q0, tau, 0.5 * h);
            let worst = coarse
                .iter()
                .zip(&fine)
                .map(|(a, b)| (a - b).amax())
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-6,
                "tau {tau:?}: halving moved q by {worst:e} rad"
            );
            if tau[0].abs() < 0.32 {
                // Held: the smooth sign lets the joint creep, but only by millirads.
                let moved = (coarse.last().unwrap() - q0).amax();
                assert!(moved < 0.06, "tau {tau:?}: a held joint moved {moved} rad");
            }
        }
    }

    #[test]
    fn a_mirrored_reference_gives_mirrored_angles() {
        // The arm and the odd friction law are odd in (q, q̇, q̈, τ): PID on a trajectory
        // and on its negation, from rest, must give mirror images to rounding.
        let trajectory = |sign: f64| Sinusoid {
            amplitude: Vector2::new(0.4, -0.3) * sign,
            omega: Vector2::new(1.3, 2.1),
            phase: Vector2::new(0.2, 1.0),
            offset: Vector2::new(0.05, -0.1) * sign,
        };
        // Largest |θ(t) + θ_mirror(t)| of the run and its mirror on `plant`.
        let mirror_error = |plant: &Plant| {
            let run = |s: f64| {
                let mut c = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
                let x0 = state(Vector2::zeros(), Vector2::zeros());
                simulate(
                    plant,
                    &mut c,
                    &trajectory(s),
                    StepSettings::default(),
                    x0,
                    4.0,
                )
                .unwrap()
            };
            let (up, down) = (run(1.0), run(-1.0));
            up.samples
                .iter()
                .zip(&down.samples)
                .map(|(a, b)| (angles(&a.x) + angles(&b.x)).amax())
                .fold(0.0, f64::max)
        };
        for sign in [SignFunction::Exact, SignFunction::default()] {
            let worst = mirror_error(&Plant {
                sign,
                ..Plant::default()
            });
            assert!(worst < 1e-12, "{sign:?}: mirror error {worst:e} rad");
        }
        // The printed form breaks the symmetry.
        let worst = mirror_error(&Plant {
            robot: RobotParams {
                friction: FrictionParams {
                    gaussian: GaussianForm::Printed,
                    ..FrictionParams::default()
                },
                ..RobotParams::default()
            },
            ..Plant::default()
        });
        assert!(worst > 1e-4, "printed form mirror error {worst:e} rad");
    }

    #[test]
    fn every_controller_tracks_step_and_sinusoid() {
        for kind in ControlLawKind::ALL {
            let sine = sine_run(1e-4, kind);
            let late = &sine.samples[3000..];
            let worst = late.iter().map(|s| s.error().amax()).fold(0.0, f64::max);
            assert!(
                worst < 0.01,
                "{kind:?} sinusoid: max |e| {worst} rad after 3 s"
            );

            let plant = Plant::default();
            let mut c = ControlLaw::paper(kind, NominalModel::default());
            let traj = simulate(
                &plant,
                &mut c,
                &Step::default(),
                StepSettings::default(),
                state(Vector2::zeros(), Vector2::zeros()),
                4.0,
            )
            .unwrap();
            let last = traj.samples.last().unwrap().error().amax();
            assert!(
                last < 0.01 * std::f64::consts::PI / 18.0 * 10.0,
                "{kind:?} step: |e| {last}"
            );
        }
    }

    #[test]
    fn endless_runs_are_refused_up_front() {
        let plant = Plant::default();
        let c = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
        let run = |steps: StepSettings, duration: f64| {
            simulate(
                &plant,
                &mut c.clone(),
                &Step::default(),
                steps,
                state(Vector2::zeros(), Vector2::zeros()),
                duration,
            )
        };
        let e = run(StepSettings::default(), 1e12).unwrap_err().to_string();
        assert!(e.contains("duration") && e.contains("1e12"), "{e}");
        for (period, substep) in [(1e-3, 1e-300), (1e-300, 1e-300), (1.0, 1e-7)] {
            let steps = StepSettings {
                control_period: period,
                substep,
            };
            let e = run(steps, 1.0).unwrap_err().to_string();
            assert!(e.contains("substep") || e.contains("control_period"), "{e}");
        }
        // 10⁵ s at 1 s periods of 10⁴ steps each: 10⁹ steps allowed; 2·10⁵ s is not.
        let long = StepSettings {
            control_period: 1.0,
            substep: 1e-4,
        };
        let e = run(long, 2e5).unwrap_err().to_string();
        assert!(e.contains("RK4 steps"), "{e}");
    }

    #[test]
    fn a_run_that_leaves_the_finite_range_is_an_error() {
        // Finite but absurd: a reference of 1e200 rad makes the PID torque overflow.
        let plant = Plant::default();
        let mut c = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
        let step = Step {
            target: Vector2::new(1e200, 0.0),
            ..Step::default()
        };
        let e = simulate(
            &plant,
            &mut c,
            &step,
            StepSettings::default(),
            state(Vector2::zeros(), Vector2::zeros()),
            1.0,
        )
        .unwrap_err();
        assert!(matches!(e, ModelError::NotFinite { .. }), "{e}");
    }

    #[test]
    fn bad_duration_is_an_error() {
        let plant = Plant::default();
        let mut c = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
        let e = simulate(
            &plant,
            &mut c,
            &Step::default(),
            StepSettings::default(),
            state(Vector2::zeros(), Vector2::zeros()),
            -1.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("duration"));
    }
}
