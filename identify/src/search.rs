//! The outer search of the separable fit over the nonlinear parameters `ωs, d, c, l`:
//! several starts (the projected cost has local minima), the best polished to
//! convergence, then rounds of robust (Huber) reweighting, each searched again.
//!
//! The search variable `u` holds each nonlinear parameter through its transform of the
//! parameter table (`ln ωs`) and folds the non-negative ones to `|·|` (and `l` into
//! `[0, L_UPPER]`), so that the search needs no bounds: `ωs > 0`, `d, c ≥ 0`,
//! `0 ≤ l ≤ 2` hold by construction.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use argmin::core::{
    CostFunction, Executor, Jacobian, Operator, State, TerminationReason, TerminationStatus,
};
use argmin::solver::neldermead::NelderMead;

use crate::dataset::{Dataset, FusedFailure, Solved};
use crate::fit::{FitSettings, Progress};
use crate::lm;
use crate::params::{nonlinear_parameters, Bound, Estimate, Slot, Transform, NN};
use crate::regressor::NonlinearParams;

/// How the outer search over `ωs, d, c, l` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OuterSearch {
    /// Levenberg–Marquardt on the projected residual (variable projection: the linear
    /// parameters are re-solved at every evaluation), its Jacobian by forward
    /// differences: five residual evaluations per iteration.
    #[default]
    LevenbergMarquardt,
    /// Nelder–Mead on the projected cost: no derivatives, many more evaluations. Kept
    /// for comparison.
    NelderMead,
}

/// Starting points spread over plausible `ωs` (0.01–0.1 rad/s), `d + c`, `|d − c|` and `l`.
pub fn default_starts() -> Vec<NonlinearParams> {
    [
        [0.03, 1.0, 2.0, 0.2],
        [0.08, 0.5, 1.5, 0.5],
        [0.015, 1.5, 3.5, 0.1],
        [0.05, 2.0, 2.5, 0.3],
    ]
    .into_iter()
    .map(NonlinearParams::from_array)
    .collect()
}

/// Range of a log-searched variable: keeps `exp` finite and `ωs` within 6e-6 to 20 rad/s.
const LOG_RANGE: (f64, f64) = (-12.0, 3.0);

/// The nonlinear parameters at search variable `u`.
fn decode(u: &[f64]) -> NonlinearParams {
    let mut p = [0.0; NN];
    for (k, spec) in nonlinear_parameters().iter().enumerate() {
        p[k] = match (spec.transform, spec.bound) {
            (Transform::Log, _) => Transform::Log.inverse(u[k].clamp(LOG_RANGE.0, LOG_RANGE.1)),
            (Transform::Identity, Bound::NonNegative) => u[k].abs(),
            (Transform::Identity, Bound::AtMost(upper)) => fold(u[k], upper),
            (Transform::Identity, _) => u[k],
        };
    }
    NonlinearParams::from_array(p)
}

/// `u` folded into `[0, upper]` by reflection at both ends (a triangle wave of period
/// `2 upper`): continuous, the identity inside, so the search needs no bound.
fn fold(u: f64, upper: f64) -> f64 {
    let period = 2.0 * upper;
    let r = u.abs() % period;
    if r <= upper {
        r
    } else {
        period - r
    }
}

/// The search variable of `p`.
fn encode(p: &NonlinearParams) -> Vec<f64> {
    nonlinear_parameters()
        .iter()
        .zip(p.to_array())
        .map(|(spec, v)| spec.transform.forward(v))
        .collect()
}

/// Nelder–Mead's initial simplex steps in the search variable, from the parameter table.
fn simplex_steps() -> [f64; NN] {
    nonlinear_parameters().map(|spec| match spec.slot {
        Slot::Nonlinear { simplex_step, .. } => simplex_step,
        Slot::Linear { .. } => unreachable!("a nonlinear row"),
    })
}

/// The outer problem for Nelder–Mead: cost of the nonlinear parameters after the linear
/// ones are solved.
struct OuterProblem<'a> {
    data: &'a Dataset,
    evaluations: &'a AtomicUsize,
}

impl CostFunction for OuterProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> Result<Self::Output, argmin::core::Error> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let s = self.data.solve_linear(&decode(u));
        // Relative cost, so that the tolerance means the same for any torque scale. A
        // failed QP counts as the worst cost, steering the search away.
        Ok(if s.failure.is_some() {
            1.0
        } else {
            s.rss / self.data.weighted_yy()
        })
    }
}

/// The projected residual `r(u)` as the Levenberg–Marquardt solver sees it: its cost
/// `½ ‖r‖²`, and `JᵀJ`, `Jᵀr` of forward differences, each accumulated in a sweep over
/// the data (the residuals themselves are never stored: a long log has millions).
///
/// On short data every point is evaluated with its forward-difference neighbours, in one
/// sweep of the products of the five points' friction columns from which the linear
/// solutions, the cost and the linearisation all follow ([`Dataset::fused_linearisation`]).
/// The solver asks for the linearisation at nearly every point whose cost it takes, and
/// the friction columns are the expensive part of a sweep, so computing the neighbours'
/// with the point's (sharing the Gaussians they share) costs less than two more sweeps
/// later. On a long log a point's cost is one sweep of it alone (trial points are often
/// rejected), and its linearisation, where asked for, one more sweep of those products.
///
/// The evaluations counted, and the differences taken, are those of a [`lm::Residuals`]
/// problem under [`lm::NumericProblem`]: one per cost, one per column of the Jacobian
/// when it is asked for (two where the first step's linear problem fails and the column
/// is taken on the other side; a zero column where both fail).
struct ProjectedProblem<'a> {
    data: &'a Dataset,
    evaluations: &'a AtomicUsize,
    /// The last two points evaluated.
    recent: Mutex<Vec<(Vec<f64>, Evaluated)>>,
}

/// A point evaluated with its neighbours.
#[derive(Clone)]
struct Evaluated {
    /// `½ ‖r‖²`, infinite where the linear problem fails.
    cost: f64,
    /// The linearisation, where the cost is finite.
    linearisation: Option<lm::Linearisation>,
    /// Evaluations of the neighbours, as a forward-difference Jacobian counts them.
    neighbour_evaluations: usize,
    /// The point and its linear solution, where the cost is finite.
    base: Option<Solved>,
}

impl<'a> ProjectedProblem<'a> {
    fn new(data: &'a Dataset, evaluations: &'a AtomicUsize) -> Self {
        Self {
            data,
            evaluations,
            recent: Mutex::new(Vec::new()),
        }
    }

    /// Forward-difference step of unknown `k` at `u`.
    fn step(u: &[f64], k: usize) -> f64 {
        1e-6 * u[k].abs().max(0.1)
    }

    /// Linear solutions at `points`, in one sweep (of parallel chunks where the data sweep
    /// so), with a table of their friction columns where one is asked for.
    fn solve_all(
        &self,
        points: &[NonlinearParams; 1 + NN],
        table: Option<&mut Vec<[f64; 4 * (1 + NN)]>>,
    ) -> Vec<Option<Solved>> {
        let solved = self
            .data
            .solve_linear_at::<{ 1 + NN }, { 4 * (1 + NN) }>(points, table);
        points
            .iter()
            .zip(solved)
            .map(|(p, s)| s.failure.is_none().then_some((*p, s.x)))
            .collect()
    }

    /// The cost at `u` and its linearisation: from one sweep of the products of the
    /// five points' friction columns ([`Dataset::fused_linearisation`]), or, where a
    /// neighbour's linear problem fails there, from the five points' linear solutions
    /// (with a table of their friction columns on short data) and a side stepped.
    fn evaluate(&self, u: &[f64]) -> Evaluated {
        let (points, steps) = Self::points(u);
        let failed = Evaluated {
            cost: f64::INFINITY,
            linearisation: None,
            neighbour_evaluations: NN,
            base: None,
        };
        match self.data.fused_linearisation(None, &points, steps) {
            Ok(f) => {
                let cost = 0.5 * f.rss / self.data.weighted_yy();
                return self.with_linearisation(f.base, cost, f.jtj, f.jtr, NN);
            }
            Err(FusedFailure::Base) => return failed,
            Err(FusedFailure::Neighbour) => {}
        }
        // Short data keep the friction columns of this sweep for the next one.
        let mut table = self.data.tabulates(4 * (1 + NN)).then(Vec::new);
        let solved = self.solve_all(&points, table.as_mut());
        let Some(base) = solved[0] else {
            return failed;
        };
        let neighbours: [Option<Solved>; NN] = std::array::from_fn(|k| solved[1 + k]);
        self.linearised(u, base, steps, neighbours, table.as_deref())
    }

    /// The step of each unknown at `u`, and the points of the base and its forward
    /// neighbours.
    fn points(u: &[f64]) -> ([NonlinearParams; 1 + NN], [f64; NN]) {
        let mut points = [decode(u); 1 + NN];
        let mut steps = [0.0; NN];
        for k in 0..NN {
            steps[k] = Self::step(u, k);
            let mut up = u.to_vec();
            up[k] += steps[k];
            points[1 + k] = decode(&up);
        }
        (points, steps)
    }

    /// The cost at `u` alone, from its linear solution (a sweep of one point): on a
    /// long log, where the solver's trial points are often not linearised (a rejected
    /// step, the last one), and the neighbours cost four points more.
    fn cost_only(&self, u: &[f64]) -> Evaluated {
        let p = decode(u);
        let s = self.data.solve_linear(&p);
        let ok = s.failure.is_none();
        Evaluated {
            cost: if ok {
                0.5 * s.rss / self.data.weighted_yy()
            } else {
                f64::INFINITY
            },
            linearisation: None,
            neighbour_evaluations: NN,
            base: ok.then_some((p, s.x)),
        }
    }

    /// [`Self::evaluate`] at `u` whose linear solution `base` and `cost` are known (a long
    /// log's point evaluated for its cost alone): the neighbours and the linearisation in
    /// one sweep ([`Dataset::fused_linearisation`]), or, where a neighbour's linear
    /// problem fails there, the neighbours' in one sweep, then the linearisation with a
    /// side stepped.
    fn linearise(&self, u: &[f64], base: Option<Solved>, cost: f64) -> Evaluated {
        let Some(base) = base else {
            return self.evaluate(u);
        };
        let (points, steps) = Self::points(u);
        if let Ok(f) = self.data.fused_linearisation(Some(&base), &points, steps) {
            return self.with_linearisation(base, cost, f.jtj, f.jtr, NN);
        }
        let four: [NonlinearParams; NN] = std::array::from_fn(|k| points[1 + k]);
        let solved = self.data.solve_linear_at::<NN, { 4 * NN }>(&four, None);
        let neighbours: [Option<Solved>; NN] = std::array::from_fn(|k| {
            solved[k]
                .failure
                .is_none()
                .then_some((four[k], solved[k].x))
        });
        self.linearised(u, base, steps, neighbours, None)
    }

    /// The linearisation at `u` from the linear solutions at its base and neighbours
    /// (`None` where the linear problem fails; the neighbour is then taken on the other
    /// side), `table` the friction columns of the sweep that solved them, if kept.
    fn linearised(
        &self,
        u: &[f64],
        base: Solved,
        steps: [f64; NN],
        neighbours: [Option<Solved>; NN],
        table: Option<&[[f64; 4 * (1 + NN)]]>,
    ) -> Evaluated {
        let solved = neighbours;
        let mut neighbour_evaluations = NN;
        let columns: [Option<(Solved, f64)>; NN] = std::array::from_fn(|k| match solved[k] {
            Some(s) => Some((s, steps[k])),
            None => {
                // Step into the other side if the linear problem fails on this one.
                neighbour_evaluations += 1;
                let mut down = u.to_vec();
                down[k] -= steps[k];
                let p = decode(&down);
                let s = self.data.solve_linear(&p);
                s.failure.is_none().then_some(((p, s.x), -steps[k]))
            }
        });
        // A neighbour taken on the other side is not in the table.
        let forward = columns
            .iter()
            .zip(&steps)
            .all(|(c, h)| c.as_ref().is_none_or(|(_, step)| step == h));
        let table = table.filter(|_| forward);
        let (cost, jtj, jtr) = self.data.projected_linearisation(&base, &columns, table);
        self.with_linearisation(base, cost, jtj, jtr, neighbour_evaluations)
    }

    /// The evaluation of `base` at `cost` with its linearisation `JᵀJ`, `Jᵀr`, for which
    /// the neighbours took `neighbour_evaluations`.
    fn with_linearisation(
        &self,
        base: Solved,
        cost: f64,
        jtj: nalgebra::DMatrix<f64>,
        jtr: nalgebra::DVector<f64>,
        neighbour_evaluations: usize,
    ) -> Evaluated {
        Evaluated {
            cost,
            linearisation: Some(lm::Linearisation {
                jtj,
                jtr,
                residuals: self.data.residual_count(),
                standard_errors: None,
            }),
            neighbour_evaluations,
            base: Some(base),
        }
    }

    /// The evaluation at `u`, from the cache where it was just made.
    fn evaluated(&self, u: &[f64]) -> Option<Evaluated> {
        let recent = self.recent.lock().expect("cache lock");
        recent.iter().find(|(p, _)| p == u).map(|(_, e)| e.clone())
    }
}

impl Operator for ProjectedProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn apply(&self, u: &Self::Param) -> Result<Self::Output, argmin::core::Error> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let e = if self.data.chunked() {
            self.cost_only(u)
        } else {
            self.evaluate(u)
        };
        let cost = e.cost;
        let mut recent = self.recent.lock().expect("cache lock");
        if recent.len() >= 2 {
            recent.remove(0);
        }
        recent.push((u.clone(), e));
        Ok(cost)
    }
}

impl Jacobian for ProjectedProblem<'_> {
    type Param = Vec<f64>;
    type Jacobian = lm::Linearisation;

    fn jacobian(&self, u: &Self::Param) -> Result<Self::Jacobian, argmin::core::Error> {
        let e = match self.evaluated(u) {
            Some(e) if e.linearisation.is_some() || !e.cost.is_finite() => e,
            // Evaluated for its cost alone (a long log): the neighbours now.
            Some(e) => self.linearise(u, e.base, e.cost),
            None => {
                self.evaluations.fetch_add(1, Ordering::Relaxed);
                self.evaluate(u)
            }
        };
        self.evaluations
            .fetch_add(e.neighbour_evaluations, Ordering::Relaxed);
        e.linearisation
            .ok_or_else(|| argmin::core::Error::msg("Jacobian at a point that cannot be evaluated"))
    }
}

/// Result of one run of the outer search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchRun {
    /// Where it started.
    pub start: NonlinearParams,
    /// Where it ended.
    pub end: NonlinearParams,
    /// Relative cost `RSS / Σ y²` at the end.
    pub cost: f64,
    /// Whether the search met its tolerance.
    pub converged: bool,
    /// The solver's message where the search stopped with an error (then `end` is the
    /// start and the cost infinite).
    pub error: Option<String>,
}

/// Where the outer search ended.
pub(crate) struct SearchOutcome {
    /// The multi-start runs, in the order of the starts.
    pub runs: Vec<SearchRun>,
    /// The nonlinear parameters found (before the `c ≥ d` convention).
    pub end: NonlinearParams,
    /// Whether the last search met its tolerance.
    pub converged: bool,
    /// The error the search that gave `end` stopped with, if it did.
    pub error: Option<String>,
}

/// One outer search on fixed data and settings, counting cost evaluations.
struct Search<'a> {
    data: &'a Dataset,
    settings: &'a FitSettings,
    evaluations: &'a AtomicUsize,
}

impl Search<'_> {
    /// One run from `start` of at most `iterations`; `step` is Nelder–Mead's initial
    /// simplex.
    fn run(&self, start: &NonlinearParams, step: [f64; NN], iterations: u64) -> SearchRun {
        match self.settings.outer {
            OuterSearch::NelderMead => self.nelder_mead(start, step, iterations),
            OuterSearch::LevenbergMarquardt => {
                let m = lm::minimise_operator(
                    ProjectedProblem::new(self.data, self.evaluations),
                    encode(start),
                    lm::LevenbergMarquardt::new(self.settings.tolerance, 1e-5),
                    iterations,
                );
                SearchRun {
                    start: *start,
                    end: decode(&m.u),
                    cost: 2.0 * m.cost,
                    converged: m.converged,
                    error: m.error,
                }
            }
        }
    }

    fn nelder_mead(&self, start: &NonlinearParams, step: [f64; NN], iterations: u64) -> SearchRun {
        let u0 = encode(start);
        let mut simplex = vec![u0.clone()];
        for k in 0..NN {
            let mut u = u0.clone();
            u[k] += step[k];
            simplex.push(u);
        }
        let problem = OuterProblem {
            data: self.data,
            evaluations: self.evaluations,
        };
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(self.settings.tolerance)
            .expect("a positive tolerance is valid");
        let result = Executor::new(problem, solver)
            .configure(|state| state.max_iters(iterations))
            .run();
        match result {
            Ok(r) => {
                let state = r.state();
                let best = state.get_best_param().cloned().unwrap_or(u0);
                SearchRun {
                    start: *start,
                    end: decode(&best),
                    cost: state.get_best_cost(),
                    converged: matches!(
                        state.get_termination_status(),
                        TerminationStatus::Terminated(TerminationReason::SolverConverged)
                    ),
                    error: None,
                }
            }
            Err(e) => SearchRun {
                start: *start,
                end: *start,
                cost: f64::INFINITY,
                converged: false,
                error: Some(scara_models::one_line(&e.to_string())),
            },
        }
    }
}

/// Search `data` from every start of `settings` (in parallel), polish the best, then
/// reweight robustly and search again for each robust round; counts cost evaluations in
/// `evaluations`. Leaves the last round's weights in `data`.
pub(crate) fn multi_start(
    data: &mut Dataset,
    settings: &FitSettings,
    progress: Progress,
    evaluations: &AtomicUsize,
) -> SearchOutcome {
    let step = simplex_steps();
    let starts = &settings.starts;
    let done = AtomicUsize::new(0);
    let threads = settings.threads.clamp(1, starts.len());
    let mut runs: Vec<Option<SearchRun>> = vec![None; starts.len()];
    {
        let search = Search {
            data,
            settings,
            evaluations,
        };
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    let (search, done) = (&search, &done);
                    scope.spawn(move || {
                        (t..starts.len())
                            .step_by(threads)
                            .map(|k| {
                                let run = search.run(&starts[k], step, settings.search_iterations);
                                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                                progress("search", finished as f64 / starts.len() as f64);
                                (k, run)
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for h in handles {
                for (k, run) in h.join().expect("a search thread panicked") {
                    runs[k] = Some(run);
                }
            }
        });
    }
    let runs: Vec<SearchRun> = runs.into_iter().flatten().collect();
    let best = runs
        .iter()
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .expect("at least one start")
        .clone();
    let small = step.map(|s| 0.1 * s);
    // The starts ran a few iterations each, enough to tell their basins apart; the best
    // goes on to convergence (Levenberg–Marquardt from where it stopped, Nelder–Mead
    // from a fresh, small simplex).
    let mut polished = best.clone();
    if !best.converged || settings.outer == OuterSearch::NelderMead {
        progress("polish", 0.0);
        polished = Search {
            data,
            settings,
            evaluations,
        }
        .run(&best.end, small, settings.polish_iterations);
    }
    let (mut end, mut error) = if polished.cost <= best.cost {
        (polished.end, polished.error.clone())
    } else {
        (best.end, best.error.clone())
    };
    for round in 0..settings.robust_rounds {
        progress("robust", round as f64 / settings.robust_rounds as f64);
        let current = Estimate {
            linear: data.solve_linear(&end).x,
            nonlinear: end,
        };
        data.reweight(&current, settings.huber_k);
        polished = Search {
            data,
            settings,
            evaluations,
        }
        .run(&end, small, settings.polish_iterations);
        end = polished.end;
        error = polished.error.clone();
    }
    SearchOutcome {
        runs,
        end,
        converged: polished.converged,
        error,
    }
}
