//! The tests the study puts the paper's claims to, as small pure functions of numbers:
//! which controller is fastest or smallest, whether an ordering holds, how much an error
//! grows, whether ρ bounded ‖Φ‖, how tight the certificate is. [`super::findings`] feeds
//! them the study's runs; the unit tests below feed them hand-made numbers and the paper's
//! own tables.

use scara_models::certificate::Certificate;
use scara_models::{ControlLawKind, FrictionModel, TrackingMetrics};

/// A claim of the paper checked against the simulation: whether the simulation bears it
/// out, and the numbers that decide it (the paper's and the simulation's).
#[derive(Debug, Clone, PartialEq)]
pub struct Claim<E> {
    /// Whether the simulation agrees with the paper.
    pub holds: bool,
    /// The numbers behind the verdict.
    pub evidence: E,
}

/// One value per controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ByLaw<T> {
    /// PID.
    pub pid: T,
    /// Model-based PD.
    pub mpd: T,
    /// The robust controller.
    pub nrc: T,
}

impl<T> ByLaw<T> {
    /// The value of `f` for each controller.
    pub fn new(mut f: impl FnMut(ControlLawKind) -> T) -> Self {
        Self {
            pid: f(ControlLawKind::Pid),
            mpd: f(ControlLawKind::Mpd),
            nrc: f(ControlLawKind::Nrc),
        }
    }

    /// From `[PID, MPD, NRC]`, the order of the paper's tables.
    pub fn from_array([pid, mpd, nrc]: [T; 3]) -> Self {
        Self { pid, mpd, nrc }
    }

    /// The value of `kind`.
    pub fn get(&self, kind: ControlLawKind) -> &T {
        match kind {
            ControlLawKind::Pid => &self.pid,
            ControlLawKind::Mpd => &self.mpd,
            ControlLawKind::Nrc => &self.nrc,
        }
    }
}

/// The two error metrics of (61)–(62).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Root-mean-square error.
    Rmse,
    /// Largest absolute error.
    Maxe,
}

impl Metric {
    /// Both, in the paper's order.
    pub const ALL: [Metric; 2] = [Metric::Rmse, Metric::Maxe];

    /// As the paper writes it.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Rmse => "RMSE",
            Metric::Maxe => "MAXE",
        }
    }
}

/// RMSE and MAXE per joint (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Errors {
    /// RMSE per joint (deg).
    pub rmse: [f64; 2],
    /// MAXE per joint (deg).
    pub maxe: [f64; 2],
}

impl Errors {
    /// The value of `metric` on joint `joint` (0 or 1).
    pub fn get(&self, metric: Metric, joint: usize) -> f64 {
        match metric {
            Metric::Rmse => self.rmse[joint],
            Metric::Maxe => self.maxe[joint],
        }
    }

    /// From per-joint (RMSE, MAXE) pairs, as the paper's Table 3 lists them.
    #[cfg(test)]
    pub fn from_pairs(pairs: [(f64, f64); 2]) -> Self {
        Self {
            rmse: [pairs[0].0, pairs[1].0],
            maxe: [pairs[0].1, pairs[1].1],
        }
    }
}

impl From<&TrackingMetrics> for Errors {
    fn from(t: &TrackingMetrics) -> Self {
        Self {
            rmse: t.rmse_deg,
            maxe: t.maxe_deg,
        }
    }
}

/// The NRC's improvement over another controller, `(other − nrc)/other`, in percent.
pub fn improvement(nrc: f64, other: f64) -> f64 {
    100.0 * (other - nrc) / other
}

/// The change from `from` to `to`, in percent of `from`.
pub fn growth_percent(from: f64, to: f64) -> f64 {
    100.0 * (to - from) / from
}

/// Whether the NRC's value is below both others' on both joints (settling time, RMSE).
pub fn nrc_below_both(values: &ByLaw<[f64; 2]>) -> bool {
    (0..2).all(|i| values.nrc[i] < values.pid[i] && values.nrc[i] < values.mpd[i])
}

/// Whether the NRC's value is at most both others' on both joints (growth with payload).
pub fn nrc_at_most_both(values: &ByLaw<[f64; 2]>) -> bool {
    (0..2).all(|i| values.nrc[i] <= values.pid[i] && values.nrc[i] <= values.mpd[i])
}

/// The wider of the two joints' error bands (deg).
pub fn widest_band(band: [(f64, f64); 2]) -> f64 {
    band.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max)
}

/// How often a signal changes sign (a sample is "positive" when it is above 0).
pub fn zero_crossings(e: &[f64]) -> usize {
    e.windows(2)
        .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
        .count()
}

/// A metric on a joint where the NRC is not below another controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Miss {
    /// Joint (0 or 1).
    pub joint: usize,
    /// Which metric.
    pub metric: Metric,
    /// The NRC's value (deg).
    pub nrc: f64,
    /// The controller it is not below.
    pub other: ControlLawKind,
    /// That controller's value (deg).
    pub value: f64,
}

/// Every metric and joint where the NRC's error is not smaller than PID's or MPD's.
pub fn nrc_misses(errors: &ByLaw<Errors>) -> Vec<Miss> {
    let mut misses = Vec::new();
    for other in [ControlLawKind::Pid, ControlLawKind::Mpd] {
        for joint in 0..2 {
            for metric in Metric::ALL {
                let (nrc, value) = (
                    errors.nrc.get(metric, joint),
                    errors.get(other).get(metric, joint),
                );
                if nrc >= value {
                    misses.push(Miss {
                        joint,
                        metric,
                        nrc,
                        other,
                        value,
                    });
                }
            }
        }
    }
    misses
}

/// Whether the NRC's and the MPD's errors differ by less than `percent` in every metric on
/// both joints.
pub fn nrc_within_of_mpd(errors: &ByLaw<Errors>, percent: f64) -> bool {
    (0..2).all(|i| {
        Metric::ALL
            .iter()
            .all(|&m| improvement(errors.nrc.get(m, i), errors.mpd.get(m, i)).abs() < percent)
    })
}

/// A step of an ordering that fails: `better` should have the smaller error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrderMiss {
    /// Joint (0 or 1).
    pub joint: usize,
    /// Which metric.
    pub metric: Metric,
    /// The compensation that should be better.
    pub better: FrictionModel,
    /// Its error (deg).
    pub better_value: f64,
    /// The compensation it should beat.
    pub worse: FrictionModel,
    /// Its error (deg).
    pub worse_value: f64,
}

/// Table 3's ordering: full compensation strictly below Coulomb–viscous, which is strictly
/// below none, in both metrics on both joints. Returns every step that fails (empty: it
/// holds).
pub fn compensation_order_misses(none: &Errors, cv: &Errors, full: &Errors) -> Vec<OrderMiss> {
    let steps = [
        (
            FrictionModel::StribeckGaussian,
            full,
            FrictionModel::CoulombViscous,
            cv,
        ),
        (FrictionModel::CoulombViscous, cv, FrictionModel::None, none),
    ];
    let mut misses = Vec::new();
    for joint in 0..2 {
        for metric in Metric::ALL {
            for &(better, b, worse, w) in &steps {
                let (better_value, worse_value) = (b.get(metric, joint), w.get(metric, joint));
                if better_value >= worse_value {
                    misses.push(OrderMiss {
                        joint,
                        metric,
                        better,
                        better_value,
                        worse,
                        worse_value,
                    });
                }
            }
        }
    }
    misses
}

/// Which runs ρ failed to bound: the indices of the certificates with a sample where
/// `‖Φ‖ > ρ`.
pub fn rho_failures(certificates: &[Certificate]) -> Vec<usize> {
    certificates
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.rho_holds())
        .map(|(k, _)| k)
        .collect()
}

/// How far the certificate's prediction is from what the runs reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tightness {
    /// The predicted ultimate bound `d̄` on ‖ê‖ (rad, rad/s).
    pub bound: f64,
    /// The largest ‖ê‖ any run reached in its last half.
    pub worst_final: f64,
    /// `bound / worst_final`: how many times the prediction exceeds the outcome.
    pub ratio: f64,
    /// `λ̄/λ̲`, the factor the bound carries from the Lyapunov function's sandwich.
    pub lambda_ratio: f64,
}

/// The certificate `base` against the runs' final errors.
pub fn tightness(base: &Certificate, runs: &[Certificate]) -> Tightness {
    let worst_final = runs.iter().map(|c| c.error_norm_final).fold(0.0, f64::max);
    Tightness {
        bound: base.ultimate_bound,
        worst_final,
        ratio: base.ultimate_bound / worst_final,
        lambda_ratio: base.lambda_high / base.lambda_low,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::paper;
    use scara_models::{ControlLaw, NominalModel, Plant, Trajectory};

    fn errors(rmse: [f64; 2], maxe: [f64; 2]) -> Errors {
        Errors { rmse, maxe }
    }

    /// The paper's hardware table at payload `p` as errors per controller.
    fn hardware(p: usize) -> ByLaw<Errors> {
        let t = &paper::PAYLOAD_TABLES[p];
        ByLaw::new(|k| {
            let c = k as usize;
            errors([t[0][0][c], t[1][0][c]], [t[0][1][c], t[1][1][c]])
        })
    }

    #[test]
    fn by_law_follows_the_papers_order() {
        let v = ByLaw::from_array([1, 2, 3]);
        assert_eq!(ControlLawKind::ALL.map(|k| *v.get(k)), [1, 2, 3]);
        assert_eq!(ByLaw::new(|k| k.label()).mpd, "MPD");
    }

    #[test]
    fn improvement_and_growth_in_percent() {
        assert_eq!(improvement(0.5, 1.0), 50.0);
        assert!(improvement(1.0, 1.0).abs() < 1e-12);
        assert!((growth_percent(0.1041, 0.1326) - 27.378).abs() < 1e-3);
        assert_eq!(growth_percent(2.0, 1.0), -50.0);
    }

    #[test]
    fn the_nrc_settles_fastest_only_when_it_is_below_both_on_both_joints() {
        // The paper: NRC about 0.6 s, the others above 0.8 s.
        let paper = ByLaw::from_array([[0.9, 0.9], [0.85, 0.85], [0.6, 0.6]]);
        assert!(nrc_below_both(&paper));
        // This simulation: MPD settles joint 2 before the NRC.
        let sim = ByLaw::from_array([[0.929, 2.220], [0.573, 0.337], [0.377, 0.396]]);
        assert!(!nrc_below_both(&sim));
        // A joint that never settles counts as infinitely slow.
        let never = ByLaw::from_array([[f64::INFINITY; 2], [1.0, 1.0], [0.5, 0.5]]);
        assert!(nrc_below_both(&never));
        // A tie is not "faster".
        assert!(!nrc_below_both(&ByLaw::from_array([
            [1.0; 2], [1.0; 2], [1.0; 2]
        ])));
    }

    #[test]
    fn band_widths_and_zero_crossings() {
        assert!((widest_band([(-0.002, 0.004), (-0.01, 0.0)]) - 0.01).abs() < 1e-15);
        let papers = paper::STEP_BANDS.map(|b| widest_band([b, b]));
        assert!(
            papers[2] < papers[1] && papers[1] < papers[0],
            "NRC narrowest"
        );
        assert_eq!(zero_crossings(&[]), 0);
        assert_eq!(zero_crossings(&[1.0, 2.0, 3.0]), 0);
        assert_eq!(zero_crossings(&[1.0, -1.0, 1.0, -1.0]), 3);
        // Zero counts as not positive: touching zero and coming back is two crossings.
        assert_eq!(zero_crossings(&[1.0, 0.0, 1.0]), 2);
        // A 19 Hz cycle sampled at 1 kHz for 5 s crosses zero 190 times.
        let e: Vec<f64> = (0..5000)
            .map(|k| (2.0 * std::f64::consts::PI * 19.0 * (k as f64 + 0.5) * 1e-3).sin())
            .collect();
        assert_eq!(zero_crossings(&e), 189);
    }

    #[test]
    fn on_the_papers_hardware_the_nrc_is_smaller_at_every_payload() {
        for p in 0..3 {
            assert_eq!(nrc_misses(&hardware(p)), [], "payload {p}");
            assert!(!nrc_within_of_mpd(&hardware(p), 1.0));
        }
    }

    #[test]
    fn a_tie_with_the_mpd_is_a_miss_and_names_the_metric() {
        // This simulation at 0 kg: NRC and MPD equal in joint 1 MAXE to the last digit.
        let sim = ByLaw::from_array([
            errors([0.51191, 0.34627], [0.85759, 0.59711]),
            errors([0.01692, 0.01495], [0.05367, 0.08130]),
            errors([0.01692, 0.01494], [0.05367, 0.08123]),
        ]);
        let misses = nrc_misses(&sim);
        // RMSE joint 1 ties too at these five digits.
        assert_eq!(misses.len(), 2, "{misses:?}");
        assert!(misses
            .iter()
            .all(|m| m.other == ControlLawKind::Mpd && m.joint == 0));
        assert_eq!(misses[1].metric, Metric::Maxe);
        assert_eq!((misses[1].nrc, misses[1].value), (0.05367, 0.05367));
        assert!(nrc_within_of_mpd(&sim, 1.0));
    }

    #[test]
    fn payload_growth_on_the_papers_hardware_is_least_for_the_nrc() {
        let g = |k: ControlLawKind, joint: usize| {
            let c = k as usize;
            growth_percent(
                paper::PAYLOAD_TABLES[0][joint][0][c],
                paper::PAYLOAD_TABLES[2][joint][0][c],
            )
        };
        let growth = ByLaw::new(|k| [g(k, 0), g(k, 1)]);
        // Joint 2 as the paper words it: +27 % NRC, +57 % MPD, +61 % PID.
        assert_eq!(
            [growth.nrc[1], growth.mpd[1], growth.pid[1]].map(|v| v.round()),
            [27.0, 57.0, 61.0]
        );
        assert!(nrc_at_most_both(&growth));
        // This simulation: the model-based controllers grow most.
        let sim = ByLaw::from_array([[23.8, 15.9], [253.6, 173.4], [253.6, 173.5]]);
        assert!(!nrc_at_most_both(&sim));
        // A tie is "at most".
        assert!(nrc_at_most_both(&ByLaw::from_array([
            [1.0; 2], [1.0; 2], [1.0; 2]
        ])));
    }

    #[test]
    fn table_3s_ordering_holds_on_the_papers_hardware() {
        let [none, cv, full] = [0, 1, 2].map(|c| {
            Errors::from_pairs([paper::FRICTION_TABLE[0][c], paper::FRICTION_TABLE[1][c]])
        });
        assert_eq!(compensation_order_misses(&none, &cv, &full), []);
    }

    #[test]
    fn table_3s_ordering_fails_where_full_compensation_has_the_larger_maxe() {
        // This simulation in the odd form: joint 2 MAXE full 0.0812° > Coulomb–viscous 0.0670°.
        let none = errors([0.0727, 0.1266], [0.1030, 0.1687]);
        let cv = errors([0.0182, 0.0160], [0.0556, 0.0670]);
        let full = errors([0.0169, 0.0149], [0.0537, 0.0812]);
        let misses = compensation_order_misses(&none, &cv, &full);
        assert_eq!(
            misses,
            [OrderMiss {
                joint: 1,
                metric: Metric::Maxe,
                better: FrictionModel::StribeckGaussian,
                better_value: 0.0812,
                worse: FrictionModel::CoulombViscous,
                worse_value: 0.0670,
            }]
        );
        // A tie breaks a strict ordering too.
        assert_eq!(compensation_order_misses(&cv, &cv, &full).len(), 5);
    }

    /// The paper's NRC on the paper's plant, evaluated along a run of `samples`.
    fn paper_certificate() -> Certificate {
        let ControlLaw::Nrc(nrc) = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default())
        else {
            unreachable!("asked for the NRC")
        };
        Certificate::evaluate(
            &Plant::default(),
            &nrc,
            &Trajectory {
                samples: Vec::new(),
            },
        )
    }

    #[test]
    fn the_certificate_constants_of_the_papers_gains() {
        let c = paper_certificate();
        // λ = min(λmin(PS), λmin(D)) = min(260, 195, 37, 25).
        assert_eq!(c.lambda, 25.0);
        // κ = 1/(4γ) + ε with γ = 1.55, ε = 1.5.
        assert!((c.kappa - (1.0 / 6.2 + 1.5)).abs() < 1e-12);
        assert!((c.decrease_radius - (c.kappa / 25.0).sqrt()).abs() < 1e-12);
        assert!((c.decrease_radius - 0.2578).abs() < 1e-4);
        let t = tightness(&c, &[]);
        assert!((t.lambda_ratio - 3811.0).abs() < 1.0, "{}", t.lambda_ratio);
        assert!((t.bound - 15.914).abs() < 1e-3, "{}", t.bound);
        assert_eq!(c.rho, 2.0);
    }

    #[test]
    fn tightness_and_rho_from_the_runs() {
        let base = paper_certificate();
        let run = |final_error: f64, exceed: f64| Certificate {
            error_norm_final: final_error,
            phi_exceed_fraction: exceed,
            ..base
        };
        let runs = [run(2.92e-2, 0.0), run(4.58e-2, 0.0), run(3.77e-2, 0.0)];
        let t = tightness(&base, &runs);
        assert_eq!(t.worst_final, 4.58e-2);
        assert!((t.ratio - 347.5).abs() < 0.5, "{}", t.ratio);
        assert_eq!(rho_failures(&runs), Vec::<usize>::new());
        let runs = [run(1e-2, 0.0), run(1e-2, 0.001), run(1e-2, 0.5)];
        assert_eq!(rho_failures(&runs), [1, 2]);
    }
}
