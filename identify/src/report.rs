//! What a fit reports: its status, the estimate, each parameter with its uncertainty,
//! correlations and the figures that tell how far to trust them.

use nalgebra::DMatrix;
use scara_models::GaussianForm;

use crate::checks::Checks;
use crate::offset::TorqueOffset;
use crate::params::{Estimate, Parameter, ParameterSpec, NP};
use crate::refine::Refinement;
use crate::search::SearchRun;
use crate::shooting::ShootingRefinement;

/// How the fit ended. Not converging is a status of the result, not an error.
#[derive(Debug, Clone, PartialEq)]
pub enum FitStatus {
    /// The polishing search met its tolerance and the linear step solved.
    Converged,
    /// The search ran out of iterations before meeting the tolerance.
    MaxIterations,
    /// The bounded least-squares step failed at the optimum (clarabel's status).
    LinearStepFailed(String),
    /// The search stopped with an error (the solver's message).
    SearchFailed(String),
}

impl FitStatus {
    /// Short name for files and reports.
    pub fn name(&self) -> String {
        match self {
            FitStatus::Converged => "converged".to_owned(),
            FitStatus::MaxIterations => "max-iterations".to_owned(),
            FitStatus::LinearStepFailed(s) => format!("linear-step-failed ({s})"),
            FitStatus::SearchFailed(s) => format!("search-failed ({s})"),
        }
    }

    /// Why the fit gave no result, where it gave none: the estimate is not one.
    pub fn failure(&self) -> Option<String> {
        match self {
            FitStatus::Converged | FitStatus::MaxIterations => None,
            FitStatus::LinearStepFailed(s) => {
                Some(format!("its bounded linear step did not solve ({s})"))
            }
            FitStatus::SearchFailed(s) => Some(format!("its search stopped with an error ({s})")),
        }
    }
}

/// One parameter of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterEstimate {
    /// Which parameter (its row of [`crate::params::PARAMETERS`]).
    pub parameter: Parameter,
    /// Name as in MODEL.md.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Estimate.
    pub value: f64,
    /// Standard error (batch-means sandwich estimate).
    pub std_error: f64,
    /// 95 % confidence interval `value ± 1.96 std_error`.
    pub ci95: (f64, f64),
    /// A bound (`m ≥ 0`, `fc ≥ 0`, `fs ≥ fc`, `fv ≥ 0`) is active: the interval ignores it.
    pub at_bound: bool,
    /// Whether the log determines the parameter: `false` where a check of
    /// [`crate::checks`] found that it does not (at a bound, too little excitation, a
    /// correlation near ±1, model error), and then [`ParameterEstimate::reason`] says why.
    /// A fit without checks leaves every parameter `true`.
    pub determined: bool,
    /// Why the parameter is not determined, in words that name the evidence.
    pub reason: Option<String>,
    /// An experiment that would determine it (a `scara excite` command line and what to
    /// do with it), where one is known.
    pub experiment: Option<String>,
    /// The standard error of the fit's own statistics (the sandwich estimate), before any
    /// widening by the checks; [`ParameterEstimate::std_error`] is this unless a check
    /// widened it.
    pub statistical_error: f64,
    /// The fit's value before the checks corrected it for the method's own error on
    /// simulated twins of the logs ([`crate::checks::BiasCorrection`]); `None` where no
    /// correction was made.
    pub uncorrected: Option<f64>,
}

impl ParameterEstimate {
    /// Every parameter of `estimate`, its standard error from `cov`, the covariance of the
    /// search variable (`ln ωs` for `ωs`: a parameter searched through a transform has its
    /// standard error carried back to its own unit); none at a bound.
    pub(crate) fn from_search_covariance(
        estimate: &Estimate,
        cov: Option<&DMatrix<f64>>,
    ) -> Vec<Self> {
        let values = estimate.values();
        let se_u = crate::stats::standard_errors(cov, NP);
        Parameter::ALL
            .iter()
            .map(|&p| {
                let k = p.index();
                let se = p.spec().transform.std_error(values[k], se_u[k]);
                Self::new(p, values[k], se, false)
            })
            .collect()
    }

    /// The estimate `value ± 1.96 std_error` of `parameter`.
    pub fn new(parameter: Parameter, value: f64, std_error: f64, at_bound: bool) -> Self {
        let spec = parameter.spec();
        Self {
            parameter,
            name: spec.name,
            unit: spec.unit,
            value,
            std_error,
            ci95: (value - 1.96 * std_error, value + 1.96 * std_error),
            at_bound,
            determined: true,
            reason: None,
            experiment: None,
            statistical_error: std_error,
            uncorrected: None,
        }
    }

    /// Mark the parameter as not determined by the log, with the reason and, where one
    /// is known, the experiment that would determine it. A second flag adds its reason
    /// to the first.
    pub fn flag(&mut self, reason: impl Into<String>, experiment: Option<String>) {
        let reason = reason.into();
        self.determined = false;
        self.reason = Some(match self.reason.take() {
            Some(first) => format!("{first}; {reason}"),
            None => reason,
        });
        if self.experiment.is_none() {
            self.experiment = experiment;
        }
    }

    /// Set the standard error to `std_error` (not below the statistical one) and the
    /// interval with it.
    pub fn widen_to(&mut self, std_error: f64) {
        let se = std_error.max(self.statistical_error);
        self.std_error = se;
        self.ci95 = (self.value - 1.96 * se, self.value + 1.96 * se);
    }

    /// The parameter's row of the table (unit, bound, note).
    pub fn spec(&self) -> &'static ParameterSpec {
        self.parameter.spec()
    }

    /// Standard error relative to the value.
    pub fn relative_error(&self) -> f64 {
        self.std_error / self.value.abs().max(1e-12)
    }
}

/// Everything a fit tells.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// How it ended.
    pub status: FitStatus,
    /// The estimate (with the `c ≥ d` convention applied).
    pub estimate: Estimate,
    /// Parameters with their uncertainty, in the order of [`crate::params::PARAM_NAMES`].
    pub parameters: Vec<ParameterEstimate>,
    /// Correlation matrix of the estimates, same order.
    pub correlation: DMatrix<f64>,
    /// Condition number of the column-scaled linear regressor at the optimum.
    pub condition_number: f64,
    /// RMS of the filtered torque residual per joint on the fitted logs (N·m).
    pub rms: [f64; 2],
    /// The same on the validation log, if one was given.
    pub validation_rms: Option<[f64; 2]>,
    /// Whether the search ended with `d > c` and the two were swapped (same torques).
    pub swapped_dc: bool,
    /// The form of the Gaussian reversal term fitted (the robot description's).
    pub gaussian: GaussianForm,
    /// Residuals fitted (both joints).
    pub residuals: usize,
    /// Cost evaluations of the outer search (on a long log, those on its segments too:
    /// [`crate::FitSettings::coarse_samples`]).
    pub evaluations: usize,
    /// The multi-start runs, in the order of the starts (on a long log, those on its
    /// segments, whose costs are the segments').
    pub runs: Vec<SearchRun>,
    /// The output-error refinement, if one was run: then the estimate, parameters and
    /// correlations above are the refinement's, and this holds what it started from.
    pub refinement: Option<Refinement>,
    /// What the checks of the fit against its own data found ([`crate::checks`]), if
    /// they ran; the flags and widened intervals they led to are in
    /// [`FitReport::parameters`].
    pub checks: Option<Checks>,
    /// The torque offset per joint, where one was fitted ([`crate::offset`]): the rest of
    /// the report is of the logs with it taken off.
    pub offset: Option<TorqueOffset>,
    /// The multiple-shooting refinement, if one was run: then the estimate, parameters
    /// and correlations above are its, and this holds what it started from and did.
    pub shooting: Option<ShootingRefinement>,
}

impl FitReport {
    /// The estimate of parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<&ParameterEstimate> {
        self.parameters.iter().find(|p| p.name == name)
    }

    /// The parameters the log does not determine.
    pub fn undetermined(&self) -> impl Iterator<Item = &ParameterEstimate> {
        self.parameters.iter().filter(|p| !p.determined)
    }
}
