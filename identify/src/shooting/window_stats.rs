//! Statistics over the windows, the natural clusters of the refinement: each window's share
//! of the Gauss–Newton matrix and the cap on its leverage, the cluster-robust covariance,
//! and the medians and per-joint RMS the scales and weights are set from.

use nalgebra::{DMatrix, DVector};

use crate::stats;

#[cfg(doc)]
use super::problem::Shooting;

/// RMS of each joint's entries of interleaved residuals.
pub(super) fn joint_rms(e: &[f64]) -> [f64; 2] {
    let mut s = [0.0; 2];
    for (k, x) in e.iter().enumerate() {
        s[k % 2] += x * x;
    }
    let n = (e.len() / 2).max(1) as f64;
    s.map(|v| (v / n).sqrt())
}

pub(super) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Factors `f_w ≤ 1` such that no window's leverage `h_w = tr(H⁻¹ b_w f_w I_w)`, `H = Σ b_w
/// f_w I_w`, exceeds `cap` (`I_w` a window's information `J_wᵀ J_w` at unit weight, `b_w`
/// its weight): bounded-influence (Schweppe-type) weights. Near a stick–slip threshold a
/// window's angles are so sensitive to the parameters that even at a small weight it
/// decides some combination of them alone (leverage near 1, measured), and then both the
/// estimate and its jackknife hang on one window. A fixed point, a few passes.
pub(super) fn leverage_caps(information: &[DMatrix<f64>], base: &[f64], cap: f64) -> Vec<f64> {
    let mut f = vec![1.0; information.len()];
    let Some(np) = information.first().map(|m| m.nrows()) else {
        return f;
    };
    for _ in 0..20 {
        let h = information
            .iter()
            .zip(base.iter().zip(&f))
            .fold(DMatrix::<f64>::zeros(np, np), |acc, (i, (b, f))| {
                acc + i * (b * f)
            });
        let Some(inv) = stats::scaled_cholesky_inverse(&h) else {
            return f;
        };
        let mut changed = false;
        for ((fw, i), b) in f.iter_mut().zip(information).zip(base) {
            let lev = b * *fw * (&inv * i).trace();
            if lev > cap * (1.0 + 1e-3) {
                *fw *= cap / lev;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    f
}

/// Largest leverage of one window ([`leverage_caps`]).
pub(super) const LEVERAGE_CAP: f64 = 0.25;

/// Each window's share `J_wᵀ J_w` of the Gauss–Newton matrix, from the Jacobian's
/// columns (`offsets` as [`Shooting::offsets`]).
pub(super) fn window_information(jac: &[Vec<f64>], offsets: &[usize]) -> Vec<DMatrix<f64>> {
    let np = jac.len();
    offsets
        .windows(2)
        .map(|win| {
            let (a, b) = (win[0], win[1]);
            DMatrix::from_fn(np, np, |p, q| {
                jac[p][a..b]
                    .iter()
                    .zip(&jac[q][a..b])
                    .map(|(x, y)| x * y)
                    .sum()
            })
        })
        .collect()
}

/// The cluster-robust covariance of the parameters from the Jacobian's columns and the
/// residuals, window by window (`offsets` as [`Shooting::offsets`]).
pub(super) fn covariance(
    jac: &[Vec<f64>],
    residual: &[f64],
    offsets: &[usize],
) -> Option<DMatrix<f64>> {
    let np = jac.len();
    if offsets.last() != Some(&residual.len()) || jac.iter().any(|c| c.len() != residual.len()) {
        return None;
    }
    let mut parts = Vec::with_capacity(offsets.len() - 1);
    let mut scores = Vec::with_capacity(offsets.len() - 1);
    for win in offsets.windows(2) {
        let (a, b) = (win[0], win[1]);
        parts.push(DMatrix::from_fn(np, np, |p, q| {
            jac[p][a..b]
                .iter()
                .zip(&jac[q][a..b])
                .map(|(x, y)| x * y)
                .sum()
        }));
        scores.push(DVector::from_fn(np, |p, _| {
            jac[p][a..b]
                .iter()
                .zip(&residual[a..b])
                .map(|(x, y)| x * y)
                .sum()
        }));
    }
    stats::cluster_jackknife(&parts, &scores).map(|c| c.covariance)
}
