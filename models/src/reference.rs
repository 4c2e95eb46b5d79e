//! Reference trajectories `θd(t)` with their first two derivatives: step (52), sinusoid
//! (53), a finite Fourier series (for excitation) and replay of a CSV trajectory.

use std::path::Path;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::ranges::{with_unit, Range, Unit, ACCELERATION, ANGLE, TIME, VELOCITY};

/// Desired angles (rad), velocities (rad/s) and accelerations (rad/s²) at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    /// `θd`.
    pub q: Vector2<f64>,
    /// `θ̇d`.
    pub dq: Vector2<f64>,
    /// `θ̈d`.
    pub ddq: Vector2<f64>,
}

/// A desired trajectory.
pub trait Reference {
    /// The reference at time `t` (s).
    fn sample(&self, t: f64) -> ReferenceSample;
}

/// A step to `target` at time `start`, from `initial` before it (52).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// Angles before the step (rad).
    pub initial: Vector2<f64>,
    /// Angles from `start` on (rad).
    pub target: Vector2<f64>,
    /// Time of the step (s).
    pub start: f64,
}

impl Default for Step {
    /// The paper's step: 10° on both joints at `t = 0`, from rest at 0.
    fn default() -> Self {
        let ten_degrees = std::f64::consts::PI / 18.0;
        Self {
            initial: Vector2::zeros(),
            target: Vector2::repeat(ten_degrees),
            start: 0.0,
        }
    }
}

/// The range of each field of [`Step`] ([`Step::RANGES`]), under the reference FMU's
/// names.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct StepRanges {
    pub initial: [Range; 2],
    pub target: [Range; 2],
    pub start: Range,
}

impl Step {
    /// Angles [`ANGLE`], step time [`TIME`].
    pub const RANGES: StepRanges = StepRanges {
        initial: [ANGLE.named("step_initial1"), ANGLE.named("step_initial2")],
        target: [ANGLE.named("step_target1"), ANGLE.named("step_target2")],
        start: TIME.named("step_time"),
    };

    /// Check every field against [`Step::RANGES`].
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for i in 0..2 {
            r.initial[i].check(self.initial[i])?;
            r.target[i].check(self.target[i])?;
        }
        r.start.check(self.start)
    }
}

impl Reference for Step {
    fn sample(&self, t: f64) -> ReferenceSample {
        ReferenceSample {
            q: if t >= self.start {
                self.target
            } else {
                self.initial
            },
            ..ReferenceSample::default()
        }
    }
}

/// `θd,i = offset_i + amplitude_i sin(ω_i t + phase_i)` (53).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sinusoid {
    /// Amplitude (rad).
    pub amplitude: Vector2<f64>,
    /// Angular frequency (rad/s).
    pub omega: Vector2<f64>,
    /// Phase (rad).
    pub phase: Vector2<f64>,
    /// Offset (rad).
    pub offset: Vector2<f64>,
}

impl Default for Sinusoid {
    /// The paper's sinusoid: `(π/6) sin t` on both joints.
    fn default() -> Self {
        Self {
            amplitude: Vector2::repeat(std::f64::consts::FRAC_PI_6),
            omega: Vector2::repeat(1.0),
            phase: Vector2::zeros(),
            offset: Vector2::zeros(),
        }
    }
}

/// The range of each field of [`Sinusoid`] ([`Sinusoid::RANGES`]), under the reference
/// FMU's names.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct SinusoidRanges {
    pub amplitude: [Range; 2],
    pub omega: [Range; 2],
    pub phase: [Range; 2],
    pub offset: [Range; 2],
}

impl Sinusoid {
    /// Amplitudes and offsets [`ANGLE`], frequencies from 0 to 1000 rad/s, phases within
    /// ±1e4 rad.
    pub const RANGES: SinusoidRanges = SinusoidRanges {
        amplitude: [
            ANGLE.named("sine_amplitude1"),
            ANGLE.named("sine_amplitude2"),
        ],
        omega: [
            Range::new("sine_omega1", 0.0, 1e3, Unit::RadPerS),
            Range::new("sine_omega2", 0.0, 1e3, Unit::RadPerS),
        ],
        phase: [
            Range::new("sine_phase1", -1e4, 1e4, Unit::Rad),
            Range::new("sine_phase2", -1e4, 1e4, Unit::Rad),
        ],
        offset: [ANGLE.named("sine_offset1"), ANGLE.named("sine_offset2")],
    };

    /// Check every field against [`Sinusoid::RANGES`], and that the signal it makes stays
    /// within the signal ranges a controller accepts: `|offset| + |amplitude|` within
    /// [`ANGLE`], `|amplitude| ω` within [`VELOCITY`], `|amplitude| ω²` within
    /// [`ACCELERATION`].
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for i in 0..2 {
            r.amplitude[i].check(self.amplitude[i])?;
            r.omega[i].check(self.omega[i])?;
            r.phase[i].check(self.phase[i])?;
            r.offset[i].check(self.offset[i])?;
            let (a, w) = (self.amplitude[i].abs(), self.omega[i]);
            let (amplitude, omega) = (
                (r.amplitude[i].name, self.amplitude[i]),
                (r.omega[i].name, w),
            );
            peaks_within(
                [amplitude, omega, omega],
                [self.offset[i].abs() + a, a * w, a * w * w],
            )?;
        }
        Ok(())
    }
}

/// `Ok` if the peaks `[|θd|, |θ̇d|, |θ̈d|]` of a reference lie within [`ANGLE`],
/// [`VELOCITY`], [`ACCELERATION`]; otherwise an error on the parameter `(name, value)`
/// given for that peak.
fn peaks_within(culprits: [(&str, f64); 3], peaks: [f64; 3]) -> Result<(), ModelError> {
    for ((peak, range, what), (name, value)) in [
        (peaks[0], ANGLE, "angle"),
        (peaks[1], VELOCITY, "velocity"),
        (peaks[2], ACCELERATION, "acceleration"),
    ]
    .into_iter()
    .zip(culprits)
    {
        if peak.is_nan() || peak > range.max {
            return Err(ModelError::InvalidParameter {
                name: name.to_owned(),
                value,
                reason: format!(
                    "the reference's peak {what} {} exceeds the {what} range {}",
                    with_unit(peak, range.unit),
                    range.describe()
                ),
            });
        }
    }
    Ok(())
}

impl Reference for Sinusoid {
    fn sample(&self, t: f64) -> ReferenceSample {
        let mut r = ReferenceSample::default();
        for i in 0..2 {
            let (a, w) = (self.amplitude[i], self.omega[i]);
            let (s, c) = (w * t + self.phase[i]).sin_cos();
            r.q[i] = self.offset[i] + a * s;
            r.dq[i] = a * w * c;
            r.ddq[i] = -a * w * w * s;
        }
        r
    }
}

/// A finite Fourier series per joint, the excitation form of Swevers et al.:
/// `θd,i(t) = q0_i + Σ_k [a_ik/(k ωf) sin(k ωf t) − b_ik/(k ωf) cos(k ωf t)]`, k = 1..N.
/// Its velocity is `Σ_k [a_ik cos(k ωf t) + b_ik sin(k ωf t)]`, so `a` and `b` are in rad/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourierSeries {
    /// Base angular frequency ωf (rad/s).
    pub base_omega: f64,
    /// Offsets `q0` (rad).
    pub offset: Vector2<f64>,
    /// Sine coefficients `a_ik` (rad/s), one list per joint.
    pub a: [Vec<f64>; 2],
    /// Cosine coefficients `b_ik` (rad/s), one list per joint.
    pub b: [Vec<f64>; 2],
}

/// The range of each field of [`FourierSeries`] ([`FourierSeries::RANGES`]), under the
/// reference FMU's names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourierRanges {
    /// ωf, from 1e-6 to 1000 rad/s.
    pub base_omega: Range,
    /// Offsets, [`ANGLE`].
    pub offset: [Range; 2],
    /// Every coefficient `a_ik`, `b_ik`, [`VELOCITY`]; coefficient `k` (from 1) of joint
    /// `i` (from 1) is reported as `fourier_a{i}_{k}` or `fourier_b{i}_{k}`.
    pub coefficient: Range,
}

impl FourierSeries {
    /// See [`FourierRanges`].
    pub const RANGES: FourierRanges = FourierRanges {
        base_omega: Range::new("fourier_omega", 1e-6, 1e3, Unit::RadPerS),
        offset: [
            ANGLE.named("fourier_offset1"),
            ANGLE.named("fourier_offset2"),
        ],
        coefficient: VELOCITY.named("fourier_coefficient"),
    };

    /// Check that the series is well formed, every field against [`FourierSeries::RANGES`],
    /// and that the signal it makes stays within the signal ranges a controller accepts
    /// (bounded by `|q0| + Σ (|a_k| + |b_k|)/(k ωf)` within [`ANGLE`], `Σ (|a_k| + |b_k|)`
    /// within [`VELOCITY`], `Σ k ωf (|a_k| + |b_k|)` within [`ACCELERATION`]).
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        r.base_omega.check(self.base_omega)?;
        for i in 0..2 {
            r.offset[i].check(self.offset[i])?;
            if self.a[i].len() != self.b[i].len() {
                return Err(ModelError::setting(
                    "a, b",
                    format!(
                        "joint {}: as many sine as cosine coefficients needed",
                        i + 1
                    ),
                ));
            }
            let mut peaks = [self.offset[i].abs(), 0.0, 0.0];
            for (k, (a, b)) in self.a[i].iter().zip(&self.b[i]).enumerate() {
                for (letter, v) in [("a", a), ("b", b)] {
                    let name = format!("fourier_{letter}{}_{}", i + 1, k + 1);
                    r.coefficient.check_as(&name, *v)?;
                }
                let (size, w) = (a.abs() + b.abs(), self.base_omega * (k + 1) as f64);
                peaks[0] += size / w;
                peaks[1] += size;
                peaks[2] += size * w;
            }
            let omega = (r.base_omega.name, self.base_omega);
            peaks_within([omega; 3], peaks)?;
        }
        Ok(())
    }
}

impl Reference for FourierSeries {
    fn sample(&self, t: f64) -> ReferenceSample {
        let mut r = ReferenceSample {
            q: self.offset,
            ..ReferenceSample::default()
        };
        let wf = self.base_omega;
        for i in 0..2 {
            for (k, (a, b)) in self.a[i].iter().zip(&self.b[i]).enumerate() {
                let w = wf * (k + 1) as f64;
                let (s, c) = (w * t).sin_cos();
                r.q[i] += (a * s - b * c) / w;
                r.dq[i] += a * c + b * s;
                r.ddq[i] += w * (-a * s + b * c);
            }
        }
        r
    }
}

/// Replay of a sampled trajectory through a natural cubic spline per joint, so that the
/// velocity and acceleration are continuous. Before the first and after the last sample the
/// trajectory holds its end value, at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedTrajectory {
    time: Vec<f64>,
    splines: [CubicSpline; 2],
}

impl TabulatedTrajectory {
    /// The time of the last sample (s): from then on the trajectory holds its end value.
    pub fn end_time(&self) -> f64 {
        self.time.last().copied().unwrap_or(0.0)
    }

    /// Build from samples; `time` must be strictly increasing, with at least 2 samples.
    pub fn new(time: Vec<f64>, q1: Vec<f64>, q2: Vec<f64>) -> Result<Self, ModelError> {
        if time.len() < 2 {
            return Err(ModelError::setting(
                "trajectory",
                "needs at least 2 samples",
            ));
        }
        if time
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(ModelError::setting(
                "trajectory",
                "time must be strictly increasing",
            ));
        }
        for (k, &t) in time.iter().enumerate() {
            crate::ranges::TIME.check_as("time", t)?;
            crate::ranges::ANGLE.check_as("qd1", q1[k])?;
            crate::ranges::ANGLE.check_as("qd2", q2[k])?;
        }
        let splines = [
            CubicSpline::natural(&time, &q1),
            CubicSpline::natural(&time, &q2),
        ];
        let trajectory = Self { time, splines };
        trajectory.check_derivatives()?;
        Ok(trajectory)
    }

    /// The spline's velocity and acceleration must stay in the ranges a controller
    /// accepts (a jump of 1e3 rad in 1e-9 s would not): checked at every sample and
    /// half-way between samples, where a cubic segment's derivatives peak or nearly so.
    fn check_derivatives(&self) -> Result<(), ModelError> {
        let t = &self.time;
        let points = t
            .iter()
            .copied()
            .chain(t.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        for at in points {
            for (i, spline) in self.splines.iter().enumerate() {
                let (_, v, a) = spline.eval(t, at);
                let (vn, an) = (["dqd1", "dqd2"][i], ["ddqd1", "ddqd2"][i]);
                crate::ranges::VELOCITY
                    .check_as(vn, v)
                    .and_then(|()| crate::ranges::ACCELERATION.check_as(an, a))
                    .map_err(|e| {
                        ModelError::setting(
                            "trajectory",
                            format!("at t = {} s the replayed {e}", crate::short(at)),
                        )
                    })?;
            }
        }
        Ok(())
    }

    /// Read a CSV with a header containing `time`, `qd1`, `qd2` (s, rad); other columns are
    /// ignored. Errors name the file, line and column.
    pub fn from_csv(path: &Path) -> Result<Self, ModelError> {
        let file = path.display().to_string();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| ModelError::Io {
                file: file.clone(),
                message: e.to_string(),
            })?;
        let headers = reader
            .headers()
            .map_err(|e| data_error(&file, 1, None, e.to_string()))?
            .clone();
        // A repeated name would leave open which column is meant.
        for (k, name) in headers.iter().enumerate() {
            if headers.iter().take(k).any(|h| h == name) {
                return Err(data_error(
                    &file,
                    1,
                    Some(name),
                    "the column name appears twice".to_owned(),
                ));
            }
        }
        let column = |name: &str| {
            headers
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| data_error(&file, 1, Some(name), "missing column".to_owned()))
        };
        let cols = [column("time")?, column("qd1")?, column("qd2")?];
        let names = ["time", "qd1", "qd2"];
        let mut data: [Vec<f64>; 3] = Default::default();
        for (row, record) in reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| data_error(&file, line, None, e.to_string()))?;
            for k in 0..3 {
                let cell = record.get(cols[k]).unwrap_or("");
                let value: f64 = cell.parse().map_err(|_| {
                    data_error(
                        &file,
                        line,
                        Some(names[k]),
                        format!("not a number: {cell:?}"),
                    )
                })?;
                if !value.is_finite() {
                    return Err(data_error(
                        &file,
                        line,
                        Some(names[k]),
                        format!("not finite: {cell}"),
                    ));
                }
                if k == 0 && data[0].last().is_some_and(|&t| value <= t) {
                    return Err(data_error(
                        &file,
                        line,
                        Some("time"),
                        "time must be strictly increasing".to_owned(),
                    ));
                }
                data[k].push(value);
            }
        }
        let [time, q1, q2] = data;
        Self::new(time, q1, q2).map_err(|e| e.in_file(&file))
    }
}

fn data_error(file: &str, line: usize, column: Option<&str>, message: String) -> ModelError {
    ModelError::Data {
        file: file.to_owned(),
        line,
        column: column.map(str::to_owned),
        message,
    }
}

impl Reference for TabulatedTrajectory {
    fn sample(&self, t: f64) -> ReferenceSample {
        let mut r = ReferenceSample::default();
        for i in 0..2 {
            let (q, dq, ddq) = self.splines[i].eval(&self.time, t);
            r.q[i] = q;
            r.dq[i] = dq;
            r.ddq[i] = ddq;
        }
        r
    }
}

/// Natural cubic spline: values `y` and second derivatives `m` at the knots.
#[derive(Debug, Clone, PartialEq)]
struct CubicSpline {
    y: Vec<f64>,
    m: Vec<f64>,
}

impl CubicSpline {
    fn natural(x: &[f64], y: &[f64]) -> Self {
        let n = x.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            // Tridiagonal system for the interior second derivatives (Thomas algorithm).
            let mut diag = vec![0.0; n];
            let mut rhs = vec![0.0; n];
            let mut upper = vec![0.0; n];
            for i in 1..n - 1 {
                let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
                diag[i] = 2.0 * (h0 + h1);
                upper[i] = h1;
                rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
                if i > 1 {
                    let w = h0 / diag[i - 1];
                    diag[i] -= w * upper[i - 1];
                    rhs[i] -= w * rhs[i - 1];
                }
            }
            for i in (1..n - 1).rev() {
                m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i];
            }
        }
        Self { y: y.to_vec(), m }
    }

    fn eval(&self, x: &[f64], t: f64) -> (f64, f64, f64) {
        let n = x.len();
        if t <= x[0] {
            return (self.y[0], 0.0, 0.0);
        }
        if t >= x[n - 1] {
            return (self.y[n - 1], 0.0, 0.0);
        }
        let i = x.partition_point(|&xi| xi <= t) - 1;
        let h = x[i + 1] - x[i];
        let (a, b) = ((x[i + 1] - t) / h, (t - x[i]) / h);
        let (m0, m1, y0, y1) = (self.m[i], self.m[i + 1], self.y[i], self.y[i + 1]);
        let q = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let dq = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let ddq = a * m0 + b * m1;
        (q, dq, ddq)
    }
}

/// Which of the references defined by parameters alone: what an FMU or a command line
/// chooses by name (a [`TabulatedTrajectory`] is defined by its data, so it has no kind).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    /// [`Step`], (52).
    Step,
    /// [`Sinusoid`], (53).
    Sinusoid,
    /// [`FourierSeries`].
    Fourier,
}

impl ReferenceKind {
    /// The three kinds.
    pub const ALL: [ReferenceKind; 3] = [
        ReferenceKind::Step,
        ReferenceKind::Sinusoid,
        ReferenceKind::Fourier,
    ];

    /// Name used in files and FMUs (`step`, `sinusoid`, `fourier`).
    pub fn name(self) -> &'static str {
        match self {
            ReferenceKind::Step => "step",
            ReferenceKind::Sinusoid => "sinusoid",
            ReferenceKind::Fourier => "fourier",
        }
    }

    /// Parse a name (`step`, `sinusoid`, `fourier`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_kinds_are_named() {
        for kind in ReferenceKind::ALL {
            assert_eq!(ReferenceKind::from_name(kind.name()), Some(kind));
        }
        assert_eq!(ReferenceKind::from_name("tabulated"), None);
    }

    fn finite_difference_check(r: &dyn Reference, t: f64, tol: f64) {
        let h = 1e-5;
        let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
        let dq = (c.q - a.q) / (2.0 * h);
        let ddq = (c.dq - a.dq) / (2.0 * h);
        assert!((dq - b.dq).norm() < tol, "dq {dq} vs {}", b.dq);
        assert!((ddq - b.ddq).norm() < tol, "ddq {ddq} vs {}", b.ddq);
    }

    #[test]
    fn sinusoid_derivatives_are_consistent() {
        finite_difference_check(&Sinusoid::default(), 0.7, 1e-7);
        let s = Sinusoid::default().sample(std::f64::consts::FRAC_PI_2);
        assert!((s.q[0] - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
    }

    #[test]
    fn fourier_derivatives_are_consistent() {
        let f = FourierSeries {
            base_omega: 0.6,
            offset: Vector2::new(0.1, -0.2),
            a: [vec![0.3, -0.1, 0.05], vec![0.2, 0.0, 0.1]],
            b: [vec![0.0, 0.2, -0.05], vec![-0.1, 0.3, 0.0]],
        };
        f.validate().unwrap();
        finite_difference_check(&f, 1.3, 1e-7);
    }

    #[test]
    fn step_holds_initial_then_target() {
        let s = Step {
            start: 1.0,
            ..Step::default()
        };
        assert_eq!(s.sample(0.5).q, Vector2::zeros());
        assert_eq!(s.sample(1.0).q, Step::default().target);
    }

    #[test]
    fn spline_reproduces_a_smooth_signal() {
        let t: Vec<f64> = (0..=400).map(|k| k as f64 * 0.01).collect();
        let q1: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let q2: Vec<f64> = t.iter().map(|t| 0.5 * (2.0 * t).cos()).collect();
        let traj = TabulatedTrajectory::new(t, q1, q2).unwrap();
        let s = traj.sample(2.005);
        assert!((s.q[0] - 2.005_f64.sin()).abs() < 1e-8);
        assert!((s.dq[0] - 2.005_f64.cos()).abs() < 1e-5);
        assert!((s.ddq[1] + 2.0 * (4.01_f64).cos()).abs() < 1e-3);
        finite_difference_check(&traj, 1.234, 1e-4);
    }

    #[test]
    fn references_in_range_give_finite_signals_within_the_signal_ranges() {
        use crate::control::ControlInput;
        let mut rng = crate::test_support::Lcg(99);
        let pick = |rng: &mut crate::test_support::Lcg, r: Range| {
            let u = rng.uniform(0.0, 1.0);
            if u < 0.3 {
                r.min
            } else if u < 0.6 {
                r.max
            } else {
                rng.uniform(r.min, r.max) * [1.0, 1e-3, 1e-6][(u * 30.0) as usize % 3]
            }
        };
        let (sr, fr) = (Sinusoid::RANGES, FourierSeries::RANGES);
        let mut accepted = 0;
        for _ in 0..20_000 {
            let mut sine = Sinusoid::default();
            let mut fourier = FourierSeries {
                base_omega: pick(&mut rng, fr.base_omega),
                offset: Vector2::zeros(),
                a: [vec![0.0; 5], vec![0.0; 5]],
                b: [vec![0.0; 5], vec![0.0; 5]],
            };
            for i in 0..2 {
                sine.amplitude[i] = pick(&mut rng, sr.amplitude[i]);
                sine.omega[i] = pick(&mut rng, sr.omega[i]);
                sine.phase[i] = pick(&mut rng, sr.phase[i]);
                sine.offset[i] = pick(&mut rng, sr.offset[i]);
                fourier.offset[i] = pick(&mut rng, fr.offset[i]);
                for k in 0..5 {
                    fourier.a[i][k] = pick(&mut rng, fr.coefficient);
                    fourier.b[i][k] = pick(&mut rng, fr.coefficient);
                }
            }
            let t = pick(&mut rng, crate::ranges::TIME);
            let samples = [
                sine.validate().map(|_| sine.sample(t)),
                fourier.validate().map(|_| fourier.sample(t)),
            ];
            for r in samples.into_iter().flatten() {
                accepted += 1;
                let x = ControlInput {
                    q: r.q,
                    dq: r.dq,
                    reference: r,
                };
                x.validate().unwrap();
            }
        }
        assert!(accepted > 100, "{accepted} references accepted");
        // The case: a 1e200 rad/s sinusoid is refused, by name.
        let fast = Sinusoid {
            omega: Vector2::new(1e200, 1.0),
            ..Sinusoid::default()
        };
        assert!(fast
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("sine_omega1 = 1e200"));
        // In range, but its velocity would not be: refused too.
        let steep = Sinusoid {
            omega: Vector2::new(1e3, 1.0),
            amplitude: Vector2::new(10.0, 0.1),
            ..Sinusoid::default()
        };
        let e = steep.validate().unwrap_err().to_string();
        assert!(
            e.contains("sine_omega1") && e.contains("peak velocity 1e4 rad/s"),
            "{e}"
        );
    }

    #[test]
    fn spline_rejects_time_going_back() {
        let e = TabulatedTrajectory::new(vec![0.0, 1.0, 1.0], vec![0.0; 3], vec![0.0; 3]);
        assert!(e.is_err());
    }

    #[test]
    fn a_trajectory_beyond_the_signal_ranges_is_refused() {
        let big = TabulatedTrajectory::new(vec![0.0, 1.0], vec![0.0, 1e200], vec![0.0; 2]);
        assert!(big.unwrap_err().to_string().contains("qd1"));
        // 1e3 rad in 1e-9 s: finite angles, an absurd velocity.
        let jump =
            TabulatedTrajectory::new(vec![0.0, 1e-9, 1.0], vec![0.0, 1e3, 1e3], vec![0.0; 3]);
        let e = jump.unwrap_err().to_string();
        assert!(e.contains("dqd1") && e.contains("outside its range"), "{e}");
    }

    #[test]
    fn a_repeated_column_is_refused_by_name() {
        let path = std::env::temp_dir().join(format!("scara-dup-{}.csv", std::process::id()));
        std::fs::write(&path, "time,qd1,qd2,qd1\n0,0,0,1\n1,0,0,1\n").unwrap();
        let e = TabulatedTrajectory::from_csv(&path)
            .unwrap_err()
            .to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(
            e.contains("line 1") && e.contains("qd1") && e.contains("twice"),
            "{e}"
        );
    }
}

/// Any of the reference signals, for code that picks one at run time.
#[derive(Debug, Clone, PartialEq)]
pub enum ReferenceSignal {
    /// A step (52).
    Step(Step),
    /// A sinusoid (53).
    Sinusoid(Sinusoid),
    /// A finite Fourier series.
    Fourier(FourierSeries),
    /// A replayed trajectory.
    Tabulated(TabulatedTrajectory),
}

impl Reference for ReferenceSignal {
    fn sample(&self, t: f64) -> ReferenceSample {
        match self {
            ReferenceSignal::Step(r) => r.sample(t),
            ReferenceSignal::Sinusoid(r) => r.sample(t),
            ReferenceSignal::Fourier(r) => r.sample(t),
            ReferenceSignal::Tabulated(r) => r.sample(t),
        }
    }
}
