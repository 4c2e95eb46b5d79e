//! What the matrix measures per class, and the targets.
//!
//! Definitions (all over the logs of one class and method):
//!
//! - **Relative error** of a parameter: `(estimate − truth)/truth`; its **median** and
//!   **90th percentile** are of `|relative error|`, over the logs whose fit returned,
//!   by linear interpolation between order statistics (position `p (n − 1)` in the sorted
//!   list; with 10 logs the 90th percentile lies between the 9th and the 10th).
//! - **Coverage**: the share of (log, parameter) pairs whose 95 % interval
//!   ([`ParameterEstimate::ci95`]) contains the truth, counting only parameters that are
//!   not flagged ([`flag_of`]) and that have a true value in the class.
//! - **Flags**: how often [`flag_of`] fires (by kind of reason, [`flag_kinds`]), the share
//!   of (log, parameter) pairs flagged, and how often a bound is active
//!   ([`ParameterEstimate::at_bound`]; an active bound is also a flag once the checks
//!   run).
//! - **Model error**: the logs on which the fit's checks found model error
//!   ([`crate::checks::Checks::findings`]), of those the checks ran on, by kind of
//!   finding.
//! - **Residual against the noise floor**: the fit's filtered-torque residual RMS per
//!   joint ([`crate::FitReport::rms`]) divided by the **σ-floor**: the RMS that white
//!   torque noise of the class's σ leaves after the fit's own preprocessing of the
//!   torque (the zero-order-hold half-sample average, when set, and the zero-phase
//!   parallel filter), `σ √(Σ h_k²)` with `h` that chain's impulse response
//!   ([`noise_floor`]). Encoder quantisation is not in the floor. Beside it, the residual
//!   of the same log at the **true** parameters through the same preprocessing, also over
//!   the floor: what the model and the preprocessing leave even when the parameters are
//!   right.

use std::collections::BTreeMap;

use crate::checks::noise::torque_chain_gain;
use crate::checks::FlagKind;
use crate::error::IdentifyError;
use crate::filter::LowPass;
use crate::fit::FitSettings;
use crate::params::{NP, PARAM_NAMES};
use crate::report::ParameterEstimate;

/// The flag a parameter estimate carries, if any: its reason (issue 8, item 3: the fit's
/// checks set `determined = false` with a `reason`, [`crate::checks`]). A flag without a
/// reason reads "not determined".
pub fn flag_of(p: &ParameterEstimate) -> Option<String> {
    (!p.determined).then(|| {
        p.reason
            .clone()
            .unwrap_or_else(|| "not determined".to_owned())
    })
}

/// The kinds of reason a flag names ([`FlagKind::label`]), for counting: one reason may
/// name several. A reason that names none counts as itself.
pub fn flag_kinds(reason: &str) -> Vec<String> {
    let kinds = FlagKind::of_reason(reason);
    if kinds.is_empty() {
        vec![reason.to_owned()]
    } else {
        kinds.into_iter().map(|k| k.label().to_owned()).collect()
    }
}

/// The outcome of one fit of one log.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOutcome {
    /// The fit's status name (`converged`, `max-iterations`, ...).
    pub status: String,
    /// Wall time of the fit (s): preparation and separable fit, plus the refinement for
    /// refined fits.
    pub seconds: f64,
    /// The parameters as the fit reported them, in the order of [`PARAM_NAMES`].
    pub parameters: Vec<ParameterEstimate>,
    /// Filtered-torque residual RMS per joint at the estimate (N·m).
    pub rms: [f64; 2],
    /// The same at the true parameters (N·m); `None` where the class has no complete
    /// truth (LuGre: the fit's model needs `d, c, l`).
    pub rms_at_truth: Option<[f64; 2]>,
    /// The σ-floor ([`noise_floor`], N·m).
    pub floor: f64,
    /// Levenberg–Marquardt iterations of the refinement; `None` for the separable fit.
    pub refine_iterations: Option<u64>,
    /// The checks' findings of model error by kind ([`crate::checks::CheckKind::name`],
    /// empty where none fired); `None` where the checks did not run on this fit.
    pub model_error: Option<Vec<String>>,
    /// Per parameter (order of [`PARAM_NAMES`]), the twin error that widened the interval
    /// (the checks' twin's for the separable fit, the own twin's for a refinement) and the
    /// third twin's drive spread (0 where it did not run, `None` for a refinement); `None`
    /// where no twin widened this fit.
    pub twin: Option<Vec<(f64, Option<f64>)>>,
    /// Per parameter (order of [`PARAM_NAMES`]), the halves' z-score
    /// ([`crate::checks::flags::halves_z`]); `None` where the halves did not run.
    pub halves_z: Option<Vec<f64>>,
}

/// One log of a class and what its fit returned.
#[derive(Debug, Clone, PartialEq)]
pub struct LogOutcome {
    /// Index of the true robot.
    pub robot: usize,
    /// The log's file name.
    pub file: String,
    /// True values in the order of [`PARAM_NAMES`]; `None` where the plant has none.
    pub truth: [Option<f64>; NP],
    /// The fit's outcome, or why there is none (the log was rejected, the fit refused).
    pub fit: Result<FitOutcome, String>,
}

/// One parameter of a class.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSummary {
    /// Name as in [`PARAM_NAMES`].
    pub name: &'static str,
    /// Logs with a returned fit and a true value.
    pub logs: usize,
    /// Median of `|relative error|`; NaN without logs.
    pub median: f64,
    /// 90th percentile of `|relative error|`; NaN without logs.
    pub p90: f64,
    /// Unflagged estimates whose interval contains the truth.
    pub covered: usize,
    /// Unflagged estimates (the coverage's denominator).
    pub unflagged: usize,
    /// Estimates with an active bound.
    pub at_bound: usize,
}

/// Which statistic a target bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// Median of `|relative error|`.
    Median,
    /// 90th percentile of `|relative error|`.
    P90,
    /// Coverage of the 95 % intervals over all parameters.
    Coverage,
}

/// One accuracy or coverage target of issue 8.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// What the table's column says.
    pub label: &'static str,
    /// The parameters it bounds (all, for coverage).
    pub parameters: &'static [&'static str],
    /// The statistic.
    pub statistic: Statistic,
    /// Upper bound (errors) or lower bound (coverage), as a fraction.
    pub limit: f64,
}

const CORE: &[&str] = &["m2", "m4", "fc1", "fc2", "fs1", "fs2"];
const SHAPE: &[&str] = &["fv1", "fv2", "ws", "d", "c", "l"];

/// Issue 8's targets on the classes without mismatch (items 2 and 3).
pub const TARGETS: [Target; 4] = [
    Target {
        label: "m2 m4 fc fs median ≤ 3 %",
        parameters: CORE,
        statistic: Statistic::Median,
        limit: 0.03,
    },
    Target {
        label: "m2 m4 fc fs p90 ≤ 8 %",
        parameters: CORE,
        statistic: Statistic::P90,
        limit: 0.08,
    },
    Target {
        label: "fv ωs d c l median ≤ 10 %",
        parameters: SHAPE,
        statistic: Statistic::Median,
        limit: 0.10,
    },
    Target {
        label: "coverage ≥ 90 %",
        parameters: &[],
        statistic: Statistic::Coverage,
        limit: 0.90,
    },
];

/// Whether a target holds for a class, and where it does not.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetVerdict {
    /// The target.
    pub target: Target,
    /// Whether it holds; `None` when nothing could be measured (no fits, no truth).
    pub holds: Option<bool>,
    /// The parameters that miss it with their statistic (fractions); for coverage, the
    /// coverage itself when it misses.
    pub misses: Vec<(&'static str, f64)>,
}

/// Everything the matrix says about one class and method.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassSummary {
    /// Logs in the class.
    pub logs: usize,
    /// Per parameter, in the order of [`PARAM_NAMES`].
    pub parameters: Vec<ParameterSummary>,
    /// Covered and unflagged (log, parameter) pairs over all parameters.
    pub coverage: (usize, usize),
    /// Fits by status name.
    pub statuses: BTreeMap<String, usize>,
    /// Why logs have no fit, one entry per log.
    pub failures: Vec<String>,
    /// Flags by kind of reason ([`flag_kinds`]; count of (log, parameter) pairs: a pair
    /// flagged for two reasons counts under each).
    pub flags: BTreeMap<String, usize>,
    /// Flagged (log, parameter) pairs, and all pairs with a true value.
    pub flagged: (usize, usize),
    /// Covered pairs among all pairs with a true value, flagged or not.
    pub coverage_all: (usize, usize),
    /// Logs on which the checks found model error, and logs the checks ran on.
    pub model_error: (usize, usize),
    /// Logs with a finding of model error, by the finding's kind.
    pub model_error_kinds: BTreeMap<String, usize>,
    /// Median and largest fit wall time (s).
    pub seconds: (f64, f64),
    /// Median over logs of residual RMS / σ-floor per joint.
    pub residual_over_floor: [f64; 2],
    /// Median over logs of the residual RMS at the true parameters / σ-floor per joint.
    pub truth_over_floor: [f64; 2],
    /// Median residual RMS per joint (N·m).
    pub residual: [f64; 2],
    /// Median σ-floor (N·m).
    pub floor: f64,
    /// The targets.
    pub targets: Vec<TargetVerdict>,
}

impl ClassSummary {
    /// Coverage as a fraction; NaN without unflagged pairs.
    pub fn coverage_fraction(&self) -> f64 {
        let (c, n) = self.coverage;
        if n == 0 {
            f64::NAN
        } else {
            c as f64 / n as f64
        }
    }

    /// The summary of parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<&ParameterSummary> {
        self.parameters.iter().find(|p| p.name == name)
    }
}

/// The `p`-quantile (`0 ≤ p ≤ 1`) of `values` by linear interpolation between order
/// statistics; NaN for no values. NaNs sort last.
pub fn quantile(values: &[f64], p: f64) -> f64 {
    let mut v = values.to_vec();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = p.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
}

/// `(estimate − truth)/truth`.
pub fn relative_error(estimate: f64, truth: f64) -> f64 {
    (estimate - truth) / truth
}

/// Whether the 95 % interval of `p` contains `truth`.
pub fn covers(p: &ParameterEstimate, truth: f64) -> bool {
    p.ci95.0 <= truth && truth <= p.ci95.1
}

/// The σ-floor of a log: the RMS (N·m) that white torque noise of standard deviation
/// `sigma` (N·m) leaves after the fit's preprocessing of the torque at `rate` (Hz) under
/// `settings` (the half-sample zero-order-hold average where set, then the zero-phase
/// parallel filter): `σ √(Σ h_k²)`, `h` the impulse response of that linear chain.
pub fn noise_floor(sigma: f64, rate: f64, settings: &FitSettings) -> Result<f64, IdentifyError> {
    let filter = LowPass::butterworth(settings.filter_order, settings.torque_cutoff, rate)?;
    Ok(sigma * torque_chain_gain(&filter, settings, 1.0 / rate))
}

/// Summarise the logs of one class and method: see the module documentation.
pub fn summarise(logs: &[LogOutcome]) -> ClassSummary {
    let fits: Vec<(&LogOutcome, &FitOutcome)> = logs
        .iter()
        .filter_map(|l| l.fit.as_ref().ok().map(|f| (l, f)))
        .collect();
    let mut statuses = BTreeMap::new();
    let mut flags = BTreeMap::new();
    for (_, f) in &fits {
        *statuses.entry(f.status.clone()).or_insert(0) += 1;
    }
    let failures = logs
        .iter()
        .filter_map(|l| l.fit.as_ref().err().map(|e| format!("{}: {e}", l.file)))
        .collect();
    let mut parameters = Vec::with_capacity(NP);
    let mut coverage = (0, 0);
    let mut flagged = 0;
    let mut pairs = 0;
    let mut covered_all = 0;
    for (k, &name) in PARAM_NAMES.iter().enumerate() {
        let mut errors = Vec::new();
        let mut s = ParameterSummary {
            name,
            logs: 0,
            median: f64::NAN,
            p90: f64::NAN,
            covered: 0,
            unflagged: 0,
            at_bound: 0,
        };
        for (log, fit) in &fits {
            let (Some(truth), Some(p)) = (log.truth[k], fit.parameters.get(k)) else {
                continue;
            };
            s.logs += 1;
            pairs += 1;
            covered_all += usize::from(covers(p, truth));
            errors.push(relative_error(p.value, truth).abs());
            s.at_bound += usize::from(p.at_bound);
            match flag_of(p) {
                Some(reason) => {
                    flagged += 1;
                    for kind in flag_kinds(&reason) {
                        *flags.entry(kind).or_insert(0) += 1;
                    }
                }
                None => {
                    s.unflagged += 1;
                    s.covered += usize::from(covers(p, truth));
                }
            }
        }
        s.median = quantile(&errors, 0.5);
        s.p90 = quantile(&errors, 0.9);
        coverage.0 += s.covered;
        coverage.1 += s.unflagged;
        parameters.push(s);
    }
    let mut model_error = (0, 0);
    let mut model_error_kinds = BTreeMap::new();
    for (_, f) in &fits {
        if let Some(kinds) = &f.model_error {
            model_error.1 += 1;
            model_error.0 += usize::from(!kinds.is_empty());
            let mut seen: Vec<&String> = kinds.iter().collect();
            seen.sort();
            seen.dedup();
            for k in seen {
                *model_error_kinds.entry(k.clone()).or_insert(0) += 1;
            }
        }
    }
    let seconds: Vec<f64> = fits.iter().map(|(_, f)| f.seconds).collect();
    let per_joint = |g: &dyn Fn(&FitOutcome) -> Option<[f64; 2]>| -> [f64; 2] {
        [0, 1].map(|i| {
            let v: Vec<f64> = fits
                .iter()
                .filter_map(|(_, f)| g(f).map(|x| x[i]))
                .collect();
            quantile(&v, 0.5)
        })
    };
    let mut summary = ClassSummary {
        logs: logs.len(),
        parameters,
        coverage,
        statuses,
        failures,
        flags,
        flagged: (flagged, pairs),
        coverage_all: (covered_all, pairs),
        model_error,
        model_error_kinds,
        seconds: (
            quantile(&seconds, 0.5),
            seconds.iter().copied().fold(f64::NAN, f64::max),
        ),
        residual_over_floor: per_joint(&|f| Some(f.rms.map(|r| r / f.floor))),
        truth_over_floor: per_joint(&|f| f.rms_at_truth.map(|r| r.map(|r| r / f.floor))),
        residual: per_joint(&|f| Some(f.rms)),
        floor: quantile(&fits.iter().map(|(_, f)| f.floor).collect::<Vec<_>>(), 0.5),
        targets: Vec::new(),
    };
    summary.targets = TARGETS.iter().map(|t| verdict(&summary, t)).collect();
    summary
}

/// Whether `target` holds on `summary`.
pub fn verdict(summary: &ClassSummary, target: &Target) -> TargetVerdict {
    match target.statistic {
        Statistic::Coverage => {
            let c = summary.coverage_fraction();
            TargetVerdict {
                target: *target,
                holds: (!c.is_nan()).then_some(c >= target.limit),
                misses: if c < target.limit {
                    vec![("coverage", c)]
                } else {
                    Vec::new()
                },
            }
        }
        Statistic::Median | Statistic::P90 => {
            let mut measured = 0;
            let mut misses = Vec::new();
            for name in target.parameters {
                let Some(p) = summary.parameter(name) else {
                    continue;
                };
                let v = if target.statistic == Statistic::Median {
                    p.median
                } else {
                    p.p90
                };
                if v.is_nan() {
                    continue;
                }
                measured += 1;
                if v > target.limit {
                    misses.push((p.name, v));
                }
            }
            TargetVerdict {
                target: *target,
                holds: (measured > 0).then_some(misses.is_empty()),
                misses,
            }
        }
    }
}
