//! The separable (variable projection) fit of MODEL.md section 5, and its statistics.
//!
//! For given nonlinear friction parameters `ωs, d, c, l`, the torque is linear in the
//! nine parameters `m1, m2, m4, fc1, fs1, fv1, fc2, fs2, fv2`; they are solved exactly as a
//! bounded least-squares problem (`m ≥ 0`, `fs ≥ fc ≥ 0`, `fv ≥ 0`, clarabel where the
//! bounds are active). A Levenberg–Marquardt search (an argmin solver, [`crate::lm`]) on
//! the projected residual, from several starts since the cost has local minima, finds
//! the four nonlinear parameters; its Jacobian is a forward difference, four extra
//! evaluations of the projected residual per iteration.
//!
//! Preprocessing: positions are low-pass filtered forwards and backwards (zero phase) and
//! differentiated twice; the measured torque and every regressor column then pass through
//! one more zero-phase low-pass filter (parallel filtering), so that the friction steps
//! that no filtered acceleration can follow hurt measured and predicted torque alike;
//! filter edges are trimmed.

use std::sync::atomic::{AtomicUsize, Ordering};

use argmin::core::{CostFunction, Executor, State, TerminationReason, TerminationStatus};
use argmin::solver::neldermead::NelderMead;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector2};
use scara_models::friction::FrictionSample;
use scara_models::{GaussianForm, RobotParams, SignFunction};

use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::lm::{self, Residuals};
use crate::log::ExperimentLog;
use crate::refine::{refine, RefineSettings, Refinement};
use crate::regressor::{MassRegressor, NonlinearParams};

/// Number of linearly entering parameters.
const NL: usize = 9;
/// Number of parameters in all.
pub const NP: usize = 13;

/// Parameter names in the order of reports and of the fitted file (MODEL.md names).
pub const PARAM_NAMES: [&str; NP] = [
    "m1", "m2", "m4", "fc1", "fc2", "fs1", "fs2", "fv1", "fv2", "ws", "d", "c", "l",
];

/// Units of [`PARAM_NAMES`].
pub const PARAM_UNITS: [&str; NP] = [
    "kg",
    "kg",
    "kg",
    "N·m",
    "N·m",
    "N·m",
    "N·m",
    "N·m·s/rad",
    "N·m·s/rad",
    "rad/s",
    "",
    "",
    "",
];

/// Index in the linear vector `[m1, m2, m4, fc1, fs1, fv1, fc2, fs2, fv2]` of each of the
/// first nine report names.
const LINEAR_SLOT: [usize; NL] = [0, 1, 2, 3, 6, 4, 7, 5, 8];

/// Settings of the preprocessing, the search and the statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSettings {
    /// Cut-off of the zero-phase filter on positions before differentiation (Hz).
    pub position_cutoff: f64,
    /// Cut-off of the parallel filter on measured and predicted torque (Hz).
    pub torque_cutoff: f64,
    /// Butterworth order of both filters (even).
    pub filter_order: usize,
    /// Seconds trimmed at each end of a log; `None`: two periods of the lower cut-off.
    pub trim: Option<f64>,
    /// Sign function of the friction model; the model crate's default unless the fitted
    /// parameters are meant for another.
    pub sign: SignFunction,
    /// Starting points of the outer search.
    pub starts: Vec<NonlinearParams>,
    /// The outer search's method.
    pub outer: OuterSearch,
    /// Iterations of the outer search from each start.
    pub search_iterations: u64,
    /// Iterations polishing the best start (Nelder–Mead) and of each robust round.
    pub polish_iterations: u64,
    /// Convergence: for Levenberg–Marquardt, the relative cost decrease of a step below
    /// which it stops; for Nelder–Mead, the standard deviation of the simplex's relative
    /// costs.
    pub tolerance: f64,
    /// Block length of the batch-means covariance estimate (s): residuals are strongly
    /// correlated after filtering, so sums over blocks much longer than the correlation
    /// time are treated as independent.
    pub covariance_block: f64,
    /// Threads for the multi-start search.
    pub threads: usize,
    /// Time constant of the first-order filter through which the friction model's
    /// Gaussian term reads the acceleration (s): the model crate's plant reads a filtered
    /// acceleration `a_f` (MODEL.md section 1), so the regressor does too. `None` uses
    /// the estimated acceleration directly.
    pub accel_filter_tau: Option<f64>,
    /// Rounds of robust (Huber) reweighting after the first fit. Closed-loop stick–slip
    /// at reversals leaves short bursts of residual that no inverse-dynamics model
    /// follows, even at the true parameters; down-weighting them keeps them from biasing
    /// the masses.
    pub robust_rounds: usize,
    /// Huber threshold in robust standard deviations of the residual.
    pub huber_k: f64,
    /// Refine the separable estimate by output error ([`crate::refine`]) with these
    /// settings; `None` (the default) stops at the separable fit.
    pub refine: Option<RefineSettings>,
    /// The logged torque at `t_k` was held until `t_{k+1}` (a drive's zero-order hold),
    /// so the motion around `t_k` answers to `(τ_{k−1} + τ_k)/2`, not to `τ_k`; without
    /// this half-sample shift the masses come out biased by several per cent.
    pub zero_order_hold: bool,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            position_cutoff: 25.0,
            torque_cutoff: 8.0,
            filter_order: 4,
            trim: None,
            sign: SignFunction::default(),
            starts: default_starts(),
            outer: OuterSearch::LevenbergMarquardt,
            search_iterations: 4,
            polish_iterations: 60,
            tolerance: 1e-6,
            covariance_block: 0.5,
            threads: 2,
            accel_filter_tau: Some(scara_models::Plant::default().accel_filter_tau),
            robust_rounds: 2,
            huber_k: 1.345,
            refine: None,
            zero_order_hold: true,
        }
    }
}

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

impl FitSettings {
    /// These settings with the outer search by Nelder–Mead and the iteration limits and
    /// tolerance it was tuned with (80 iterations from each start, 300 polishing, simplex
    /// tolerance 1e-9): the method before Levenberg–Marquardt, for comparisons.
    pub fn with_nelder_mead(self) -> Self {
        Self {
            outer: OuterSearch::NelderMead,
            search_iterations: 80,
            polish_iterations: 300,
            tolerance: 1e-9,
            ..self
        }
    }

    fn validate(&self) -> Result<(), IdentifyError> {
        if self.starts.is_empty() {
            return Err(IdentifyError::setting(
                "starts",
                "at least one starting point needed",
            ));
        }
        for s in &self.starts {
            let finite = s.to_array().iter().all(|v| v.is_finite());
            if !(finite && s.ws > 0.0 && s.d >= 0.0 && s.c >= 0.0 && s.l >= 0.0) {
                return Err(IdentifyError::setting(
                    "starts",
                    "ωs > 0 and d, c, l ≥ 0 needed",
                ));
            }
        }
        if let Some(t) = self.trim {
            if !(t.is_finite() && t >= 0.0) {
                return Err(IdentifyError::setting("trim", "must be zero or positive"));
            }
        }
        if !(self.covariance_block.is_finite() && self.covariance_block > 0.0) {
            return Err(IdentifyError::setting(
                "covariance block",
                "must be positive",
            ));
        }
        if let Some(t) = self.accel_filter_tau {
            if !(t.is_finite() && t > 0.0) {
                return Err(IdentifyError::setting(
                    "acceleration filter",
                    "must be positive",
                ));
            }
        }
        if !(self.huber_k.is_finite() && self.huber_k > 0.0) {
            return Err(IdentifyError::setting(
                "Huber threshold",
                "must be positive",
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(IdentifyError::setting("tolerance", "must be positive"));
        }
        Ok(())
    }
}

/// A full parameter estimate: the nine linear parameters and the four nonlinear ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// `[m1, m2, m4, fc1, fs1, fv1, fc2, fs2, fv2]` (kg, N·m, N·m, N·m·s/rad).
    pub linear: [f64; NL],
    /// `ωs, d, c, l`.
    pub nonlinear: NonlinearParams,
}

impl Estimate {
    /// The parameters of a robot description.
    pub fn of(robot: &RobotParams) -> Self {
        let f = &robot.friction;
        Self {
            linear: [
                robot.m1, robot.m2, robot.m4, f.fc1, f.fs1, f.fv1, f.fc2, f.fs2, f.fv2,
            ],
            nonlinear: NonlinearParams::of(robot),
        }
    }

    /// The values in the order of [`PARAM_NAMES`].
    pub fn values(&self) -> [f64; NP] {
        let mut v = [0.0; NP];
        for (k, slot) in LINEAR_SLOT.iter().enumerate() {
            v[k] = self.linear[*slot];
        }
        v[NL..].copy_from_slice(&self.nonlinear.to_array());
        v
    }

    /// `robot` with these values in place of its own.
    pub fn apply(&self, robot: &RobotParams) -> RobotParams {
        let mut r = *robot;
        let x = &self.linear;
        (r.m1, r.m2, r.m4) = (x[0], x[1], x[2]);
        let f = &mut r.friction;
        (f.fc1, f.fs1, f.fv1, f.fc2, f.fs2, f.fv2) = (x[3], x[4], x[5], x[6], x[7], x[8]);
        let p = self.nonlinear;
        (f.ws, f.d, f.c, f.l) = (p.ws, p.d, p.c, p.l);
        r
    }
}

/// One log after preprocessing.
#[derive(Debug, Clone)]
struct PreparedLog {
    file: String,
    /// What the friction regressor reads at each sample of the whole log, both joints.
    friction: Vec<[FrictionSample; 2]>,
    /// Kept samples `lo..hi`.
    lo: usize,
    hi: usize,
    dt: f64,
    torque_filter: LowPass,
    /// Times of the kept samples (s).
    time: Vec<f64>,
}

/// Logs preprocessed for fitting: filtered, differentiated, regressor columns that do
/// not depend on the nonlinear parameters computed and filtered, edges trimmed. The
/// problem data of the fit; solvers are separate.
#[derive(Debug, Clone)]
pub struct Dataset {
    logs: Vec<PreparedLog>,
    /// Kept samples per joint, all logs together.
    n: usize,
    /// Form of the Gaussian reversal term of the regressor.
    gaussian: GaussianForm,
    /// Filtered measured torque (N·m).
    tau: [Vec<f64>; 2],
    /// Filtered measured torque less the filtered torque of the known inertias (N·m).
    y: [Vec<f64>; 2],
    /// Filtered mass columns (N·m/kg).
    mass: [[Vec<f64>; 3]; 2],
    /// Filtered viscous column: the velocity (rad/s).
    viscous: [Vec<f64>; 2],
    /// Row weights of the (robust) least squares, per joint, and their square roots.
    w: [Vec<f64>; 2],
    sqrt_w: [Vec<f64>; 2],
    /// Weighted Gram matrix of `[Y_m1, Y_m2, Y_m4, v]` per joint, and products with `y`.
    fixed_gram: [[[f64; 4]; 4]; 2],
    fixed_h: [[f64; 4]; 2],
    yy: f64,
}

/// The parallel-filtered friction columns `φc, φs` of both joints for some `ωs, d, c, l`.
struct FrictionColumns {
    phi_c: [Vec<f64>; 2],
    phi_s: [Vec<f64>; 2],
}

/// What the bounded linear least-squares step returned.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LinearSolution {
    x: [f64; NL],
    /// Residual sum of squares (N·m²).
    rss: f64,
    /// `None` if solved; otherwise clarabel's status.
    failure: Option<SolverStatus>,
}

impl Dataset {
    /// Preprocess `logs` for the robot geometry and CAD inertias of `robot`.
    pub fn prepare(
        logs: &[ExperimentLog],
        robot: &RobotParams,
        settings: &FitSettings,
    ) -> Result<Self, IdentifyError> {
        settings.validate()?;
        if logs.is_empty() {
            return Err(IdentifyError::setting("logs", "at least one log needed"));
        }
        robot.validate()?;
        let regressor = MassRegressor::new(robot);
        let mut data = Dataset {
            logs: Vec::new(),
            n: 0,
            gaussian: robot.friction.gaussian,
            tau: Default::default(),
            y: Default::default(),
            mass: Default::default(),
            viscous: Default::default(),
            fixed_gram: [[[0.0; 4]; 4]; 2],
            fixed_h: [[0.0; 4]; 2],
            yy: 0.0,
            w: Default::default(),
            sqrt_w: Default::default(),
        };
        for log in logs {
            let dt = log.sample_period();
            let rate = 1.0 / dt;
            let order = settings.filter_order;
            let position_filter = LowPass::butterworth(order, settings.position_cutoff, rate)?;
            let torque_filter = LowPass::butterworth(order, settings.torque_cutoff, rate)?;
            let n = log.len();
            let trim = match settings.trim {
                Some(t) => (t / dt).round() as usize,
                None => position_filter
                    .edge_samples()
                    .max(torque_filter.edge_samples()),
            };
            if n < 2 * trim + 100 {
                return Err(IdentifyError::data(
                    &log.file,
                    n + 1,
                    None,
                    format!("{n} samples leave fewer than 100 after trimming {trim} at each end"),
                ));
            }
            let (lo, hi) = (trim, n - trim);
            let qf = [
                position_filter.filtfilt(&log.q[0]),
                position_filter.filtfilt(&log.q[1]),
            ];
            let v = match &log.dq {
                Some(dq) => [
                    position_filter.filtfilt(&dq[0]),
                    position_filter.filtfilt(&dq[1]),
                ],
                None => [derivative(&qf[0], dt), derivative(&qf[1], dt)],
            };
            let a = [derivative(&v[0], dt), derivative(&v[1], dt)];
            // What the friction's Gaussian term reads: a first-order filtered acceleration.
            let a_friction = match settings.accel_filter_tau {
                Some(tau) => a.clone().map(|x| first_order(&x, dt, tau)),
                None => a.clone(),
            };
            // Known-inertia torque and mass columns over the whole log.
            let mut tau0 = [vec![0.0; n], vec![0.0; n]];
            let mut mass: [[Vec<f64>; 3]; 2] = Default::default();
            for joint in mass.iter_mut() {
                for col in joint.iter_mut() {
                    *col = vec![0.0; n];
                }
            }
            for k in 0..n {
                let dq = Vector2::new(v[0][k], v[1][k]);
                let ddq = Vector2::new(a[0][k], a[1][k]);
                let (t0, y) = regressor.eval(qf[1][k], &dq, &ddq);
                for i in 0..2 {
                    tau0[i][k] = t0[i];
                    for j in 0..3 {
                        mass[i][j][k] = y[j][i];
                    }
                }
            }
            let keep = |x: &[f64]| torque_filter.filtfilt(x)[lo..hi].to_vec();
            for i in 0..2 {
                let held: Vec<f64> = if settings.zero_order_hold {
                    let t = &log.tau[i];
                    (0..n)
                        .map(|k| 0.5 * (t[k.saturating_sub(1)] + t[k]))
                        .collect()
                } else {
                    log.tau[i].clone()
                };
                let tau = keep(&held);
                let t0 = keep(&tau0[i]);
                data.y[i].extend(tau.iter().zip(&t0).map(|(t, t0)| t - t0));
                data.tau[i].extend(tau);
                for j in 0..3 {
                    data.mass[i][j].extend(keep(&mass[i][j]));
                }
                data.viscous[i].extend(keep(&v[i]));
            }
            data.n += hi - lo;
            let (form, sign) = (robot.friction.gaussian, settings.sign);
            let friction = (0..n)
                .map(|k| [0, 1].map(|i| FrictionSample::new(form, sign, v[i][k], a_friction[i][k])))
                .collect();
            data.logs.push(PreparedLog {
                file: log.file.clone(),
                friction,
                lo,
                hi,
                dt,
                torque_filter,
                time: log.time[lo..hi].to_vec(),
            });
        }
        data.w = [vec![1.0; data.n], vec![1.0; data.n]];
        data.refresh_gram();
        Ok(data)
    }

    /// Recompute the weighted products of the columns that do not depend on `ωs, d, c, l`.
    fn refresh_gram(&mut self) {
        self.sqrt_w = self
            .w
            .clone()
            .map(|w| w.into_iter().map(f64::sqrt).collect());
        self.yy = 0.0;
        for i in 0..2 {
            let cols = self.fixed_columns(i);
            let w = &self.w[i];
            let mut gram = [[0.0; 4]; 4];
            let mut h = [0.0; 4];
            for r in 0..4 {
                for c in 0..4 {
                    gram[r][c] = wdot(cols[r], cols[c], w);
                }
                h[r] = wdot(cols[r], &self.y[i], w);
            }
            let yy = wdot(&self.y[i], &self.y[i], w);
            self.fixed_gram[i] = gram;
            self.fixed_h[i] = h;
            self.yy += yy;
        }
    }

    /// Huber weights from the residuals of estimate `e`: 1 within `k` robust standard
    /// deviations (1.4826 × median absolute residual, per joint), `k σ/|r|` beyond.
    fn reweight(&mut self, e: &Estimate, k: f64) {
        let pred = self.predicted(e);
        for i in 0..2 {
            let r: Vec<f64> = self.tau[i]
                .iter()
                .zip(&pred[i])
                .map(|(m, p)| m - p)
                .collect();
            let mut abs: Vec<f64> = r.iter().map(|x| x.abs()).collect();
            abs.sort_by(f64::total_cmp);
            let sigma = 1.4826 * abs[abs.len() / 2];
            let limit = k * sigma.max(1e-12);
            self.w[i] = r
                .iter()
                .map(|x| {
                    if x.abs() <= limit {
                        1.0
                    } else {
                        limit / x.abs()
                    }
                })
                .collect();
        }
        self.refresh_gram();
    }

    /// Number of residuals (both joints).
    pub fn residual_count(&self) -> usize {
        2 * self.n
    }

    fn fixed_columns(&self, i: usize) -> [&[f64]; 4] {
        [
            &self.mass[i][0],
            &self.mass[i][1],
            &self.mass[i][2],
            &self.viscous[i],
        ]
    }

    /// Friction columns for `p`, parallel-filtered and trimmed.
    fn friction_columns(&self, p: &NonlinearParams) -> FrictionColumns {
        let mut out = FrictionColumns {
            phi_c: [Vec::with_capacity(self.n), Vec::with_capacity(self.n)],
            phi_s: [Vec::with_capacity(self.n), Vec::with_capacity(self.n)],
        };
        thread_local! {
            static SCRATCH: std::cell::RefCell<Vec<[f64; 4]>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        let inv_ws2 = 1.0 / (p.ws * p.ws);
        SCRATCH.with_borrow_mut(|scratch| {
            for log in &self.logs {
                let filtered = log.torque_filter.filtfilt_lanes_with(
                    log.friction.len(),
                    |k| {
                        let [j0, j1] = &log.friction[k];
                        let (c0, s0) = j0.columns(p.ws, p.d, p.c, p.l, inv_ws2);
                        let (c1, s1) = j1.columns(p.ws, p.d, p.c, p.l, inv_ws2);
                        [c0, s0, c1, s1]
                    },
                    scratch,
                );
                for row in &filtered[log.lo..log.hi] {
                    out.phi_c[0].push(row[0]);
                    out.phi_s[0].push(row[1]);
                    out.phi_c[1].push(row[2]);
                    out.phi_s[1].push(row[3]);
                }
            }
        });
        out
    }

    /// Normal equations `G x = h` of the linear parameters for given friction columns.
    fn normal_equations(&self, f: &FrictionColumns) -> (SMatrix<f64, NL, NL>, SVector<f64, NL>) {
        let mut g = SMatrix::<f64, NL, NL>::zeros();
        let mut h = SVector::<f64, NL>::zeros();
        for i in 0..2 {
            // Local column order [Y_m1, Y_m2, Y_m4, v, φc, φs] → slots in x.
            let slot = [0, 1, 2, 5 + 3 * i, 3 + 3 * i, 4 + 3 * i];
            let fixed = self.fixed_columns(i);
            let varying = [f.phi_c[i].as_slice(), f.phi_s[i].as_slice()];
            let w = &self.w[i];
            let mut local = [[0.0; 6]; 6];
            let mut local_h = [0.0; 6];
            for r in 0..4 {
                local[r][..4].copy_from_slice(&self.fixed_gram[i][r]);
                local_h[r] = self.fixed_h[i][r];
            }
            for (vr, col) in varying.iter().enumerate() {
                let r = 4 + vr;
                for c in 0..4 {
                    let d = wdot(col, fixed[c], w);
                    local[r][c] = d;
                    local[c][r] = d;
                }
                local_h[r] = wdot(col, &self.y[i], w);
            }
            let cross = wdot(varying[0], varying[1], w);
            local[4][4] = wdot(varying[0], varying[0], w);
            local[5][5] = wdot(varying[1], varying[1], w);
            local[4][5] = cross;
            local[5][4] = cross;
            for r in 0..6 {
                h[slot[r]] += local_h[r];
                for c in 0..6 {
                    g[(slot[r], slot[c])] += local[r][c];
                }
            }
        }
        (g, h)
    }

    /// The bounded linear least-squares solution for nonlinear parameters `p`.
    fn solve_linear(&self, p: &NonlinearParams) -> LinearSolution {
        let columns = self.friction_columns(p);
        let (g, h) = self.normal_equations(&columns);
        let (x, failure) = bounded_least_squares(&g, &h);
        let xv = SVector::<f64, NL>::from(x);
        let rss = (self.yy - 2.0 * xv.dot(&h) + xv.dot(&(g * xv))).max(0.0);
        LinearSolution { x, rss, failure }
    }

    /// The projected residual at `p`: the linear parameters solved for `p`, then the
    /// weighted residuals `√w (y − A x)` of both joints, relative to `√(Σ w y²)`; `None`
    /// if the bounded least-squares step failed.
    fn projected_residuals(&self, p: &NonlinearParams) -> Option<Vec<f64>> {
        let f = self.friction_columns(p);
        let (g, h) = self.normal_equations(&f);
        let (x, failure) = bounded_least_squares(&g, &h);
        if failure.is_some() {
            return None;
        }
        let scale = 1.0 / self.yy.max(f64::MIN_POSITIVE).sqrt();
        let mut r = Vec::with_capacity(2 * self.n);
        for i in 0..2 {
            let (fc, fs, fv) = (x[3 + 3 * i], x[4 + 3 * i], x[5 + 3 * i]);
            let [y0, y1, y2] = &self.mass[i];
            r.extend((0..self.n).map(|k| {
                let pred = x[0] * y0[k]
                    + x[1] * y1[k]
                    + x[2] * y2[k]
                    + fc * f.phi_c[i][k]
                    + fs * f.phi_s[i][k]
                    + fv * self.viscous[i][k];
                scale * self.sqrt_w[i][k] * (self.y[i][k] - pred)
            }));
        }
        Some(r)
    }

    /// Filtered predicted torque of both joints for estimate `e` (N·m).
    fn predicted(&self, e: &Estimate) -> [Vec<f64>; 2] {
        let f = self.friction_columns(&e.nonlinear);
        self.predicted_with(&e.linear, &f)
    }

    fn predicted_with(&self, x: &[f64; NL], f: &FrictionColumns) -> [Vec<f64>; 2] {
        let mut out: [Vec<f64>; 2] = Default::default();
        for (i, joint) in out.iter_mut().enumerate() {
            let (fc, fs, fv) = (x[3 + 3 * i], x[4 + 3 * i], x[5 + 3 * i]);
            *joint = (0..self.n)
                .map(|k| {
                    self.tau[i][k] - self.y[i][k]
                        + x[0] * self.mass[i][0][k]
                        + x[1] * self.mass[i][1][k]
                        + x[2] * self.mass[i][2][k]
                        + fc * f.phi_c[i][k]
                        + fs * f.phi_s[i][k]
                        + fv * self.viscous[i][k]
                })
                .collect();
        }
        out
    }

    /// RMS of the filtered torque residual per joint for estimate `e` (N·m).
    pub fn residual_rms(&self, e: &Estimate) -> [f64; 2] {
        let pred = self.predicted(e);
        [0, 1].map(|i| rms_difference(&self.tau[i], &pred[i]))
    }

    /// Measured against predicted filtered torque, log by log, for plots.
    pub fn comparison(&self, e: &Estimate) -> Vec<TorqueComparison> {
        let pred = self.predicted(e);
        let mut start = 0;
        self.logs
            .iter()
            .map(|log| {
                let len = log.hi - log.lo;
                let range = start..start + len;
                start += len;
                TorqueComparison {
                    file: log.file.clone(),
                    time: log.time.clone(),
                    measured: [0, 1].map(|i| self.tau[i][range.clone()].to_vec()),
                    predicted: [0, 1].map(|i| pred[i][range.clone()].to_vec()),
                }
            })
            .collect()
    }

    /// Condition number of the regressor (columns scaled to unit norm) at `p`.
    fn condition_number(&self, p: &NonlinearParams) -> f64 {
        let (g, _) = self.normal_equations(&self.friction_columns(p));
        let d = SVector::<f64, NL>::from_fn(|k, _| {
            let v = g[(k, k)];
            if v > 0.0 {
                1.0 / v.sqrt()
            } else {
                0.0
            }
        });
        let scaled = SMatrix::<f64, NL, NL>::from_fn(|r, c| g[(r, c)] * d[r] * d[c]);
        let eig = scaled.symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if lo <= 0.0 {
            f64::INFINITY
        } else {
            (hi / lo).sqrt()
        }
    }
}

/// Measured and predicted filtered torque of one log.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueComparison {
    /// The log's file.
    pub file: String,
    /// Sample times after trimming (s).
    pub time: Vec<f64>,
    /// Filtered measured torque per joint (N·m).
    pub measured: [Vec<f64>; 2],
    /// Filtered predicted torque per joint (N·m).
    pub predicted: [Vec<f64>; 2],
}

/// `Σ a b w`, in four interleaved partial sums so that the compiler can vectorise it.
fn wdot(a: &[f64], b: &[f64], w: &[f64]) -> f64 {
    let n = a.len().min(b.len()).min(w.len());
    let (a, b, w) = (&a[..n], &b[..n], &w[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb, cw) = (a.chunks_exact(4), b.chunks_exact(4), w.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .zip(cw.remainder())
        .map(|((x, y), w)| x * y * w)
        .sum();
    for ((x, y), w) in ca.zip(cb).zip(cw) {
        for l in 0..4 {
            acc[l] += x[l] * y[l] * w[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Causal first-order low-pass `ẏ = (x − y)/τ`, exact for a signal held over each step,
/// starting at `x[0]`.
fn first_order(x: &[f64], dt: f64, tau: f64) -> Vec<f64> {
    let alpha = 1.0 - (-dt / tau).exp();
    let mut y = x.first().copied().unwrap_or(0.0);
    x.iter()
        .map(|&v| {
            y += alpha * (v - y);
            y
        })
        .collect()
}

fn rms_difference(a: &[f64], b: &[f64]) -> f64 {
    let s: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (s / a.len().max(1) as f64).sqrt()
}

/// Whether `x` meets the bounds `m ≥ 0`, `fs ≥ fc ≥ 0`, `fv ≥ 0`, up to `tol` relative.
fn feasible(x: &[f64; NL], tol: f64) -> bool {
    let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-12) * tol;
    x[..3].iter().all(|&m| m >= -scale)
        && (0..2).all(|i| {
            let (fc, fs, fv) = (x[3 + 3 * i], x[4 + 3 * i], x[5 + 3 * i]);
            fc >= -scale && fs - fc >= -scale && fv >= -scale
        })
}

/// `min ½ xᵀGx − hᵀx` subject to the bounds. The unconstrained minimiser is the answer
/// whenever it is feasible (the problem is convex); otherwise clarabel solves the QP.
fn bounded_least_squares(
    g: &SMatrix<f64, NL, NL>,
    h: &SVector<f64, NL>,
) -> ([f64; NL], Option<SolverStatus>) {
    // Scale to unit diagonal: the columns differ by orders of magnitude.
    let d = SVector::<f64, NL>::from_fn(|k, _| {
        let v = g[(k, k)];
        if v > 0.0 {
            1.0 / v.sqrt()
        } else {
            1.0
        }
    });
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
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    let mut nonneg = |k: usize, ai: &mut Vec<usize>, aj: &mut Vec<usize>, av: &mut Vec<f64>| {
        ai.push(row);
        aj.push(k);
        av.push(-1.0);
        row += 1;
    };
    for k in [0, 1, 2, 3, 5, 6, 8] {
        nonneg(k, &mut ai, &mut aj, &mut av);
    }
    for i in 0..2 {
        // fs − fc ≥ 0 in scaled variables: d_fs z_fs − d_fc z_fc ≥ 0.
        let (fc, fs) = (3 + 3 * i, 4 + 3 * i);
        ai.extend([7 + i, 7 + i]);
        aj.extend([fs, fc]);
        av.extend([-d[fs], d[fc]]);
    }
    let a = CscMatrix::new_from_triplets(NL, NL, ai, aj, av);
    let b = vec![0.0; NL];
    let cones = [NonnegativeConeT(NL)];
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
            (x, (!ok).then_some(status))
        }
        Err(_) => ([0.0; NL], Some(SolverStatus::NumericalError)),
    }
}

/// The outer problem: cost of the nonlinear parameters after the linear ones are solved.
///
/// The search variable is `u = [ln ωs, d, c, l]` with `d, c, l` folded to `|·|`, so that
/// the search needs no bounds: `ωs > 0`, `d, c, l ≥ 0` hold by construction.
struct OuterProblem<'a> {
    data: &'a Dataset,
    evaluations: &'a AtomicUsize,
}

fn decode(u: &[f64]) -> NonlinearParams {
    NonlinearParams {
        ws: u[0].clamp(-12.0, 3.0).exp(),
        d: u[1].abs(),
        c: u[2].abs(),
        l: u[3].abs(),
    }
}

fn encode(p: &NonlinearParams) -> Vec<f64> {
    vec![p.ws.ln(), p.d, p.c, p.l]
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
            s.rss / self.data.yy.max(f64::MIN_POSITIVE)
        })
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
}

/// The projected residual as a least-squares problem in `u = [ln ωs, d, c, l]`.
struct ProjectedProblem<'a> {
    data: &'a Dataset,
}

impl Residuals for ProjectedProblem<'_> {
    fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
        self.data.projected_residuals(&decode(u))
    }
    fn step(&self, u: &[f64], k: usize) -> f64 {
        1e-6 * u[k].abs().max(0.1)
    }
}

/// One run of the outer search from `start`; `step` is Nelder–Mead's initial simplex.
#[allow(clippy::too_many_arguments)]
fn search(
    data: &Dataset,
    evaluations: &AtomicUsize,
    start: &NonlinearParams,
    step: [f64; 4],
    iterations: u64,
    settings: &FitSettings,
    threads: usize,
) -> SearchRun {
    match settings.outer {
        OuterSearch::NelderMead => nelder_mead(
            data,
            evaluations,
            start,
            step,
            iterations,
            settings.tolerance,
        ),
        OuterSearch::LevenbergMarquardt => {
            let m = lm::minimise(
                &ProjectedProblem { data },
                encode(start),
                iterations,
                settings.tolerance,
                1e-5,
                threads,
                evaluations,
            );
            SearchRun {
                start: *start,
                end: decode(&m.u),
                cost: 2.0 * m.cost,
                converged: m.converged,
            }
        }
    }
}

fn nelder_mead(
    data: &Dataset,
    evaluations: &AtomicUsize,
    start: &NonlinearParams,
    step: [f64; 4],
    iterations: u64,
    tolerance: f64,
) -> SearchRun {
    let u0 = encode(start);
    let mut simplex = vec![u0.clone()];
    for k in 0..4 {
        let mut u = u0.clone();
        u[k] += step[k];
        simplex.push(u);
    }
    let problem = OuterProblem { data, evaluations };
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(tolerance)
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
            }
        }
        Err(_) => SearchRun {
            start: *start,
            end: *start,
            cost: f64::INFINITY,
            converged: false,
        },
    }
}

/// How the fit ended. Not converging is a status of the result, not an error.
#[derive(Debug, Clone, PartialEq)]
pub enum FitStatus {
    /// The polishing search met its tolerance and the linear step solved.
    Converged,
    /// The search ran out of iterations before meeting the tolerance.
    MaxIterations,
    /// The bounded least-squares step failed at the optimum (clarabel's status).
    LinearStepFailed(String),
}

impl FitStatus {
    /// Short name for files and reports.
    pub fn name(&self) -> String {
        match self {
            FitStatus::Converged => "converged".to_owned(),
            FitStatus::MaxIterations => "max-iterations".to_owned(),
            FitStatus::LinearStepFailed(s) => format!("linear-step-failed ({s})"),
        }
    }
}

/// One parameter of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterEstimate {
    /// Name as in MODEL.md.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Estimate.
    pub value: f64,
    /// Standard error (batch-means sandwich estimate).
    pub std_error: f64,
    /// 95 % confidence interval `value ± 1.96 std_error`.
    pub ci95: (f64, f64),
    /// A bound (`m ≥ 0`, `fc ≥ 0`, `fs ≥ fc`, `fv ≥ 0`) is active: the interval ignores it.
    pub at_bound: bool,
}

impl ParameterEstimate {
    /// Standard error relative to the value.
    pub fn relative_error(&self) -> f64 {
        self.std_error / self.value.abs().max(1e-12)
    }
}

/// Everything a fit tells.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// How it ended.
    pub status: FitStatus,
    /// The estimate (with the `c ≥ d` convention applied).
    pub estimate: Estimate,
    /// Parameters with their uncertainty, in the order of [`PARAM_NAMES`].
    pub parameters: Vec<ParameterEstimate>,
    /// Correlation matrix of the estimates, same order.
    pub correlation: DMatrix<f64>,
    /// Condition number of the column-scaled linear regressor at the optimum.
    pub condition_number: f64,
    /// RMS of the filtered torque residual per joint on the fitted logs (N·m).
    pub rms: [f64; 2],
    /// The same on the validation log, if one was given.
    pub validation_rms: Option<[f64; 2]>,
    /// Whether the search ended with `d > c` and the two were swapped (same torques).
    pub swapped_dc: bool,
    /// The form of the Gaussian reversal term fitted (the robot description's).
    pub gaussian: GaussianForm,
    /// Residuals fitted (both joints).
    pub residuals: usize,
    /// Cost evaluations of the outer search.
    pub evaluations: usize,
    /// The multi-start runs, in the order of the starts.
    pub runs: Vec<SearchRun>,
    /// The output-error refinement, if one was run: then the estimate, parameters and
    /// correlations above are the refinement's, and this holds what it started from.
    pub refinement: Option<Refinement>,
}

impl FitReport {
    /// The estimate of parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<&ParameterEstimate> {
        self.parameters.iter().find(|p| p.name == name)
    }
}

/// Progress of a fit: a stage name and the fraction of it done.
pub type Progress<'a> = &'a (dyn Fn(&str, f64) + Sync);

/// Fit `data`; see the module documentation.
pub fn fit(data: &mut Dataset, settings: &FitSettings) -> FitReport {
    fit_with_progress(data, settings, &|_, _| {})
}

/// [`fit`], reporting progress.
pub fn fit_with_progress(
    data: &mut Dataset,
    settings: &FitSettings,
    progress: Progress,
) -> FitReport {
    for w in data.w.iter_mut() {
        w.iter_mut().for_each(|v| *v = 1.0);
    }
    data.refresh_gram();
    let data_ref: &Dataset = data;
    let evaluations = AtomicUsize::new(0);
    let step = [0.5, 0.4, 0.6, 0.15];
    let starts = &settings.starts;
    let done = AtomicUsize::new(0);
    let threads = settings.threads.clamp(1, starts.len());
    // Threads left over by the starts difference the Jacobian.
    let inner_threads = (settings.threads.max(1) / threads).max(1);
    let mut runs: Vec<Option<SearchRun>> = vec![None; starts.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (evaluations, done, data) = (&evaluations, &done, data_ref);
                scope.spawn(move || {
                    (t..starts.len())
                        .step_by(threads)
                        .map(|k| {
                            let run = search(
                                data,
                                evaluations,
                                &starts[k],
                                step,
                                settings.search_iterations,
                                settings,
                                inner_threads,
                            );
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
        polished = search(
            data,
            &evaluations,
            &best.end,
            small,
            settings.polish_iterations,
            settings,
            settings.threads,
        );
    }
    let mut end = if polished.cost <= best.cost {
        polished.end
    } else {
        best.end
    };
    for round in 0..settings.robust_rounds {
        progress("robust", round as f64 / settings.robust_rounds as f64);
        let current = Estimate {
            linear: data.solve_linear(&end).x,
            nonlinear: end,
        };
        data.reweight(&current, settings.huber_k);
        polished = search(
            data,
            &evaluations,
            &end,
            small,
            settings.polish_iterations,
            settings,
            settings.threads,
        );
        end = polished.end;
    }
    let (nonlinear, swapped_dc) = end.canonical();
    let solution = data.solve_linear(&nonlinear);
    let status = match solution.failure {
        Some(s) => FitStatus::LinearStepFailed(format!("{s:?}")),
        None if polished.converged => FitStatus::Converged,
        None => FitStatus::MaxIterations,
    };
    progress("statistics", 0.0);
    let estimate = Estimate {
        linear: solution.x,
        nonlinear,
    };
    let (parameters, correlation) = statistics(data, &estimate, settings);
    progress("statistics", 1.0);
    FitReport {
        status,
        estimate,
        parameters,
        correlation,
        condition_number: data.condition_number(&nonlinear),
        rms: data.residual_rms(&estimate),
        validation_rms: None,
        swapped_dc,
        gaussian: data.gaussian,
        residuals: data.residual_count(),
        evaluations: evaluations.load(Ordering::Relaxed),
        runs,
        refinement: None,
    }
}

/// The batch-means sandwich covariance `H⁻¹ S H⁻¹` of a least-squares estimate: `H =
/// JᵀJ` from the (weighted) Jacobian columns `jac`, `S` the sum over blocks of the outer
/// products of the blocks' score sums `Σ Jₜᵀ rₜ`; `block[row]` numbers each row's block,
/// `0..blocks`. `H` is inverted with unit-diagonal scaling; `None` if it is singular.
pub(crate) fn sandwich_covariance(
    jac: &[Vec<f64>],
    residual: &[f64],
    block: &[usize],
    blocks: usize,
) -> Option<DMatrix<f64>> {
    let np = jac.len();
    let ones = vec![1.0; residual.len()];
    let hess = DMatrix::<f64>::from_fn(np, np, |r, c| wdot(&jac[r], &jac[c], &ones));
    let mut scores = DMatrix::<f64>::zeros(np, blocks.max(1));
    for (c, col) in jac.iter().enumerate() {
        for ((v, r), b) in col.iter().zip(residual).zip(block) {
            scores[(c, *b)] += v * r;
        }
    }
    let mut meat = &scores * scores.transpose();
    if blocks > 1 {
        meat *= blocks as f64 / (blocks - 1) as f64;
    }
    let dscale = DVector::<f64>::from_fn(np, |k, _| {
        let v = hess[(k, k)];
        if v > 0.0 {
            1.0 / v.sqrt()
        } else {
            0.0
        }
    });
    let scaled = DMatrix::<f64>::from_fn(np, np, |r, c| hess[(r, c)] * dscale[r] * dscale[c]);
    scaled.cholesky().map(|ch| {
        let inv_scaled = ch.inverse();
        let inv =
            DMatrix::<f64>::from_fn(np, np, |r, c| inv_scaled[(r, c)] * dscale[r] * dscale[c]);
        &inv * &meat * &inv
    })
}

/// Standard errors, 95 % intervals and correlations from the Jacobian at the optimum.
///
/// After parallel filtering the residuals are strongly correlated in time, and near
/// velocity reversals they carry model error, not white noise; `σ² (JᵀJ)⁻¹` would then
/// claim a precision the data do not have. The covariance is therefore the sandwich
/// `H⁻¹ S H⁻¹`, `H = JᵀJ`, with `S` the sum over time blocks (of
/// [`FitSettings::covariance_block`] seconds) of the outer products of the blocks' score
/// sums `Σ Jₜᵀ rₜ` (a batch-means estimate). The bounds are ignored: a parameter at a
/// bound is flagged instead.
fn statistics(
    data: &Dataset,
    e: &Estimate,
    settings: &FitSettings,
) -> (Vec<ParameterEstimate>, DMatrix<f64>) {
    let n = data.n;
    let columns = data.friction_columns(&e.nonlinear);
    let pred = data.predicted_with(&e.linear, &columns);
    // Weighted Jacobian √w ∂(predicted torque)/∂θ (= −∂r/∂θ; the sign cancels in H and
    // S), column by column, rows joint 1 then joint 2; and the weighted residual.
    let sqrt_w: Vec<f64> = data.sqrt_w[0]
        .iter()
        .chain(&data.sqrt_w[1])
        .copied()
        .collect();
    let both = |a: &[f64], b: &[f64]| -> Vec<f64> {
        a.iter().chain(b).zip(&sqrt_w).map(|(v, w)| v * w).collect()
    };
    let zeros = vec![0.0; n];
    let mut jac: Vec<Vec<f64>> = Vec::with_capacity(NP);
    jac.push(both(&data.mass[0][0], &data.mass[1][0]));
    jac.push(both(&data.mass[0][1], &data.mass[1][1]));
    jac.push(both(&data.mass[0][2], &data.mass[1][2]));
    jac.push(both(&columns.phi_c[0], &zeros));
    jac.push(both(&zeros, &columns.phi_c[1]));
    jac.push(both(&columns.phi_s[0], &zeros));
    jac.push(both(&zeros, &columns.phi_s[1]));
    jac.push(both(&data.viscous[0], &zeros));
    jac.push(both(&zeros, &data.viscous[1]));
    let theta = e.nonlinear.to_array();
    for k in 0..4 {
        let h = 1e-4 * theta[k].abs().max(if k == 0 { 1e-3 } else { 0.05 });
        let (mut up, mut down) = (theta, theta);
        up[k] += h;
        down[k] -= h;
        let fu = data.friction_columns(&NonlinearParams::from_array(up));
        let fd = data.friction_columns(&NonlinearParams::from_array(down));
        let d = [0, 1].map(|i| {
            let (fc, fs) = (e.linear[3 + 3 * i], e.linear[4 + 3 * i]);
            (0..n)
                .map(|t| {
                    let du = fc * fu.phi_c[i][t] + fs * fu.phi_s[i][t];
                    let dd = fc * fd.phi_c[i][t] + fs * fd.phi_s[i][t];
                    (du - dd) / (2.0 * h)
                })
                .collect::<Vec<f64>>()
        });
        jac.push(both(&d[0], &d[1]));
    }
    let residual = both(
        &data.tau[0]
            .iter()
            .zip(&pred[0])
            .map(|(m, p)| m - p)
            .collect::<Vec<_>>(),
        &data.tau[1]
            .iter()
            .zip(&pred[1])
            .map(|(m, p)| m - p)
            .collect::<Vec<_>>(),
    );
    // Blocks of time, log by log; both joints' rows at one time share a block.
    let mut block = vec![0usize; 2 * n];
    let mut blocks = 0usize;
    let mut offset = 0;
    for log in &data.logs {
        let len = log.hi - log.lo;
        let target = (settings.covariance_block / log.dt).round().max(1.0) as usize;
        // At least 10 blocks over all logs, or the variances themselves are too noisy.
        let size = target.min((len * data.logs.len() / 10).max(1));
        for t in 0..len {
            let b = blocks + t / size;
            block[offset + t] = b;
            block[n + offset + t] = b;
        }
        blocks += len.div_ceil(size);
        offset += len;
    }
    let cov = sandwich_covariance(&jac, &residual, &block, blocks);
    let values = e.values();
    let x = &e.linear;
    let tol = 1e-7;
    let at_bound = |k: usize| -> bool {
        match PARAM_NAMES[k] {
            "m1" => x[0] <= tol,
            "m2" => x[1] <= tol,
            "m4" => x[2] <= tol,
            "fc1" => x[3] <= tol || x[4] - x[3] <= tol,
            "fc2" => x[6] <= tol || x[7] - x[6] <= tol,
            "fs1" => x[4] - x[3] <= tol,
            "fs2" => x[7] - x[6] <= tol,
            "fv1" => x[5] <= tol,
            "fv2" => x[8] <= tol,
            _ => false,
        }
    };
    let std_errors: Vec<f64> = (0..NP)
        .map(|k| match &cov {
            Some(c) => c[(k, k)].max(0.0).sqrt(),
            None => f64::INFINITY,
        })
        .collect();
    let correlation = correlation_matrix(cov.as_ref());
    let parameters = (0..NP)
        .map(|k| ParameterEstimate {
            name: PARAM_NAMES[k],
            unit: PARAM_UNITS[k],
            value: values[k],
            std_error: std_errors[k],
            ci95: (
                values[k] - 1.96 * std_errors[k],
                values[k] + 1.96 * std_errors[k],
            ),
            at_bound: at_bound(k),
        })
        .collect();
    (parameters, correlation)
}

/// Read nothing, fit everything: prepare `logs`, fit, refine if the settings ask for it,
/// and evaluate on `validation` (its filtered-torque residual).
pub fn identify(
    logs: &[ExperimentLog],
    validation: Option<&ExperimentLog>,
    robot: &RobotParams,
    settings: &FitSettings,
    progress: Progress,
) -> Result<(FitReport, Dataset, Option<Dataset>), IdentifyError> {
    progress("prepare", 0.0);
    let data = Dataset::prepare(logs, robot, settings)?;
    let held_out = validation
        .map(|v| Dataset::prepare(std::slice::from_ref(v), robot, settings))
        .transpose()?;
    progress("prepare", 1.0);
    let mut data = data;
    let mut report = fit_with_progress(&mut data, settings, progress);
    if let Some(r) = &settings.refine {
        report = refine(logs, robot, &report, r, progress)?;
        report.rms = data.residual_rms(&report.estimate);
    }
    report.validation_rms = held_out.as_ref().map(|v| v.residual_rms(&report.estimate));
    Ok((report, data, held_out))
}

/// The correlation matrix of a covariance; all NaN where there is none (a singular fit).
pub(crate) fn correlation_matrix(cov: Option<&DMatrix<f64>>) -> DMatrix<f64> {
    match cov {
        Some(c) => DMatrix::from_fn(NP, NP, |r, cc| {
            let d = (c[(r, r)] * c[(cc, cc)]).sqrt();
            if d > 0.0 {
                c[(r, cc)] / d
            } else {
                f64::NAN
            }
        }),
        None => DMatrix::from_element(NP, NP, f64::NAN),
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
    fn estimate_round_trips_through_a_robot() {
        let robot = RobotParams {
            m2: 0.61,
            ..RobotParams::default()
        };
        let e = Estimate::of(&robot);
        assert_eq!(e.apply(&RobotParams::default()), robot);
        let v = e.values();
        assert_eq!(v[1], 0.61);
        assert_eq!(v[5], robot.friction.fs1);
        assert_eq!(v[8], robot.friction.fv2);
    }
}
