//! The identified uncertainty of a fitted-parameter file: the estimate, the covariance
//! `Σ = D R D` from the `[fit.<name>] std_error` values and the `[fit.correlation]`
//! matrix that `scara identify` writes, and the robots inside its 95 % confidence region.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use nalgebra::{DMatrix, DVector};
use scara_models::{FittedParams, RobotParams};
use toml::Value;

/// The identifiable parameters, in the order of `scara identify`'s correlation matrix.
pub const NAMES: [&str; 13] = [
    "m1", "m2", "m4", "fc1", "fc2", "fs1", "fs2", "fv1", "fv2", "ws", "d", "c", "l",
];

/// The estimate and its covariance.
#[derive(Debug, Clone)]
pub struct FitRegion {
    /// The file read.
    pub path: PathBuf,
    /// The robot with the estimate in place: the controllers' nominal model.
    pub nominal: RobotParams,
    /// Estimate of each parameter of [`NAMES`].
    pub estimate: DVector<f64>,
    /// Standard error of each (0 where the file gives none: held at the estimate).
    pub std_error: DVector<f64>,
    /// `L` with `L Lᵀ = Σ` (from the eigen-decomposition, negative eigenvalues of the
    /// rounded correlation matrix clipped to 0).
    pub sqrt_cov: DMatrix<f64>,
    /// Whether `[fit.correlation]` was read (else the parameters are taken as
    /// uncorrelated).
    pub correlated: bool,
    /// Parameters held at their estimate (no standard error in the file).
    pub held: Vec<&'static str>,
}

impl FitRegion {
    /// Read `path` on top of `robot` (the robot of `--robot`, or the paper's).
    pub fn from_file(path: &Path, robot: &RobotParams) -> Result<Self> {
        let origin = path.display().to_string();
        let fitted = FittedParams::from_toml_file(path)?;
        let nominal = robot.with_fitted(&fitted).map_err(|e| e.in_file(&origin))?;
        let estimate = DVector::from_iterator(13, values(&nominal));
        let fit = fitted.fit.clone().unwrap_or_default();
        let mut held = Vec::new();
        let mut std_error = DVector::zeros(13);
        for (k, name) in NAMES.iter().enumerate() {
            let se = fit
                .get(*name)
                .and_then(Value::as_table)
                .and_then(|t| t.get("std_error"))
                .map(|v| {
                    v.as_float()
                        .filter(|x| x.is_finite() && *x >= 0.0)
                        .ok_or_else(|| {
                            anyhow!("{origin}: fit.{name}.std_error must be a number >= 0")
                        })
                })
                .transpose()?;
            match se {
                Some(se) if se > 0.0 => std_error[k] = se,
                _ => held.push(*name),
            }
        }
        let (corr, correlated) = correlation(&fit, &origin)?;
        let d = DMatrix::from_diagonal(&std_error);
        let cov = &d * corr * &d;
        let eig = cov.symmetric_eigen();
        let root = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
        let sqrt_cov = &eig.eigenvectors * DMatrix::from_diagonal(&root);
        Ok(Self {
            path: path.to_path_buf(),
            nominal,
            estimate,
            std_error,
            sqrt_cov,
            correlated,
            held,
        })
    }

    /// The parameters `θ̂ + L z` (a whitened deviation `z`).
    pub fn at(&self, z: &DVector<f64>) -> DVector<f64> {
        &self.estimate + &self.sqrt_cov * z
    }

    /// The robot with parameters `theta` (geometry and the rest from the nominal robot), or
    /// `None` where they are not a valid robot (a negative friction value).
    pub fn robot(&self, theta: &DVector<f64>) -> Option<RobotParams> {
        let mut p = self.nominal;
        let f = &mut p.friction;
        let slots = [
            &mut p.m1, &mut p.m2, &mut p.m4, &mut f.fc1, &mut f.fc2, &mut f.fs1, &mut f.fs2,
            &mut f.fv1, &mut f.fv2, &mut f.ws, &mut f.d, &mut f.c, &mut f.l,
        ];
        for (slot, v) in slots.into_iter().zip(theta.iter()) {
            *slot = *v;
        }
        p.validate().ok().map(|()| p)
    }

    /// Number of parameters that vary (not held).
    pub fn dimension(&self) -> usize {
        13 - self.held.len()
    }

    /// The radius `c` of the 95 % confidence ellipsoid `{θ̂ + L z : ‖z‖ ≤ c}`:
    /// `c² = χ²(0.95)` with as many degrees of freedom as parameters vary.
    pub fn radius95(&self) -> f64 {
        chi_square_quantile_95(self.dimension().max(1)).sqrt()
    }

    /// The extreme values of parameter `k` over the 95 % ellipsoid: `θ̂ₖ ± c ‖Lₖ‖`.
    pub fn extent95(&self, k: usize) -> (f64, f64) {
        let half = self.radius95() * self.sqrt_cov.row(k).norm();
        (self.estimate[k] - half, self.estimate[k] + half)
    }
}

/// The values of [`NAMES`] of a robot.
pub fn values(p: &RobotParams) -> [f64; 13] {
    let f = &p.friction;
    [
        p.m1, p.m2, p.m4, f.fc1, f.fc2, f.fs1, f.fs2, f.fv1, f.fv2, f.ws, f.d, f.c, f.l,
    ]
}

/// The 95 % quantile of χ² with `k` degrees of freedom, by the Wilson–Hilferty cube
/// approximation `k (1 − 2/(9k) + z √(2/(9k)))³` with `z = 1.644854` (within 1 % of the
/// tabulated values from k = 2 on, 0.1 % from k = 10; 22.35 for k = 13 against 22.362).
pub fn chi_square_quantile_95(k: usize) -> f64 {
    if k == 1 {
        return 1.959964f64 * 1.959964; // exact: z(0.975)²
    }
    let k = k as f64;
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + 1.644854 * a.sqrt()).powi(3)
}

/// The correlation matrix in the order of [`NAMES`], and whether the file had one.
fn correlation(fit: &toml::Table, origin: &str) -> Result<(DMatrix<f64>, bool)> {
    let Some(t) = fit.get("correlation").and_then(Value::as_table) else {
        return Ok((DMatrix::identity(13, 13), false));
    };
    let bad = |what: &str| anyhow!("{origin}: fit.correlation.{what}");
    let names: Vec<&str> = t
        .get("names")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("names is missing"))?
        .iter()
        .map(|v| v.as_str().ok_or_else(|| bad("names must be strings")))
        .collect::<Result<_>>()?;
    let rows = t
        .get("matrix")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("matrix is missing"))?;
    if rows.len() != names.len() {
        return Err(bad("matrix must have one row per name"));
    }
    let mut full = DMatrix::<f64>::identity(13, 13);
    let index: Vec<Option<usize>> = names
        .iter()
        .map(|n| NAMES.iter().position(|m| m == n))
        .collect();
    for (r, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .filter(|a| a.len() == names.len())
            .ok_or_else(|| {
                bad(&format!(
                    "matrix row {} must have {} numbers",
                    r + 1,
                    names.len()
                ))
            })?;
        for (c, v) in row.iter().enumerate() {
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .filter(|x| x.is_finite() && x.abs() <= 1.0 + 1e-9)
                .ok_or_else(|| {
                    bad(&format!(
                        "matrix row {} column {} must be a number in [-1, 1]",
                        r + 1,
                        c + 1
                    ))
                })?;
            if let (Some(i), Some(j)) = (index[r], index[c]) {
                full[(i, j)] = if i == j { 1.0 } else { x };
            }
        }
    }
    Ok(((&full + full.transpose()) * 0.5, true))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi_square_quantiles_match_the_tables() {
        for (k, table) in [
            (1, 3.841),
            (2, 5.991),
            (5, 11.070),
            (13, 22.362),
            (20, 31.410),
        ] {
            let q = chi_square_quantile_95(k);
            let tol = if k >= 10 { 1e-3 } else { 1e-2 };
            assert!(
                (q / table - 1.0).abs() < tol,
                "k = {k}: {q} against {table}"
            );
        }
    }

    #[test]
    fn the_covariance_is_rebuilt_from_errors_and_correlations() {
        let dir = std::env::temp_dir().join(format!("scara-region-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fitted.toml");
        std::fs::write(
            &path,
            "m4 = 3.2\nfc1 = 0.3\n[fit.m4]\nstd_error = 0.1\n[fit.fc1]\nstd_error = 0.02\n\
             [fit.correlation]\nnames = [\"m4\", \"fc1\"]\nmatrix = [[1.0, 0.5], [0.5, 1.0]]\n",
        )
        .unwrap();
        let r = FitRegion::from_file(&path, &RobotParams::default()).unwrap();
        assert_eq!(r.estimate[2], 3.2);
        assert_eq!(r.dimension(), 2);
        assert!(r.correlated);
        let cov = &r.sqrt_cov * r.sqrt_cov.transpose();
        assert!((cov[(2, 2)] - 0.01).abs() < 1e-12);
        assert!((cov[(2, 3)] - 0.5 * 0.1 * 0.02).abs() < 1e-12);
        assert_eq!(cov[(0, 0)], 0.0);
        let (lo, hi) = r.extent95(2);
        assert!((hi - 3.2 - 0.1 * chi_square_quantile_95(2).sqrt()).abs() < 1e-9);
        assert!(lo < 3.2);
        std::fs::write(&path, "m4 = 3.2\n[fit.m4]\nstd_error = \"big\"\n").unwrap();
        let e = FitRegion::from_file(&path, &RobotParams::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("fit.m4.std_error"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
