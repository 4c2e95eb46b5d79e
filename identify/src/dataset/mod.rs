//! Logs prepared for the separable fit (MODEL.md section 5): the problem data, with the
//! evaluations the solvers ask of it (normal equations, projected costs and their
//! linearisation, statistics).
//!
//! Preprocessing: positions are low-pass filtered forwards and backwards (zero phase) and
//! differentiated twice; the measured torque and every regressor column then pass through
//! one more zero-phase low-pass filter (parallel filtering), so that the friction steps
//! that no filtered acceleration can follow hurt measured and predicted torque alike;
//! filter edges are trimmed.
//!
//! Memory: a dataset keeps, per sample, the velocities the friction model reads, and per
//! kept sample the filtered columns that do not depend on `ωs, d, c, l` (about 100 bytes
//! per sample of both joints). The friction columns, which do, are recomputed and
//! filtered at every evaluation and consumed as the filter produces them
//! ([`LowPass::filtfilt_blocks`]; the machinery is in the `sweep` module): every evaluation
//! is a sweep over the samples that accumulates sums, and nothing of the log's length is
//! allocated for it (short logs keep one table of friction columns within an
//! evaluation).
//!
//! Here: preparation, weights, residuals. The sweeps and what the solvers ask of them are
//! in `sweeps`, the standard errors in `statistics`, the dwells at rest and the reversals
//! in `regimes`.

use std::cmp::Ordering;

use nalgebra::Vector2;
use scara_models::friction::FrictionSample;
use scara_models::{GaussianForm, RobotParams, SignFunction};

use crate::error::IdentifyError;
use crate::filter::LowPass;
use crate::fit::FitSettings;
use crate::log::ExperimentLog;
use crate::params::{friction_slots, mass_slots, Estimate, NL};
use crate::regressor::{MassRegressor, NonlinearParams};
use crate::sweep::{self, Motion, Sums, Weights};

mod regimes;
mod statistics;
mod sweeps;
pub(crate) use sweeps::FusedFailure;

use regimes::regimes;
pub use regimes::{RegimeShares, RestDwell};

/// One log after preprocessing.
#[derive(Debug, Clone)]
struct PreparedLog {
    file: String,
    /// Samples of the whole log.
    len: usize,
    /// Kept samples `lo..hi`.
    lo: usize,
    hi: usize,
    /// Sampling period (s).
    dt: f64,
    torque_filter: LowPass,
    /// What the friction regressor reads at each sample of the whole log.
    motion: Motion,
}

/// The filtered columns of one joint at one kept sample that do not depend on `ωs, d, c,
/// l`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Fixed {
    /// Filtered measured torque (N·m).
    tau: f64,
    /// Filtered measured torque less the filtered torque of the known inertias (N·m).
    y: f64,
    /// Filtered torque per kilogram of `m1, m2, m4` (N·m/kg).
    mass: [f64; 3],
    /// Filtered velocity: the viscous column (rad/s).
    viscous: f64,
}

impl Fixed {
    /// The columns `[Y_m1, Y_m2, Y_m4, v]` in the order of the fixed Gram matrix.
    fn columns(&self) -> [f64; 4] {
        [self.mass[0], self.mass[1], self.mass[2], self.viscous]
    }

    /// `y − A x` at one sample for the linear parameters `x` and the friction columns
    /// `(φc, φs)` of `joint`: the residual the linear part is fitted to.
    #[inline]
    fn projected(&self, joint: usize, x: &[f64; NL], phi: (f64, f64)) -> f64 {
        let [m1, m2, m4] = mass_slots().map(|k| x[k]);
        let [fc, fs, fv] = friction_slots(joint).map(|k| x[k]);
        let pred = m1 * self.mass[0]
            + m2 * self.mass[1]
            + m4 * self.mass[2]
            + fc * phi.0
            + fs * phi.1
            + fv * self.viscous;
        self.y - pred
    }

    /// The filtered torque predicted at one sample (N·m), for `x` and `phi` as in
    /// [`Fixed::projected`].
    #[inline]
    fn predicted(&self, joint: usize, x: &[f64; NL], phi: (f64, f64)) -> f64 {
        let [m1, m2, m4] = mass_slots().map(|k| x[k]);
        let [fc, fs, fv] = friction_slots(joint).map(|k| x[k]);
        self.tau - self.y
            + m1 * self.mass[0]
            + m2 * self.mass[1]
            + m4 * self.mass[2]
            + fc * phi.0
            + fs * phi.1
            + fv * self.viscous
    }

    /// Measured less predicted filtered torque (N·m).
    #[inline]
    fn residual(&self, joint: usize, x: &[f64; NL], phi: (f64, f64)) -> f64 {
        self.tau - self.predicted(joint, x, phi)
    }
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
    /// Sign function of the friction regressor.
    sign: SignFunction,
    /// The kept samples of all logs: [`Fixed`] of joint 1 (`tau, y, Y_m1, Y_m2, Y_m4, v`),
    /// then of joint 2 without `Y_m1`, which is zero there: `m1` enters only `a`, which
    /// acts on joint 1 alone ([`MassRegressor::eval`]).
    rows: Vec<[f64; 11]>,
    /// Row weights of the robust least squares per joint, the rows weighing less than 1
    /// with their weights, in row order (the rest, most rows, weigh 1); `None` while all
    /// do.
    weights: Option<[Vec<(u32, f64)>; 2]>,
    /// Per joint, the kept rows in dwells at rest ([`RestDwell`]), in row order: they
    /// weigh 0 in every fit, whatever the robust weights.
    rest: [Vec<u32>; 2],
    /// Per joint, the kept rows near a velocity reversal outside the dwells (within half
    /// a period of the torque filter's cut-off of a sign change of the velocity), in row
    /// order: where friction switches.
    reversal: [Vec<u32>; 2],
    /// Weighted Gram matrix of `[Y_m1, Y_m2, Y_m4, v]` per joint, and products with `y`.
    fixed_gram: [[[f64; 4]; 4]; 2],
    fixed_h: [[f64; 4]; 2],
    yy: f64,
}

/// A point `p` of the nonlinear parameters with its linear solution `x`.
pub(crate) type Solved = (NonlinearParams, [f64; NL]);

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
        // Filters and trims first, so that every log is checked before any work and the
        // rows are allocated once.
        let mut plans = Vec::with_capacity(logs.len());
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
            plans.push((dt, position_filter, torque_filter, trim));
        }
        let kept: usize = logs
            .iter()
            .zip(&plans)
            .map(|(l, p)| l.len() - 2 * p.3)
            .sum();
        let mut data = Dataset {
            logs: Vec::with_capacity(logs.len()),
            n: 0,
            gaussian: robot.friction.gaussian,
            sign: settings.sign,
            rows: Vec::with_capacity(kept),
            weights: None,
            rest: [Vec::new(), Vec::new()],
            reversal: [Vec::new(), Vec::new()],
            fixed_gram: [[[0.0; 4]; 4]; 2],
            fixed_h: [[0.0; 4]; 2],
            yy: 0.0,
        };
        for (log, (dt, position_filter, torque_filter, trim)) in logs.iter().zip(plans) {
            let n = log.len();
            let (lo, hi) = (trim, n - trim);
            // Velocities straight into `velocity`, differentiated from the filtered angles as
            // the filter produces them; the filtered angle of joint 2 is kept for the
            // regressor.
            let mut velocity = vec![[0.0; 2]; n];
            let mut q2 = Vec::with_capacity(n);
            for i in 0..2 {
                match &log.dq {
                    Some(dq) => position_filter.filtfilt_blocks(
                        n,
                        0..n,
                        |k| [dq[i][k]],
                        |k, y| {
                            velocity[k][i] = y[0];
                        },
                    ),
                    None => {
                        // The last three filtered angles; the derivative at k − 1 once k
                        // is known ([`derivative_at`] sample by sample).
                        let mut window = [0.0; 3];
                        position_filter.filtfilt_blocks(
                            n,
                            0..n,
                            |k| [log.q[i][k]],
                            |k, y| {
                                window = [window[1], window[2], y[0]];
                                if k == 1 {
                                    velocity[0][i] = (window[2] - window[1]) / dt;
                                } else if k >= 2 {
                                    velocity[k - 1][i] = (window[2] - window[0]) / (2.0 * dt);
                                }
                                if k + 1 == n && n >= 2 {
                                    velocity[k][i] = (window[2] - window[1]) / dt;
                                }
                                if i == 1 {
                                    q2.push(y[0]);
                                }
                            },
                        );
                    }
                }
            }
            if log.dq.is_some() {
                position_filter.filtfilt_blocks(n, 0..n, |k| [log.q[1][k]], |_, y| q2.push(y[0]));
            }
            // The torque filter's padding reads the friction inputs out of order within
            // its length of each end.
            let edge = torque_filter.padding(n) + 2;
            let row0 = data.rows.len();
            for i in 0..2 {
                let v = |k: usize| velocity[k][i];
                let (rest, reversal) = regimes(v, lo, hi, dt, settings, torque_filter.cutoff);
                let row = |k: usize| u32::try_from(row0 + k - lo).expect("fewer than 2^32 samples");
                data.rest[i].extend(rest.into_iter().map(row));
                data.reversal[i].extend(reversal.into_iter().map(row));
            }
            let motion = Motion::new(velocity, dt, settings.accel_filter_tau, edge);
            // Known-inertia torque and mass columns, the held torque and the velocity,
            // all filtered in one pass of twelve lanes.
            let (w_prev, w_now) = settings.hold_weights(dt);
            let held = |i: usize, k: usize| -> f64 {
                let t = &log.tau[i];
                w_prev * t[k.saturating_sub(1)] + w_now * t[k]
            };
            let raw = |k: usize| -> [f64; 12] {
                let v = motion.velocity[k];
                let dq = Vector2::new(v[0], v[1]);
                let ddq = Vector2::new(motion.acceleration(0, k), motion.acceleration(1, k));
                let (t0, y) = regressor.eval(q2[k], &dq, &ddq);
                debug_assert_eq!(y[0][1], 0.0, "m1 acts on joint 1 alone");
                let mut out = [0.0; 12];
                for i in 0..2 {
                    out[6 * i..6 * i + 6].copy_from_slice(&[
                        held(i, k),
                        t0[i],
                        y[0][i],
                        y[1][i],
                        y[2][i],
                        v[i],
                    ]);
                }
                out
            };
            torque_filter.filtfilt_blocks(n, lo..hi, raw, |_, f| {
                let [j1, j2] = [0, 1].map(|i| &f[6 * i..6 * i + 6]);
                data.rows.push([
                    j1[0],
                    j1[0] - j1[1],
                    j1[2],
                    j1[3],
                    j1[4],
                    j1[5],
                    j2[0],
                    j2[0] - j2[1],
                    j2[3],
                    j2[4],
                    j2[5],
                ]);
            });
            data.n += hi - lo;
            data.logs.push(PreparedLog {
                file: log.file.clone(),
                len: n,
                lo,
                hi,
                dt,
                torque_filter,
                motion,
            });
        }
        data.reset_weights();
        Ok(data)
    }

    /// Unit weights on every row outside the dwells at rest, which weigh 0: the plain
    /// least squares the fit starts with.
    pub(crate) fn reset_weights(&mut self) {
        self.weights = self.rest_weights();
        self.refresh_gram();
    }

    /// The form of the Gaussian reversal term of the regressor (the robot description's).
    pub fn gaussian(&self) -> GaussianForm {
        self.gaussian
    }

    /// Number of residuals (both joints).
    pub fn residual_count(&self) -> usize {
        2 * self.n
    }

    /// `Σ w y²` over both joints (N·m²), kept away from zero: the scale of relative costs.
    pub(crate) fn weighted_yy(&self) -> f64 {
        self.yy.max(f64::MIN_POSITIVE)
    }

    /// The row weights, for rows taken in increasing order.
    fn weights(&self) -> Weights<'_> {
        Weights {
            lists: self.weights.as_ref().map(|w| [&w[0][..], &w[1][..]]),
            next: [0, 0],
        }
    }

    /// The row weights, for rows taken in increasing order from `row`.
    fn weights_from(&self, row: usize) -> Weights<'_> {
        let mut w = self.weights();
        if let Some(lists) = &w.lists {
            w.next = [0, 1].map(|i| lists[i].partition_point(|&(r, _)| (r as usize) < row));
        }
        w
    }

    /// The fixed columns of both joints at kept row `row`.
    #[inline]
    fn fixed(&self, row: usize) -> [Fixed; 2] {
        let r = &self.rows[row];
        [
            Fixed {
                tau: r[0],
                y: r[1],
                mass: [r[2], r[3], r[4]],
                viscous: r[5],
            },
            Fixed {
                tau: r[6],
                y: r[7],
                mass: [0.0, r[8], r[9]],
                viscous: r[10],
            },
        ]
    }

    /// Recompute the weighted products of the columns that do not depend on `ωs, d, c, l`.
    fn refresh_gram(&mut self) {
        // Per joint: the ten products of [Y_m1, Y_m2, Y_m4, v] with each other, four
        // with y, and y².
        let mut sums = Sums::<30>::new(self.n);
        let mut weights = self.weights();
        for row in 0..self.n {
            let fixed = self.fixed(row);
            let w = weights.at(row);
            let mut t = [0.0; 30];
            for i in 0..2 {
                let cols = fixed[i].columns();
                let y = fixed[i].y;
                let mut k = 15 * i;
                for r in 0..4 {
                    for c in r..4 {
                        t[k] = cols[r] * cols[c] * w[i];
                        k += 1;
                    }
                }
                for r in 0..4 {
                    t[k + r] = cols[r] * y * w[i];
                }
                t[k + 4] = y * y * w[i];
            }
            sums.add(row, &t);
        }
        let t = sums.totals();
        self.yy = 0.0;
        for i in 0..2 {
            let mut k = 15 * i;
            for r in 0..4 {
                for c in r..4 {
                    self.fixed_gram[i][r][c] = t[k];
                    self.fixed_gram[i][c][r] = t[k];
                    k += 1;
                }
            }
            self.fixed_h[i].copy_from_slice(&t[k..k + 4]);
            self.yy += t[k + 4];
        }
    }

    /// `|measured − predicted|` filtered torque of joint `i` for estimate `e` at every
    /// kept row (N·m), in consecutive parts: in parallel chunks where the data sweep so.
    fn absolute_residuals(&self, i: usize, e: &Estimate) -> Vec<Vec<f64>> {
        let points = std::slice::from_ref(&e.nonlinear);
        if self.chunked() {
            let set = sweep::PointSet::new(points);
            let (form, sign) = (self.gaussian, self.sign);
            let lanes = |m: &[[f64; 2]; 2]| -> [f64; 2] {
                let sample = FrictionSample::new(form, sign, m[i][0], m[i][1]);
                let mut out = [0.0; 2];
                set.columns(&sample, |_, (c, s)| out = [c, s]);
                out
            };
            return self.sweep_chunks(lanes, Vec::new, |out: &mut Vec<f64>, _, fixed, _, phi| {
                out.push(fixed[i].residual(i, &e.linear, (phi[0], phi[1])).abs());
            });
        }
        let mut out = Vec::with_capacity(self.n);
        self.sweep_joint::<2>(i, points, |_, fixed, _, phi| {
            out.push(fixed.residual(i, &e.linear, (phi[0], phi[1])).abs());
        });
        vec![out]
    }

    /// Huber weights from the residuals of estimate `e`: 1 within `k` robust standard
    /// deviations (1.4826 × median absolute residual, per joint), `k σ/|r|` beyond.
    pub(crate) fn reweight(&mut self, e: &Estimate, k: f64) {
        // The residuals do not depend on the weights: the old ones go first. Each joint's
        // residuals are computed once and give its median, then its weights, so that no
        // more than one joint's are alive at once. Rows at rest weigh 0 and take no part
        // in the robust scale.
        self.weights = None;
        let weights = [0, 1].map(|i| {
            let residuals = self.absolute_residuals(i, e);
            let all = || residuals.iter().flatten().copied().enumerate();
            let mut rest = self.rest[i].iter().peekable();
            let mut abs: Vec<f64> = all()
                .filter(|&(row, _)| rest.next_if(|&&r| r as usize == row).is_none())
                .map(|(_, x)| x)
                .collect();
            let limit = if abs.is_empty() {
                0.0
            } else {
                let mid = abs.len() / 2;
                let sigma = 1.4826 * *abs.select_nth_unstable_by(mid, f64::total_cmp).1;
                k * sigma.max(1e-12)
            };
            drop(abs);
            let mut rest = self.rest[i].iter().peekable();
            let mut list: Vec<(u32, f64)> = all()
                .filter_map(|(row, x)| {
                    let at_rest = rest.next_if(|&&r| r as usize == row).is_some();
                    let row = u32::try_from(row).expect("fewer than 2^32 samples");
                    if at_rest {
                        return Some((row, 0.0));
                    }
                    // As `if |r| ≤ limit { 1 } else { limit/|r| }`, NaN included.
                    (!matches!(
                        x.partial_cmp(&limit),
                        Some(Ordering::Less | Ordering::Equal)
                    ))
                    .then(|| (row, limit / x))
                })
                .collect();
            // Collected without knowing its length, the list holds up to twice the room it
            // needs; on a long log that is megabytes for the rest of the fit, given back
            // before the next joint's residuals.
            list.shrink_to_fit();
            list
        });
        self.weights = Some(weights);
        self.refresh_gram();
    }

    /// RMS of the filtered torque residual per joint for estimate `e` over the fitted
    /// rows (outside the dwells at rest) (N·m).
    pub fn residual_rms(&self, e: &Estimate) -> [f64; 2] {
        // Per joint the sum of squares and the next row at rest, found from the first row
        // a part of the sweep visits.
        struct Part {
            sum: [f64; 2],
            next: Option<[usize; 2]>,
        }
        let add = |part: &mut Part, row: usize, fixed: &[Fixed; 2], phi: &[f64; 4]| {
            let next = part.next.get_or_insert_with(|| {
                [0, 1].map(|i| self.rest[i].partition_point(|&r| (r as usize) < row))
            });
            for i in 0..2 {
                if self.rest[i]
                    .get(next[i])
                    .is_some_and(|&r| r as usize == row)
                {
                    next[i] += 1;
                    continue;
                }
                let r = fixed[i].residual(i, &e.linear, (phi[2 * i], phi[2 * i + 1]));
                part.sum[i] += r * r;
            }
        };
        let new_part = || Part {
            sum: [-0.0; 2],
            next: None,
        };
        let point = std::slice::from_ref(&e.nonlinear);
        let sum = if self.chunked() {
            // A long log: parallel chunks, added in row order.
            let set = crate::sweep::PointSet::new(point);
            let parts = self.sweep_chunks(
                self.friction_lanes::<4>(&set),
                new_part,
                |part, row, fixed, _, phi| add(part, row, fixed, phi),
            );
            parts
                .iter()
                .fold([-0.0; 2], |s, p| [s[0] + p.sum[0], s[1] + p.sum[1]])
        } else {
            let mut part = new_part();
            self.sweep::<4>(point, |row, fixed, _, phi| add(&mut part, row, fixed, phi));
            part.sum
        };
        let rows = self.fitted_rows();
        [0, 1].map(|i| (sum[i] / rows[i].max(1) as f64).sqrt())
    }

    /// Per joint, the weighted mean of the filtered-torque residual of estimate `e` under
    /// the fit's current weights (rows at rest weigh 0, outliers their Huber weight), with
    /// its standard error from the means of consecutive blocks of `block_seconds` (at the
    /// first log's sample period; the residual is correlated over the filters' length):
    /// `(mean, standard error)` (N·m). A torque offset the model lacks shows here;
    /// [`crate::offset`] fits it.
    pub fn residual_mean(&self, e: &Estimate, block_seconds: f64) -> [(f64, f64); 2] {
        let block = self
            .logs
            .first()
            .map_or(1, |l| ((block_seconds / l.dt).round() as usize).max(1));
        let mut weights = self.weights();
        // Per joint, each block's (Σ w r, Σ w).
        let mut blocks: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
        let mut current = [(0.0, 0.0); 2];
        self.sweep::<4>(std::slice::from_ref(&e.nonlinear), |row, fixed, _, phi| {
            let w = weights.at(row);
            for i in 0..2 {
                let r = fixed[i].residual(i, &e.linear, (phi[2 * i], phi[2 * i + 1]));
                current[i].0 += w[i] * r;
                current[i].1 += w[i];
                if (row + 1) % block == 0 {
                    blocks[i].push(std::mem::take(&mut current[i]));
                }
            }
        });
        [0, 1].map(|i| {
            if current[i].1 > 0.0 {
                blocks[i].push(current[i]);
            }
            let b: Vec<(f64, f64)> = blocks[i].iter().copied().filter(|x| x.1 > 0.0).collect();
            let (sum, weight) = b.iter().fold((0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1));
            if weight <= 0.0 {
                return (0.0, f64::INFINITY);
            }
            let mean = sum / weight;
            // The ratio estimator's variance over blocks: n/(n − 1) Σ (S_b − m W_b)² / W².
            let n = b.len() as f64;
            let se = if b.len() < 2 {
                f64::INFINITY
            } else {
                let ss: f64 = b.iter().map(|x| (x.0 - mean * x.1).powi(2)).sum();
                (n / (n - 1.0) * ss).sqrt() / weight
            };
            (mean, se)
        })
    }

    /// Measured against predicted filtered torque, log by log, for plots: `logs` are the
    /// logs this dataset was prepared from, whose times it does not keep.
    pub fn comparison(
        &self,
        logs: &[ExperimentLog],
        e: &Estimate,
    ) -> Result<Vec<TorqueComparison>, IdentifyError> {
        let same = logs.len() == self.logs.len()
            && logs
                .iter()
                .zip(&self.logs)
                .all(|(l, p)| l.file == p.file && l.len() == p.len);
        if !same {
            return Err(IdentifyError::setting(
                "logs",
                "not the logs the dataset was prepared from",
            ));
        }
        let mut measured: [Vec<f64>; 2] = Default::default();
        let mut predicted: [Vec<f64>; 2] = Default::default();
        self.sweep::<4>(std::slice::from_ref(&e.nonlinear), |_, fixed, _, phi| {
            for i in 0..2 {
                measured[i].push(fixed[i].tau);
                predicted[i].push(fixed[i].predicted(i, &e.linear, (phi[2 * i], phi[2 * i + 1])));
            }
        });
        let mut start = 0;
        Ok(logs
            .iter()
            .zip(&self.logs)
            .map(|(log, p)| {
                let range = start..start + (p.hi - p.lo);
                start = range.end;
                TorqueComparison {
                    file: p.file.clone(),
                    time: log.time[p.lo..p.hi].to_vec(),
                    measured: [0, 1].map(|i| measured[i][range.clone()].to_vec()),
                    predicted: [0, 1].map(|i| predicted[i][range.clone()].to_vec()),
                }
            })
            .collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::NN;
    use crate::synth::{standard_excitation, synthesize, SynthSettings};

    #[test]
    fn a_table_of_the_friction_columns_gives_the_sums_of_a_sweep() {
        let log = synthesize(
            &SynthSettings {
                duration: 4.0,
                ..SynthSettings::default()
            },
            &standard_excitation(0),
            "t.csv",
        )
        .unwrap();
        let data =
            Dataset::prepare(&[log], &RobotParams::default(), &FitSettings::default()).unwrap();
        let base = NonlinearParams::from_array([0.05, 1.3, 2.4, 0.25]);
        let mut points = [base; 1 + NN];
        for k in 0..NN {
            let mut v = base.to_array();
            v[k] *= 1.0 + 1e-6;
            points[1 + k] = NonlinearParams::from_array(v);
        }
        let mut table = Vec::new();
        let solved =
            data.solve_linear_at::<{ 1 + NN }, { 4 * (1 + NN) }>(&points, Some(&mut table));
        assert_eq!(table.len(), data.residual_count() / 2);
        let one = |j: usize| (points[j], solved[j].x);
        let columns: [Option<(Solved, f64)>; NN] =
            std::array::from_fn(|k| Some((one(1 + k), 1e-6 * base.to_array()[k])));
        let swept = data.projected_linearisation(&one(0), &columns, None);
        let tabulated = data.projected_linearisation(&one(0), &columns, Some(&table));
        assert_eq!(swept, tabulated);
        // And the linear solution of one point is that of the set.
        assert_eq!(data.solve_linear(&points[2]).x, solved[2].x);
        // One sweep of the products gives the base's solution and cost, the neighbours'
        // solutions and the Jacobian, to what the differences resolve.
        let steps = std::array::from_fn(|k| 1e-6 * base.to_array()[k]);
        let fused = data
            .fused_linearisation(None, &points, steps)
            .expect("every point solves");
        assert!(relative(&fused.base.1, &solved[0].x) < 1e-10);
        let (cost, jtj, jtr) = swept;
        let fused_cost = 0.5 * fused.rss / data.weighted_yy();
        assert!(
            (fused_cost - cost).abs() <= 1e-9 * cost,
            "{fused_cost} {cost}"
        );
        for (k, (_, x)) in fused.neighbours.iter().enumerate() {
            assert!(relative(x, &solved[k + 1].x) < 1e-9);
        }
        assert!(
            relative(fused.jtj.as_slice(), jtj.as_slice()) < 1e-7,
            "{} {jtj}",
            fused.jtj
        );
        // The gradient, a forward difference of step 1e-6, to what rounding leaves of it.
        assert!(
            relative(fused.jtr.as_slice(), jtr.as_slice()) < 1e-6,
            "{} {jtr}",
            fused.jtr
        );
    }

    /// Relative difference of two vectors, by the larger norm.
    fn relative(a: &[f64], b: &[f64]) -> f64 {
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let diff: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        norm(&diff) / norm(a).max(norm(b))
    }

    #[test]
    fn a_long_log_sweeps_in_parallel_chunks_with_the_numbers_of_one_sweep() {
        // 110 s at 1 kHz: too many rows to tabulate five points, so the evaluations sweep
        // in chunks; a table, where asked for, is still filled by one sequential sweep.
        let log = synthesize(
            &SynthSettings {
                duration: 110.0,
                ..SynthSettings::default()
            },
            &standard_excitation(0),
            "long.csv",
        )
        .unwrap();
        let mut data =
            Dataset::prepare(&[log], &RobotParams::default(), &FitSettings::default()).unwrap();
        assert!(data.chunked() && data.chunks().len() > 1);
        let base = NonlinearParams::from_array([0.05, 1.3, 2.4, 0.25]);
        // Robust weights, so that each chunk starts reading them in the middle.
        let x = data.solve_linear(&base).x;
        data.reweight(
            &Estimate {
                linear: x,
                nonlinear: base,
            },
            1.345,
        );
        let mut points = [base; 1 + NN];
        for k in 0..NN {
            let mut v = base.to_array();
            v[k] *= 1.0 + 1e-6;
            points[1 + k] = NonlinearParams::from_array(v);
        }
        let mut table = Vec::new();
        let sequential =
            data.solve_linear_at::<{ 1 + NN }, { 4 * (1 + NN) }>(&points, Some(&mut table));
        let chunked = data.solve_linear_at::<{ 1 + NN }, { 4 * (1 + NN) }>(&points, None);
        for (s, c) in sequential.iter().zip(&chunked) {
            assert!(relative(&s.x, &c.x) < 1e-10, "{:?} {:?}", s.x, c.x);
            assert!((s.rss - c.rss).abs() <= 1e-10 * s.rss);
        }
        let one = |j: usize| (points[j], sequential[j].x);
        let columns: [Option<(Solved, f64)>; NN] =
            std::array::from_fn(|k| Some((one(1 + k), 1e-6 * base.to_array()[k])));
        let (cost_t, jtj_t, jtr_t) = data.projected_linearisation(&one(0), &columns, Some(&table));
        let (cost_c, jtj_c, jtr_c) = data.projected_linearisation(&one(0), &columns, None);
        assert!(
            (cost_t - cost_c).abs() <= 1e-10 * cost_t,
            "{cost_t} {cost_c}"
        );
        // The Jacobian is a forward difference of step 1e-6: rounding in the residuals
        // enters it magnified by 1e6.
        assert!(relative(jtj_t.as_slice(), jtj_c.as_slice()) < 1e-6);
        assert!(relative(jtr_t.as_slice(), jtr_c.as_slice()) < 1e-6);
        // The neighbours and the linearisation in one sweep: the same solutions, and the
        // same Jacobian to what the differences resolve.
        let steps = std::array::from_fn(|k| 1e-6 * base.to_array()[k]);
        let sweeps::Fused {
            neighbours,
            jtj: jtj_f,
            jtr: jtr_f,
            ..
        } = data
            .fused_linearisation(Some(&one(0)), &points, steps)
            .expect("every neighbour solves");
        for (k, (p, x)) in neighbours.iter().enumerate() {
            assert_eq!(*p, points[k + 1]);
            assert!(
                relative(x, &chunked[k + 1].x) < 1e-9,
                "{x:?} {:?}",
                chunked[k + 1].x
            );
        }
        assert!(
            relative(jtj_f.as_slice(), jtj_c.as_slice()) < 1e-7,
            "{jtj_f} {jtj_c}"
        );
        assert!(
            relative(jtr_f.as_slice(), jtr_c.as_slice()) < 1e-7,
            "{jtr_f} {jtr_c}"
        );
    }
}
