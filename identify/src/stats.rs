//! The statistics both fits report: sandwich covariances whose middle is a batch-means
//! estimate of the score's long-run covariance, the unit-diagonal scaling that makes
//! their inverses and condition numbers meaningful for parameters of different units,
//! and correlations.
//!
//! After parallel filtering (the separable fit) or under a closed loop (the output-error
//! refinement) residuals are strongly correlated in time, and near velocity reversals they
//! carry model error, not white noise; `σ² (JᵀJ)⁻¹` would then claim a precision the data
//! do not have. The covariance is therefore the sandwich `H⁻¹ S H⁻¹`, `H = JᵀJ`, with `S`
//! the long-run covariance of the score `Σₜ Jₜᵀ rₜ`, estimated from sums over time blocks
//! much longer than the correlation time.

use nalgebra::{DMatrix, DVector};

/// The factor `1/√v` that scales a Gram matrix's diagonal entry `v` to 1; 1 where `v` is
/// not positive (an all-zero column has no scale: left unscaled, it stays visible as
/// singular).
pub fn unit_scale(v: f64) -> f64 {
    if v > 0.0 {
        1.0 / v.sqrt()
    } else {
        1.0
    }
}

/// [`unit_scale`] of each diagonal entry of `m`.
pub fn unit_diagonal_scaling(m: &DMatrix<f64>) -> DVector<f64> {
    DVector::from_fn(m.nrows(), |k, _| unit_scale(m[(k, k)]))
}

/// `D m D` for the diagonal scaling `d`.
pub fn scaled(m: &DMatrix<f64>, d: &DVector<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)] * d[r] * d[c])
}

/// The inverse of the symmetric positive definite `m`, computed by Cholesky on the
/// unit-diagonal scaled matrix (the columns of a regressor differ by orders of
/// magnitude); `None` if `m` is singular.
pub fn scaled_cholesky_inverse(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let d = unit_diagonal_scaling(m);
    let inv_scaled = scaled(m, &d).cholesky()?.inverse();
    Some(scaled(&inv_scaled, &d))
}

/// Condition number of a regressor from its Gram matrix `g = AᵀA`, columns scaled to unit
/// norm: `√(λmax/λmin)` of the scaled `g`; infinite if it is singular.
pub fn scaled_condition_number(g: &DMatrix<f64>) -> f64 {
    let eig = scaled(g, &unit_diagonal_scaling(g)).symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if lo <= 0.0 {
        f64::INFINITY
    } else {
        (hi / lo).sqrt()
    }
}

/// The sandwich `H⁻¹ S H⁻¹` with `H` inverted by [`scaled_cholesky_inverse`]; `None` if
/// `H` is singular.
pub fn sandwich(hess: &DMatrix<f64>, meat: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let inv = scaled_cholesky_inverse(hess)?;
    Some(&inv * meat * &inv)
}

/// Batch-means estimate of the score's long-run covariance from disjoint blocks: `S = Σ_b
/// s_b s_bᵀ · B/(B − 1)`, the columns of `scores` being the blocks' score sums `s_b = Σ_{t
/// in b} Jₜᵀ rₜ` (`B` of them; the factor corrects for the mean removed with one block
/// per degree of freedom).
pub fn batch_means(scores: &DMatrix<f64>) -> DMatrix<f64> {
    let blocks = scores.ncols();
    let mut meat = scores * scores.transpose();
    if blocks > 1 {
        meat *= blocks as f64 / (blocks - 1) as f64;
    }
    meat
}

/// Overlapping-batch-means estimate of the score's long-run covariance (Meketon &
/// Schmeiser 1984; asymptotically a Bartlett-kernel HAC estimate, and far less variable
/// than disjoint blocks when the windows must be long), summed over independent
/// experiments.
///
/// `jac` holds the Jacobian's columns and `residual` the residuals, rows sample by sample
/// with `channels` rows per sample, experiment after experiment; experiment `e` has
/// `lengths[e]` samples and windows of `window[e]` samples. The score of sample `t` is
/// `gₜ = Σ_c J_{tc} r_{tc}` over its channels.
pub fn overlapping_batch_means(
    jac: &[Vec<f64>],
    residual: &[f64],
    channels: usize,
    lengths: &[usize],
    window: &[usize],
) -> DMatrix<f64> {
    let np = jac.len();
    let mut meat = DMatrix::<f64>::zeros(np, np);
    let mut row0 = 0;
    for (&n, &b) in lengths.iter().zip(window) {
        // Prefix sums of the score, sample by sample.
        let mut prefix = DMatrix::<f64>::zeros(np, n + 1);
        for t in 0..n {
            for k in 0..np {
                let g: f64 = (0..channels)
                    .map(|c| {
                        let row = row0 + t * channels + c;
                        jac[k][row] * residual[row]
                    })
                    .sum();
                prefix[(k, t + 1)] = prefix[(k, t)] + g;
            }
        }
        row0 += n * channels;
        let b = b.clamp(1, n);
        let windows = n - b + 1;
        let mean = prefix.column(n) / n as f64;
        let mut s = DMatrix::<f64>::zeros(np, np);
        let mut d = DVector::<f64>::zeros(np);
        for j in 0..windows {
            for k in 0..np {
                d[k] = prefix[(k, j + b)] - prefix[(k, j)] - b as f64 * mean[k];
            }
            s.ger(1.0, &d, &d, 1.0);
        }
        // Long-run covariance per sample, with the OBM bias correction n/(n − b).
        let per_sample = s / (windows as f64 * b as f64) * (n as f64 / (n - b).max(1) as f64);
        meat += per_sample * n as f64;
    }
    meat
}

/// A cluster-robust covariance and how it was formed ([`cluster_jackknife`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterCovariance {
    /// The covariance of the estimates.
    pub covariance: DMatrix<f64>,
    /// Clusters without which the rest do not determine the estimate (`H − H_g`
    /// singular), so that their leave-one-out term is undefined: their term is the plain
    /// `H⁻¹ g` scaled by `G/(G − 1)` instead.
    pub unadjusted: usize,
}

/// Cluster-robust covariance with the jackknife small-sample correction (CR3: MacKinnon &
/// White 1985; Bell & McCaffrey 2002) for a least-squares estimate whose residuals are
/// independent between clusters and arbitrarily correlated within one.
///
/// `parts[g] = J_gᵀ J_g` and `scores[g] = J_gᵀ r_g` are cluster `g`'s share of the
/// Gauss–Newton matrix `H = Σ_g J_gᵀ J_g` and of the score at the estimate. The estimate
/// without cluster `g` differs by `−(H − H_g)⁻¹ g_g` to first order (exactly, for a
/// linear model), and the covariance is `(G − 1)/G Σ_g (H − H_g)⁻¹ g_g g_gᵀ (H − H_g)⁻¹`:
/// the sandwich `H⁻¹ (Σ_g g_g g_gᵀ) H⁻¹` with each score inflated by its cluster's
/// leverage, which the plain sandwich lacks (residuals at the estimate are smaller than
/// the errors, most so in clusters that pull the estimate). `None` if `H` is singular.
pub fn cluster_jackknife(
    parts: &[DMatrix<f64>],
    scores: &[DVector<f64>],
) -> Option<ClusterCovariance> {
    let clusters = parts.len();
    let np = parts.first()?.nrows();
    if clusters < 2 || scores.len() != clusters {
        return None;
    }
    let h = parts
        .iter()
        .fold(DMatrix::<f64>::zeros(np, np), |acc, p| acc + p);
    let h_inv = scaled_cholesky_inverse(&h)?;
    let g = clusters as f64;
    let mut sum = DMatrix::<f64>::zeros(np, np);
    let mut unadjusted = 0;
    for (part, score) in parts.iter().zip(scores) {
        let shift = match scaled_cholesky_inverse(&(&h - part)) {
            Some(inv) => inv * score,
            None => {
                unadjusted += 1;
                &h_inv * score * (g / (g - 1.0))
            }
        };
        sum.ger(1.0, &shift, &shift, 1.0);
    }
    Some(ClusterCovariance {
        covariance: sum * ((g - 1.0) / g),
        unadjusted,
    })
}

/// Standard errors: the square roots of the covariance's diagonal; infinite without one.
pub fn standard_errors(cov: Option<&DMatrix<f64>>, np: usize) -> Vec<f64> {
    (0..np)
        .map(|k| match cov {
            Some(c) => c[(k, k)].max(0.0).sqrt(),
            None => f64::INFINITY,
        })
        .collect()
}

/// The correlation matrix of an `np × np` covariance; all NaN where there is none (a
/// singular fit).
pub fn correlation_matrix(cov: Option<&DMatrix<f64>>, np: usize) -> DMatrix<f64> {
    match cov {
        Some(c) => DMatrix::from_fn(np, np, |r, cc| {
            let d = (c[(r, r)] * c[(cc, cc)]).sqrt();
            if d > 0.0 {
                c[(r, cc)] / d
            } else {
                f64::NAN
            }
        }),
        None => DMatrix::from_element(np, np, f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_inverse_inverts_badly_scaled_matrices() {
        let m = DMatrix::from_row_slice(3, 3, &[1e6, 2e2, 0.0, 2e2, 1.0, 1e-4, 0.0, 1e-4, 1e-6]);
        let inv = scaled_cholesky_inverse(&m).unwrap();
        let id = &m * &inv;
        for r in 0..3 {
            for c in 0..3 {
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((id[(r, c)] - want).abs() < 1e-9, "{id}");
            }
        }
        assert!(scaled_cholesky_inverse(&DMatrix::from_element(2, 2, 1.0)).is_none());
        assert!(scaled_condition_number(&DMatrix::from_element(2, 2, 1.0)).is_infinite());
        assert!(
            (scaled_condition_number(&DMatrix::from_diagonal_element(3, 3, 7.0)) - 1.0).abs()
                < 1e-12
        );
    }

    #[test]
    fn batch_means_of_independent_blocks_is_their_sum_of_squares_corrected() {
        let scores = DMatrix::from_row_slice(1, 4, &[1.0, -1.0, 2.0, 0.0]);
        assert!((batch_means(&scores)[(0, 0)] - 6.0 * 4.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn the_cluster_jackknife_is_the_leave_one_cluster_out_jackknife_of_a_linear_fit() {
        // y = 1 + 2 x + e in 6 clusters of 5 points, e correlated within a cluster.
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let clusters: Vec<Vec<(f64, f64)>> = (0..6)
            .map(|c| {
                let shared = next();
                (0..5)
                    .map(|k| {
                        let x = c as f64 + 0.3 * k as f64 + next();
                        (x, 1.0 + 2.0 * x + shared + 0.2 * next())
                    })
                    .collect()
            })
            .collect();
        let fit = |data: &[&Vec<(f64, f64)>]| -> DVector<f64> {
            let mut h = DMatrix::<f64>::zeros(2, 2);
            let mut b = DVector::<f64>::zeros(2);
            for (x, y) in data.iter().flat_map(|c| c.iter()) {
                let row = DVector::from_row_slice(&[1.0, *x]);
                h += &row * row.transpose();
                b += &row * *y;
            }
            h.cholesky().unwrap().solve(&b)
        };
        let all: Vec<&Vec<(f64, f64)>> = clusters.iter().collect();
        let theta = fit(&all);
        let (mut parts, mut scores) = (Vec::new(), Vec::new());
        for c in &clusters {
            let mut h = DMatrix::<f64>::zeros(2, 2);
            let mut g = DVector::<f64>::zeros(2);
            for (x, y) in c {
                let row = DVector::from_row_slice(&[1.0, *x]);
                h += &row * row.transpose();
                g += &row * (y - theta[0] - theta[1] * x);
            }
            parts.push(h);
            scores.push(g);
        }
        let got = cluster_jackknife(&parts, &scores).unwrap();
        assert_eq!(got.unadjusted, 0);
        // The jackknife by refitting without each cluster.
        let mut want = DMatrix::<f64>::zeros(2, 2);
        for k in 0..clusters.len() {
            let rest: Vec<&Vec<(f64, f64)>> = clusters
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, c)| c)
                .collect();
            let d = fit(&rest) - &theta;
            want += &d * d.transpose();
        }
        want *= 5.0 / 6.0;
        for (a, b) in got.covariance.iter().zip(want.iter()) {
            assert!(
                (a - b).abs() < 1e-10 * want.amax(),
                "{}\n{want}",
                got.covariance
            );
        }
        // It is larger than the plain cluster sandwich, which ignores the leverage.
        let h: DMatrix<f64> = parts.iter().sum();
        let meat = scores
            .iter()
            .fold(DMatrix::<f64>::zeros(2, 2), |m, g| m + g * g.transpose());
        let plain = sandwich(&h, &meat).unwrap();
        assert!(got.covariance[(1, 1)] > plain[(1, 1)]);
    }
}
