//! The bounded linear least-squares step of the separable fit: for given nonlinear
//! parameters, the nine linear ones minimise `½ xᵀGx − hᵀx` (the normal equations of the
//! filtered regressor) subject to the bounds of [`crate::params::linear_constraints`]
//! (`m ≥ 0`, `fs ≥ fc ≥ 0`, `fv ≥ 0`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{SMatrix, SVector};

use crate::params::{linear_constraints, NL};
use crate::stats::unit_scale;

/// Why the bounded linear least-squares step failed.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LinearFailure {
    /// clarabel solved and ended with this status.
    Status(SolverStatus),
    /// clarabel refused the problem before solving, with this message.
    Setup(String),
}

impl std::fmt::Display for LinearFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinearFailure::Status(s) => write!(f, "{s:?}"),
            LinearFailure::Setup(why) => write!(f, "solver setup: {why}"),
        }
    }
}

/// What the bounded linear least-squares step returned.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LinearSolution {
    /// The linear parameters in their slots.
    pub x: [f64; NL],
    /// Residual sum of squares (N·m²).
    pub rss: f64,
    /// `None` if solved; otherwise why not.
    pub failure: Option<LinearFailure>,
}

impl LinearSolution {
    /// Solve `G x = h` within the bounds; `yy = Σ w y²` gives the residual sum of squares
    /// `yy − 2 xᵀh + xᵀGx`.
    pub fn new(g: &SMatrix<f64, NL, NL>, h: &SVector<f64, NL>, yy: f64) -> Self {
        let (x, failure) = bounded_least_squares(g, h);
        let xv = SVector::<f64, NL>::from(x);
        let rss = (yy - 2.0 * xv.dot(h) + xv.dot(&(g * xv))).max(0.0);
        Self { x, rss, failure }
    }
}

/// Whether `x` meets the bounds up to `tol` relative to its largest entry.
pub(crate) fn feasible(x: &[f64; NL], tol: f64) -> bool {
    let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-12) * tol;
    linear_constraints().iter().all(|c| c.slack(x) >= -scale)
}

/// `min ½ xᵀGx − hᵀx` subject to the bounds. The unconstrained minimiser is the answer
/// whenever it is feasible (the problem is convex); otherwise clarabel solves the QP.
pub(crate) fn bounded_least_squares(
    g: &SMatrix<f64, NL, NL>,
    h: &SVector<f64, NL>,
) -> ([f64; NL], Option<LinearFailure>) {
    // Scale to unit diagonal: the columns differ by orders of magnitude.
    let d = SVector::<f64, NL>::from_fn(|k, _| unit_scale(g[(k, k)]));
    let gs = SMatrix::<f64, NL, NL>::from_fn(|r, c| g[(r, c)] * d[r] * d[c]);
    let hs = h.component_mul(&d);
    if let Some(chol) = gs.cholesky() {
        let x: [f64; NL] = chol.solve(&hs).component_mul(&d).into();
        if feasible(&x, 0.0) {
            return (x, None);
        }
    }
    // Upper triangle of P, and the constraint rows −C z + s = 0, s ≥ 0.
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for c in 0..NL {
        for r in 0..=c {
            if gs[(r, c)] != 0.0 {
                pi.push(r);
                pj.push(c);
                pv.push(gs[(r, c)]);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(NL, NL, pi, pj, pv);
    let q: Vec<f64> = (-hs).iter().copied().collect();
    let constraints = linear_constraints();
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    for (row, c) in constraints.iter().enumerate() {
        match c.lower {
            // x ≥ 0 is z ≥ 0 in scaled variables.
            None => {
                ai.push(row);
                aj.push(c.upper);
                av.push(-1.0);
            }
            // x_u − x_l ≥ 0 in scaled variables: d_u z_u − d_l z_l ≥ 0.
            Some(l) => {
                ai.extend([row, row]);
                aj.extend([c.upper, l]);
                av.extend([-d[c.upper], d[l]]);
            }
        }
    }
    let m = constraints.len();
    let a = CscMatrix::new_from_triplets(m, NL, ai, aj, av);
    let b = vec![0.0; m];
    let cones = [NonnegativeConeT(m)];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let solved = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map(|mut solver| {
        solver.solve();
        (solver.solution.x.clone(), solver.solution.status)
    });
    match solved {
        Ok((z, status)) => {
            let mut x = [0.0; NL];
            for k in 0..NL {
                x[k] = z[k] * d[k];
            }
            let ok = matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved);
            (x, (!ok).then_some(LinearFailure::Status(status)))
        }
        Err(e) => ([0.0; NL], Some(LinearFailure::Setup(e.to_string()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_solution_is_kept_when_feasible_and_bounds_hold_otherwise() {
        // G = I, h = x*: the minimiser is x* itself.
        let g = SMatrix::<f64, NL, NL>::identity();
        let target = [0.5, 0.4, 3.0, 0.3, 0.4, 0.05, 0.4, 0.6, 0.03];
        let (x, failure) = bounded_least_squares(&g, &SVector::from(target));
        assert!(failure.is_none());
        assert!(x.iter().zip(&target).all(|(a, b)| (a - b).abs() < 1e-12));
        // Infeasible target: negative m1, fs1 < fc1, negative fv2.
        let bad = [-0.2, 0.4, 3.0, 0.5, 0.3, 0.05, 0.4, 0.6, -0.1];
        let (x, failure) = bounded_least_squares(&g, &SVector::from(bad));
        assert!(failure.is_none());
        assert!(feasible(&x, 1e-6), "{x:?}");
        assert!(x[0].abs() < 1e-6 && x[8].abs() < 1e-6);
        // Projection of (0.5, 0.3) onto fs ≥ fc is (0.4, 0.4).
        assert!(
            (x[3] - 0.4).abs() < 1e-6 && (x[4] - 0.4).abs() < 1e-6,
            "{x:?}"
        );
        assert!((x[2] - 3.0).abs() < 1e-6);
    }

    #[test]
    fn a_problem_that_cannot_be_solved_says_why() {
        // A NaN in the normal equations: clarabel runs and reports a numerical error,
        // never a solution.
        let mut g = SMatrix::<f64, NL, NL>::identity();
        g[(0, 0)] = f64::NAN;
        let (_, failure) = bounded_least_squares(&g, &SVector::from([1.0; NL]));
        let failure = failure.expect("no solution");
        assert_eq!(failure, LinearFailure::Status(SolverStatus::NumericalError));
        assert_eq!(failure.to_string(), "NumericalError");
        let setup = LinearFailure::Setup("Bad input data: P not square".into());
        assert_eq!(
            setup.to_string(),
            "solver setup: Bad input data: P not square"
        );
    }
}
