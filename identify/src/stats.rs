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
}
