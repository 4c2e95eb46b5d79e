//! The rules that decide whether a log determines a parameter, each a function of numbers
//! a fit reports, so that each can be tested on hand-made cases; and the thresholds, each
//! with where it comes from.
//!
//! Every threshold here was fixed from the statistics before the evaluation matrix was
//! run with the checks, and none was changed after (issue 8 asks that flags be earned,
//! not tuned to the matrix):
//!
//! - [`Thresholds::relative_error`] = 1/1.96: a standard error above half the value puts
//!   zero inside the 95 % interval, so the log cannot tell the parameter from its absence
//!   (the classical `|t| < 1.96` of a regression coefficient).
//! - [`Thresholds::bound`] = 0.05: an estimate closer to its bound than a twentieth of the
//!   standard error of the bound's slack sits on it: the interval `± 1.96 SE` is then
//!   centred on the bound to within 2.5 % of its half-width, and the bound cuts off almost
//!   half of it. The tolerance is relative to the estimate's own uncertainty, so it
//!   catches clarabel's interior-point solutions (`m2 = 2e-6 … 9e-5` kg where the bound is
//!   active), which an absolute tolerance of 1e-7 missed.
//! - [`Thresholds::correlation`] = 0.99: at `|ρ| ≥ 0.99` the variance of each of the two is
//!   at least 50 times what it would be were the other known (`1/(1 − ρ²)`), so the log
//!   determines their combination, not each; along the long axis of their confidence
//!   ellipse, 7 times longer than the short one, the linearisation behind the interval no
//!   longer holds for the nonlinear parameters.
//! - [`Thresholds::halves_z`] = 3: the largest `|z|` of 13 independent normal z-scores
//!   exceeds 2.9 with probability 5 % (Bonferroni, two-sided), rounded up.
//! - [`Thresholds::residual_ratio`] = 1.5: the residual RMS of a 20 s log is a mean over
//!   some 40 half-second blocks of correlated residual, relative standard deviation about
//!   `1/√(2·40)` = 11 %, so the ratio of the log's and its twin's varies by about 16 %;
//!   1.5 is three such deviations.
//! - [`Thresholds::offset_z`] = 3: the residual's mean over its standard error from the
//!   means of 0.5 s blocks (those of the covariance) is, without an offset, near normal
//!   with unit variance, and `|z| > 3` on either joint has probability 0.5 %. (Added after
//!   the matrix had been run with the others. The method's own residual mean is not quite
//!   zero on a model without an offset: on seeds 1 and 2, 4 of 70 logs without an offset
//!   each reach 3.1–3.8, against 6.0–31 on the worse joint of every log with one; see
//!   identify/BENCHMARKS.md. The threshold was not moved to suit them. The same
//!   threshold applies to the log's mean less the twin's over their combined standard
//!   error: the twin's fit leaves the method's own mean, which a log without an offset
//!   shares, and a finding needs both.)
//! - [`Thresholds::concentration_ratio`] = 2: the share of the residual energy near
//!   reversals or at rest is a mean over the log's 10 to 40 reversals or dwells, relative
//!   standard deviation `√(2/20)` ≈ 32 % with 20, so the ratio of the log's and the twin's
//!   shares varies by about 45 %; 2 is a little over two such deviations (a looser test
//!   than the residual's, and a finding, not a flag).

/// Fewest dwells at rest or reversals (in the log and its twin) for which the
/// concentration test is made: the lower end of the 10 to 40 that the spread behind
/// [`Thresholds::concentration_ratio`] assumes. With a handful of dwells the share of the
/// residual energy in them is too noisy to compare. (Added after the first runs of the
/// matrix with the checks, where dwells of joint 2 on 1 to 2 % of the samples of
/// `baseline-synth` logs made this test fire on 5 of 10 logs without mismatch; see
/// identify/BENCHMARKS.md.)
pub const CONCENTRATION_EVENTS: usize = 10;

/// The thresholds of the rules; see the module documentation for each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Largest standard error relative to the value of a determined parameter.
    pub relative_error: f64,
    /// An estimate whose bound's slack is within this many standard errors of the slack
    /// is at the bound.
    pub bound: f64,
    /// Largest `|ρ|` with another parameter of a determined parameter.
    pub correlation: f64,
    /// Largest `|z|` between the halves of a log for a parameter without model error.
    pub halves_z: f64,
    /// Largest residual RMS over the twin's, per joint, of a log without model error.
    pub residual_ratio: f64,
    /// Largest share of the residual energy at rest or near reversals over the twin's
    /// share there, of a log without model error.
    pub concentration_ratio: f64,
    /// Largest `|z|` of the residual's mean per joint of a log without a torque offset.
    pub offset_z: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Self {
            relative_error: 1.0 / 1.96,
            bound: 0.05,
            correlation: 0.99,
            halves_z: 3.0,
            residual_ratio: 1.5,
            concentration_ratio: 2.0,
            offset_z: 3.0,
        }
    }
}

/// The kinds of reason a parameter is flagged for, each the first words of its reason
/// (the matrix counts flags by kind).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FlagKind {
    /// An active bound.
    AtBound,
    /// A standard error too large for the value: the log does not excite it.
    Excitation,
    /// A correlation near ±1 with another parameter.
    Correlation,
    /// The method's own error on the log's twin is too large for the value.
    MethodError,
    /// Model error: the halves of the log disagree beyond their errors, the interval
    /// widened for the residual above the twin's is too wide for the value, or the
    /// parameter shapes the friction law on a log whose residual is above the twin's.
    ModelError,
}

impl FlagKind {
    /// Every kind, in the order reasons are given.
    pub const ALL: [FlagKind; 5] = [
        FlagKind::AtBound,
        FlagKind::Excitation,
        FlagKind::Correlation,
        FlagKind::MethodError,
        FlagKind::ModelError,
    ];

    /// The words a reason of this kind begins with.
    pub fn label(self) -> &'static str {
        match self {
            FlagKind::AtBound => "at a bound",
            FlagKind::Excitation => "too little excitation",
            FlagKind::Correlation => "correlated",
            FlagKind::MethodError => "method error",
            FlagKind::ModelError => "model error",
        }
    }

    /// The kinds a reason (one or several joined by `"; "`) names.
    pub fn of_reason(reason: &str) -> Vec<FlagKind> {
        reason
            .split("; ")
            .filter_map(|part| Self::ALL.into_iter().find(|k| part.starts_with(k.label())))
            .collect()
    }
}

/// The smallest `ωs` (rad/s) whose Stribeck hump the fit can tell from the velocity
/// sign: the sign's default smoothing width (`SignFunction`'s ε, 1e-3 rad/s). Where `ωs`
/// falls below it, `fs − fc` acts only inside the sign's own ramp, on no sample the log
/// resolves, and `fs` is not determined (the paper's ωs is 0.05 rad/s).
pub const STRIBECK_FLOOR: f64 = 1e-3;

/// Whether an estimate sits on its bound: its slack (distance from the bound, ≥ 0 where
/// the bound holds) is at most `threshold` standard errors of the slack. A slack whose
/// standard error is not finite or zero is compared with `1e-9` of `scale` instead.
pub fn at_bound(slack: f64, slack_std_error: f64, scale: f64, threshold: f64) -> bool {
    if slack_std_error.is_finite() && slack_std_error > 0.0 {
        slack <= threshold * slack_std_error
    } else {
        slack <= 1e-9 * scale.abs().max(f64::MIN_POSITIVE)
    }
}

/// The standard error relative to the value, infinite for a zero value.
pub fn relative_error(value: f64, std_error: f64) -> f64 {
    if value == 0.0 {
        f64::INFINITY
    } else {
        std_error / value.abs()
    }
}

/// Whether a standard error is too large for its value: relative to it above `threshold`,
/// or not finite.
pub fn too_uncertain(value: f64, std_error: f64, threshold: f64) -> bool {
    !std_error.is_finite() || relative_error(value, std_error) > threshold
}

/// The parameter most correlated with parameter `k` in `correlation` (a row of the
/// correlation matrix) beyond `threshold` in magnitude, with its correlation; `None` if
/// none is. Undefined (NaN) entries are skipped.
pub fn strongest_correlation(row: &[f64], k: usize, threshold: f64) -> Option<(usize, f64)> {
    row.iter()
        .enumerate()
        .filter(|&(j, r)| j != k && r.is_finite() && r.abs() >= threshold)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(j, r)| (j, *r))
}

/// The z-score of two independent estimates `a`, `b` of one parameter with standard
/// errors `se_a`, `se_b`, and a method error `method` (its size on the log's twin) that
/// may differ between them by as much as its full size, so that it enters the
/// difference's variance once for each: `(a − b)/√(se_a² + se_b² + 2 method²)`. NaN where
/// the denominator is not finite and positive.
pub fn halves_z(a: f64, se_a: f64, b: f64, se_b: f64, method: f64) -> f64 {
    let var = se_a * se_a + se_b * se_b + 2.0 * method * method;
    if var.is_finite() && var > 0.0 {
        (a - b) / var.sqrt()
    } else {
        f64::NAN
    }
}

/// A torque offset's z-scores: the residual's mean `(m, se)` over its standard error, and
/// (where the twin's mean `(m_t, se_t)` is known and finite) the log's mean less the
/// twin's over their combined standard error, `(m − m_t)/√(se² + se_t²)`. `Some` where
/// both exceed `threshold` in size (the first alone without a twin): the mean is beyond
/// zero and beyond the method's own. `None` where `se` is not finite and positive.
pub fn offset_z(
    mean: (f64, f64),
    twin: Option<(f64, f64)>,
    threshold: f64,
) -> Option<(f64, Option<f64>)> {
    let (m, se) = mean;
    if !(se.is_finite() && se > 0.0 && m.is_finite()) {
        return None;
    }
    let z = m / se;
    let zt = twin
        .filter(|(mt, set)| mt.is_finite() && set.is_finite())
        .map(|(mt, set)| (m - mt) / se.hypot(set));
    (z.abs() > threshold && zt.is_none_or(|zt| zt.abs() > threshold)).then_some((z, zt))
}

/// The standard error widened by the method's error on the log's twin, added in
/// quadrature: `√(se² + e²)`. With one twin, `e` is the bias plus one draw of the noise;
/// adding it in full covers the bias whenever `|e|` is at least the bias, and widens an
/// unbiased parameter's interval by at most `√2` on average.
pub fn widened(std_error: f64, method_error: f64) -> f64 {
    if method_error.is_finite() {
        (std_error * std_error + method_error * method_error).sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interior_point_solution_on_its_bound_is_at_it() {
        let t = Thresholds::default();
        // m2 = 9e-5 kg with a standard error of 0.03 kg: on the bound.
        assert!(at_bound(9e-5, 0.03, 0.5, t.bound));
        // The same value known to 1e-6 kg is a small mass, not a bound.
        assert!(!at_bound(9e-5, 1e-6, 0.5, t.bound));
        // A well-determined fv far from zero.
        assert!(!at_bound(0.03, 0.001, 0.03, t.bound));
        // Without a usable standard error, only an exact zero (to 1e-9 of the scale).
        assert!(at_bound(1e-12, f64::INFINITY, 0.5, t.bound));
        assert!(!at_bound(1e-6, f64::NAN, 0.5, t.bound));
    }

    #[test]
    fn a_standard_error_above_half_the_value_is_too_uncertain() {
        let t = Thresholds::default();
        assert!(!too_uncertain(0.5, 0.25, t.relative_error));
        assert!(too_uncertain(0.5, 0.26, t.relative_error));
        assert!(too_uncertain(-0.5, 0.3, t.relative_error));
        assert!(too_uncertain(0.0, 0.0, t.relative_error));
        assert!(too_uncertain(3.0, f64::INFINITY, t.relative_error));
        assert_eq!(relative_error(-2.0, 0.5), 0.25);
    }

    #[test]
    fn the_strongest_correlation_beyond_the_threshold_is_named() {
        let row = [1.0, 0.2, -0.995, 0.991, f64::NAN];
        assert_eq!(strongest_correlation(&row, 0, 0.99), Some((2, -0.995)));
        assert_eq!(strongest_correlation(&row, 0, 0.999), None);
        // Its own entry never counts.
        assert_eq!(strongest_correlation(&[1.0, 0.5], 0, 0.99), None);
    }

    #[test]
    fn an_offset_is_a_mean_beyond_zero_and_beyond_the_twins() {
        // Without a twin: beyond zero suffices.
        assert_eq!(offset_z((0.04, 0.01), None, 3.0), Some((4.0, None)));
        assert_eq!(offset_z((0.02, 0.01), None, 3.0), None);
        // The twin leaves about as much: the method's own mean, not an offset.
        assert_eq!(offset_z((0.04, 0.01), Some((0.03, 0.01)), 3.0), None);
        // The twin leaves none: an offset.
        let (z, zt) = offset_z((0.05, 0.01), Some((0.0, 0.01)), 3.0).expect("found");
        assert!((z - 5.0).abs() < 1e-12 && (zt.expect("twin") - 5.0 / 2f64.sqrt()).abs() < 1e-12);
        // A twin without a standard error is not counted; no standard error, no finding.
        assert!(offset_z((0.04, 0.01), Some((0.04, f64::INFINITY)), 3.0).is_some());
        assert_eq!(offset_z((0.04, f64::INFINITY), None, 3.0), None);
        assert_eq!(offset_z((f64::NAN, 0.01), None, 3.0), None);
    }

    #[test]
    fn halves_z_counts_the_method_error_once_per_half() {
        assert!((halves_z(1.1, 0.03, 1.0, 0.04, 0.0) - 2.0).abs() < 1e-12);
        let with_method = halves_z(1.1, 0.03, 1.0, 0.04, 0.05);
        assert!((with_method - 0.1 / (0.0025f64 + 0.005).sqrt()).abs() < 1e-12);
        assert!(halves_z(1.0, f64::INFINITY, 2.0, 0.1, 0.0).is_nan());
        assert!(halves_z(1.0, 0.0, 1.0, 0.0, 0.0).is_nan());
    }

    #[test]
    fn widening_adds_in_quadrature_and_reasons_name_their_kinds() {
        assert!((widened(0.03, 0.04) - 0.05).abs() < 1e-15);
        assert_eq!(widened(0.03, f64::NAN), f64::INFINITY);
        assert_eq!(
            FlagKind::of_reason("at a bound: m2 = 1e-5 kg; too little excitation: …"),
            [FlagKind::AtBound, FlagKind::Excitation]
        );
        assert!(FlagKind::of_reason("something else").is_empty());
    }
}
