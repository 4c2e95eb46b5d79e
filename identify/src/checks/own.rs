//! The refinement's own twin: where the report comes from an output-error method (the
//! closed-loop refinement or multiple shooting), the checks' twins are fitted by the
//! separable fit and say nothing of the refinement's own error. One more twin is written
//! at the refined values, as the refinement assumes the experiment ran (the closed loop
//! on the logged reference for the closed-loop refinement,
//! [`crate::refine::closed_loop_twin`]; the logged torque replayed for multiple shooting,
//! [`super::twin::twin_log`]), fitted by the same separable fit and refinement, and the
//! refinement's error there widens each refined interval in quadrature, as the separable
//! fit's first twin widens its intervals where no correction is made. A parameter whose
//! interval the widening makes too wide for its value is flagged for method error.
//!
//! One twin, no correction: a second refinement of a second twin would double the cost
//! again, and the refinement's error at the refined values is what the interval needs.

use super::flags::{self, FlagKind, Thresholds};
use super::{percent, suggested_experiment, CheckKind, Finding, LogExcitation};
use crate::report::{FitReport, ParameterEstimate};

/// What the refinement's own twin showed.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnTwin {
    /// The method that fitted it, in words ("closed-loop refinement", "multiple shooting").
    pub method: &'static str,
    /// The twin's refined fit less the values it was written with, per parameter (report
    /// order).
    pub error: Vec<f64>,
    /// Status of the twin's refinement.
    pub status: String,
    /// The closed-loop refinement's output-error RMS on the log over that on its twin, the
    /// largest of the four channels (positions and torques per joint) at the two
    /// refinements' ends; `None` for multiple shooting. Where the refined closed loop
    /// reproduces the log as it reproduces its own twin, it is about 1.
    pub residual_ratio: Option<f64>,
}

impl OwnTwin {
    /// The residual ratio where it is above `threshold`: the refined closed loop does not
    /// reproduce the log.
    pub fn ratio_above(&self, threshold: f64) -> Option<f64> {
        self.residual_ratio.filter(|r| *r > threshold)
    }
}

/// The largest of the four channels' ratios of the log's refinement output error, `log`,
/// to its twin's, `twin` (positions, then torques, per joint); `None` unless every ratio is
/// finite.
pub fn residual_ratio(log: ([f64; 2], [f64; 2]), twin: ([f64; 2], [f64; 2])) -> Option<f64> {
    let pairs = [
        (log.0[0], twin.0[0]),
        (log.0[1], twin.0[1]),
        (log.1[0], twin.1[0]),
        (log.1[1], twin.1[1]),
    ];
    let ratios: Vec<f64> = pairs.iter().map(|(a, b)| a / b).collect();
    ratios
        .iter()
        .all(|r| r.is_finite())
        .then(|| ratios.iter().copied().fold(0.0, f64::max))
}

/// Apply the own twin's outcome to `report`, whose checks have run: widen and flag its
/// parameters (by its error in quadrature, or by the residual ratio), and where the log's
/// output error is above the twin's by more than [`Thresholds::residual_ratio`] say so:
/// as model error where the separable fit's checks found model error too, otherwise as a
/// note (the plant's model fits the log; the loop the refinement simulates may not be the
/// one that wrote it). Record the twin (or why it could not run) in the checks.
pub fn apply(report: &mut FitReport, own: Result<OwnTwin, String>, t: &Thresholds) {
    let Some(checks) = report.checks.as_mut() else {
        return;
    };
    if let Ok(o) = &own {
        // The separable fit's checks test the plant's model without a loop; where they
        // find no model error, a closed loop that does not reproduce the log points to
        // the loop the refinement simulates (its controller, its timing), not the plant.
        let plant_model_error = checks.model_error();
        widen_and_flag(
            &mut report.parameters,
            o,
            t,
            &checks.excitation,
            plant_model_error,
        );
        if let Some(ratio) = o.ratio_above(t.residual_ratio) {
            let seen = format!(
                "the {} leaves {ratio:.2} times its own twin's output error on the log: \
                 the refined closed loop does not reproduce it; every refined interval is \
                 widened by that and flagged",
                o.method
            );
            let (into, tail) = if plant_model_error {
                (&mut checks.findings, "")
            } else {
                (
                    &mut checks.notes,
                    ". The separable fit's checks find no model error on the log, so the \
                     loop the refinement simulates (its controller and timing) may not be \
                     the one that wrote it",
                )
            };
            into.push(Finding {
                kind: CheckKind::Residual,
                message: seen + tail,
            });
        }
    }
    checks.own_twin = Some(own);
}

/// Widen each interval of `parameters` (a report's) by the own twin's error, in
/// quadrature, and flag the parameters it leaves too uncertain (not those already flagged
/// for too little excitation). Where the log's output error is above the twin's by more
/// than [`Thresholds::residual_ratio`], the refined closed loop does not reproduce the log:
/// every interval is widened by that ratio as well, and every parameter flagged, for model
/// error where the separable fit's checks found it (`plant_model_error`), otherwise for
/// method error (the loop the refinement simulates is not the log's).
fn widen_and_flag(
    parameters: &mut [ParameterEstimate],
    own: &OwnTwin,
    t: &Thresholds,
    e: &LogExcitation,
    plant_model_error: bool,
) {
    let above = own.ratio_above(t.residual_ratio);
    for (p, err) in parameters.iter_mut().zip(&own.error) {
        let before = p.std_error;
        let widened = flags::widened(before, *err) * above.unwrap_or(1.0);
        p.widen_to(widened);
        if let Some(ratio) = above {
            let (kind, why) = if plant_model_error {
                (FlagKind::ModelError, "model error")
            } else {
                (FlagKind::MethodError, "method error")
            };
            let reason = format!(
                "{why}: the {} leaves {ratio:.2} times its own twin's output error on the \
                 log, so the refined model does not reproduce it, and {} is the fit's value, \
                 not the robot's",
                own.method, p.name
            );
            let experiment = suggested_experiment(p, kind, e);
            p.flag(reason, experiment);
            continue;
        }
        flag_if_too_uncertain(p, before, widened, t, e, |p| {
            format!(
                "method error: on a simulated twin of this log the {} misses {} by {} of \
                 its value",
                own.method,
                p.name,
                percent(flags::relative_error(p.value, *err))
            )
        });
    }
}

/// Flag `p` for method error, with `reason`, where widening its standard error from
/// `before` to `widened` made it too uncertain for its value
/// ([`Thresholds::relative_error`]); not where it is flagged for too little excitation
/// already.
pub(super) fn flag_if_too_uncertain(
    p: &mut ParameterEstimate,
    before: f64,
    widened: f64,
    t: &Thresholds,
    e: &LogExcitation,
    reason: impl FnOnce(&ParameterEstimate) -> String,
) {
    let excitation = p
        .reason
        .as_deref()
        .is_some_and(|r| r.contains("too little excitation"));
    if !excitation
        && !flags::too_uncertain(p.value, before, t.relative_error)
        && flags::too_uncertain(p.value, widened, t.relative_error)
    {
        let reason = reason(p);
        let experiment = suggested_experiment(p, FlagKind::MethodError, e);
        p.flag(reason, experiment);
    }
}

/// Every parameter at 1 with standard error 0.1, and a log that excites every joint: what
/// the unit tests of the refined intervals' widenings start from.
#[cfg(test)]
pub(super) fn unit_parameters() -> Vec<ParameterEstimate> {
    crate::params::Parameter::ALL
        .iter()
        .map(|&p| ParameterEstimate::new(p, 1.0, 0.1, false))
        .collect()
}

/// See [`unit_parameters`].
#[cfg(test)]
pub(super) fn unit_excitation() -> LogExcitation {
    LogExcitation {
        velocity: [1.0, 1.0],
        acceleration: [1.0, 1.0],
        duration: 20.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::NP;

    #[test]
    fn the_own_twins_error_widens_in_quadrature_and_flags_what_it_leaves_too_uncertain() {
        let mut p = unit_parameters();
        let mut error = vec![0.0; NP];
        error[0] = 0.3;
        error[1] = 0.6;
        let own = OwnTwin {
            method: "closed-loop refinement",
            error,
            status: "converged".into(),
            residual_ratio: Some(1.2),
        };
        let e = unit_excitation();
        widen_and_flag(&mut p, &own, &Thresholds::default(), &e, true);
        assert!((p[0].std_error - 0.1f64.hypot(0.3)).abs() < 1e-15);
        assert!(p[0].determined, "{:?}", p[0].reason);
        assert!((p[1].std_error - 0.1f64.hypot(0.6)).abs() < 1e-15);
        assert!(!p[1].determined);
        assert!(p[1]
            .reason
            .as_deref()
            .unwrap()
            .starts_with("method error: on a simulated twin of this log the closed-loop"));
        // A zero error leaves the interval alone.
        assert_eq!(p[2].std_error, 0.1);
        assert!(p[2].determined);
        // A log the refined loop does not reproduce: every interval widened by the ratio,
        // every parameter flagged.
        let mut q = unit_parameters();
        let far = OwnTwin {
            residual_ratio: residual_ratio(([2.0, 1.0], [3.0, 1.0]), ([1.0, 1.0], [1.0, 1.0])),
            ..own.clone()
        };
        assert_eq!(far.residual_ratio, Some(3.0));
        widen_and_flag(&mut q, &far, &Thresholds::default(), &e, true);
        assert!((q[0].std_error - 3.0 * 0.1f64.hypot(0.3)).abs() < 1e-15);
        assert!((q[2].std_error - 0.3).abs() < 1e-15);
        assert!(q.iter().all(|p| !p.determined
            && p.reason
                .as_deref()
                .unwrap()
                .contains("leaves 3.00 times its own twin's")));
        // The same where the separable fit's checks found no model error: flagged for the
        // refinement's method, widened alike.
        let mut r = unit_parameters();
        widen_and_flag(&mut r, &far, &Thresholds::default(), &e, false);
        assert!(r.iter().zip(&q).all(|(a, b)| a.std_error == b.std_error));
        assert!(r.iter().all(|p| !p.determined
            && p.reason
                .as_deref()
                .unwrap()
                .starts_with("method error: the closed-loop refinement leaves 3.00 times")));
        assert_eq!(
            residual_ratio(([1.0, 1.0], [1.0, 1.0]), ([0.0, 1.0], [1.0, 1.0])),
            None
        );
    }
}
