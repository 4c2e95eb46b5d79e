//! Logs prepared for the separable fit (MODEL.md section 5): the problem data, with the
//! evaluations the solvers ask of it (normal equations, projected residuals, statistics).
//!
//! Preprocessing: positions are low-pass filtered forwards and backwards (zero phase) and
//! differentiated twice; the measured torque and every regressor column then pass through
//! one more zero-phase low-pass filter (parallel filtering), so that the friction steps
//! that no filtered acceleration can follow hurt measured and predicted torque alike;
//! filter edges are trimmed.

use nalgebra::{DMatrix, SMatrix, SVector, Vector2};
use scara_models::friction::FrictionSample;
use scara_models::{GaussianForm, RobotParams};

use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::fit::FitSettings;
use crate::linear::{bounded_least_squares, LinearSolution};
use crate::log::ExperimentLog;
use crate::params::{
    friction_slots, linear_constraints, linear_slot, mass_slots, Column, Estimate, Parameter, Slot,
    NL, NP, PARAMETERS,
};
use crate::regressor::{MassRegressor, NonlinearParams};
use crate::report::ParameterEstimate;
use crate::stats;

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

/// The parallel-filtered friction columns `φc, φs` of both joints for some `ωs, d, c, l`.
struct FrictionColumns {
    phi_c: [Vec<f64>; 2],
    phi_s: [Vec<f64>; 2],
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

    /// Unit weights on every row: the plain least squares the fit starts with.
    pub(crate) fn reset_weights(&mut self) {
        for w in self.w.iter_mut() {
            w.iter_mut().for_each(|v| *v = 1.0);
        }
        self.refresh_gram();
    }

    /// The form of the Gaussian reversal term of the regressor (the robot description's).
    pub fn gaussian(&self) -> GaussianForm {
        self.gaussian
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
    pub(crate) fn reweight(&mut self, e: &Estimate, k: f64) {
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
            let [m1, m2, m4] = mass_slots();
            let [coulomb, stat, viscous] = friction_slots(i);
            let slot = [m1, m2, m4, viscous, coulomb, stat];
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
    pub(crate) fn solve_linear(&self, p: &NonlinearParams) -> LinearSolution {
        let columns = self.friction_columns(p);
        let (g, h) = self.normal_equations(&columns);
        LinearSolution::new(&g, &h, self.yy)
    }

    /// `Σ w y²` over both joints (N·m²), kept away from zero: the scale of relative costs.
    pub(crate) fn weighted_yy(&self) -> f64 {
        self.yy.max(f64::MIN_POSITIVE)
    }

    /// The projected residual at `p`: the linear parameters solved for `p`, then the
    /// weighted residuals `√w (y − A x)` of both joints, relative to `√(Σ w y²)`; `None`
    /// if the bounded least-squares step failed.
    pub(crate) fn projected_residuals(&self, p: &NonlinearParams) -> Option<Vec<f64>> {
        let f = self.friction_columns(p);
        let (g, h) = self.normal_equations(&f);
        let (x, failure) = bounded_least_squares(&g, &h);
        if failure.is_some() {
            return None;
        }
        let scale = 1.0 / self.weighted_yy().sqrt();
        let [m1, m2, m4] = mass_slots().map(|k| x[k]);
        let mut r = Vec::with_capacity(2 * self.n);
        for i in 0..2 {
            let [fc, fs, fv] = friction_slots(i).map(|k| x[k]);
            let [y0, y1, y2] = &self.mass[i];
            r.extend((0..self.n).map(|k| {
                let pred = m1 * y0[k]
                    + m2 * y1[k]
                    + m4 * y2[k]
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
        let [m1, m2, m4] = mass_slots().map(|k| x[k]);
        for (i, joint) in out.iter_mut().enumerate() {
            let [fc, fs, fv] = friction_slots(i).map(|k| x[k]);
            *joint = (0..self.n)
                .map(|k| {
                    self.tau[i][k] - self.y[i][k]
                        + m1 * self.mass[i][0][k]
                        + m2 * self.mass[i][1][k]
                        + m4 * self.mass[i][2][k]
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
    pub(crate) fn condition_number(&self, p: &NonlinearParams) -> f64 {
        let (g, _) = self.normal_equations(&self.friction_columns(p));
        stats::scaled_condition_number(&DMatrix::from_column_slice(NL, NL, g.as_slice()))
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

impl Dataset {
    /// Standard errors, 95 % intervals and correlations from the Jacobian at the optimum
    /// `e`: the batch-means sandwich of [`crate::stats`], over time blocks of
    /// `covariance_block` seconds (both joints' rows at one time share a block). The
    /// bounds are ignored: a parameter at a bound is flagged instead.
    pub(crate) fn statistics(
        &self,
        e: &Estimate,
        covariance_block: f64,
    ) -> (Vec<ParameterEstimate>, DMatrix<f64>) {
        let n = self.n;
        let columns = self.friction_columns(&e.nonlinear);
        let pred = self.predicted_with(&e.linear, &columns);
        // Weighted Jacobian √w ∂(predicted torque)/∂θ (= −∂r/∂θ; the sign cancels in H
        // and S), column by column in report order, rows joint 1 then joint 2; and the
        // weighted residual.
        let sqrt_w: Vec<f64> = self.sqrt_w[0]
            .iter()
            .chain(&self.sqrt_w[1])
            .copied()
            .collect();
        let both = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().chain(b).zip(&sqrt_w).map(|(v, w)| v * w).collect()
        };
        let zeros = vec![0.0; n];
        let on_joint = |i: usize, col: &[f64]| -> Vec<f64> {
            if i == 0 {
                both(col, &zeros)
            } else {
                both(&zeros, col)
            }
        };
        let theta = e.nonlinear.to_array();
        let jac: Vec<Vec<f64>> = PARAMETERS
            .iter()
            .map(|p| match p.slot {
                Slot::Linear { column, .. } => match column {
                    Column::Mass(j) => both(&self.mass[0][j], &self.mass[1][j]),
                    Column::Coulomb(i) => on_joint(i, &columns.phi_c[i]),
                    Column::Static(i) => on_joint(i, &columns.phi_s[i]),
                    Column::Viscous(i) => on_joint(i, &self.viscous[i]),
                },
                Slot::Nonlinear {
                    slot: k,
                    difference_floor,
                    ..
                } => {
                    // Central differences of the friction torque `fc φc + fs φs`.
                    let h = 1e-4 * theta[k].abs().max(difference_floor);
                    let (mut up, mut down) = (theta, theta);
                    up[k] += h;
                    down[k] -= h;
                    let fu = self.friction_columns(&NonlinearParams::from_array(up));
                    let fd = self.friction_columns(&NonlinearParams::from_array(down));
                    let d = [0, 1].map(|i| {
                        let [fc, fs, _] = friction_slots(i).map(|s| e.linear[s]);
                        (0..n)
                            .map(|t| {
                                let du = fc * fu.phi_c[i][t] + fs * fu.phi_s[i][t];
                                let dd = fc * fd.phi_c[i][t] + fs * fd.phi_s[i][t];
                                (du - dd) / (2.0 * h)
                            })
                            .collect::<Vec<f64>>()
                    });
                    both(&d[0], &d[1])
                }
            })
            .collect();
        let residual = both(
            &self.tau[0]
                .iter()
                .zip(&pred[0])
                .map(|(m, p)| m - p)
                .collect::<Vec<_>>(),
            &self.tau[1]
                .iter()
                .zip(&pred[1])
                .map(|(m, p)| m - p)
                .collect::<Vec<_>>(),
        );
        // Blocks of time, log by log; both joints' rows at one time share a block.
        let mut block = vec![0usize; 2 * n];
        let mut blocks = 0usize;
        let mut offset = 0;
        for log in &self.logs {
            let len = log.hi - log.lo;
            let target = (covariance_block / log.dt).round().max(1.0) as usize;
            // At least 10 blocks over all logs, or the variances themselves are too noisy.
            let size = target.min((len * self.logs.len() / 10).max(1));
            for t in 0..len {
                let b = blocks + t / size;
                block[offset + t] = b;
                block[n + offset + t] = b;
            }
            blocks += len.div_ceil(size);
            offset += len;
        }
        let ones = vec![1.0; residual.len()];
        let hess = DMatrix::<f64>::from_fn(NP, NP, |r, c| wdot(&jac[r], &jac[c], &ones));
        let mut scores = DMatrix::<f64>::zeros(NP, blocks.max(1));
        for (c, col) in jac.iter().enumerate() {
            for ((v, r), b) in col.iter().zip(&residual).zip(&block) {
                scores[(c, *b)] += v * r;
            }
        }
        let cov = stats::sandwich(&hess, &stats::batch_means(&scores));
        let values = e.values();
        let constraints = linear_constraints();
        let tol = 1e-7;
        let at_bound = |p: Parameter| -> bool {
            linear_slot(p).is_some_and(|k| {
                constraints
                    .iter()
                    .any(|c| c.involves(k) && c.slack(&e.linear) <= tol)
            })
        };
        let std_errors = stats::standard_errors(cov.as_ref(), NP);
        let parameters = Parameter::ALL
            .iter()
            .map(|&p| {
                ParameterEstimate::new(p, values[p.index()], std_errors[p.index()], at_bound(p))
            })
            .collect();
        (parameters, stats::correlation_matrix(cov.as_ref(), NP))
    }
}
