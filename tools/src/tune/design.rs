//! γ and ε from the certificate: the largest `κ = 1/(4γ) + ε` whose ultimate bound meets
//! the target, split between the two so that the torque stays within the limits.

use nalgebra::Vector2;
use scara_models::certificate::LyapunovConstants;
use scara_models::{ControlInput, Controller, InertiaConstants, RobustController};

/// The shares of κ given to ε, tried from the largest (the smoothest robust term, the
/// largest γ) down to the smallest γ that meets the bound, `1/(4κ)` in the limit.
pub const EPSILON_SHARES: [f64; 7] = [0.5, 0.3, 0.2, 0.1, 0.05, 0.02, 0.01];

/// The result of the design.
#[derive(Debug, Clone)]
pub struct Design {
    /// The constants of the Lyapunov analysis over the region and envelope.
    pub constants: LyapunovConstants,
    /// The largest κ meeting the target.
    pub kappa: f64,
    /// The gains chosen, or `None` if no split of κ keeps the torque within the limits.
    pub chosen: Option<Chosen>,
    /// The NRC peak torque per joint at the share that gave the smallest (N·m).
    pub smallest_peak: Vector2<f64>,
    /// The MPD part's peak torque per joint (NRC without its robust term) (N·m).
    pub pd_peak: Vector2<f64>,
    /// When the target cannot be met: the smallest ultimate bound that can within the
    /// limits, if any can.
    pub smallest_feasible_bound: Option<f64>,
}

/// Chosen gains and what they give.
#[derive(Debug, Clone, Copy)]
pub struct Chosen {
    /// NRC with ρ, γ, ε set.
    pub nrc: RobustController,
    /// Share of κ given to ε.
    pub share: f64,
    /// The predicted ultimate bound on ‖ê‖.
    pub bound: f64,
    /// Peak torque per joint over the envelope's sampled points (N·m).
    pub peak: Vector2<f64>,
}

/// The eigenvalue range of the true `M` over the masses `[lo, hi]` (each a triple
/// m1, m2, m4): each mass adds a positive semidefinite term, so the extremes are at the
/// corners.
pub fn inertia_range(
    robot: &scara_models::RobotParams,
    lo: (f64, f64, f64),
    hi: (f64, f64, f64),
) -> (f64, f64) {
    (
        InertiaConstants::new(robot, lo.0, lo.1, lo.2)
            .eigenvalue_bounds()
            .0,
        InertiaConstants::new(robot, hi.0, hi.1, hi.2)
            .eigenvalue_bounds()
            .1,
    )
}

/// Largest `|τᵢ|` of `nrc` over `inputs`.
pub fn peak_torque(nrc: &RobustController, inputs: &[ControlInput]) -> Vector2<f64> {
    inputs.iter().fold(Vector2::zeros(), |m, x| {
        let t = nrc.torque(x).abs();
        Vector2::new(m[0].max(t[0]), m[1].max(t[1]))
    })
}

pub fn within(peak: &Vector2<f64>, limit: Option<[f64; 2]>) -> bool {
    limit.is_none_or(|l| peak[0] <= l[0] && peak[1] <= l[1])
}

/// NRC with ρ and the share `share` of `kappa` given to ε, or `None` where γ or ε leave
/// their ranges.
fn split(base: &RobustController, rho: f64, kappa: f64, share: f64) -> Option<RobustController> {
    let nrc = RobustController {
        rho,
        epsilon: share * kappa,
        gamma: 1.0 / (4.0 * kappa * (1.0 - share)),
        ..*base
    };
    nrc.validate().ok().map(|()| nrc)
}

/// Whether gains hold up in the sampled closed loop (see `scara tune`'s check runs).
pub type SampledCheck<'a> = &'a dyn Fn(&RobustController, f64) -> bool;

/// The first share of [`EPSILON_SHARES`] whose gains meet `limit` at every input and pass
/// `sampled` for the bound `kappa` gives.
fn first_within(
    base: &RobustController,
    rho: f64,
    constants: &LyapunovConstants,
    kappa: f64,
    inputs: &[ControlInput],
    limit: Option<[f64; 2]>,
    sampled: SampledCheck,
) -> (Option<Chosen>, Vector2<f64>) {
    let mut smallest = Vector2::repeat(f64::INFINITY);
    for share in EPSILON_SHARES {
        let Some(nrc) = split(base, rho, kappa, share) else {
            continue;
        };
        let peak = peak_torque(&nrc, inputs);
        if peak.max() < smallest.max() {
            smallest = peak;
        }
        if within(&peak, limit) && sampled(&nrc, constants.ultimate_bound(kappa)) {
            return (
                Some(Chosen {
                    nrc,
                    share,
                    bound: 0.0,
                    peak,
                }),
                peak,
            );
        }
    }
    (None, smallest)
}

/// γ and ε for `target` on ‖ê‖ given ρ, the PD part of `base`, the constants and the
/// inputs where the torque is checked.
pub fn design(
    base: &RobustController,
    rho: f64,
    constants: LyapunovConstants,
    target: f64,
    inputs: &[ControlInput],
    limit: Option<[f64; 2]>,
    sampled: SampledCheck,
) -> Design {
    let kappa = constants.kappa_for_bound(target);
    let pd_peak = inputs.iter().fold(Vector2::zeros(), |m: Vector2<f64>, x| {
        let t = base.pd.torque(x).abs();
        Vector2::new(m[0].max(t[0]), m[1].max(t[1]))
    });
    let (mut chosen, smallest_peak) =
        first_within(base, rho, &constants, kappa, inputs, limit, sampled);
    if let Some(c) = &mut chosen {
        c.bound = constants.ultimate_bound(LyapunovConstants::kappa(c.nrc.gamma, c.nrc.epsilon));
    }
    let smallest_feasible_bound = if chosen.is_some() || !within(&pd_peak, limit) {
        None
    } else {
        // Bisect on the bound (log scale) for the smallest one the smallest share (the
        // smallest γ) meets.
        let share = EPSILON_SHARES[EPSILON_SHARES.len() - 1];
        let meets = |bound: f64| {
            split(base, rho, constants.kappa_for_bound(bound), share).is_some_and(|nrc| {
                within(&peak_torque(&nrc, inputs), limit) && sampled(&nrc, bound)
            })
        };
        let (mut lo, mut hi) = (target, target);
        let mut found = false;
        for _ in 0..40 {
            hi *= 2.0;
            if meets(hi) {
                found = true;
                break;
            }
            lo = hi;
        }
        if found {
            for _ in 0..30 {
                let mid = (lo * hi).sqrt();
                if meets(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            Some(hi)
        } else {
            None
        }
    };
    Design {
        constants,
        kappa,
        chosen,
        smallest_peak,
        pd_peak,
        smallest_feasible_bound,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scara_models::{ModelBasedPd, Plant, ReferenceSample};

    fn inputs() -> Vec<ControlInput> {
        (0..50)
            .map(|k| {
                let t = k as f64 * 0.1;
                ControlInput {
                    q: Vector2::new(0.1 + 0.5 * t.sin(), 0.1 + 0.5 * t.sin()),
                    dq: Vector2::repeat(0.5 * t.cos()),
                    reference: ReferenceSample {
                        q: Vector2::repeat(0.5 * t.sin()),
                        dq: Vector2::repeat(0.5 * t.cos()),
                        ddq: Vector2::repeat(-0.5 * t.sin()),
                    },
                }
            })
            .collect()
    }

    #[test]
    fn the_split_meets_the_target_and_a_tight_limit_is_refused() {
        let base = RobustController::default();
        let k = LyapunovConstants::for_plant(&Plant::default(), &ModelBasedPd::default());
        let always = |_: &RobustController, _: f64| true;
        let d = design(&base, 2.0, k, 2.0, &inputs(), None, &always);
        let c = d.chosen.expect("no limit: the first share is taken");
        assert_eq!(c.share, EPSILON_SHARES[0]);
        assert!((c.bound / 2.0 - 1.0).abs() < 1e-9, "{}", c.bound);
        assert!((c.nrc.epsilon - 0.5 * d.kappa).abs() < 1e-15);
        // A limit below what the MPD part alone needs: none, and nothing feasible.
        let tight = design(&base, 2.0, k, 2.0, &inputs(), Some([1e-3, 1e-3]), &always);
        assert!(tight.chosen.is_none() && tight.smallest_feasible_bound.is_none());
        // A sampled check that refuses large γ: a smaller share, then none.
        let small_gamma = |n: &RobustController, _: f64| n.gamma < 2.0 / (4.0 * d.kappa);
        let s = design(&base, 2.0, k, 2.0, &inputs(), None, &small_gamma);
        assert!(s.chosen.unwrap().share < EPSILON_SHARES[0]);
        let never = |_: &RobustController, _: f64| false;
        let n = design(&base, 2.0, k, 2.0, &inputs(), None, &never);
        assert!(n.chosen.is_none() && n.smallest_feasible_bound.is_none());
    }
}
