//! The refinement against the separable fit it started from: two estimates of the same
//! parameters by methods with different errors. Where the refined interval is honest, the
//! separable estimate, corrected by the separable fit's own error on the checks' twin
//! (written at the refined values), lies within both methods' errors of the refined one;
//! where the refinement's simulation departs from how the log was written (another
//! plant's integration, another loop's timing), the refined interval is the refinement's
//! own and too narrow, and the two estimates part. Which of them is nearer the truth the
//! log does not say, so their difference is added to each refined interval in quadrature,
//! as the twins' errors are; a parameter it leaves too uncertain for its value is flagged
//! for method error.
//!
//! The corrected separable estimate costs nothing more: the checks of a refined report
//! already fit the twin written at the refined values with the separable fit, and its
//! error there is the separable fit's error near the refined values (identify/BENCHMARKS.md,
//! "The refinement against the separable fit").

use super::flags::{self, Thresholds};
use super::own::flag_if_too_uncertain;
use super::{percent, within_bounds, LogExcitation};
use crate::report::{FitReport, ParameterEstimate};

/// Per parameter (report order), the refined value less the separable estimate it started
/// from corrected by the separable fit's error on the checks' twin; `None` where the report
/// is not a refinement or the twin did not run.
pub fn disagreement(report: &FitReport) -> Option<Vec<f64>> {
    let start = report
        .refinement
        .as_ref()
        .map(|r| r.separable)
        .or_else(|| report.shooting.as_ref().map(|s| s.separable))?;
    let twin = match report.checks.as_ref()?.twin.as_ref()? {
        Ok(t) => t,
        Err(_) => return None,
    };
    let corrected: Vec<f64> = start
        .values()
        .iter()
        .zip(&twin.error)
        .map(|(v, e)| v - e)
        .collect();
    let corrected = within_bounds(&corrected);
    Some(
        report
            .parameters
            .iter()
            .zip(corrected)
            .map(|(p, c)| p.value - c)
            .collect(),
    )
}

/// Widen each refined interval of `report` by its [`disagreement`] with the corrected
/// separable estimate, in quadrature, flag the parameters it leaves too uncertain (not
/// those already flagged for too little excitation), and record it in the checks.
pub fn apply(report: &mut FitReport, t: &Thresholds) {
    let Some(difference) = disagreement(report) else {
        return;
    };
    let Some(checks) = report.checks.as_mut() else {
        return;
    };
    widen_and_flag(&mut report.parameters, &difference, t, &checks.excitation);
    checks.separable_difference = Some(difference);
}

fn widen_and_flag(
    parameters: &mut [ParameterEstimate],
    difference: &[f64],
    t: &Thresholds,
    e: &LogExcitation,
) {
    for (p, d) in parameters.iter_mut().zip(difference) {
        let before = p.std_error;
        let widened = flags::widened(before, *d);
        p.widen_to(widened);
        flag_if_too_uncertain(p, before, widened, t, e, |p| {
            format!(
                "method error: the refinement and the separable fit (corrected by its error \
                 on the log's simulated twin) differ on {} by {} of its value",
                p.name,
                percent(flags::relative_error(p.value, *d))
            )
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Parameter;

    #[test]
    fn the_difference_widens_in_quadrature_and_flags_what_it_leaves_too_uncertain() {
        let mut p: Vec<ParameterEstimate> = Parameter::ALL
            .iter()
            .map(|&p| ParameterEstimate::new(p, 1.0, 0.1, false))
            .collect();
        let mut difference = vec![0.0; p.len()];
        difference[0] = -0.3;
        difference[1] = 0.6;
        let e = LogExcitation {
            velocity: [1.0, 1.0],
            acceleration: [1.0, 1.0],
            duration: 20.0,
        };
        widen_and_flag(&mut p, &difference, &Thresholds::default(), &e);
        assert!((p[0].std_error - 0.1f64.hypot(0.3)).abs() < 1e-15);
        assert!(p[0].determined, "{:?}", p[0].reason);
        assert!((p[1].std_error - 0.1f64.hypot(0.6)).abs() < 1e-15);
        assert!(!p[1].determined);
        assert!(p[1]
            .reason
            .as_deref()
            .unwrap()
            .starts_with("method error: the refinement and the separable fit"));
        assert_eq!(p[2].std_error, 0.1);
        assert!(p[2].determined);
    }
}
