//! The separable (variable projection) fit of MODEL.md section 5: its settings, and the
//! composition of its parts.
//!
//! For given nonlinear friction parameters `ωs, d, c, l`, the torque is linear in the
//! nine parameters `m1, m2, m4, fc1, fs1, fv1, fc2, fs2, fv2`; they are solved exactly as a
//! bounded least-squares problem ([`crate::linear`]). A Levenberg–Marquardt search (an
//! argmin solver, the `lm` module) on the projected residual, from several starts since the
//! cost has local minima, finds the four nonlinear parameters ([`crate::search`]); its
//! Jacobian is a forward difference, four extra evaluations of the projected residual
//! per iteration. The data are prepared by [`crate::dataset`]; the statistics are those
//! of [`crate::stats`]; the report is [`crate::report`].

use std::sync::atomic::{AtomicUsize, Ordering};

use scara_models::{RobotParams, SignFunction};

use crate::checks::noise::LogNoise;
use crate::checks::twin::{twin_log, TwinDrive};
use crate::checks::{self, CheckSettings};
use crate::coarse::coarse_fit;
use crate::dataset::{Dataset, RestDwell};
use crate::error::IdentifyError;
use crate::log::ExperimentLog;
use crate::offset;
use crate::params::{nonlinear_parameters, Estimate};
use crate::refine::{closed_loop_twin, refine, RefineSettings};
use crate::regressor::NonlinearParams;
use crate::report::{FitReport, FitStatus};
use crate::search::{default_starts, multi_start, OuterSearch, SearchOutcome};
use crate::shooting::{refine_by_shooting, ShootingSettings};

/// Settings of the preprocessing, the search and the statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSettings {
    /// Cut-off of the zero-phase filter on positions before differentiation (Hz).
    pub position_cutoff: f64,
    /// Cut-off of the parallel filter on measured and predicted torque (Hz).
    pub torque_cutoff: f64,
    /// Butterworth order of both filters (even).
    pub filter_order: usize,
    /// Seconds trimmed at each end of a log; `None`: two periods of the lower cut-off.
    pub trim: Option<f64>,
    /// Sign function of the friction model; the model crate's default unless the fitted
    /// parameters are meant for another.
    pub sign: SignFunction,
    /// Starting points of the outer search.
    pub starts: Vec<NonlinearParams>,
    /// The outer search's method.
    pub outer: OuterSearch,
    /// Iterations of the outer search from each start.
    pub search_iterations: u64,
    /// Iterations polishing the best start (Nelder–Mead) and of each robust round.
    pub polish_iterations: u64,
    /// Convergence: for Levenberg–Marquardt, the relative cost decrease of a step below
    /// which it stops; for Nelder–Mead, the standard deviation of the simplex's relative
    /// costs.
    pub tolerance: f64,
    /// Block length of the batch-means covariance estimate (s): residuals are strongly
    /// correlated after filtering, so sums over blocks much longer than the correlation
    /// time are treated as independent.
    pub covariance_block: f64,
    /// Threads for the multi-start search.
    pub threads: usize,
    /// Time constant of the first-order filter through which the friction model's
    /// Gaussian term reads the acceleration (s): the model crate's plant reads a filtered
    /// acceleration `a_f` (MODEL.md section 1), so the regressor does too. `None` uses
    /// the estimated acceleration directly.
    pub accel_filter_tau: Option<f64>,
    /// Rounds of robust (Huber) reweighting after the first fit. Closed-loop stick–slip
    /// at reversals leaves short bursts of residual that no inverse-dynamics model
    /// follows, even at the true parameters; down-weighting them keeps them from biasing
    /// the masses.
    pub robust_rounds: usize,
    /// Huber threshold in robust standard deviations of the residual.
    pub huber_k: f64,
    /// Refine the separable estimate by output error ([`mod@crate::refine`]) with these
    /// settings; `None` (the default) stops at the separable fit.
    pub refine: Option<RefineSettings>,
    /// The logged torque at `t_k` was held until `t_{k+1}` (a drive's zero-order hold),
    /// so the motion around `t_k` answers to `(τ_{k−1} + τ_k)/2`, not to `τ_k`; without
    /// this half-sample shift the masses come out biased by several per cent.
    pub zero_order_hold: bool,
    /// The drive's control period (s), where it is shorter than the log's sample period
    /// (a 1 kHz drive logged at 500 Hz): the drive then changed its torque between two
    /// logged samples, the logged `τ_k` was held for one control period only, and the
    /// motion around `t_k` answers to the torque half a control period before, `τ(t_k −
    /// h/2)` interpolated between `τ_{k−1}` and `τ_k`, not to their mean (which would be
    /// half a log period before, and biases `fv` by `M ω² (Δt − h)/2`). `None`: the drive
    /// is taken to update at the log's rate or faster (the log then sees its steps).
    pub drive_period: Option<f64>,
    /// Dwells at rest, whose samples are left out of the fit ([`RestDwell`]); `None`
    /// fits every sample as if it were moving.
    pub rest: Option<RestDwell>,
    /// Check the fit against its own data after it ([`crate::checks`]): flags, widened
    /// intervals and the model-error checks; `None` reports the fit's own statistics
    /// only.
    pub checks: Option<CheckSettings>,
    /// Fit a constant torque offset per joint ([`crate::offset`]); [`identify`] only.
    pub offset: bool,
    /// Refine the separable estimate by multiple shooting ([`mod@crate::shooting`]) with
    /// these settings: output error on any log, without controller or reference. `None`
    /// (the default) stops at the separable fit; at most one of this and
    /// [`FitSettings::refine`].
    pub shooting: Option<ShootingSettings>,
    /// Logs of more samples than this (all logs together) are first searched on evenly
    /// spaced segments of about this many samples, and the search over every sample
    /// starts where that one ended (the `coarse` module); `None` searches every sample
    /// from every start.
    pub coarse_samples: Option<usize>,
}

impl FitSettings {
    /// The weights of `(τ_{k−1}, τ_k)` in the torque the motion at `t_k` answers to, for
    /// a log sampled every `dt` seconds ([`FitSettings::zero_order_hold`],
    /// [`FitSettings::drive_period`]): `(0, 1)` without a hold, `(½, ½)` for a drive at
    /// the log's rate or faster, `(h/2Δt, 1 − h/2Δt)` for a drive of period `h < Δt`.
    pub fn hold_weights(&self, dt: f64) -> (f64, f64) {
        if !self.zero_order_hold {
            return (0.0, 1.0);
        }
        let w = match self.drive_period {
            Some(h) if h < dt => 0.5 * h / dt,
            _ => 0.5,
        };
        (w, 1.0 - w)
    }
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            position_cutoff: 25.0,
            torque_cutoff: 8.0,
            filter_order: 4,
            trim: None,
            sign: SignFunction::default(),
            starts: default_starts(),
            outer: OuterSearch::LevenbergMarquardt,
            search_iterations: 4,
            polish_iterations: 60,
            tolerance: 1e-6,
            covariance_block: 0.5,
            threads: 2,
            accel_filter_tau: Some(scara_models::Plant::default().accel_filter_tau),
            robust_rounds: 2,
            huber_k: 1.345,
            refine: None,
            zero_order_hold: true,
            drive_period: None,
            rest: Some(RestDwell::default()),
            checks: Some(CheckSettings::default()),
            offset: false,
            shooting: None,
            coarse_samples: Some(1 << 17),
        }
    }
}

impl FitSettings {
    /// These settings with the outer search by Nelder–Mead and the iteration limits and
    /// tolerance it was tuned with (80 iterations from each start, 300 polishing, simplex
    /// tolerance 1e-9): the method before Levenberg–Marquardt, for comparisons.
    pub fn with_nelder_mead(self) -> Self {
        Self {
            outer: OuterSearch::NelderMead,
            search_iterations: 80,
            polish_iterations: 300,
            tolerance: 1e-9,
            ..self
        }
    }

    pub(crate) fn validate(&self) -> Result<(), IdentifyError> {
        if self.starts.is_empty() {
            return Err(IdentifyError::setting(
                "starts",
                "at least one starting point needed",
            ));
        }
        for s in &self.starts {
            let admitted = nonlinear_parameters()
                .iter()
                .zip(s.to_array())
                .all(|(p, v)| v.is_finite() && p.bound.admits(v));
            if !admitted {
                return Err(IdentifyError::setting(
                    "starts",
                    "ωs > 0, d, c ≥ 0 and 0 ≤ l ≤ 2 needed",
                ));
            }
        }
        if self.coarse_samples == Some(0) {
            return Err(IdentifyError::setting(
                "coarse samples",
                "must be positive (or none)",
            ));
        }
        if let Some(t) = self.trim {
            if !(t.is_finite() && t >= 0.0) {
                return Err(IdentifyError::setting("trim", "must be zero or positive"));
            }
        }
        if !(self.covariance_block.is_finite() && self.covariance_block > 0.0) {
            return Err(IdentifyError::setting(
                "covariance block",
                "must be positive",
            ));
        }
        if let Some(t) = self.accel_filter_tau {
            if !(t.is_finite() && t > 0.0) {
                return Err(IdentifyError::setting(
                    "acceleration filter",
                    "must be positive",
                ));
            }
        }
        if let Some(r) = self.rest {
            if !(r.speed.is_finite() && r.speed > 0.0 && r.duration.is_finite() && r.duration > 0.0)
            {
                return Err(IdentifyError::setting(
                    "rest dwell",
                    "speed and duration must be positive",
                ));
            }
        }
        if let Some(c) = &self.checks {
            c.validate()?;
        }
        if let Some(h) = self.drive_period {
            if !(h.is_finite() && h > 0.0) {
                return Err(IdentifyError::setting(
                    "drive period",
                    format!("{h} s: must be positive"),
                ));
            }
        }
        if !(self.huber_k.is_finite() && self.huber_k > 0.0) {
            return Err(IdentifyError::setting(
                "Huber threshold",
                "must be positive",
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(IdentifyError::setting("tolerance", "must be positive"));
        }
        if self.refine.is_some() && self.shooting.is_some() {
            return Err(IdentifyError::setting(
                "refine",
                "either the closed-loop refinement or multiple shooting, not both",
            ));
        }
        Ok(())
    }
}

/// Progress of a fit: a stage name and the fraction of it done.
pub type Progress<'a> = &'a (dyn Fn(&str, f64) + Sync);

/// Fit `data`; see the module documentation.
pub fn fit(data: &mut Dataset, settings: &FitSettings) -> FitReport {
    fit_with_progress(data, settings, &|_, _| {})
}

/// [`fit`], reporting progress.
pub fn fit_with_progress(
    data: &mut Dataset,
    settings: &FitSettings,
    progress: Progress,
) -> FitReport {
    fit_searched(data, settings, progress, |data, evaluations| {
        multi_start(data, settings, progress, evaluations)
    })
}

/// [`fit_with_progress`] from `start` alone, which a search on part of the data found
/// ([`mod@crate::coarse`]): one search from there to convergence, then the robust rounds.
pub(crate) fn fit_from(
    data: &mut Dataset,
    settings: &FitSettings,
    progress: Progress,
    start: &NonlinearParams,
) -> FitReport {
    let one = FitSettings {
        starts: vec![*start],
        search_iterations: settings.polish_iterations,
        ..settings.clone()
    };
    fit_with_progress(data, &one, progress)
}

/// The fit of `data` with the outer search `search`, which counts its cost evaluations.
fn fit_searched(
    data: &mut Dataset,
    settings: &FitSettings,
    progress: Progress,
    search: impl FnOnce(&mut Dataset, &AtomicUsize) -> SearchOutcome,
) -> FitReport {
    data.reset_weights();
    let evaluations = AtomicUsize::new(0);
    let outcome = search(data, &evaluations);
    let (nonlinear, swapped_dc) = outcome.end.canonical();
    let (solution, condition_number) = data.solve_linear_and_condition(&nonlinear);
    let status = match (&outcome.error, &solution.failure) {
        (Some(e), _) => FitStatus::SearchFailed(e.clone()),
        (None, Some(s)) => FitStatus::LinearStepFailed(s.to_string()),
        (None, None) if outcome.converged => FitStatus::Converged,
        (None, None) => FitStatus::MaxIterations,
    };
    progress("statistics", 0.0);
    let estimate = Estimate {
        linear: solution.x,
        nonlinear,
    };
    let (parameters, correlation) = data.statistics(&estimate, settings.covariance_block);
    progress("statistics", 1.0);
    FitReport {
        status,
        estimate,
        parameters,
        correlation,
        condition_number,
        rms: data.residual_rms(&estimate),
        validation_rms: None,
        swapped_dc,
        gaussian: data.gaussian(),
        residuals: data.fitted_count(),
        evaluations: evaluations.load(Ordering::Relaxed),
        runs: outcome.runs,
        refinement: None,
        checks: None,
        offset: None,
        shooting: None,
    }
}

/// Offset of the refinement's own twin's noise seed from the checks' (so that its noise
/// is independent of the other twins').
const OWN_TWIN_SEED: u64 = 0x0A5E_0000;

/// The refinement's own twin of `logs` at the values of `report` ([`checks::own`]),
/// written as the refinement assumes the experiment ran and fitted by `inner` (the
/// separable fit the checks use) and the refinements of `settings`; `None` where
/// `settings` ask for no refinement or the checks for no twin.
fn own_twin(
    report: &FitReport,
    logs: &[ExperimentLog],
    robot: &RobotParams,
    settings: &FitSettings,
    inner: &FitSettings,
    c: &CheckSettings,
) -> Option<Result<checks::own::OwnTwin, String>> {
    if !c.twin || (settings.refine.is_none() && settings.shooting.is_none()) {
        return None;
    }
    // The closed-loop refinement, where it is the last refinement asked for.
    let closed_loop = settings
        .refine
        .as_ref()
        .filter(|_| settings.shooting.is_none());
    let method = match closed_loop {
        Some(_) => "closed-loop refinement",
        None => "multiple shooting",
    };
    let mut at = report.estimate.apply(robot);
    at.friction.gaussian = report.gaussian;
    let seed = c.seed.wrapping_add(OWN_TWIN_SEED);
    let run = || -> Result<checks::own::OwnTwin, IdentifyError> {
        let twins = logs
            .iter()
            .enumerate()
            .map(|(k, log)| {
                // The log's noise as the checks found it.
                let noise = match report.checks.as_ref().and_then(|f| f.noise.get(k)) {
                    Some(n) => *n,
                    None => LogNoise::of(log),
                };
                let seed = seed.wrapping_add(k as u64);
                match closed_loop {
                    // The closed-loop refinement simulates the loop on the reference:
                    // so is its twin written.
                    Some(r) => closed_loop_twin(log, &at, r, &noise, seed),
                    // Multiple shooting is driven by the logged torque: the checks' twin.
                    None => twin_log(
                        log,
                        &at,
                        &noise,
                        settings.position_cutoff,
                        settings.drive_period,
                        &TwinDrive::default(),
                        seed,
                    ),
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut data = Dataset::prepare(&twins, robot, inner)?;
        let mut fitted = fit(&mut data, inner);
        if let Some(r) = &settings.refine {
            fitted = refine(&twins, robot, &fitted, r, &|_, _| {})?;
        }
        if let Some(s) = &settings.shooting {
            fitted = refine_by_shooting(&twins, robot, &fitted, s, inner, &|_, _| {})?;
        }
        Ok(checks::own::OwnTwin {
            method,
            error: fitted
                .parameters
                .iter()
                .zip(&report.parameters)
                .map(|(t, p)| t.value - p.value)
                .collect(),
            status: fitted.status.name(),
            // The closed-loop refinement's output error on the log against its twin's.
            residual_ratio: match (&report.refinement, &fitted.refinement) {
                (Some(log), Some(twin)) if closed_loop.is_some() => checks::own::residual_ratio(
                    (log.rms_position.1, log.rms_torque.1),
                    (twin.rms_position.1, twin.rms_torque.1),
                ),
                _ => None,
            },
        })
    };
    Some(run().map_err(|e| format!("the {method}'s own twin: {e}")))
}

/// What [`identify`] returns: the report and the prepared data it was fitted on, for
/// plots and further evaluations.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The fit's report (the refinement's, if one was asked for).
    pub report: FitReport,
    /// The fitted logs, prepared.
    pub data: Dataset,
    /// The held-out log, prepared, if one was given.
    pub held_out: Option<Dataset>,
}

/// Read nothing, fit everything: prepare `logs`, fit, refine if the settings ask for it,
/// and evaluate on `validation` (its filtered-torque residual).
pub fn identify(
    logs: &[ExperimentLog],
    validation: Option<&ExperimentLog>,
    robot: &RobotParams,
    settings: &FitSettings,
    progress: Progress,
) -> Result<Identification, IdentifyError> {
    // With an offset, everything below sees the logs with the offset taken off.
    let offset = settings
        .offset
        .then(|| offset::fit_offset(logs, robot, settings, progress))
        .transpose()?;
    let shifted: Option<(Vec<ExperimentLog>, Option<ExperimentLog>)> = offset.map(|o| {
        (
            logs.iter()
                .map(|l| offset::without_offset(l, o.value))
                .collect(),
            validation.map(|v| offset::without_offset(v, o.value)),
        )
    });
    let (logs, validation) = match &shifted {
        Some((l, v)) => (&l[..], v.as_ref()),
        None => (logs, validation),
    };
    progress("prepare", 0.0);
    let data = Dataset::prepare(logs, robot, settings)?;
    let held_out = validation
        .map(|v| Dataset::prepare(std::slice::from_ref(v), robot, settings))
        .transpose()?;
    progress("prepare", 1.0);
    let mut data = data;
    let mut report = match coarse_fit(logs, robot, settings, progress)? {
        Some(coarse) => {
            let mut report = fit_from(&mut data, settings, progress, &coarse.start);
            report.runs = coarse.runs;
            report.evaluations += coarse.evaluations;
            report
        }
        None => fit_with_progress(&mut data, settings, progress),
    };
    if let Some(r) = &settings.refine {
        report = refine(logs, robot, &report, r, progress)?;
        report.rms = data.residual_rms(&report.estimate);
    }
    if let Some(s) = &settings.shooting {
        report = refine_by_shooting(logs, robot, &report, s, settings, progress)?;
        report.rms = data.residual_rms(&report.estimate);
    }
    if let Some(c) = &settings.checks {
        progress("checks", 0.0);
        // The twin and the halves are fitted by the separable fit without checks; its
        // errors on the twin are the refinement's only where there is none.
        let inner = FitSettings {
            checks: None,
            refine: None,
            shooting: None,
            offset: false,
            ..settings.clone()
        };
        let method = |logs: &[ExperimentLog],
                      start: Option<&NonlinearParams>|
         -> Result<FitReport, IdentifyError> {
            let mut d = Dataset::prepare(logs, robot, &inner)?;
            Ok(match start {
                Some(s) => fit_from(&mut d, &inner, &|_, _| {}, s),
                None => fit(&mut d, &inner),
            })
        };
        let found = checks::check(
            &report,
            logs,
            &data,
            robot,
            settings,
            c,
            checks::Refit {
                method: &method,
                same_method: settings.refine.is_none() && settings.shooting.is_none(),
            },
        );
        checks::apply(&mut report, &found, c);
        checks::disagreement::apply(&mut report, &c.thresholds);
        if let Some(own) = own_twin(&report, logs, robot, settings, &inner, c) {
            checks::own::apply(&mut report, own, &c.thresholds);
        }
        progress("checks", 1.0);
    }
    report.offset = offset;
    report.validation_rms = held_out.as_ref().map(|v| v.residual_rms(&report.estimate));
    Ok(Identification {
        report,
        data,
        held_out,
    })
}
