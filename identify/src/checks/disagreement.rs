//! The refinement against the separable fit it started from: two estimates of the same
//! parameters by methods with different errors. Where the refined interval is honest, the
//! separable estimate, corrected by the separable fit's own error on the checks' twin,
//! lies within both methods' errors of the refined one; where the refinement's simulation
//! departs from how the log was written (another plant's integration, another loop's
//! timing), the refined interval is the refinement's own and too narrow, and the two
//! estimates part. Which of them is nearer the truth the log does not say, so their
//! difference is added to each refined interval in quadrature, as the twins' errors are; a
//! parameter it leaves too uncertain for its value is flagged for method error.
//!
//! The difference is to the separable estimate less its error on the checks' twin
//! (written at the refined values), which costs nothing more: the checks of a refined
//! report fit that twin with the separable fit anyway. Where that corrected estimate, or
//! the one the bias correction's second twin gives (written at it, nearer the truth, as in
//! the separable fit's own checks; one more separable fit of a twin), has a friction level
//! (or m2) on its bound, the refinement started in a corner of the law, and the law's shape
//! (or m1, m4) is flagged (identify/BENCHMARKS.md, "The refinement against the separable
//! fit", "A refinement started in a corner").

use super::flags::{self, FlagKind, Thresholds};
use super::own::flag_if_too_uncertain;
use super::{
    friction_level, friction_shape, percent, suggested_experiment, within_bounds, LogExcitation,
    POSITIVE_FLOOR,
};
use crate::params::{Bound, Estimate, Parameter, NP};
use crate::report::{FitReport, ParameterEstimate};

/// The separable estimate a refinement started from; `None` where the report is not a
/// refinement.
pub(crate) fn separable_start(report: &FitReport) -> Option<Estimate> {
    report
        .refinement
        .as_ref()
        .map(|r| r.separable)
        .or_else(|| report.shooting.as_ref().map(|s| s.separable))
}

/// The separable estimate a refinement started from, corrected for the separable fit's
/// error in the two ways its own checks measure it, each kept within the bounds (report
/// order): less its error on the checks' twin (written at the refined values), and, where
/// the bias correction ran, less the second twin's error (written at the first corrected
/// estimate, nearer the truth). Where the fit's error depends on the parameters the two
/// differ, and which is nearer the truth the log does not say. Empty where the report is
/// not a refinement or the twin did not run.
fn corrected_separable(report: &FitReport) -> Vec<[f64; NP]> {
    let (Some(start), Some(Some(Ok(twin)))) = (
        separable_start(report).map(|e| e.values()),
        report.checks.as_ref().map(|c| c.twin.as_ref()),
    ) else {
        return Vec::new();
    };
    let first: Vec<f64> = start.iter().zip(&twin.error).map(|(v, e)| v - e).collect();
    let mut out = vec![within_bounds(&first)];
    if let Some(Ok(c)) = &twin.correction {
        out.push(c.corrected(&start));
    }
    out
}

/// The friction levels (`fc, fv ≥ 0`, `fs ≥ fc`) that the corrected separable estimate
/// `values` has on their bounds, each with its bound in words.
fn cornered(values: &[f64; NP]) -> Vec<(Parameter, String)> {
    Parameter::ALL
        .into_iter()
        .filter(|p| friction_level(*p))
        .filter_map(|p| {
            let spec = p.spec();
            let (lower, words) = match spec.bound {
                Bound::AtLeast(other) => (
                    values[other.index()],
                    format!("{} ≥ {}", spec.name, other.spec().name),
                ),
                _ => (0.0, format!("{} ≥ 0", spec.name)),
            };
            (values[p.index()] <= lower).then_some((p, words))
        })
        .collect()
}

/// Widen each refined interval of `report` by the refined value less the corrected
/// separable estimate (its error on the checks' twin taken off), in quadrature, flag the
/// parameters it leaves too uncertain (not those already flagged for too little
/// excitation), flag the law's shape (m1, m4) where either corrected estimate has a
/// friction level (m2) on its bound, and record the difference in the checks. Nothing
/// where the report is not a refinement or the twin did not run.
pub fn apply(report: &mut FitReport, t: &Thresholds) {
    let corrected = corrected_separable(report);
    let (Some(first), Some(e)) = (
        corrected.first(),
        report.checks.as_ref().map(|c| c.excitation),
    ) else {
        return;
    };
    let difference: Vec<f64> = report
        .parameters
        .iter()
        .zip(first)
        .map(|(p, c)| p.value - c)
        .collect();
    widen_and_flag(&mut report.parameters, &difference, t, &e);
    if let Some((level, words)) = corrected
        .iter()
        .find_map(|c| cornered(c).into_iter().next())
    {
        flag_the_corner(&mut report.parameters, level, &words, &e);
    }
    // m2 on its bound: m1 and m4 take up what the log would give it, as in the separable
    // fit's own checks.
    if corrected
        .iter()
        .any(|c| c[Parameter::M2.index()] <= POSITIVE_FLOOR)
    {
        for p in report
            .parameters
            .iter_mut()
            .filter(|p| matches!(p.parameter, Parameter::M1 | Parameter::M4))
        {
            let reason = format!(
                "at a bound: the separable fit the refinement started from, corrected for its \
                 error on the log's simulated twins, has m2 on m2 > 0, so {} took up what the \
                 log would give m2 past that bound, and the refinement started there",
                p.name
            );
            let experiment = suggested_experiment(p, FlagKind::AtBound, &e);
            p.flag(reason, experiment);
        }
    }
    if let Some(checks) = report.checks.as_mut() {
        checks.separable_difference = Some(difference);
    }
}

/// Where the corrected separable estimate has the friction level `level` on its bound
/// (`words`), the friction law was fitted in a corner and the refinement started there: the
/// rest of the law's shape is flagged, as the separable fit's own checks flag it.
fn flag_the_corner(
    parameters: &mut [ParameterEstimate],
    level: Parameter,
    words: &str,
    e: &LogExcitation,
) {
    let name = level.spec().name;
    for p in parameters
        .iter_mut()
        .filter(|p| friction_shape(p.parameter) && p.parameter != level)
    {
        let reason = format!(
            "at a bound: the separable fit the refinement started from, corrected for its \
             error on the log's simulated twins, is fitted against {words} ({name} sits on \
             it), so {} belongs to a law the log would move past that bound, and the \
             refinement started in that corner",
            p.name
        );
        let experiment = suggested_experiment(p, FlagKind::AtBound, e);
        p.flag(reason, experiment);
    }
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
    use super::super::own::{unit_excitation, unit_parameters};
    use super::*;

    #[test]
    fn the_difference_widens_in_quadrature_and_flags_what_it_leaves_too_uncertain() {
        let mut p = unit_parameters();
        let mut difference = vec![0.0; p.len()];
        difference[0] = -0.3;
        difference[1] = 0.6;
        let e = unit_excitation();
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

    #[test]
    fn a_level_on_its_bound_in_the_corrected_separable_fit_flags_the_laws_shape() {
        let mut v = [1.0; NP];
        // fs = fc = 1: both Stribeck levels sit on fs ≥ fc.
        let levels: Vec<Parameter> = cornered(&v).into_iter().map(|(p, _)| p).collect();
        assert_eq!(levels, [Parameter::Fs1, Parameter::Fs2]);
        v[Parameter::Fs1.index()] = 1.5;
        v[Parameter::Fs2.index()] = 1.5;
        assert!(cornered(&v).is_empty());
        v[Parameter::Fv2.index()] = 0.0;
        let corner = cornered(&v);
        assert_eq!(corner.len(), 1);
        assert_eq!(corner[0].0, Parameter::Fv2);
        assert_eq!(corner[0].1, "fv2 ≥ 0");
        let mut p = unit_parameters();
        let e = unit_excitation();
        flag_the_corner(&mut p, Parameter::Fv2, "fv2 ≥ 0", &e);
        for q in &p {
            let flagged = friction_shape(q.parameter) && q.parameter != Parameter::Fv2;
            assert_eq!(!q.determined, flagged, "{}", q.name);
        }
        assert!(p[Parameter::Ws.index()]
            .reason
            .as_deref()
            .unwrap()
            .contains("fitted against fv2 ≥ 0 (fv2 sits on it)"));
    }
}
