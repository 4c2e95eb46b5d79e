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

use std::cmp::Ordering;

use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector2};
use scara_models::friction::FrictionSample;
use scara_models::{GaussianForm, RobotParams, SignFunction};

use crate::error::IdentifyError;
use crate::filter::LowPass;
use crate::fit::FitSettings;
use crate::linear::LinearSolution;
use crate::log::ExperimentLog;
use crate::params::{
    friction_slots, linear_constraints, linear_slot, mass_slots, Column, Estimate, Parameter, Slot,
    NL, NN, NP, PARAMETERS,
};
use crate::regressor::{MassRegressor, NonlinearParams};
use crate::report::ParameterEstimate;
use crate::stats;
use crate::sweep::{Motion, PointSet, Sums, Weights};
use rayon::prelude::*;

/// Kept samples per chunk of a parallel sweep ([`Dataset::sweep_chunks`]): long enough
/// that the filters' warm-up before each costs a few per cent of it.
const CHUNK: usize = 1 << 16;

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

/// Pairs `(a, b)`, `a ≤ b`, of the upper triangle of `JᵀJ` over the nonlinear parameters.
const PAIRS: usize = NN * (NN + 1) / 2;

/// The sums of [`Dataset::projected_linearisation`]: `Σ r²`, the upper triangle of `JᵀJ`
/// row by row, and `Jᵀr`, with `J` by forward differences.
struct Linearised {
    rr: f64,
    jtj: [f64; PAIRS],
    jtr: [f64; NN],
}

impl Linearised {
    fn new() -> Self {
        // `Iterator::sum` of floats starts from −0.
        Self {
            rr: -0.0,
            jtj: [-0.0; PAIRS],
            jtr: [-0.0; NN],
        }
    }

    /// Add one residual: `r(0)` at the base, `r(k + 1)` at the neighbour of column `k`
    /// (a step `h` away), a zero column where there is none.
    #[inline]
    fn add(&mut self, columns: &[Option<(Solved, f64)>; NN], r: impl Fn(usize) -> f64) {
        let r0 = r(0);
        self.rr += r0 * r0;
        let mut jac = [0.0; NN];
        for (k, c) in columns.iter().enumerate() {
            if let Some((_, h)) = c {
                jac[k] = (r(k + 1) - r0) / h;
            }
        }
        let mut pair = 0;
        for a in 0..NN {
            for b in a..NN {
                self.jtj[pair] += jac[a] * jac[b];
                pair += 1;
            }
            self.jtr[a] += jac[a] * r0;
        }
    }

    /// Add the sums of another part of the data.
    fn merge(&mut self, other: &Self) {
        self.rr += other.rr;
        self.jtj
            .iter_mut()
            .zip(&other.jtj)
            .for_each(|(a, b)| *a += b);
        self.jtr
            .iter_mut()
            .zip(&other.jtr)
            .for_each(|(a, b)| *a += b);
    }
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
            let held = |i: usize, k: usize| -> f64 {
                let t = &log.tau[i];
                if settings.zero_order_hold {
                    0.5 * (t[k.saturating_sub(1)] + t[k])
                } else {
                    t[k]
                }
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

    /// The weights that exclude the dwells at rest and nothing else; `None` without
    /// dwells.
    fn rest_weights(&self) -> Option<[Vec<(u32, f64)>; 2]> {
        if self.rest.iter().all(Vec::is_empty) {
            return None;
        }
        Some([0, 1].map(|i| self.rest[i].iter().map(|&r| (r, 0.0)).collect()))
    }

    /// Rows fitted per joint: the kept rows outside the dwells at rest.
    pub fn fitted_rows(&self) -> [usize; 2] {
        [0, 1].map(|i| self.n - self.rest[i].len())
    }

    /// Residuals fitted (both joints): [`Dataset::residual_count`] less the rows in
    /// dwells at rest.
    pub fn fitted_count(&self) -> usize {
        self.fitted_rows().iter().sum()
    }

    /// Per joint, the kept rows in dwells at rest ([`RestDwell`]), in row order.
    pub fn rest_rows(&self) -> [&[u32]; 2] {
        [&self.rest[0][..], &self.rest[1][..]]
    }

    /// Per joint, the kept rows near a velocity reversal outside the dwells, in row
    /// order.
    pub fn reversal_rows(&self) -> [&[u32]; 2] {
        [&self.reversal[0][..], &self.reversal[1][..]]
    }

    /// Per joint, the share of the residual energy `Σ r²` of estimate `e` over all kept
    /// rows that falls in the dwells at rest and near reversals, with the share of the
    /// rows there: where the residual concentrates ([`RegimeShares`]).
    pub fn regime_shares(&self, e: &Estimate) -> [RegimeShares; 2] {
        let mut energy = [[0.0; 3]; 2];
        let mut next = [[0usize; 2]; 2];
        self.sweep::<4>(std::slice::from_ref(&e.nonlinear), |row, fixed, _, phi| {
            for i in 0..2 {
                let r = fixed[i].residual(i, &e.linear, (phi[2 * i], phi[2 * i + 1]));
                let lists = [&self.rest[i], &self.reversal[i]];
                let mut regime = 2;
                for (k, list) in lists.iter().enumerate() {
                    if list.get(next[i][k]).is_some_and(|&x| x as usize == row) {
                        next[i][k] += 1;
                        regime = regime.min(k);
                    }
                }
                energy[i][regime] += r * r;
            }
        });
        [0, 1].map(|i| {
            let total = energy[i].iter().sum::<f64>().max(f64::MIN_POSITIVE);
            let n = self.n.max(1) as f64;
            RegimeShares {
                dwells: episodes(&self.rest[i]),
                reversals: episodes(&self.reversal[i]),
                rest: (energy[i][0] / total, self.rest[i].len() as f64 / n),
                reversal: (energy[i][1] / total, self.reversal[i].len() as f64 / n),
            }
        })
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

    /// Stream filtered signals computed from each sample's motion over the kept rows of
    /// every log, in order: `visit(row, fixed columns, weights, filtered)`.
    fn sweep_lanes<const L: usize>(
        &self,
        lanes: impl Fn(&[[f64; 2]; 2]) -> [f64; L],
        mut visit: impl FnMut(usize, &[Fixed; 2], [f64; 2], &[f64; L]),
    ) {
        let mut offset = 0;
        let mut weights = self.weights();
        for log in &self.logs {
            let mut reader = log.motion.reader();
            log.torque_filter.filtfilt_blocks(
                log.len,
                log.lo..log.hi,
                |k| lanes(&reader.at(&log.motion, k)),
                |k, f| {
                    let row = offset + k - log.lo;
                    visit(row, &self.fixed(row), weights.at(row), f);
                },
            );
            offset += log.hi - log.lo;
        }
    }

    /// The rows of one of [`Dataset::sweep_chunks`]'s chunks of the kept samples: the log,
    /// the row of its first kept sample, and the chunk's samples.
    fn chunks(&self) -> Vec<(usize, usize, std::ops::Range<usize>)> {
        let mut out = Vec::new();
        let mut offset = 0;
        for (l, log) in self.logs.iter().enumerate() {
            let mut a = log.lo;
            while a < log.hi {
                let b = (a + CHUNK).min(log.hi);
                out.push((l, offset, a..b));
                a = b;
            }
            offset += log.hi - log.lo;
        }
        out
    }

    /// Whether the evaluations sweep in parallel chunks ([`Dataset::sweep_chunks`]):
    /// where the friction columns of a sweep are too many to keep (a long log).
    pub(crate) fn chunked(&self) -> bool {
        !self.tabulates(4 * (1 + NN))
    }

    /// [`Dataset::sweep_lanes`] over chunks of [`CHUNK`] kept samples in parallel, each
    /// with its own accumulator: `visit(acc, row, fixed columns, weights, filtered)` for
    /// the rows of a chunk in order, the accumulators returned in row order. Each chunk's
    /// filters start a warm-up before it ([`LowPass::filtfilt_chunk`]), so the filtered
    /// columns equal a sequential sweep's to rounding, and the chunks, hence the numbers,
    /// do not depend on the threads.
    fn sweep_chunks<const L: usize, A: Send>(
        &self,
        lanes: impl Fn(&[[f64; 2]; 2]) -> [f64; L] + Sync,
        init: impl Fn() -> A + Sync,
        visit: impl Fn(&mut A, usize, &[Fixed; 2], [f64; 2], &[f64; L]) + Sync,
    ) -> Vec<A> {
        self.chunks()
            .into_par_iter()
            .map(|(l, offset, range)| {
                let log = &self.logs[l];
                let mut acc = init();
                let first_row = offset + range.start - log.lo;
                let mut weights = self.weights_from(first_row);
                // The first sample the forward pass reads in order.
                let mut reader = log
                    .motion
                    .reader_at(range.start.saturating_sub(log.torque_filter.warm_up()));
                log.torque_filter.filtfilt_chunk(
                    log.len,
                    range,
                    |k| lanes(&reader.at(&log.motion, k)),
                    |k, f| {
                        let row = offset + k - log.lo;
                        visit(&mut acc, row, &self.fixed(row), weights.at(row), f);
                    },
                );
                acc
            })
            .collect()
    }

    /// The sweep's lanes of the friction columns at the points of `set` for both joints:
    /// `φ[4p + 2i]`, `φ[4p + 2i + 1]` are `φc, φs` of joint `i` at point `p`.
    fn friction_lanes<'s, const L: usize>(
        &self,
        set: &'s PointSet<'s>,
    ) -> impl Fn(&[[f64; 2]; 2]) -> [f64; L] + Sync + 's {
        let (form, sign) = (self.gaussian, self.sign);
        move |m: &[[f64; 2]; 2]| -> [f64; L] {
            let mut out = [0.0; L];
            for i in 0..2 {
                let sample = FrictionSample::new(form, sign, m[i][0], m[i][1]);
                set.columns(&sample, |j, (c, s)| {
                    out[4 * j + 2 * i] = c;
                    out[4 * j + 2 * i + 1] = s;
                });
            }
            out
        }
    }

    /// [`Dataset::sweep_lanes`] of the parallel-filtered friction columns at `points`:
    /// `φ[4p + 2i]`, `φ[4p + 2i + 1]` are `φc, φs` of joint `i` at point `p` (`L = 4 ×`
    /// points).
    fn sweep<const L: usize>(
        &self,
        points: &[NonlinearParams],
        visit: impl FnMut(usize, &[Fixed; 2], [f64; 2], &[f64; L]),
    ) {
        assert_eq!(L, 4 * points.len(), "four lanes per point");
        let set = PointSet::new(points);
        self.sweep_lanes(self.friction_lanes::<L>(&set), visit);
    }

    /// [`Dataset::sweep`] of one joint: `φ[2p]`, `φ[2p + 1]` are `φc, φs` of `joint` at
    /// point `p` (`L = 2 ×` points). Sums over the residuals of both joints, taken joint
    /// after joint, add in the order of a stored residual vector.
    fn sweep_joint<const L: usize>(
        &self,
        joint: usize,
        points: &[NonlinearParams],
        mut visit: impl FnMut(usize, &Fixed, f64, &[f64; L]),
    ) {
        assert_eq!(L, 2 * points.len(), "two lanes per point");
        let set = PointSet::new(points);
        let (form, sign) = (self.gaussian, self.sign);
        let lanes = |m: &[[f64; 2]; 2]| -> [f64; L] {
            let mut out = [0.0; L];
            let sample = FrictionSample::new(form, sign, m[joint][0], m[joint][1]);
            set.columns(&sample, |j, (c, s)| {
                out[2 * j] = c;
                out[2 * j + 1] = s;
            });
            out
        };
        self.sweep_lanes(lanes, |row, fixed, w, f| {
            visit(row, &fixed[joint], w[joint], f)
        });
    }

    /// Normal equations `G x = h` of the linear parameters at each of the nonlinear
    /// parameters `points` (`L = 4P`), in one sweep.
    fn normal_equations<const P: usize, const L: usize>(
        &self,
        points: &[NonlinearParams; P],
        mut table: Option<&mut Vec<[f64; L]>>,
    ) -> [(SMatrix<f64, NL, NL>, SVector<f64, NL>); P] {
        // Per joint: φc and φs times [Y_m1, Y_m2, Y_m4, v] and y, then φc φs, φc², φs².
        let add = |sums: &mut [Sums<26>; P],
                   row: usize,
                   fixed: &[Fixed; 2],
                   w: [f64; 2],
                   phi: &[f64; L]| {
            for (j, sums) in sums.iter_mut().enumerate() {
                let mut t = [0.0; 26];
                for i in 0..2 {
                    let (c, s) = (phi[4 * j + 2 * i], phi[4 * j + 2 * i + 1]);
                    let cols = fixed[i].columns();
                    let (y, w) = (fixed[i].y, w[i]);
                    let b = 13 * i;
                    for k in 0..4 {
                        t[b + k] = c * cols[k] * w;
                        t[b + 4 + k] = s * cols[k] * w;
                    }
                    t[b + 8] = c * y * w;
                    t[b + 9] = s * y * w;
                    t[b + 10] = c * s * w;
                    t[b + 11] = c * c * w;
                    t[b + 12] = s * s * w;
                }
                sums.add(row, &t);
            }
        };
        let new_sums = || -> [Sums<26>; P] { std::array::from_fn(|_| Sums::new(self.n)) };
        if table.is_none() && self.chunked() {
            assert_eq!(L, 4 * P, "four lanes per point");
            let set = PointSet::new(points);
            let parts = self.sweep_chunks(self.friction_lanes::<L>(&set), new_sums, add);
            let mut totals = [[0.0; 26]; P];
            for part in &parts {
                for (total, sums) in totals.iter_mut().zip(part) {
                    for (t, s) in total.iter_mut().zip(sums.totals()) {
                        *t += s;
                    }
                }
            }
            return totals.map(|t| self.assemble_normal_equations(&t));
        }
        let mut sums = new_sums();
        if let Some(t) = table.as_deref_mut() {
            t.clear();
            t.reserve_exact(self.n);
        }
        self.sweep::<L>(points, |row, fixed, w, phi| {
            if let Some(t) = table.as_deref_mut() {
                t.push(*phi);
            }
            add(&mut sums, row, fixed, w, phi);
        });
        sums.map(|s| self.assemble_normal_equations(&s.totals()))
    }

    /// `G`, `h` from the fixed Gram matrix and the sums of [`Dataset::normal_equations`].
    fn assemble_normal_equations(&self, t: &[f64; 26]) -> (SMatrix<f64, NL, NL>, SVector<f64, NL>) {
        let mut g = SMatrix::<f64, NL, NL>::zeros();
        let mut h = SVector::<f64, NL>::zeros();
        for i in 0..2 {
            // Local column order [Y_m1, Y_m2, Y_m4, v, φc, φs] → slots in x.
            let [m1, m2, m4] = mass_slots();
            let [coulomb, stat, viscous] = friction_slots(i);
            let slot = [m1, m2, m4, viscous, coulomb, stat];
            let b = 13 * i;
            let mut local = [[0.0; 6]; 6];
            let mut local_h = [0.0; 6];
            for r in 0..4 {
                local[r][..4].copy_from_slice(&self.fixed_gram[i][r]);
                local_h[r] = self.fixed_h[i][r];
            }
            for vr in 0..2 {
                let r = 4 + vr;
                for c in 0..4 {
                    let d = t[b + 4 * vr + c];
                    local[r][c] = d;
                    local[c][r] = d;
                }
                local_h[r] = t[b + 8 + vr];
            }
            local[4][4] = t[b + 11];
            local[5][5] = t[b + 12];
            local[4][5] = t[b + 10];
            local[5][4] = t[b + 10];
            for r in 0..6 {
                h[slot[r]] += local_h[r];
                for c in 0..6 {
                    g[(slot[r], slot[c])] += local[r][c];
                }
            }
        }
        (g, h)
    }

    /// The bounded linear least-squares solutions at each of `points`, in one sweep;
    /// `table` receives the filtered friction columns of every row ([`Dataset::sweep`]'s
    /// lanes), where given.
    pub(crate) fn solve_linear_at<const P: usize, const L: usize>(
        &self,
        points: &[NonlinearParams; P],
        table: Option<&mut Vec<[f64; L]>>,
    ) -> [LinearSolution; P] {
        self.normal_equations::<P, L>(points, table)
            .map(|(g, h)| LinearSolution::new(&g, &h, self.yy))
    }

    /// The bounded linear least-squares solution for nonlinear parameters `p`.
    pub(crate) fn solve_linear(&self, p: &NonlinearParams) -> LinearSolution {
        let [s] = self.solve_linear_at::<1, 4>(&[*p], None);
        s
    }

    /// Factor of the projected residual `√w (y − A x)/√(Σ w y²)`: relative, so that
    /// tolerances mean the same for any torque scale.
    fn projection_scale(&self) -> f64 {
        1.0 / self.weighted_yy().sqrt()
    }

    /// Whether a table of the filtered friction columns of `lanes` lanes (one point: 4)
    /// at every kept row is small enough to keep for reuse within one evaluation (16 MB,
    /// about 100 000 rows at five points); longer logs filter them again instead.
    pub(crate) fn tabulates(&self, lanes: usize) -> bool {
        self.n * lanes * std::mem::size_of::<f64>() <= 16 << 20
    }

    /// The projected residual `r = √w (y − A x) / √(Σ w y²)` at `base`: its cost `½ ‖r‖²`,
    /// and `JᵀJ` and `Jᵀr` with `J` by forward differences, column `k` from the point
    /// `columns[k] = Some(((p, x), h))` a step `h` of the search variable away, or zero
    /// where no neighbour could be evaluated. `table`, where given, holds the filtered
    /// friction columns at the base and its forward neighbours as
    /// [`Dataset::solve_linear_at`] stored them (every column a forward step).
    pub(crate) fn projected_linearisation(
        &self,
        base: &Solved,
        columns: &[Option<(Solved, f64)>; NN],
        table: Option<&[[f64; 4 * (NN + 1)]]>,
    ) -> (f64, DMatrix<f64>, DVector<f64>) {
        let scale = self.projection_scale();
        // The base and its neighbours, a missing neighbour standing in as the base.
        let mut points = [base.0; NN + 1];
        let mut xs = [base.1; NN + 1];
        for (k, c) in columns.iter().enumerate() {
            if let Some(((p, x), _)) = c {
                points[k + 1] = *p;
                xs[k + 1] = *x;
            }
        }
        let mut sums = Linearised::new();
        if table.is_none() && self.chunked() {
            // Both joints in one sweep of parallel chunks; the chunks' sums in row order.
            let set = PointSet::new(&points);
            let parts = self.sweep_chunks(
                self.friction_lanes::<{ 4 * (NN + 1) }>(&set),
                Linearised::new,
                |acc: &mut Linearised, _, fixed, w, phi| {
                    for i in 0..2 {
                        let s = scale * w[i].sqrt();
                        acc.add(columns, |j| {
                            let phi = (phi[4 * j + 2 * i], phi[4 * j + 2 * i + 1]);
                            s * fixed[i].projected(i, &xs[j], phi)
                        });
                    }
                },
            );
            parts.iter().for_each(|p| sums.merge(p));
        }
        for i in (0..2).filter(|_| table.is_some() || !self.chunked()) {
            let mut add = |fixed: &Fixed, w: f64, phi: &[f64; 2 * (NN + 1)]| {
                let s = scale * w.sqrt();
                sums.add(columns, |j| {
                    s * fixed.projected(i, &xs[j], (phi[2 * j], phi[2 * j + 1]))
                });
            };
            match table {
                // The columns as the sweep of the linear solutions stored them: the same
                // numbers the filter would produce again.
                Some(t) => {
                    let mut weights = self.weights();
                    for (row, lanes) in t.iter().enumerate() {
                        let phi = std::array::from_fn(|l| lanes[4 * (l / 2) + 2 * i + l % 2]);
                        add(&self.fixed(row)[i], weights.at(row)[i], &phi);
                    }
                }
                None => self.sweep_joint::<{ 2 * (NN + 1) }>(i, &points, |_, fixed, w, phi| {
                    add(fixed, w, phi)
                }),
            }
        }
        let Linearised { rr, jtj, jtr } = sums;
        let mut a = DMatrix::<f64>::zeros(NN, NN);
        let mut pair = 0;
        for p in 0..NN {
            for q in p..NN {
                a[(p, q)] = jtj[pair];
                a[(q, p)] = jtj[pair];
                pair += 1;
            }
        }
        (0.5 * rr, a, DVector::from_row_slice(&jtr))
    }

    /// `|measured − predicted|` filtered torque of joint `i` for estimate `e` at every
    /// kept row (N·m).
    fn absolute_residuals(&self, i: usize, e: &Estimate) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.n);
        self.sweep_joint::<2>(i, std::slice::from_ref(&e.nonlinear), |_, fixed, _, phi| {
            out.push(fixed.residual(i, &e.linear, (phi[0], phi[1])).abs());
        });
        out
    }

    /// Huber weights from the residuals of estimate `e`: 1 within `k` robust standard
    /// deviations (1.4826 × median absolute residual, per joint), `k σ/|r|` beyond.
    pub(crate) fn reweight(&mut self, e: &Estimate, k: f64) {
        // The residuals do not depend on the weights: the old ones go first, and each
        // joint's residuals are computed twice (for the median, then for the weights)
        // rather than kept, so that no more than one residual vector is alive at once.
        // Rows at rest weigh 0 and take no part in the robust scale.
        self.weights = None;
        let limits = [0, 1].map(|i| {
            let mut abs = self.absolute_residuals(i, e);
            let mut rest = self.rest[i].iter().peekable();
            let mut row = 0;
            abs.retain(|_| {
                let at_rest = rest.next_if(|&&r| r as usize == row).is_some();
                row += 1;
                !at_rest
            });
            if abs.is_empty() {
                return 0.0;
            }
            let mid = abs.len() / 2;
            let sigma = 1.4826 * *abs.select_nth_unstable_by(mid, f64::total_cmp).1;
            k * sigma.max(1e-12)
        });
        let weights = [0, 1].map(|i| {
            let abs = self.absolute_residuals(i, e);
            let mut rest = self.rest[i].iter().peekable();
            abs.iter()
                .enumerate()
                .filter_map(|(row, x)| {
                    let at_rest = rest.next_if(|&&r| r as usize == row).is_some();
                    let row = u32::try_from(row).expect("fewer than 2^32 samples");
                    if at_rest {
                        return Some((row, 0.0));
                    }
                    // As `if |r| ≤ limit { 1 } else { limit/|r| }`, NaN included.
                    (!matches!(
                        x.partial_cmp(&limits[i]),
                        Some(Ordering::Less | Ordering::Equal)
                    ))
                    .then(|| (row, limits[i] / x))
                })
                .collect()
        });
        self.weights = Some(weights);
        self.refresh_gram();
    }

    /// RMS of the filtered torque residual per joint for estimate `e` over the fitted
    /// rows (outside the dwells at rest) (N·m).
    pub fn residual_rms(&self, e: &Estimate) -> [f64; 2] {
        let mut sum = [-0.0; 2];
        let mut next = [0usize; 2];
        self.sweep::<4>(std::slice::from_ref(&e.nonlinear), |row, fixed, _, phi| {
            for i in 0..2 {
                if self.rest[i]
                    .get(next[i])
                    .is_some_and(|&r| r as usize == row)
                {
                    next[i] += 1;
                    continue;
                }
                let r = fixed[i].residual(i, &e.linear, (phi[2 * i], phi[2 * i + 1]));
                sum[i] += r * r;
            }
        });
        let rows = self.fitted_rows();
        [0, 1].map(|i| (sum[i] / rows[i].max(1) as f64).sqrt())
    }

    /// Per joint, the weighted mean of the filtered-torque residual of estimate `e` under
    /// the fit's current weights (rows at rest weigh 0, outliers their Huber weight), with
    /// its standard error from the means of consecutive blocks of `block` rows (the
    /// residual is correlated over the filters' length): `(mean, standard error)` (N·m).
    /// A torque offset the model lacks shows here; [`crate::offset`] fits it.
    pub fn residual_mean(&self, e: &Estimate, block: usize) -> [(f64, f64); 2] {
        let block = block.max(1);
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

    /// Condition number of the regressor (columns scaled to unit norm) at `p`.
    pub(crate) fn condition_number(&self, p: &NonlinearParams) -> f64 {
        let [(g, _)] = self.normal_equations::<1, 4>(&[*p], None);
        stats::scaled_condition_number(&DMatrix::from_column_slice(NL, NL, g.as_slice()))
    }

    /// Standard errors, 95 % intervals and correlations from the Jacobian at the optimum
    /// `e`: the batch-means sandwich of [`crate::stats`], over time blocks of
    /// `covariance_block` seconds (both joints' rows at one time share a block). The
    /// bounds are ignored: a parameter at a bound is flagged instead.
    pub(crate) fn statistics(
        &self,
        e: &Estimate,
        covariance_block: f64,
    ) -> (Vec<ParameterEstimate>, DMatrix<f64>) {
        // The optimum, then each nonlinear parameter a central-difference step up and down.
        let theta = e.nonlinear.to_array();
        let mut points = [e.nonlinear; 1 + 2 * NN];
        let mut steps = [0.0; NN];
        for p in &PARAMETERS {
            if let Slot::Nonlinear {
                slot: k,
                difference_floor,
                ..
            } = p.slot
            {
                let h = 1e-4 * theta[k].abs().max(difference_floor);
                let (mut up, mut down) = (theta, theta);
                up[k] += h;
                down[k] -= h;
                points[1 + 2 * k] = NonlinearParams::from_array(up);
                points[2 + 2 * k] = NonlinearParams::from_array(down);
                steps[k] = h;
            }
        }
        // Blocks of time, log by log, numbered from each row.
        let mut first_block = Vec::with_capacity(self.logs.len());
        let mut block_size = Vec::with_capacity(self.logs.len());
        let mut blocks = 0usize;
        for log in &self.logs {
            let len = log.hi - log.lo;
            let target = (covariance_block / log.dt).round().max(1.0) as usize;
            // At least 10 blocks over all logs, or the variances themselves are too noisy.
            let size = target.min((len * self.logs.len() / 10).max(1));
            first_block.push((blocks, len));
            block_size.push(size);
            blocks += len.div_ceil(size);
        }
        let block_of = |row: usize| -> usize {
            let mut start = 0;
            for (l, &(b0, len)) in first_block.iter().enumerate() {
                if row < start + len {
                    return b0 + (row - start) / block_size[l];
                }
                start += len;
            }
            unreachable!("a kept row")
        };
        const PAIRS: usize = NP * (NP + 1) / 2;
        // Rows joint 1 then joint 2, as a stored Jacobian's would be.
        let mut hess = Sums::<PAIRS>::new(2 * self.n);
        let mut scores = DMatrix::<f64>::zeros(NP, blocks.max(1));
        let x = &e.linear;
        for i in 0..2 {
            let [fc, fs, _] = friction_slots(i).map(|k| x[k]);
            self.sweep_joint::<{ 2 * (1 + 2 * NN) }>(i, &points, |row, fixed, w, phi| {
                let block = block_of(row);
                // Weighted Jacobian √w ∂(predicted torque)/∂θ (= −∂r/∂θ; the sign cancels
                // in H and S) in report order, and the weighted residual.
                let sw = w.sqrt();
                let phi_at = |j: usize| (phi[2 * j], phi[2 * j + 1]);
                let (c0, s0) = phi_at(0);
                let mut jac = [0.0; NP];
                for (k, p) in PARAMETERS.iter().enumerate() {
                    let v = match p.slot {
                        Slot::Linear { column, .. } => match column {
                            Column::Mass(j) => fixed.mass[j],
                            Column::Coulomb(j) if j == i => c0,
                            Column::Static(j) if j == i => s0,
                            Column::Viscous(j) if j == i => fixed.viscous,
                            _ => 0.0,
                        },
                        Slot::Nonlinear { slot, .. } => {
                            let (cu, su) = phi_at(1 + 2 * slot);
                            let (cd, sd) = phi_at(2 + 2 * slot);
                            let du = fc * cu + fs * su;
                            let dd = fc * cd + fs * sd;
                            (du - dd) / (2.0 * steps[slot])
                        }
                    };
                    jac[k] = v * sw;
                }
                let r = fixed.residual(i, x, (c0, s0)) * sw;
                let mut terms = [0.0; PAIRS];
                let mut pair = 0;
                for a in 0..NP {
                    for b in a..NP {
                        terms[pair] = jac[a] * jac[b];
                        pair += 1;
                    }
                    scores[(a, block)] += jac[a] * r;
                }
                hess.add(i * self.n + row, &terms);
            });
        }
        let hess = hess.totals();
        let mut h = DMatrix::<f64>::zeros(NP, NP);
        let mut pair = 0;
        for a in 0..NP {
            for b in a..NP {
                h[(a, b)] = hess[pair];
                h[(b, a)] = hess[pair];
                pair += 1;
            }
        }
        let cov = stats::sandwich(&h, &stats::batch_means(&scores));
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

/// Where a residual's energy lies: in the dwells at rest and near velocity reversals,
/// each as `(share of Σ r², share of the rows)`. A share of energy well above the share
/// of rows says the residual concentrates there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegimeShares {
    /// Dwells at rest.
    pub rest: (f64, f64),
    /// Near velocity reversals, outside the dwells.
    pub reversal: (f64, f64),
    /// Number of dwells at rest (runs of consecutive rows at rest).
    pub dwells: usize,
    /// Number of runs of consecutive rows near reversals.
    pub reversals: usize,
}

/// Runs of consecutive rows in `rows` (increasing).
fn episodes(rows: &[u32]) -> usize {
    rows.windows(2).filter(|w| w[1] != w[0] + 1).count() + usize::from(!rows.is_empty())
}

/// What a dwell at rest is: a joint held by friction, where the friction is whatever
/// holds it (anything up to `fs`), not a function of the measured velocity, so that its
/// samples say nothing the friction law could fit. A dwell is a run of at least
/// `duration` seconds over which the joint's filtered velocity stays below `speed`.
/// A reversal at acceleration `a` crosses that band in `2 speed/|a|`: with the defaults
/// (0.01 rad/s, 0.1 s) every reversal at `|a| ≥ 0.2` rad/s² stays in the fit, and with it
/// the samples that inform the Gaussian term; a joint that sticks at a reversal for
/// longer is held, and leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestDwell {
    /// Largest filtered `|θ̇|` of a joint at rest (rad/s).
    pub speed: f64,
    /// Shortest dwell (s).
    pub duration: f64,
}

impl Default for RestDwell {
    fn default() -> Self {
        Self {
            speed: 0.01,
            duration: 0.1,
        }
    }
}

/// The kept samples `lo..hi` of one joint in dwells at rest, and those near a reversal
/// outside them (within half a period of the torque filter's `cutoff` (Hz) of a sign
/// change of the velocity `v`: as far as the parallel filter spreads a friction step), each
/// in increasing order.
fn regimes(
    v: impl Fn(usize) -> f64,
    lo: usize,
    hi: usize,
    dt: f64,
    settings: &FitSettings,
    cutoff: f64,
) -> (Vec<usize>, Vec<usize>) {
    let mut rest = Vec::new();
    if let Some(dwell) = settings.rest {
        let shortest = (dwell.duration / dt).ceil().max(1.0) as usize;
        let mut run_start = None;
        for k in lo..=hi {
            let slow = k < hi && v(k).abs() < dwell.speed;
            match (slow, run_start) {
                (true, None) => run_start = Some(k),
                (false, Some(start)) => {
                    if k - start >= shortest {
                        rest.extend(start..k);
                    }
                    run_start = None;
                }
                _ => {}
            }
        }
    }
    let half = ((0.5 / cutoff) / dt).round() as usize;
    let mut near = vec![false; hi - lo];
    let mut last_sign = 0.0;
    for k in lo..hi {
        let s = v(k).signum();
        if v(k) != 0.0 {
            if last_sign != 0.0 && s != last_sign {
                let (a, b) = (k.saturating_sub(half).max(lo), (k + half).min(hi));
                near[a - lo..b - lo].iter_mut().for_each(|x| *x = true);
            }
            last_sign = s;
        }
    }
    let mut at_rest = rest.iter().peekable();
    let reversal = (lo..hi)
        .filter(|&k| {
            let resting = at_rest.next_if(|&&r| r == k).is_some();
            near[k - lo] && !resting
        })
        .collect();
    (rest, reversal)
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
    use crate::synth::{standard_excitation, synthesize, SynthSettings};

    #[test]
    fn episodes_count_runs_of_consecutive_rows() {
        assert_eq!(episodes(&[]), 0);
        assert_eq!(episodes(&[4]), 1);
        assert_eq!(episodes(&[1, 2, 3, 7, 8, 20]), 3);
    }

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
    }
}
