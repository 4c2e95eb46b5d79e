//! Levenberg–Marquardt for small nonlinear least-squares problems whose residuals are
//! differentiated numerically, as an argmin [`Solver`].
//!
//! Both fits of this crate have few unknowns (4 in the separable fit, 13 in the
//! output-error refinement) and expensive residuals (a filtered regressor, a closed-loop
//! simulation), so the Jacobian is a forward difference: one extra residual evaluation
//! per unknown, spread over threads. The damping follows Nielsen's rule with Marquardt's
//! diagonal scaling, so parameters of different units need no hand scaling.
//!
//! The solver sees a problem through its cost `½ ‖r‖²` (argmin's `Operator`) and the
//! normal equations of its linearisation (`Jacobian`, a [`Linearisation`]), never the
//! residual vector itself: a problem with millions of residuals can accumulate `JᵀJ`
//! and `Jᵀr` as it computes them ([`crate::search`] does) instead of storing them. A
//! [`Residuals`] problem is seen so through [`NumericProblem`].

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use argmin::core::{
    Error, Executor, IterState, Jacobian, Operator, Problem, Solver, State, TerminationReason,
    TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector};

/// A least-squares problem: the residual vector as a function of the unknowns.
pub trait Residuals: Sync {
    /// Residuals at `u`; `None` where the model cannot be evaluated (a parameter set
    /// that the model rejects), which the solver treats as an infinitely bad step.
    fn residuals(&self, u: &[f64]) -> Option<Vec<f64>>;

    /// Forward-difference step of unknown `k` at `u`.
    fn step(&self, u: &[f64], k: usize) -> f64 {
        1e-6 * u[k].abs().max(1e-2)
    }
}

/// Columns of a Jacobian: `∂r/∂u_k` for each unknown `k`.
pub type Columns = Vec<Vec<f64>>;

/// What the solver needs of a problem's linearisation `r(u + δ) ≈ r + J δ` at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// `JᵀJ`.
    pub jtj: DMatrix<f64>,
    /// `Jᵀr`.
    pub jtr: DVector<f64>,
    /// Number of residuals (for the white-noise standard errors).
    pub residuals: usize,
    /// Standard errors of the unknowns at the point, where the problem computes its own
    /// ([`LevenbergMarquardt::with_standard_errors`]).
    pub standard_errors: Option<Vec<f64>>,
}

/// A [`Residuals`] problem seen by argmin: `apply` evaluates the residuals and returns
/// their cost, `jacobian` differences them, reusing the residuals of the point itself
/// when they were just evaluated, with the columns spread over `threads`.
pub struct NumericProblem<'a, P: Residuals> {
    problem: &'a P,
    threads: usize,
    evaluations: &'a AtomicUsize,
    /// The last two evaluated points and their residuals (the accepted point and a
    /// rejected trial).
    recent: Mutex<Vec<(Vec<f64>, Vec<f64>)>>,
    standard_errors: Option<StandardErrors>,
}

impl<'a, P: Residuals> NumericProblem<'a, P> {
    /// Wrap `problem`, counting residual evaluations in `evaluations`.
    pub fn new(problem: &'a P, threads: usize, evaluations: &'a AtomicUsize) -> Self {
        Self {
            problem,
            threads: threads.max(1),
            evaluations,
            recent: Mutex::new(Vec::new()),
            standard_errors: None,
        }
    }

    /// Compute the standard errors of each linearisation with `se` (from its Jacobian
    /// columns and residuals).
    fn with_standard_errors(mut self, se: Option<StandardErrors>) -> Self {
        self.standard_errors = se;
        self
    }

    fn eval(&self, u: &[f64]) -> Option<Vec<f64>> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        self.problem.residuals(u)
    }
}

/// Residuals that stand for a model that could not be evaluated: one huge value.
fn failed() -> Vec<f64> {
    vec![f64::INFINITY]
}

impl<P: Residuals> Operator for NumericProblem<'_, P> {
    type Param = Vec<f64>;
    type Output = f64;

    fn apply(&self, u: &Self::Param) -> Result<Self::Output, Error> {
        let r = self.eval(u).unwrap_or_else(failed);
        let cost = half_squared_norm(&r);
        let mut recent = self.recent.lock().expect("cache lock");
        if recent.len() >= 2 {
            recent.remove(0);
        }
        recent.push((u.clone(), r));
        Ok(cost)
    }
}

impl<P: Residuals> Jacobian for NumericProblem<'_, P> {
    type Param = Vec<f64>;
    type Jacobian = Linearisation;

    fn jacobian(&self, u: &Self::Param) -> Result<Self::Jacobian, Error> {
        let (columns, base) = self.columns_and_residuals(u);
        let (jtj, jtr) = normal_matrix(&columns, &base);
        Ok(Linearisation {
            jtj,
            jtr,
            residuals: base.len(),
            standard_errors: self
                .standard_errors
                .as_ref()
                .and_then(|f| f(&columns, &base)),
        })
    }
}

impl<P: Residuals> NumericProblem<'_, P> {
    /// The Jacobian's columns at `u` by forward differences.
    pub fn columns(&self, u: &[f64]) -> Columns {
        self.columns_and_residuals(u).0
    }

    /// The Jacobian's columns at `u` and the residuals there.
    fn columns_and_residuals(&self, u: &[f64]) -> (Columns, Vec<f64>) {
        let cached = {
            let recent = self.recent.lock().expect("cache lock");
            recent.iter().find(|(p, _)| p == u).map(|(_, r)| r.clone())
        };
        let base = match cached {
            Some(r) => r,
            None => self.eval(u).unwrap_or_else(failed),
        };
        let column = |k: usize| -> Vec<f64> {
            let h = self.problem.step(u, k);
            let mut up = u.to_vec();
            up[k] += h;
            // Step into the other side if the model rejects this one.
            let (r, h) = match self.eval(&up) {
                Some(r) => (r, h),
                None => {
                    up[k] = u[k] - h;
                    (self.eval(&up).unwrap_or_else(failed), -h)
                }
            };
            if r.len() != base.len() {
                return vec![0.0; base.len()];
            }
            r.iter().zip(&base).map(|(a, b)| (a - b) / h).collect()
        };
        (spread(u.len(), self.threads, column), base)
    }
}

/// `f(0), …, f(n − 1)`, computed on up to `threads` threads (each taking every
/// `threads`-th index), in order.
pub fn spread<T: Send>(n: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = threads.min(n).max(1);
    if threads == 1 {
        return (0..n).map(f).collect();
    }
    let mut out: Vec<Option<T>> = (0..n).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let f = &f;
                scope.spawn(move || {
                    (t..n)
                        .step_by(threads)
                        .map(|k| (k, f(k)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, v) in h.join().expect("a worker thread panicked") {
                out[k] = Some(v);
            }
        }
    });
    out.into_iter().flatten().collect()
}

/// `½ ‖r‖²`, infinite for a failed evaluation.
pub fn half_squared_norm(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// `JᵀJ` and `Jᵀr` from Jacobian columns.
pub fn normal_matrix(j: &Columns, r: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let n = j.len();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    for p in 0..n {
        for q in p..n {
            let v: f64 = j[p].iter().zip(&j[q]).map(|(x, y)| x * y).sum();
            a[(p, q)] = v;
            a[(q, p)] = v;
        }
        g[p] = j[p].iter().zip(r).map(|(x, y)| x * y).sum();
    }
    (a, g)
}

/// Levenberg–Marquardt with Nielsen's damping update and Marquardt's scaling.
///
/// Converges when an accepted step lowers the cost by less than `ftol` relative, or
/// moves every unknown by less than `xtol` relative to its size (plus `xtol`), or when
/// the damping grows so large that no step is possible (a minimum to the accuracy of the
/// differences).
#[derive(Clone)]
pub struct LevenbergMarquardt {
    ftol: f64,
    xtol: f64,
    lambda: f64,
    nu: f64,
    /// The linearisation at the current point, until a step is accepted.
    normal: Option<Linearisation>,
    converged: bool,
    se_tol: Option<f64>,
    /// [`Self::stopping_at_rejected_steps_within_noise`].
    stop_at_rejected_within_noise: bool,
    /// Handed to the [`NumericProblem`] of [`minimise_with`], which computes them.
    standard_errors: Option<StandardErrors>,
}

/// Standard errors of the unknowns at a point, from the Jacobian columns and residuals
/// there; `None` where they cannot be computed.
pub type StandardErrors = Arc<dyn Fn(&Columns, &[f64]) -> Option<Vec<f64>> + Send + Sync>;

impl std::fmt::Debug for LevenbergMarquardt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LevenbergMarquardt")
            .field("ftol", &self.ftol)
            .field("xtol", &self.xtol)
            .field("lambda", &self.lambda)
            .field("nu", &self.nu)
            .field("converged", &self.converged)
            .field("se_tol", &self.se_tol)
            .field(
                "stop_at_rejected_within_noise",
                &self.stop_at_rejected_within_noise,
            )
            .field("standard_errors", &self.standard_errors.is_some())
            .finish_non_exhaustive()
    }
}

impl LevenbergMarquardt {
    /// A solver with relative cost tolerance `ftol` and step tolerance `xtol`.
    pub fn new(ftol: f64, xtol: f64) -> Self {
        Self {
            ftol,
            xtol,
            lambda: 1e-3,
            nu: 2.0,
            normal: None,
            converged: false,
            se_tol: None,
            stop_at_rejected_within_noise: false,
            standard_errors: None,
        }
    }

    /// Also converge when an accepted step moves every unknown by less than `tol` times
    /// its standard error `√(σ² (JᵀJ)⁻¹ₖₖ)`, `σ² = ‖r‖²/m` (white-noise form, which is
    /// never larger than an honest one for correlated residuals). For residuals that
    /// are rough in the unknowns at the scale of their noise (a simulated closed loop with
    /// switching friction), steps below that change nothing a statistic can see, and
    /// the relative cost decrease may never fall below `ftol`.
    pub fn with_standard_error_tolerance(mut self, tol: f64) -> Self {
        self.se_tol = Some(tol);
        self
    }

    /// With [`Self::with_standard_error_tolerance`], also converge when the cost rejects
    /// a step that small: no point within the noise of this one is seen to be better, the
    /// trust region has shrunk below what the cost resolves (the linearised model may
    /// still point further, from a Jacobian of differences that the roughness dominates),
    /// and raising the damping further would only spend the remaining iterations on
    /// rejected steps smaller still.
    pub fn stopping_at_rejected_steps_within_noise(mut self) -> Self {
        self.stop_at_rejected_within_noise = true;
        self
    }

    /// Measure the steps of [`Self::with_standard_error_tolerance`] in the standard
    /// errors that `se` computes from the Jacobian and residuals at each point where the
    /// Jacobian is taken (e.g. a sandwich for serially correlated residuals, whose
    /// standard errors can be many times the white-noise ones) instead of the white-noise
    /// form, which is used where `se` returns `None`.
    pub fn with_standard_errors(mut self, se: StandardErrors) -> Self {
        self.standard_errors = Some(se);
        self
    }

    /// Whether `step` is below `tol` standard errors at the point of `(a = JᵀJ, cost)`
    /// with `m` residuals.
    fn step_within_noise(
        step: &DVector<f64>,
        a: &DMatrix<f64>,
        cost: f64,
        m: usize,
        tol: f64,
    ) -> bool {
        let Some(inv) = crate::stats::scaled_cholesky_inverse(a) else {
            return false;
        };
        let sigma2 = 2.0 * cost / m.max(1) as f64;
        (0..a.nrows()).all(|k| step[k].abs() <= tol * (inv[(k, k)] * sigma2).sqrt())
    }
}

type LmState = IterState<Vec<f64>, (), (), (), (), f64>;

impl<O> Solver<O, LmState> for LevenbergMarquardt
where
    O: Operator<Param = Vec<f64>, Output = f64>
        + Jacobian<Param = Vec<f64>, Jacobian = Linearisation>,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let u = state
            .take_param()
            .ok_or_else(|| Error::msg("Levenberg-Marquardt needs a starting point"))?;
        let cost = problem.apply(&u)?;
        Ok((state.param(u).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let u = state.take_param().expect("param set in init");
        let cost = state.get_cost();
        if !cost.is_finite() {
            // Nowhere to go from a point the model cannot evaluate.
            self.converged = false;
            state = state.param(u).cost(cost);
            return Ok((
                state.terminate_with(TerminationReason::SolverExit("start not evaluable".into())),
                None,
            ));
        }
        if self.normal.is_none() {
            self.normal = Some(problem.jacobian(&u)?);
        }
        let lin = self.normal.clone().expect("just set");
        let (a, g) = (&lin.jtj, &lin.jtr);
        let n = u.len();
        let diag: Vec<f64> = (0..n).map(|k| a[(k, k)].max(1e-300)).collect();
        let mut damped = a.clone();
        for k in 0..n {
            damped[(k, k)] += self.lambda * diag[k];
        }
        let step = damped.cholesky().map(|c| -c.solve(g));
        let Some(step) = step else {
            self.lambda *= self.nu;
            self.nu *= 2.0;
            state = state.param(u).cost(cost);
            return Ok((state, None));
        };
        let trial: Vec<f64> = u.iter().zip(step.iter()).map(|(x, d)| x + d).collect();
        let cost_t = problem.apply(&trial)?;
        // Gain ratio: actual against predicted reduction of the linearised model.
        let predicted = -(step.dot(g) + 0.5 * step.dot(&(a * &step)));
        let rho = if predicted > 0.0 {
            (cost - cost_t) / predicted
        } else {
            -1.0
        };
        let (mut step, mut trial, mut cost_t) = (step, trial, cost_t);
        if rho > 1.2 && cost_t.is_finite() {
            // The cost fell faster than the linear model predicts: the Gauss–Newton
            // curvature overstates the true one along this step (large residuals). The
            // parabola through f(0), f'(0) and f(1) places the minimum further on; one
            // evaluation there often saves an iteration of `n + 1`.
            let slope = step.dot(g);
            let curvature = 2.0 * (cost_t - cost - slope);
            if curvature > 0.0 {
                let alpha = (-slope / curvature).min(4.0);
                if alpha > 1.2 {
                    let longer = &step * alpha;
                    let u_long: Vec<f64> =
                        u.iter().zip(longer.iter()).map(|(x, d)| x + d).collect();
                    let cost_long = problem.apply(&u_long)?;
                    if cost_long < cost_t {
                        (step, trial, cost_t) = (longer, u_long, cost_long);
                    }
                }
            }
        }
        let within_noise = self.se_tol.is_some_and(|t| match &lin.standard_errors {
            Some(se) if se.len() == n => (0..n).all(|k| step[k].abs() <= t * se[k]),
            _ => Self::step_within_noise(&step, a, cost, lin.residuals, t),
        });
        if rho > 0.0 && cost_t.is_finite() {
            let small_step = step
                .iter()
                .zip(&u)
                .all(|(d, x)| d.abs() <= self.xtol * (x.abs() + self.xtol));
            let small_gain = cost - cost_t <= self.ftol * cost;
            self.converged = small_step || small_gain || within_noise;
            self.lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
            self.nu = 2.0;
            self.normal = None;
            state = state.param(trial).cost(cost_t);
        } else {
            self.lambda *= self.nu;
            self.nu *= 2.0;
            // The damping has shrunk the step below what the differences resolve, or the
            // cost rejects a step within the noise
            // ([`Self::stopping_at_rejected_steps_within_noise`]).
            if self.lambda > 1e10 || (self.stop_at_rejected_within_noise && within_noise) {
                self.converged = true;
            }
            state = state.param(u).cost(cost);
        }
        Ok((state, None))
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        if self.converged {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

/// Where a run of [`minimise_with`] or [`minimise_operator`] ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The best point found.
    pub u: Vec<f64>,
    /// `½ ‖r‖²` there.
    pub cost: f64,
    /// Whether the solver met its tolerance (not the iteration limit).
    pub converged: bool,
    /// Iterations run.
    pub iterations: u64,
    /// The solver's message where it stopped with an error (then `u` is the start and
    /// the cost infinite).
    pub error: Option<String>,
}

/// Minimise `½ ‖r(u)‖²` from `u0` with `solver` (a [`LevenbergMarquardt`], e.g. with
/// [`LevenbergMarquardt::with_standard_error_tolerance`]), at most `iterations`
/// iterations, the Jacobian's columns on `threads` threads.
pub fn minimise_with<P: Residuals>(
    problem: &P,
    u0: Vec<f64>,
    solver: LevenbergMarquardt,
    iterations: u64,
    threads: usize,
    evaluations: &AtomicUsize,
) -> Minimum {
    let mut solver = solver;
    let operator = NumericProblem::new(problem, threads, evaluations)
        .with_standard_errors(solver.standard_errors.take());
    minimise_operator(operator, u0, solver, iterations)
}

/// [`minimise_with`] for a problem that computes its own cost and [`Linearisation`].
pub fn minimise_operator<O>(
    operator: O,
    u0: Vec<f64>,
    solver: LevenbergMarquardt,
    iterations: u64,
) -> Minimum
where
    O: Operator<Param = Vec<f64>, Output = f64>
        + Jacobian<Param = Vec<f64>, Jacobian = Linearisation>,
{
    let result = Executor::new(operator, solver)
        .configure(|s| s.param(u0.clone()).max_iters(iterations))
        .run();
    match result {
        Ok(mut res) => {
            let state = &mut res.state;
            let converged = matches!(
                state.get_termination_status(),
                TerminationStatus::Terminated(TerminationReason::SolverConverged)
            );
            let iterations = state.get_iter();
            let cost = state.get_cost();
            let u = state.take_param().unwrap_or(u0);
            Minimum {
                u,
                cost,
                converged,
                iterations,
                error: None,
            }
        }
        Err(e) => Minimum {
            u: u0,
            cost: f64::INFINITY,
            converged: false,
            iterations: 0,
            error: Some(scara_models::one_line(&e.to_string())),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as residuals: minimum 0 at (1, 1).
    struct Rosenbrock;
    impl Residuals for Rosenbrock {
        fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
            Some(vec![10.0 * (u[1] - u[0] * u[0]), 1.0 - u[0]])
        }
    }

    /// An exponential decay fitted to samples; rejects negative rates.
    struct Decay {
        t: Vec<f64>,
        y: Vec<f64>,
    }
    impl Residuals for Decay {
        fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
            (u[1] > 0.0).then(|| {
                self.t
                    .iter()
                    .zip(&self.y)
                    .map(|(t, y)| y - u[0] * (-u[1] * t).exp())
                    .collect()
            })
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum() {
        let evaluations = AtomicUsize::new(0);
        let solver = LevenbergMarquardt::new(1e-14, 1e-10);
        let m = minimise_with(&Rosenbrock, vec![-1.2, 1.0], solver, 200, 1, &evaluations);
        assert!(m.converged);
        assert!(
            (m.u[0] - 1.0).abs() < 1e-5 && (m.u[1] - 1.0).abs() < 1e-5,
            "{m:?}"
        );
        assert!(evaluations.load(Ordering::Relaxed) < 400);
    }

    #[test]
    fn fits_a_decay_on_two_threads_and_stays_where_the_model_is_valid() {
        let t: Vec<f64> = (0..50).map(|k| 0.1 * k as f64).collect();
        let y = t.iter().map(|t| 2.5 * (-0.7 * t).exp()).collect();
        let p = Decay { t, y };
        let evaluations = AtomicUsize::new(0);
        // A start far off, where a full Gauss–Newton step would go to a negative rate.
        let solver = LevenbergMarquardt::new(1e-15, 1e-12);
        let m = minimise_with(&p, vec![0.5, 4.0], solver, 100, 2, &evaluations);
        assert!(m.converged, "{m:?}");
        assert!(
            (m.u[0] - 2.5).abs() < 1e-6 && (m.u[1] - 0.7).abs() < 1e-6,
            "{m:?}"
        );
        assert!(m.cost < 1e-12);
    }

    #[test]
    fn steps_within_the_given_standard_errors_count_as_converged() {
        let t: Vec<f64> = (0..50).map(|k| 0.1 * k as f64).collect();
        let y = t.iter().map(|t| 2.5 * (-0.7 * t).exp()).collect();
        let p = Decay { t, y };
        let evaluations = AtomicUsize::new(0);
        // Standard errors far larger than any step: the first accepted step ends it,
        // where the white-noise ones (σ ≈ 0 on exact data) would not.
        let solver = LevenbergMarquardt::new(1e-15, 1e-12)
            .with_standard_error_tolerance(0.2)
            .with_standard_errors(Arc::new(|_: &Columns, _: &[f64]| Some(vec![1e3, 1e3])));
        let m = minimise_with(&p, vec![2.0, 0.8], solver, 100, 1, &evaluations);
        assert!(m.converged && m.iterations == 1, "{m:?}");
    }

    /// `½ ‖u − 1‖²`, except that every point but `start` costs 0.01 more: a cost whose
    /// roughness rejects every step from there, with standard errors `se`.
    struct RoughAway {
        start: Vec<f64>,
        se: f64,
    }
    impl Operator for RoughAway {
        type Param = Vec<f64>;
        type Output = f64;
        fn apply(&self, u: &Self::Param) -> Result<f64, Error> {
            let smooth: f64 = u.iter().map(|x| 0.5 * (x - 1.0).powi(2)).sum();
            Ok(smooth + if *u == self.start { 0.0 } else { 0.01 })
        }
    }
    impl Jacobian for RoughAway {
        type Param = Vec<f64>;
        type Jacobian = Linearisation;
        fn jacobian(&self, u: &Self::Param) -> Result<Linearisation, Error> {
            Ok(Linearisation {
                jtj: DMatrix::identity(2, 2),
                jtr: DVector::from_iterator(2, u.iter().map(|x| x - 1.0)),
                residuals: 2,
                standard_errors: Some(vec![self.se; 2]),
            })
        }
    }

    #[test]
    fn a_rejected_step_within_the_standard_errors_counts_as_converged() {
        let start = vec![1.02, 0.98];
        let solver = || {
            LevenbergMarquardt::new(1e-15, 1e-12)
                .with_standard_error_tolerance(0.2)
                .stopping_at_rejected_steps_within_noise()
        };
        // The step to the minimum is 0.1 standard errors: its rejection ends the search
        // at the start, where the damping alone would have spent every iteration.
        let near = RoughAway {
            start: start.clone(),
            se: 0.2,
        };
        let m = minimise_operator(near, start.clone(), solver(), 5);
        assert!(m.converged && m.iterations == 1 && m.u == start, "{m:?}");
        // Two standard errors: rejected steps that large leave it unconverged.
        let far = RoughAway {
            start: start.clone(),
            se: 0.01,
        };
        let m = minimise_operator(far, start.clone(), solver(), 3);
        assert!(!m.converged && m.iterations == 3 && m.u == start, "{m:?}");
        // Nor without being asked to.
        let near = RoughAway {
            start: start.clone(),
            se: 0.2,
        };
        let plain = LevenbergMarquardt::new(1e-15, 1e-12).with_standard_error_tolerance(0.2);
        let m = minimise_operator(near, start.clone(), plain, 5);
        assert!(!m.converged && m.iterations == 5, "{m:?}");
    }

    /// A cost anyone can evaluate, with a Jacobian nobody can.
    struct NoJacobian;
    impl Operator for NoJacobian {
        type Param = Vec<f64>;
        type Output = f64;
        fn apply(&self, u: &Self::Param) -> Result<f64, Error> {
            Ok(u.iter().map(|x| x * x).sum())
        }
    }
    impl Jacobian for NoJacobian {
        type Param = Vec<f64>;
        type Jacobian = Linearisation;
        fn jacobian(&self, _: &Self::Param) -> Result<Linearisation, Error> {
            Err(Error::msg("no Jacobian\n  here"))
        }
    }

    #[test]
    fn a_solver_error_is_kept_with_its_message_not_dropped() {
        let m = minimise_operator(
            NoJacobian,
            vec![1.0, 2.0],
            LevenbergMarquardt::new(1e-9, 1e-9),
            10,
        );
        assert!(!m.converged && m.cost.is_infinite(), "{m:?}");
        assert_eq!(m.u, vec![1.0, 2.0]);
        assert_eq!(m.error.as_deref(), Some("no Jacobian here"));
    }
}
