//! The statistics of a fitted [`Dataset`]: the regressor's condition number and the
//! parameters' standard errors (a batch-means sandwich over blocks of time) and
//! correlations.

use nalgebra::DMatrix;
use scara_models::friction::FrictionSample;

use super::Dataset;
use crate::params::{
    friction_slots, linear_constraints, linear_slot, Column, Estimate, Parameter, Slot, NL, NN, NP,
    PARAMETERS,
};
use crate::regressor::NonlinearParams;
use crate::report::ParameterEstimate;
use crate::stats;
use crate::sweep::{PointSet, Sums};

impl Dataset {
    /// The bounded linear solution at `p` ([`Dataset::solve_linear`]) and the condition
    /// number of the regressor there (columns scaled to unit norm), from one sweep.
    pub(crate) fn solve_linear_and_condition(
        &self,
        p: &NonlinearParams,
    ) -> (crate::linear::LinearSolution, f64) {
        let [(g, h)] = self.normal_equations::<1, 4>(&[*p], None);
        let condition =
            stats::scaled_condition_number(&DMatrix::from_column_slice(NL, NL, g.as_slice()));
        (
            crate::linear::LinearSolution::new(&g, &h, self.yy),
            condition,
        )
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
        let x = &e.linear;
        let coefficients = [0, 1].map(|i| friction_slots(i).map(|k| x[k]));
        // One row of one joint: the weighted Jacobian √w ∂(predicted torque)/∂θ (= −∂r/∂θ;
        // the sign cancels in H and S) in report order, and the weighted residual.
        let row_terms =
            |i: usize, fixed: &super::Fixed, w: f64, phi_at: &dyn Fn(usize) -> (f64, f64)| {
                let [fc, fs, _] = coefficients[i];
                let sw = w.sqrt();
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
                let mut score = [0.0; NP];
                let mut pair = 0;
                for a in 0..NP {
                    for b in a..NP {
                        terms[pair] = jac[a] * jac[b];
                        pair += 1;
                    }
                    score[a] = jac[a] * r;
                }
                (terms, score)
            };
        let mut scores = DMatrix::<f64>::zeros(NP, blocks.max(1));
        let hess: [f64; PAIRS] = if self.chunked() {
            // A long log: joint by joint, a sweep of parallel chunks each, each chunk with
            // its sums and its blocks' scores, added in row order.
            struct Part {
                hess: [f64; PAIRS],
                scores: Vec<(usize, [f64; NP])>,
            }
            let set = PointSet::new(&points);
            let (form, sign) = (self.gaussian, self.sign);
            let mut parts = Vec::new();
            for i in 0..2 {
                let lanes = |m: &[[f64; 2]; 2]| -> [f64; 2 * (1 + 2 * NN)] {
                    let mut out = [0.0; 2 * (1 + 2 * NN)];
                    let sample = FrictionSample::new(form, sign, m[i][0], m[i][1]);
                    set.columns(&sample, |j, (c, s)| {
                        out[2 * j] = c;
                        out[2 * j + 1] = s;
                    });
                    out
                };
                parts.extend(self.sweep_chunks(
                    lanes,
                    || Part {
                        hess: [0.0; PAIRS],
                        scores: Vec::new(),
                    },
                    |part: &mut Part, row, fixed, w, phi| {
                        let block = block_of(row);
                        if part.scores.last().is_none_or(|(b, _)| *b != block) {
                            part.scores.push((block, [0.0; NP]));
                        }
                        let phi_at = |j: usize| (phi[2 * j], phi[2 * j + 1]);
                        let (terms, score) = row_terms(i, &fixed[i], w[i], &phi_at);
                        part.hess.iter_mut().zip(&terms).for_each(|(h, t)| *h += t);
                        let last = &mut part.scores.last_mut().expect("just pushed").1;
                        last.iter_mut().zip(&score).for_each(|(s, t)| *s += t);
                    },
                ));
            }
            let mut hess = [0.0; PAIRS];
            for part in &parts {
                hess.iter_mut().zip(&part.hess).for_each(|(h, t)| *h += t);
                for (block, score) in &part.scores {
                    for (a, v) in score.iter().enumerate() {
                        scores[(a, *block)] += v;
                    }
                }
            }
            hess
        } else {
            // Rows joint 1 then joint 2, as a stored Jacobian's would be.
            let mut hess = Sums::<PAIRS>::new(2 * self.n);
            for i in 0..2 {
                self.sweep_joint::<{ 2 * (1 + 2 * NN) }>(i, &points, |row, fixed, w, phi| {
                    let block = block_of(row);
                    let phi_at = |j: usize| (phi[2 * j], phi[2 * j + 1]);
                    let (terms, score) = row_terms(i, fixed, w, &phi_at);
                    for (a, v) in score.iter().enumerate() {
                        scores[(a, block)] += v;
                    }
                    hess.add(i * self.n + row, &terms);
                });
            }
            hess.totals()
        };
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
