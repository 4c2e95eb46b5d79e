//! Checks of a fit against its own data (issue 8, items 3 and 4): which parameters the log
//! determines, how large the method's own error is on a log like this one, and whether
//! the model fits the log at all. They take a fit's report, the logs and a way to fit
//! again, so they apply to any method's [`FitReport`] (the separable fit's, the
//! refinement's), not to one search.
//!
//! 1. **A simulated twin** of each log ([`twin`]): the logged motion and record, written
//!    by the plant with the fitted parameters, with the log's own torque noise and
//!    encoder resolution ([`noise`]), and fitted by the same method. Where the fit of the
//!    twin misses the parameters the twin was written with, the method errs on such a
//!    log even when its model is right; each interval is widened by that error
//!    ([`flags::widened`]). A third twin, written as the first but driven by a softer
//!    loop ([`CheckSettings::drive_spread`]), measures how much that error depends on the
//!    loop that wrote the log, which the fit does not know; the difference widens the
//!    intervals as well. The twin's residual is the floor that the method's own
//!    inverse-dynamics error sets (beside the floor that the log's noise alone sets),
//!    and its shares of the residual at rest and near reversals are the reference for
//!    the log's.
//! 2. **The halves** of the log (the first and the second half of every log), fitted
//!    separately, each from the estimate checked: a z-score per parameter
//!    ([`flags::halves_z`]).
//! 3. **The residual** of the log against the twin's, per joint, and its concentration at
//!    rest and near reversals against the twin's ([`crate::dataset::RegimeShares`]), where
//!    both have at least [`flags::CONCENTRATION_EVENTS`] dwells or reversals. Where the
//!    third twin, driven by the softer loop, leaves as much (its residual, or its share
//!    there, within the threshold of the log's), the excess is a note, not a finding: the
//!    method's error under a loop the fit does not know may account for it (the intervals
//!    are widened and the friction law's shape flagged all the same). And the residual's
//!    mean per joint against its standard error ([`Dataset::residual_mean`]), beyond both
//!    zero and the twin's mean (the method's own): a constant torque offset, which
//!    `--offset` fits. For a refinement these are the figures of the separable fit it
//!    started from, since the twin is fitted by the separable fit and a refinement does not
//!    minimise this residual ([`Checks::residual_of_separable`]).
//! 4. **The flag rules** ([`flags`]) on each parameter: at a bound, too little excitation,
//!    a correlation near ±1, the method's error on the twin, disagreeing halves; and, on a
//!    log whose residual is above the twin's (3), the parameters of the friction law's
//!    shape (`fs`, `fv`, `ωs`, `d`, `c`, `l`), which take up what the model lacks; `fs`
//!    where `ωs` fell below the velocity sign's width ([`flags::STRIBECK_FLOOR`]), so that
//!    the Stribeck hump is on no sample, and with it every friction parameter (the
//!    reversal Gaussian's width is `ωs` times `d` and `c`: the law is then a step at rest,
//!    its levels fitted to it); and the friction law's shape where one of its levels
//!    (`fc`, `fv ≥ 0`, `fs ≥ fc`) sits on its bound, so that the fit is constrained there
//!    and the curvature behind the other intervals is not that of the data's optimum; and,
//!    for the same reason, `m1` and `m4` where `m2` sits on its bound.
//!
//! Findings of model error (3, and 2 where any parameter disagrees) are stated in the
//! report, the notes beside them; a residual above the twin's by a factor `S` beyond the
//! threshold widens every interval by `S` as well, found or noted (the Particle Data
//! Group's scale factor for inconsistent data), since the model or the method then leaves
//! out something the intervals cannot know of.

pub mod disagreement;
pub mod flags;
mod long;
pub mod noise;
pub mod own;
pub mod twin;

use rayon::prelude::*;
use scara_models::{GaussianForm, InertiaConstants, RobotParams};

use crate::dataset::{Dataset, RegimeShares};
use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::fit::FitSettings;
use crate::log::ExperimentLog;
use crate::params::{linear_constraints, linear_slot, Bound, Estimate, Parameter, Slot, NP};
use crate::regressor::NonlinearParams;
use crate::report::{FitReport, ParameterEstimate};

pub use flags::{FlagKind, Thresholds};
pub use long::LongLog;
pub use noise::LogNoise;
pub use twin::TwinDrive;

/// Which checks run, and their thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckSettings {
    /// Simulate and fit a twin of the logs (one more simulation and fit).
    pub twin: bool,
    /// Fit the logs' halves separately (two more fits of half the length).
    pub halves: bool,
    /// Correct the estimate for the method's own error, measured on a second twin
    /// written at the estimate less the first twin's error (one more simulation and fit).
    /// Where the twin is fitted by another method than the report's (a refinement's
    /// checks), the correction is of the separable estimate the refinement started from,
    /// which [`disagreement`] looks at for a corner; the report's values are not corrected.
    pub correct_bias: bool,
    /// The rules' thresholds.
    pub thresholds: Thresholds,
    /// Seed of the twin's torque noise.
    pub seed: u64,
    /// Check long logs on segments ([`LongLog`]); `None` checks every sample of any log.
    pub long_log: Option<LongLog>,
    /// How the twins drive their plant ([`TwinDrive`]).
    pub drive: TwinDrive,
    /// A third twin, written at the estimate as the first is but driven so: its error
    /// less the first twin's is how much the method's error on this log depends on the
    /// loop that wrote it, which the fit does not know; it widens every interval the twin
    /// widens (in quadrature). `None`: no third twin.
    pub drive_spread: Option<TwinDrive>,
}

impl Default for CheckSettings {
    fn default() -> Self {
        Self {
            twin: true,
            halves: true,
            correct_bias: true,
            thresholds: Thresholds::default(),
            seed: 1,
            long_log: Some(LongLog::default()),
            drive: TwinDrive::default(),
            drive_spread: Some(TwinDrive::SOFT),
        }
    }
}

impl CheckSettings {
    pub(crate) fn validate(&self) -> Result<(), IdentifyError> {
        let t = &self.thresholds;
        let all = [
            t.relative_error,
            t.bound,
            t.correlation,
            t.halves_z,
            t.residual_ratio,
            t.concentration_ratio,
            t.offset_z,
        ];
        if !all.iter().all(|x| x.is_finite() && *x > 0.0) || t.correlation > 1.0 {
            return Err(IdentifyError::setting(
                "check thresholds",
                "must be positive (the correlation at most 1)",
            ));
        }
        self.drive.validate()?;
        if let Some(d) = &self.drive_spread {
            d.validate()?;
        }
        if let Some(l) = &self.long_log {
            if l.segment == 0 || l.segment > l.above {
                return Err(IdentifyError::setting(
                    "long log",
                    "segments must be positive and no longer than the threshold",
                ));
            }
        }
        Ok(())
    }
}

/// What the twin showed.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinCheck {
    /// How it (and the bias correction's second twin) drove its plant.
    pub drive: TwinDrive,
    /// The fit of the twin.
    pub estimate: Estimate,
    /// Its status.
    pub status: String,
    /// The twin's fit less the values it was written with, per parameter of the report
    /// (report order): the method's own error on this log (on a long log, from the
    /// segments' twin, as it would be on the whole log: [`LongLog`]).
    pub error: Vec<f64>,
    /// Segments the twin was written for, on a long log ([`LongLog`]); `None`: the
    /// whole logs.
    pub segments: Option<usize>,
    /// Filtered-torque residual RMS per joint of the twin's fit on the twin (N·m).
    pub rms: [f64; 2],
    /// Where the twin's residual lies.
    pub regimes: [RegimeShares; 2],
    /// The twin's residual mean per joint and its standard error, as [`Checks::mean`]
    /// (N·m): the method's own, which a log's mean must exceed to show an offset.
    pub mean: [(f64, f64); 2],
    /// The second twin of the bias correction, if it ran: what it showed, or why it
    /// could not run. For a refinement's checks it is written at the separable estimate the
    /// refinement started from less this twin's error, and corrects that estimate
    /// ([`disagreement`]), not the report's values.
    pub correction: Option<Result<BiasCorrection, String>>,
    /// The third twin, if it ran ([`CheckSettings::drive_spread`]): what it showed, or why
    /// it could not run.
    pub drive_spread: Option<Result<DriveSpread, String>>,
}

impl TwinCheck {
    /// The drive spread of parameter `k`: 0 where the third twin did not run.
    pub fn spread(&self, k: usize) -> f64 {
        self.third()
            .and_then(|s| s.error.get(k).copied())
            .unwrap_or(0.0)
    }

    /// The third twin, where it ran.
    pub fn third(&self) -> Option<&DriveSpread> {
        self.drive_spread.as_ref()?.as_ref().ok()
    }

    /// The third twin's loop in words, where it ran: "a softer loop" where it is softer
    /// than this twin's (lower gains, or the same gains and a wider feedforward),
    /// otherwise "a stiffer loop".
    pub fn third_loop_words(&self) -> Option<&'static str> {
        let (third, first) = (self.third()?.drive, self.drive);
        let softer = third.gain_scale < first.gain_scale
            || (third.gain_scale == first.gain_scale
                && third.feedforward_cutoff > first.feedforward_cutoff);
        Some(if softer {
            "a softer loop"
        } else {
            "a stiffer loop"
        })
    }
}

/// What the third twin, driven by another loop ([`CheckSettings::drive_spread`]), showed.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSpread {
    /// How it drove its plant.
    pub drive: TwinDrive,
    /// The third twin's error less the first one's, per parameter (report order): the
    /// uncertainty of the method's error that the unknown loop leaves.
    pub error: Vec<f64>,
    /// Filtered-torque residual RMS per joint of its fit on it (N·m): the floor of the
    /// method's own inverse-dynamics error under the softer loop.
    pub rms: [f64; 2],
    /// Where its residual lies.
    pub regimes: [RegimeShares; 2],
}

/// The bias correction (a parametric bootstrap iterated once): the first twin, written
/// at the estimate `θ̂`, misses it by `b0`; the method's error depends on the parameters,
/// and at `θ̂` it is not quite what it is at the truth, so a second twin is written at
/// `θ1 = θ̂ − b0` (kept within the bounds), nearer the truth, and its error `b1` is the
/// correction: `θ̂ − b1` is reported. Its standard error adds the second twin's noise (its
/// fit's statistical standard error), the change between the two errors, `b1 − b0`, and
/// `b1/√3` for the loop: the twins' loop is as stiff as the paper's PID, and the loop that
/// wrote the log is unknown. Under a loop like the twins' the correction is right; under a
/// loop that compensates the friction (MPD and NRC logs) the method's error at the
/// reversals is smaller and the uncorrected value nearer the truth (identify/BENCHMARKS.md,
/// "The correction's loop"). With nothing in the log to tell which, the error the
/// correction leaves is taken as uniform between none and all of `b1`: its root mean
/// square about the corrected value is `|b1|/√3`.
#[derive(Debug, Clone, PartialEq)]
pub struct BiasCorrection {
    /// The values the second twin was written with, `θ1` (report order).
    pub start: Vec<f64>,
    /// The second twin's fit less `start`: the correction `b1`.
    pub error: Vec<f64>,
    /// The statistical standard error of the second twin's fit, per parameter: the noise
    /// the correction carries (as large as the log's own where the twin is of the whole
    /// log, larger where it is of segments of a long one).
    pub twin_std_error: Vec<f64>,
    /// Status of the second twin's fit.
    pub status: String,
}

impl BiasCorrection {
    /// The corrected values `θ̂ − b1`, within the bounds.
    pub fn corrected(&self, values: &[f64]) -> [f64; NP] {
        let v: Vec<f64> = values.iter().zip(&self.error).map(|(x, b)| x - b).collect();
        within_bounds(&v)
    }

    /// The standard error of corrected parameter `k` whose statistical standard error
    /// is `se`, given the first twin's error `b0`: `√(σ² + σ_twin² + (b1 − b0)² + b1²/3)`.
    pub fn std_error(&self, k: usize, se: f64, b0: &[f64]) -> f64 {
        let b1 = self.error[k];
        let change = b1 - b0[k];
        let twin = self.twin_std_error[k];
        (se * se + twin * twin + change * change + b1 * b1 / 3.0).sqrt()
    }
}

/// Smallest value a mass or `ωs` is given by [`within_bounds`]: the model's parameters
/// must be positive (its own limits are 1e-9 kg and 1e-6 rad/s).
const POSITIVE_FLOOR: f64 = 1e-6;

/// `values` (report order) moved onto the parameter table's bounds where they cross one:
/// each parameter within its own limits (masses and `ωs` at least `POSITIVE_FLOOR`),
/// then each `fs` at least its `fc`.
pub fn within_bounds(values: &[f64]) -> [f64; NP] {
    let mut v: [f64; NP] = std::array::from_fn(|k| values[k]);
    for p in Parameter::ALL {
        let k = p.index();
        let (lo, hi) = p.spec().bound.limits();
        let positive = matches!(p.spec().bound, Bound::Positive)
            || matches!(p, Parameter::M1 | Parameter::M2 | Parameter::M4);
        let lo = if positive { lo.max(POSITIVE_FLOOR) } else { lo };
        v[k] = if v[k].is_nan() {
            lo
        } else {
            v[k].clamp(lo, hi)
        };
    }
    for p in Parameter::ALL {
        if let Bound::AtLeast(other) = p.spec().bound {
            v[p.index()] = v[p.index()].max(v[other.index()]);
        }
    }
    v
}

/// What the halves showed.
#[derive(Debug, Clone, PartialEq)]
pub struct HalvesCheck {
    /// Value and standard error per parameter (report order) from the first halves.
    pub first: Vec<(f64, f64)>,
    /// The same from the second halves.
    pub second: Vec<(f64, f64)>,
    /// z-score per parameter ([`flags::halves_z`]).
    pub z: Vec<f64>,
    /// Segments of each half fitted, on a long log ([`LongLog`]); `None`: the whole
    /// halves.
    pub segments: Option<usize>,
}

/// Which check a finding of model error comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CheckKind {
    /// The residual against the twin's.
    Residual,
    /// The residual's concentration at rest or near reversals against the twin's.
    Concentration,
    /// The halves' estimates.
    Halves,
    /// The residual's mean: a constant torque offset.
    Offset,
}

impl CheckKind {
    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            CheckKind::Residual => "residual",
            CheckKind::Concentration => "concentration",
            CheckKind::Halves => "halves",
            CheckKind::Offset => "offset",
        }
    }
}

/// A finding of model error.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// The check.
    pub kind: CheckKind,
    /// What it found, with the figures.
    pub message: String,
}

/// How much the logs excite the arm: RMS of the low-passed velocity and acceleration per
/// joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogExcitation {
    /// RMS velocity per joint (rad/s).
    pub velocity: [f64; 2],
    /// RMS acceleration per joint (rad/s²).
    pub acceleration: [f64; 2],
    /// Length of all logs together (s).
    pub duration: f64,
}

/// Everything the checks found.
#[derive(Debug, Clone, PartialEq)]
pub struct Checks {
    /// Measurement noise of each log, from the log.
    pub noise: Vec<LogNoise>,
    /// Residual RMS per joint that the logs' noise alone leaves after the preprocessing
    /// ([`noise::noise_floor`], the largest over the logs) (N·m).
    pub noise_floor: [f64; 2],
    /// The fit's filtered-torque residual RMS per joint on the logs (N·m); for a
    /// refinement, the separable fit's it started from ([`Checks::residual_of_separable`]).
    pub rms: [f64; 2],
    /// The fit's residual mean per joint and its standard error from block means
    /// ([`Dataset::residual_mean`]) (N·m): a torque offset the model lacks shows here.
    /// For a refinement, the separable fit's, as [`Checks::rms`].
    pub mean: [(f64, f64); 2],
    /// Where the fit's residual lies (for a refinement, the separable fit's).
    pub regimes: [RegimeShares; 2],
    /// Whether the residual figures (`rms`, `mean`, `regimes`) are those of the separable
    /// fit a refinement started from, not the refined values'. The twin is fitted by the
    /// separable fit, which minimises the filtered-torque residual; a refinement does not,
    /// and its values leave more of that residual on any log, of the model or not. The
    /// residual checks compare like with like: the separable fit on the log with the
    /// separable fit on its twin. The refinement's own residual is checked against its own
    /// twin's ([`own::OwnTwin::residual_ratio`]).
    pub residual_of_separable: bool,
    /// How much the logs excite the arm.
    pub excitation: LogExcitation,
    /// The twin, if it ran: what it showed, or why it could not run.
    pub twin: Option<Result<TwinCheck, String>>,
    /// The halves, if they ran: what they showed, or why they could not.
    pub halves: Option<Result<HalvesCheck, String>>,
    /// The factor every interval was widened by for model error (1 without).
    pub scale_factor: f64,
    /// Whether the intervals were widened by the twin's errors (only when the twin was
    /// fitted by the method of the report).
    pub widened_by_twin: bool,
    /// Findings of model error.
    pub findings: Vec<Finding>,
    /// What the residual checks saw beyond the twin's that the third twin, driven by
    /// another loop, also shows ([`CheckSettings::drive_spread`]): the method's error under
    /// a loop the fit does not know may account for it, so it is not taken for model
    /// error; the intervals are still widened for it, and the friction law's shape flagged.
    pub notes: Vec<Finding>,
    /// The refinement's own twin, where the report is a refinement's and the twin ran
    /// ([`own`]): what it showed, or why it could not run.
    pub own_twin: Option<Result<own::OwnTwin, String>>,
    /// Where the report is a refinement's and the twin ran, the refined values less the
    /// separable estimate corrected by the separable fit's error on the twin, per parameter
    /// (report order): added to each refined interval ([`disagreement`]).
    pub separable_difference: Option<Vec<f64>>,
}

impl Checks {
    /// Whose residual the residual figures are, in words before "residual": "the
    /// separable start's " for a refinement's checks ([`Checks::residual_of_separable`]),
    /// otherwise nothing (the fit's own).
    pub fn residual_owner(&self) -> &'static str {
        if self.residual_of_separable {
            "the separable start's "
        } else {
            ""
        }
    }

    /// Whether any check found model error.
    pub fn model_error(&self) -> bool {
        !self.findings.is_empty()
    }

    /// The third twin's loop in words ([`TwinCheck::third_loop_words`]), where it ran.
    pub fn third_loop_words(&self) -> Option<&'static str> {
        match &self.twin {
            Some(Ok(t)) => t.third_loop_words(),
            _ => None,
        }
    }

    /// Residual RMS over the third twin's (driven by another loop) per joint, where it ran.
    pub fn third_residual_ratio(&self) -> Option<[f64; 2]> {
        match &self.twin {
            Some(Ok(t)) => {
                let s = t.third()?;
                Some([0, 1].map(|i| self.rms[i] / s.rms[i].max(f64::MIN_POSITIVE)))
            }
            _ => None,
        }
    }

    /// Residual RMS over the twin's per joint, where the twin ran.
    pub fn residual_ratio(&self) -> Option<[f64; 2]> {
        match &self.twin {
            Some(Ok(t)) => Some([0, 1].map(|i| self.rms[i] / t.rms[i].max(f64::MIN_POSITIVE))),
            _ => None,
        }
    }
}

/// Offset of the second twin's noise seed from the first's (so that the two twins' noise
/// is independent).
const CORRECTION_SEED: u64 = 0x5EED_0000;

/// A method that fits logs: what the checks fit the twin and the halves with; from its own
/// starts, or from one start where one is given (the halves start at the estimate checked).
pub type Method<'a> =
    &'a dyn Fn(&[ExperimentLog], Option<&NonlinearParams>) -> Result<FitReport, IdentifyError>;

/// How the checks fit again: the method, and whether it is the method that produced the
/// report checked, so that its errors on the twin are the report's own and may widen its
/// intervals.
#[derive(Clone, Copy)]
pub struct Refit<'a> {
    /// The method.
    pub method: Method<'a>,
    /// Whether it produced the report.
    pub same_method: bool,
}

fn excitation(logs: &[ExperimentLog], cutoff: f64) -> LogExcitation {
    let mut sums = [[0.0; 2]; 2];
    let mut count = 0usize;
    let mut duration = 0.0;
    for log in logs {
        let dt = log.sample_period();
        duration += dt * (log.len() - 1) as f64;
        let Ok(filter) = LowPass::butterworth(4, cutoff, 1.0 / dt) else {
            continue;
        };
        let edge = filter.edge_samples().min(log.len() / 4);
        for i in 0..2 {
            let q = filter.filtfilt(&log.q[i]);
            let v = derivative(&q, dt);
            let a = derivative(&v, dt);
            for k in edge..log.len() - edge {
                sums[i][0] += v[k] * v[k];
                sums[i][1] += a[k] * a[k];
            }
        }
        count += log.len() - 2 * edge;
    }
    let rms = |s: f64| (s / count.max(1) as f64).sqrt();
    LogExcitation {
        velocity: [rms(sums[0][0]), rms(sums[1][0])],
        acceleration: [rms(sums[0][1]), rms(sums[1][1])],
        duration,
    }
}

/// The diagonal inertias `M11` (at the logs' mean `cos θ2`) and `M22` of the fitted arm
/// (kg·m²): what turns an acceleration error into a torque error.
fn inertias(logs: &[ExperimentLog], fitted: &RobotParams) -> [f64; 2] {
    let k = InertiaConstants::new(fitted, fitted.m1, fitted.m2, fitted.m4);
    let (sum, n) = logs.iter().fold((0.0, 0usize), |(s, n), l| {
        (s + l.q[1].iter().map(|q| q.cos()).sum::<f64>(), n + l.len())
    });
    let cos = sum / n.max(1) as f64;
    [k.a + 2.0 * k.b * cos, k.delta]
}

/// The robot `estimate` describes: `robot`'s geometry and CAD inertias with the
/// estimate's values and the Gaussian form `gaussian`.
fn robot_of(estimate: &Estimate, gaussian: GaussianForm, robot: &RobotParams) -> RobotParams {
    let mut r = estimate.apply(robot);
    r.friction.gaussian = gaussian;
    r
}

/// Run the checks of `settings` on the fit `report` of `logs` (`data` the logs as the
/// separable fit prepares them, whose residuals the checks compare; `fit_settings` its
/// preprocessing), fitting the twin and the halves as `refit` says.
pub fn check(
    report: &FitReport,
    logs: &[ExperimentLog],
    data: &Dataset,
    robot: &RobotParams,
    fit_settings: &FitSettings,
    settings: &CheckSettings,
    refit: Refit,
) -> Checks {
    let Refit {
        method,
        same_method,
    } = refit;
    let t = &settings.thresholds;
    let fitted = robot_of(&report.estimate, report.gaussian, robot);
    let noise: Vec<LogNoise> = logs.iter().map(LogNoise::of).collect();
    let inertia = inertias(logs, &fitted);
    let mut noise_floor = [0.0_f64; 2];
    for (log, n) in logs.iter().zip(&noise) {
        if let Ok(f) = noise::noise_floor(n, 1.0 / log.sample_period(), inertia, fit_settings) {
            noise_floor = [0, 1].map(|i| noise_floor[i].max(f[i]));
        }
    }
    // The log's residual where the twin's is taken: at the separable fit's values (for a
    // refinement, the separable estimate it started from; [`Checks::residual_of_separable`]).
    let separable = if same_method {
        None
    } else {
        disagreement::separable_start(report)
    };
    let at = separable.as_ref().unwrap_or(&report.estimate);
    let rms = data.residual_rms(at);
    let regimes = data.regime_shares(at);
    let mean = data.residual_mean(at, fit_settings.covariance_block);

    let values: Vec<f64> = report.parameters.iter().map(|p| p.value).collect();
    // On a long log, the twins are of evenly spaced segments of it.
    let parts = if settings.twin {
        long::twin_segments(logs, settings.long_log.as_ref())
    } else {
        None
    };
    let sources = parts.as_deref().unwrap_or(logs);
    // The twins of every log (or segment) for the robot `at`, with torque noise seeded
    // from `seed`.
    let twins_of = |at: &RobotParams,
                    drive: &TwinDrive,
                    seed: u64|
     -> Result<Vec<ExperimentLog>, IdentifyError> {
        // Each log (or segment) on its own seed: simulated in parallel, the same twins.
        sources
            .par_iter()
            .enumerate()
            .map(|(k, log)| {
                // A segment's noise is its log's.
                let n = match parts {
                    Some(_) => &noise[logs.iter().position(|l| l.file == log.file).unwrap_or(0)],
                    None => &noise[k],
                };
                twin::twin_log(
                    log,
                    at,
                    n,
                    fit_settings.position_cutoff,
                    fit_settings.drive_period,
                    drive,
                    seed.wrapping_add(k as u64),
                )
            })
            .collect()
    };
    // A twin's residual under its own fit: its RMS per joint, where it lies, and its mean.
    let residual_figures =
        |twins: &[ExperimentLog], fit: &FitReport, which: &str| -> Result<Residual, String> {
            let data = Dataset::prepare(twins, robot, fit_settings)
                .map_err(|e| format!("the {which} could not be prepared: {e}"))?;
            Ok(Residual {
                rms: data.residual_rms(&fit.estimate),
                regimes: data.regime_shares(&fit.estimate),
                mean: data.residual_mean(&fit.estimate, fit_settings.covariance_block),
            })
        };
    // The twins of every log at `at` driven by `drive` with noise from `seed`, their fit,
    // and the fit's values less `at_values` (the method's error); `which` names the twin in
    // the messages.
    let fit_twin = |at: &RobotParams,
                    at_values: &[f64],
                    drive: &TwinDrive,
                    seed: u64,
                    which: &str|
     -> Result<(Vec<ExperimentLog>, FitReport, Vec<f64>), String> {
        let twins = twins_of(at, drive, seed)
            .map_err(|e| format!("the {which} could not be simulated: {e}"))?;
        let fit =
            method(&twins, None).map_err(|e| format!("the {which} could not be fitted: {e}"))?;
        let error = fit
            .parameters
            .iter()
            .zip(at_values)
            .map(|(p, v)| p.value - v)
            .collect();
        Ok((twins, fit, error))
    };
    let twin = settings.twin.then(|| -> Result<TwinCheck, String> {
        let (twins, fit, raw) = fit_twin(&fitted, &values, &settings.drive, settings.seed, "twin")?;
        // The twin's residual figures, and its logs and data dropped before the next twins.
        let twin_residual = residual_figures(&twins, &fit, "twin")?;
        drop(twins);
        // The values the correction is for: the fit's own, or for a refinement the
        // separable estimate it started from (the twin, written at the refined values, is
        // then fitted by the separable fit), whose corrected value the refinement is
        // compared with ([`disagreement`]): `separable`, which the residual figures took.
        let base: Option<Vec<f64>> = if same_method {
            Some(values.clone())
        } else {
            separable.as_ref().map(|e| e.values().to_vec())
        };
        let correction = base.filter(|_| settings.correct_bias).map(|base| {
            let start = within_bounds(
                &base
                    .iter()
                    .zip(&raw)
                    .map(|(v, b)| v - b)
                    .collect::<Vec<_>>(),
            );
            let at = robot_of(&Estimate::from_values(&start), report.gaussian, robot);
            at.validate()
                .map_err(|e| format!("the corrected estimate is not a robot: {e}"))?;
            let (_, fit, error) = fit_twin(
                &at,
                &start,
                &settings.drive,
                settings.seed.wrapping_add(CORRECTION_SEED),
                "second twin",
            )?;
            Ok(BiasCorrection {
                error,
                twin_std_error: fit.parameters.iter().map(|p| p.statistical_error).collect(),
                start: start.to_vec(),
                status: fit.status.name(),
            })
        });
        // The third twin has the first one's noise (the same seed), so that the difference
        // of their errors is the drive's, not the noise's. For a refinement it is fitted by
        // the separable fit as the first is: it widens no refined interval, but its residual
        // is the floor the log's separable residual is compared with beside the first's.
        let drive_spread = settings
            .drive_spread
            .map(|drive| -> Result<DriveSpread, String> {
                let (twins, fit, error) =
                    fit_twin(&fitted, &values, &drive, settings.seed, "third twin")?;
                let Residual { rms, regimes, .. } = residual_figures(&twins, &fit, "third twin")?;
                Ok(DriveSpread {
                    drive,
                    error: error.iter().zip(&raw).map(|(e, b0)| e - b0).collect(),
                    rms,
                    regimes,
                })
            });
        Ok(TwinCheck {
            drive: settings.drive,
            // On segments, the twin's error less what the segments' own noise explains.
            error: fit
                .parameters
                .iter()
                .zip(&report.parameters)
                .zip(&raw)
                .map(|((p, whole), e)| match parts {
                    Some(_) => long::whole_log_error(*e, p.std_error, whole.std_error),
                    None => *e,
                })
                .collect(),
            segments: parts.as_ref().map(Vec::len),
            rms: twin_residual.rms,
            regimes: twin_residual.regimes,
            mean: twin_residual.mean,
            status: fit.status.name(),
            estimate: fit.estimate,
            correction,
            drive_spread,
        })
    });
    let method_error = |k: usize| -> f64 {
        match &twin {
            Some(Ok(t)) => t.error.get(k).copied().unwrap_or(0.0),
            _ => 0.0,
        }
    };

    let halves = settings.halves.then(|| -> Result<HalvesCheck, String> {
        let mut segments = None;
        let mut fit = |first: bool| -> Result<Vec<(f64, f64)>, String> {
            let (half, parts) = long::halves(logs, settings.long_log.as_ref(), first);
            segments = parts;
            // From the estimate checked: the halves are to tell whether the log's two parts
            // agree about the law the fit found, not whether a multi-start search of half
            // the data finds another (a collapsed law on a half of a point-to-point log).
            let r = method(&half, Some(&report.estimate.nonlinear))
                .map_err(|e| format!("a half could not be fitted: {e}"))?;
            Ok(r.parameters
                .iter()
                .map(|p| (p.value, p.std_error))
                .collect())
        };
        let (first, second) = (fit(true)?, fit(false)?);
        let z = first
            .iter()
            .zip(&second)
            .enumerate()
            .map(|(k, (a, b))| flags::halves_z(a.0, a.1, b.0, b.1, method_error(k)))
            .collect();
        Ok(HalvesCheck {
            first,
            second,
            z,
            segments,
        })
    });

    let mut checks = Checks {
        noise,
        noise_floor,
        rms,
        mean,
        regimes,
        residual_of_separable: separable.is_some(),
        excitation: excitation(logs, fit_settings.position_cutoff),
        twin,
        halves,
        scale_factor: 1.0,
        widened_by_twin: false,
        findings: Vec::new(),
        notes: Vec::new(),
        own_twin: None,
        separable_difference: None,
    };
    if let Some(ratio) = checks.residual_ratio() {
        let Some(Ok(tw)) = &checks.twin else {
            unreachable!("a ratio needs a twin")
        };
        let third = tw.third();
        let third_ratio = checks.third_residual_ratio();
        let other = tw.third_loop_words().unwrap_or("");
        for i in 0..2 {
            if ratio[i] > t.residual_ratio {
                let seen = format!(
                    "joint {}: {}residual {:.4} N·m is {:.1} times what the fit leaves on \
                     the log's simulated twin ({:.4} N·m; the log's noise alone leaves {:.4} \
                     N·m)",
                    i + 1,
                    checks.residual_owner(),
                    checks.rms[i],
                    ratio[i],
                    tw.rms[i],
                    checks.noise_floor[i]
                );
                let beside = third.zip(third_ratio).map(|(s, r)| {
                    let (floor, r) = (s.rms[i], r[i]);
                    Beside {
                        within: r <= t.residual_ratio,
                        note: format!(
                            ", but within what it leaves on a twin driven by {other} \
                             ({floor:.4} N·m, {r:.1} times)"
                        ),
                        finding: format!(
                            ", and {r:.1} times what it leaves on a twin driven by {other} \
                             ({floor:.4} N·m)"
                        ),
                    }
                });
                let (into, tail) = excess_into(&mut checks.findings, &mut checks.notes, beside);
                into.push(Finding {
                    kind: CheckKind::Residual,
                    message: seen + &tail,
                });
                checks.scale_factor = checks.scale_factor.max(ratio[i]);
            }
        }
        for i in 0..2 {
            let (real, twin) = (&checks.regimes[i], &tw.regimes[i]);
            let beside = third.map(|s| &s.regimes[i]);
            for (name, r, w, w_third, events) in [
                (
                    "at rest",
                    real.rest,
                    twin.rest,
                    beside.map(|s| s.rest),
                    real.dwells.min(twin.dwells),
                ),
                (
                    "near velocity reversals",
                    real.reversal,
                    twin.reversal,
                    beside.map(|s| s.reversal),
                    real.reversals.min(twin.reversals),
                ),
            ] {
                let concentrated = r.0 > r.1;
                // The threshold's spread assumes at least this many dwells or reversals.
                let enough = events >= flags::CONCENTRATION_EVENTS;
                if enough && concentrated && r.0 > t.concentration_ratio * w.0 {
                    let seen = format!(
                        "joint {}: {:.0} % of the residual energy lies {name}, on {:.0} % of \
                         the samples; on the twin {:.0} %",
                        i + 1,
                        100.0 * r.0,
                        100.0 * r.1,
                        100.0 * w.0
                    );
                    let beside = w_third.map(|ws| Beside {
                        within: r.0 <= t.concentration_ratio * ws.0,
                        note: format!(", but on a twin driven by {other} {:.0} %", 100.0 * ws.0),
                        finding: format!(", on a twin driven by {other} {:.0} %", 100.0 * ws.0),
                    });
                    let (into, tail) = excess_into(&mut checks.findings, &mut checks.notes, beside);
                    into.push(Finding {
                        kind: CheckKind::Concentration,
                        message: seen + &tail,
                    });
                }
            }
        }
    }
    let twin_mean = match &checks.twin {
        Some(Ok(tw)) => Some(tw.mean),
        _ => None,
    };
    for i in 0..2 {
        let (m, _) = checks.mean[i];
        let twin = twin_mean.map(|tm| tm[i]);
        if let Some((z, zt)) = flags::offset_z(checks.mean[i], twin, t.offset_z) {
            // Beyond the twin's mean too: the method leaves a mean of its own.
            let twin_words = zt.zip(twin).map_or(String::new(), |(zt, (mt, _))| {
                format!(
                    " and {:.1} from the twin's ({mt:+.4} N·m, the method's own)",
                    zt.abs()
                )
            });
            checks.findings.push(Finding {
                kind: CheckKind::Offset,
                message: format!(
                    "joint {}: the residual's mean is {m:+.4} N·m, {:.1} standard errors from \
                     zero{twin_words}: a constant torque offset (a torque sensor's or a \
                     current measurement's bias) that the model lacks and the friction levels \
                     take up; fit it with --offset",
                    i + 1,
                    z.abs()
                ),
            });
        }
    }
    if let Some(Ok(h)) = &checks.halves {
        let apart: Vec<String> =
            h.z.iter()
                .zip(&report.parameters)
                .filter(|(z, _)| z.abs() > t.halves_z)
                .map(|(z, p)| format!("{} (z = {z:+.1})", p.name))
                .collect();
        if !apart.is_empty() {
            checks.findings.push(Finding {
                kind: CheckKind::Halves,
                message: format!(
                    "the halves of the log disagree beyond their errors on {}",
                    apart.join(", ")
                ),
            });
        }
    }
    checks.widened_by_twin = same_method && matches!(checks.twin, Some(Ok(_)));
    checks
}

/// A twin's residual under its own fit.
struct Residual {
    rms: [f64; 2],
    regimes: [RegimeShares; 2],
    mean: [(f64, f64); 2],
}

/// What the third twin showed beside a residual check's excess over the first twin's:
/// whether it leaves as much (`within`), and the words for either case.
struct Beside {
    within: bool,
    note: String,
    finding: String,
}

/// Where an excess over the first twin's goes: among the notes where the third twin leaves
/// as much (the loop that wrote the log may account for it), otherwise among the findings;
/// with the words to append to what was seen.
fn excess_into<'a>(
    findings: &'a mut Vec<Finding>,
    notes: &'a mut Vec<Finding>,
    beside: Option<Beside>,
) -> (&'a mut Vec<Finding>, String) {
    match beside {
        Some(b) if b.within => (
            notes,
            b.note
                + ": the loop that wrote the log, which the fit does not know, may account for it",
        ),
        Some(b) => (findings, b.finding),
        None => (findings, String::new()),
    }
}

/// The slack of the bound of parameter `k` of `report` and its standard error (from the
/// statistical standard errors and the correlations), with the bound in words.
fn bound_slack(report: &FitReport, k: usize) -> Option<(f64, f64, String)> {
    let p = &report.parameters[k];
    let se = |j: usize| report.parameters[j].statistical_error;
    if let Some(slot) = linear_slot(p.parameter) {
        // The linear part's constraints on this parameter as the upper side: `x ≥ 0` or
        // `x ≥ other`.
        let constraint = linear_constraints()
            .into_iter()
            .rfind(|c| c.upper == slot)?;
        return match constraint.lower {
            None => Some((p.value, se(k), format!("{} ≥ 0", p.name))),
            Some(lower) => {
                let other = Parameter::ALL
                    .iter()
                    .position(|q| linear_slot(*q) == Some(lower))?;
                let o = &report.parameters[other];
                let rho = report.correlation[(k, other)];
                let rho = if rho.is_finite() { rho } else { 0.0 };
                let var = se(k).powi(2) + se(other).powi(2) - 2.0 * rho * se(k) * se(other);
                Some((
                    p.value - o.value,
                    var.max(0.0).sqrt(),
                    format!("{} ≥ {}", p.name, o.name),
                ))
            }
        };
    }
    if !matches!(p.spec().slot, Slot::Nonlinear { .. }) {
        return None;
    }
    let (lo, hi) = p.spec().bound.limits();
    let (slack, words) = if p.value - lo <= hi - p.value {
        (p.value - lo, format!("{} ≥ {lo}", p.name))
    } else {
        (hi - p.value, format!("{} ≤ {hi}", p.name))
    };
    let words = if matches!(p.spec().bound, Bound::Positive) {
        format!("{} > 0", p.name)
    } else {
        words
    };
    Some((slack, se(k), words))
}

/// An experiment that would determine parameter `p`, flagged for `kind`, given how much
/// the logs excite the arm.
pub fn suggested_experiment(
    p: &ParameterEstimate,
    kind: FlagKind,
    e: &LogExcitation,
) -> Option<String> {
    use Parameter::*;
    let accel = format!(
        "this log's RMS accelerations are {:.2} and {:.2} rad/s²",
        e.acceleration[0], e.acceleration[1]
    );
    Some(match (p.parameter, kind) {
        (_, FlagKind::ModelError | FlagKind::MethodError) => format!(
            "fit a log of another experiment alone (`scara excite --out other.csv --seed 2`, \
             run and logged) and compare: {} moves with the experiment where the model is wrong",
            p.name
        ),
        (M1, _) => "m1 enters only through a (sensitivity c1² = 0.017 m²): no experiment \
                    determines it well; take it from CAD"
            .to_owned(),
        (M2 | M4, _) => format!(
            "a faster excitation, `scara excite --out fast.csv --base-freq 0.2 --velocity-limit \
             1.5,2.0` ({accel}), run and logged, fitted together with this log"
        ),
        (Fv1 | Fv2, _) => format!(
            "a wider range of velocities, `scara excite --out wide.csv --velocity-limit 2.0,2.5` \
             (this log's RMS velocities are {:.2} and {:.2} rad/s)",
            e.velocity[0], e.velocity[1]
        ),
        (Fc1 | Fc2 | Fs1 | Fs2 | Ws | D | C | L, _) => format!(
            "more reversals at different accelerations, `scara excite --out reversals.csv \
             --duration 60 --harmonics 7` ({accel}; the Gaussian term and the Stribeck hump \
             are seen only at reversals), fitted together with this log"
        ),
    })
}

/// Apply the checks to the report: widen the intervals (by the twin's errors where
/// `checks.widened_by_twin`, by the scale factor), then flag each parameter the rules
/// find undetermined, with its reason and an experiment. Every bound of the parameter
/// table is tested, and `at_bound` set accordingly.
pub fn apply(report: &mut FitReport, checks: &Checks, settings: &CheckSettings) {
    let t = &settings.thresholds;
    let names: Vec<&'static str> = report.parameters.iter().map(|p| p.name).collect();
    // The twin, where its errors are the report's own.
    let twin = match &checks.twin {
        Some(Ok(tw)) if checks.widened_by_twin => Some(tw),
        _ => None,
    };
    let twin_error: Option<&Vec<f64>> = twin.map(|tw| &tw.error);
    let spread = |k: usize| twin.map_or(0.0, |tw| tw.spread(k));
    // The bias correction first, so that the bounds are tested at the corrected values.
    let correction = twin.and_then(|tw| tw.correction.as_ref()?.as_ref().ok());
    if let Some(c) = correction {
        let values: Vec<f64> = report.parameters.iter().map(|p| p.value).collect();
        let corrected = c.corrected(&values);
        for (p, v) in report.parameters.iter_mut().zip(corrected) {
            p.uncorrected = Some(p.value);
            p.value = v;
            p.widen_to(p.std_error);
        }
        report.estimate = Estimate::from_values(&corrected);
    }
    let bounds: Vec<Option<(f64, f64, String)>> = (0..report.parameters.len())
        .map(|k| bound_slack(report, k))
        .collect();
    let correlation = report.correlation.clone();
    let halves = match &checks.halves {
        Some(Ok(h)) => Some(h),
        _ => None,
    };
    // ωs gone to (nearly) zero: the Stribeck hump lies inside the velocity sign's own ramp.
    let ws = report.parameter("ws").map_or(f64::NAN, |w| w.value);
    let ws_at_floor = ws < flags::STRIBECK_FLOOR;
    let residual_finding = checks
        .findings
        .iter()
        .any(|f| f.kind == CheckKind::Residual);
    // A residual above the twin's that the third twin accounts for: the intervals
    // are widened and the law's shape flagged as for model error, but for the method's
    // error under an unknown loop.
    let (excess, excess_words) = if residual_finding {
        (FlagKind::ModelError, "model error")
    } else {
        (FlagKind::MethodError, "method error")
    };
    // The third twin's loop in words.
    let other = checks.third_loop_words().unwrap_or("another loop");
    let beside_third = if residual_finding {
        String::new()
    } else {
        format!(
            " (within what it leaves on a twin driven by {other}: the loop that wrote the \
             log, or the model, differs from the twin's)"
        )
    };
    // Which parameters sit on a bound (at the corrected values; the widening below does
    // not move them).
    let on_bound: Vec<bool> = report
        .parameters
        .iter()
        .zip(&bounds)
        .map(|(p, b)| {
            b.as_ref().is_some_and(|(slack, slack_se, _)| {
                flags::at_bound(*slack, *slack_se, p.value.abs().max(1.0), t.bound)
            })
        })
        .collect();
    // The parameters on their bounds, with their names and the bound's words.
    let sitting: Vec<(Parameter, &'static str, &str)> = report
        .parameters
        .iter()
        .zip(&bounds)
        .zip(&on_bound)
        .filter(|(_, &on)| on)
        .filter_map(|((p, b), _)| Some((p.parameter, p.name, b.as_ref()?.2.as_str())))
        .collect();
    // The friction levels on their bounds (`fc, fv ≥ 0`, `fs ≥ fc`): the friction law is
    // then fitted in a corner of its parameters.
    let cornered: Vec<(&'static str, &str)> = sitting
        .iter()
        .filter(|(p, _, _)| friction_level(*p))
        .map(|&(_, name, words)| (name, words))
        .collect();
    // m2 on its bound: the masses beside it are then fitted in a corner too (m1 on its
    // bound is not: it enters the torques weakly, through c1²).
    let m2_cornered: Option<&str> = sitting
        .iter()
        .find(|(p, _, _)| *p == Parameter::M2)
        .map(|&(_, _, words)| words);
    for (k, p) in report.parameters.iter_mut().enumerate() {
        let se = p.statistical_error;
        let shapes_law = friction_shape(p.parameter);
        // Widened by the method's error on the twin, then by the scale factor of model
        // error; each widening that makes the interval too wide for the value is named
        // as the reason.
        let twin_only = match (correction, twin_error) {
            (Some(c), Some(b0)) => flags::widened(c.std_error(k, se, b0), spread(k)),
            (None, Some(b0)) => flags::widened(flags::widened(se, b0[k]), spread(k)),
            _ => se,
        };
        let total = twin_only * checks.scale_factor;
        p.widen_to(total);
        let unit = if p.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", p.unit)
        };
        let mut reasons: Vec<(FlagKind, String)> = Vec::new();
        if let Some((slack, slack_se, words)) = &bounds[k] {
            p.at_bound = on_bound[k];
            if on_bound[k] {
                reasons.push((
                    FlagKind::AtBound,
                    format!(
                        "at a bound: {} = {:.3e}{unit} sits on {words} (within {:.2} of a \
                         standard error); its interval ignores the bound",
                        p.name,
                        p.value,
                        if slack_se.is_finite() && *slack_se > 0.0 {
                            slack / slack_se
                        } else {
                            0.0
                        }
                    ),
                ));
            }
        }
        if ws_at_floor && matches!(p.parameter, Parameter::Fs1 | Parameter::Fs2) {
            reasons.push((
                FlagKind::AtBound,
                format!(
                    "at a bound: ωs = {:.1e} rad/s sits on its lower end, so the Stribeck hump \
                     {} − fc lies within the velocity sign's own ramp ({:.0e} rad/s) and {} is \
                     not seen",
                    ws,
                    p.name,
                    flags::STRIBECK_FLOOR,
                    p.name
                ),
            ));
        } else if ws_at_floor && (shapes_law || friction_level(p.parameter)) {
            // The reversal Gaussian's width is ωs (d|a| + c a sgn v): it collapses with the
            // Stribeck hump, and the levels beside them take up what the two would.
            reasons.push((
                FlagKind::AtBound,
                format!(
                    "at a bound: ωs = {:.1e} rad/s sits on its lower end, so the Stribeck hump \
                     and the reversal Gaussian (of width ωs (d|a| + c a sgn v)) lie within the \
                     velocity sign's own ramp ({:.0e} rad/s): the friction law is a step at \
                     rest that the log's velocities do not resolve, and {} is fitted to it",
                    ws,
                    flags::STRIBECK_FLOOR,
                    p.name
                ),
            ));
        } else if shapes_law {
            // A friction level on its bound: the data would move it past the bound, so the
            // fit is constrained there, and the curvature behind the intervals of the
            // parameters shaping the law with it is not the data's optimum's.
            if let Some((name, words)) = cornered.iter().find(|(name, _)| *name != p.name) {
                reasons.push((
                    FlagKind::AtBound,
                    format!(
                        "at a bound: the friction law is fitted against {words} ({name} sits \
                         on it), so {} belongs to a law the log would move past that bound, \
                         and its interval, from the curvature at a constrained point, does \
                         not hold",
                        p.name
                    ),
                ));
            }
        }
        if let (Some(words), Parameter::M1 | Parameter::M4) = (m2_cornered, p.parameter) {
            // The log would move m2 past its bound; the other masses take up what it would.
            reasons.push((
                FlagKind::AtBound,
                format!(
                    "at a bound: the masses are fitted against {words} (m2 sits on it), so {} \
                     takes up what the log would give m2 past that bound, and its interval, \
                     from the curvature at a constrained point, does not hold",
                    p.name
                ),
            ));
        }
        if flags::too_uncertain(p.value, se, t.relative_error) {
            let accel = if matches!(p.parameter, Parameter::M1 | Parameter::M2 | Parameter::M4) {
                format!(
                    " (the log's RMS accelerations are {:.2} and {:.2} rad/s²)",
                    checks.excitation.acceleration[0], checks.excitation.acceleration[1]
                )
            } else {
                String::new()
            };
            reasons.push((
                FlagKind::Excitation,
                format!(
                    "too little excitation: standard error {} of the value{accel}",
                    percent(flags::relative_error(p.value, se))
                ),
            ));
        }
        // Between two linear parameters the covariance is exact whatever their
        // correlation (the linear part is solved exactly); only where a nonlinear
        // parameter takes part does the interval rest on a linearisation, which fails
        // along the long axis of a thin confidence ellipse.
        let nonlinear = |j: usize| matches!(slot_of(&names, j), Some(Slot::Nonlinear { .. }));
        let row: Vec<f64> = (0..correlation.ncols())
            .map(|j| {
                if nonlinear(k) || nonlinear(j) {
                    correlation[(k, j)]
                } else {
                    f64::NAN
                }
            })
            .collect();
        if let Some((j, rho)) = flags::strongest_correlation(&row, k, t.correlation) {
            reasons.push((
                FlagKind::Correlation,
                format!(
                    "correlated: ρ = {rho:+.3} with {}; the log determines their combination, \
                     not each",
                    names[j]
                ),
            ));
        }
        let excitation = reasons
            .iter()
            .any(|(kind, _)| *kind == FlagKind::Excitation);
        if let Some(e) = twin_error.and_then(|e| e.get(k)) {
            if !excitation && flags::too_uncertain(p.value, twin_only, t.relative_error) {
                let reason = match (correction, p.uncorrected) {
                    (Some(c), Some(raw)) => format!(
                        "method error: on simulated twins of this log the fit misses {} by \
                         {} and then {} of its value; corrected for it, the standard error is \
                         {} of the value",
                        p.name,
                        percent(flags::relative_error(raw, *e)),
                        percent(flags::relative_error(raw, c.error[k])),
                        percent(flags::relative_error(p.value, twin_only))
                    ),
                    _ => format!(
                        "method error: on a simulated twin of this log the fit misses {} by \
                         {} of its value",
                        p.name,
                        percent(flags::relative_error(p.value, *e))
                    ),
                };
                let reason = if spread(k) != 0.0 {
                    format!(
                        "{reason} (a twin driven by {other} errs by {} of the value more or \
                         less: the loop that wrote the log matters)",
                        percent(flags::relative_error(p.value, spread(k).abs()))
                    )
                } else {
                    reason
                };
                reasons.push((FlagKind::MethodError, reason));
            }
        }
        if !excitation
            && checks.scale_factor > 1.0
            && !flags::too_uncertain(p.value, twin_only, t.relative_error)
            && flags::too_uncertain(p.value, total, t.relative_error)
        {
            reasons.push((
                excess,
                format!(
                    "{excess_words}: with its interval widened {:.2} times for the residual \
                     above the twin's{beside_third}, its standard error is {} of the value",
                    checks.scale_factor,
                    percent(flags::relative_error(p.value, total))
                ),
            ));
        }
        if let Some(h) = halves {
            if let Some(z) = h.z.get(k).filter(|z| z.abs() > t.halves_z) {
                reasons.push((
                    FlagKind::ModelError,
                    format!(
                        "model error: the log's halves give {:.4} and {:.4}{unit}, {:.1} \
                         standard errors apart",
                        h.first[k].0,
                        h.second[k].0,
                        z.abs()
                    ),
                ));
            }
        }
        // Where the residual is well above the twin's, the model leaves out something,
        // and the friction law's shape (the only form the model assumes beyond rigid-body
        // dynamics) takes it up: its parameters are then the fit's, not the robot's. The
        // masses and the Coulomb levels keep their widened intervals.
        if checks.scale_factor > 1.0
            && shapes_law
            && !reasons
                .iter()
                .any(|(kind, _)| *kind == FlagKind::ModelError || *kind == excess)
        {
            reasons.push((
                excess,
                format!(
                    "{excess_words}: the log's residual is {:.2} times what the fit leaves on \
                     its simulated twin{beside_third}, and {} shapes the friction law, which \
                     takes up what the model lacks: its value is the fit's, not the robot's",
                    checks.scale_factor, p.name
                ),
            ));
        }
        for (kind, reason) in reasons {
            let experiment = suggested_experiment(p, kind, &checks.excitation);
            p.flag(reason, experiment);
        }
    }
    report.checks = Some(checks.clone());
}

/// Whether `p` shapes the friction law: every friction parameter but the Coulomb levels.
fn friction_shape(p: Parameter) -> bool {
    matches!(
        p,
        Parameter::Fs1
            | Parameter::Fs2
            | Parameter::Fv1
            | Parameter::Fv2
            | Parameter::Ws
            | Parameter::D
            | Parameter::C
            | Parameter::L
    )
}

/// Whether `p` is a friction level, bounded by 0 or by another level: `fc`, `fs`, `fv`.
fn friction_level(p: Parameter) -> bool {
    matches!(
        p,
        Parameter::Fc1
            | Parameter::Fc2
            | Parameter::Fs1
            | Parameter::Fs2
            | Parameter::Fv1
            | Parameter::Fv2
    )
}

/// The slot of the parameter called `names[j]`.
fn slot_of(names: &[&'static str], j: usize) -> Option<Slot> {
    names
        .get(j)
        .and_then(|n| Parameter::named(n))
        .map(|p| p.spec().slot)
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0} %", 100.0 * x)
    } else {
        "∞".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(p: Parameter) -> usize {
        p.index()
    }

    #[test]
    fn values_outside_the_bounds_are_moved_onto_them() {
        let mut v = Estimate::of(&RobotParams::default()).values();
        v[at(Parameter::M2)] = -5e-5;
        v[at(Parameter::Ws)] = -0.02;
        v[at(Parameter::L)] = 3.0;
        v[at(Parameter::Fv1)] = -0.1;
        v[at(Parameter::Fs1)] = v[at(Parameter::Fc1)] - 0.01;
        v[at(Parameter::D)] = f64::NAN;
        let inside = within_bounds(&v);
        assert_eq!(inside[at(Parameter::M2)], POSITIVE_FLOOR);
        assert_eq!(inside[at(Parameter::Ws)], POSITIVE_FLOOR);
        assert_eq!(inside[at(Parameter::L)], crate::params::L_UPPER);
        assert_eq!(inside[at(Parameter::Fv1)], 0.0);
        assert_eq!(inside[at(Parameter::Fs1)], inside[at(Parameter::Fc1)]);
        assert_eq!(inside[at(Parameter::D)], 0.0);
        // A robot again.
        let mut r = Estimate::from_values(&inside).apply(&RobotParams::default());
        r.friction.gaussian = RobotParams::default().friction.gaussian;
        r.validate().unwrap();
        // Values inside are left alone.
        let paper = Estimate::of(&RobotParams::default()).values();
        assert_eq!(within_bounds(&paper), paper);
    }

    #[test]
    fn the_correction_subtracts_the_second_twins_error_and_widens_by_the_change() {
        let values = [1.0; NP];
        let b0 = vec![0.1; NP];
        let mut error = vec![0.05; NP];
        error[3] = 0.5;
        let c = BiasCorrection {
            start: vec![0.9; NP],
            error,
            twin_std_error: vec![0.03; NP],
            status: "converged".into(),
        };
        let corrected = c.corrected(&values);
        assert!((corrected[0] - 0.95).abs() < 1e-15);
        assert!((corrected[3] - 0.5).abs() < 1e-15);
        // √(2 σ² + (b1 − b0)² + b1²/3)
        let expected =
            |b1: f64| (2.0 * 0.03f64.powi(2) + (b1 - 0.1f64).powi(2) + b1 * b1 / 3.0).sqrt();
        assert!((c.std_error(0, 0.03, &b0) - expected(0.05)).abs() < 1e-15);
        assert!((c.std_error(3, 0.03, &b0) - expected(0.5)).abs() < 1e-15);
        // Without a correction (b1 = 0) only the noise and the change are left.
        let none = BiasCorrection {
            error: vec![0.0; NP],
            ..c.clone()
        };
        assert!(
            (none.std_error(0, 0.03, &b0) - (2.0 * 0.03f64.powi(2) + 0.01f64).sqrt()).abs() < 1e-15
        );
    }
}
