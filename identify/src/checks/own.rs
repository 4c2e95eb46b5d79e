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
use super::{percent, suggested_experiment, LogExcitation};
use crate::report::ParameterEstimate;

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
}

/// Widen each interval of `parameters` (a report's) by the own twin's error, in
/// quadrature, and flag the parameters it leaves too uncertain (not those already flagged
/// for too little excitation).
pub fn apply(
    parameters: &mut [ParameterEstimate],
    own: &OwnTwin,
    t: &Thresholds,
    e: &LogExcitation,
) {
    for (p, err) in parameters.iter_mut().zip(&own.error) {
        let before = p.std_error;
        let widened = flags::widened(before, *err);
        p.widen_to(widened);
        let excitation = p
            .reason
            .as_deref()
            .is_some_and(|r| r.contains("too little excitation"));
        if !excitation
            && !flags::too_uncertain(p.value, before, t.relative_error)
            && flags::too_uncertain(p.value, widened, t.relative_error)
        {
            let reason = format!(
                "method error: on a simulated twin of this log the {} misses {} by {} of \
                 its value",
                own.method,
                p.name,
                percent(flags::relative_error(p.value, *err))
            );
            let experiment = suggested_experiment(p, FlagKind::MethodError, e);
            p.flag(reason, experiment);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Parameter, NP};

    #[test]
    fn the_own_twins_error_widens_in_quadrature_and_flags_what_it_leaves_too_uncertain() {
        let mut p: Vec<ParameterEstimate> = Parameter::ALL
            .iter()
            .map(|&p| ParameterEstimate::new(p, 1.0, 0.1, false))
            .collect();
        let mut error = vec![0.0; NP];
        error[0] = 0.3;
        error[1] = 0.6;
        let own = OwnTwin {
            method: "closed-loop refinement",
            error,
            status: "converged".into(),
        };
        let e = LogExcitation {
            velocity: [1.0, 1.0],
            acceleration: [1.0, 1.0],
            duration: 20.0,
        };
        apply(&mut p, &own, &Thresholds::default(), &e);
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
    }
}
