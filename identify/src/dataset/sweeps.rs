//! The sweeps of a [`Dataset`]: the friction columns at several points of the nonlinear
//! parameters, filtered and consumed row by row (in parallel chunks on a long log), and
//! what the solvers ask of them: normal equations, linear solutions, the projected
//! residual's cost and linearisation.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use rayon::prelude::*;
use scara_models::friction::FrictionSample;

use super::{Dataset, Fixed, Solved};
use crate::linear::LinearSolution;
use crate::params::{friction_slots, mass_slots, NL, NN};
use crate::regressor::NonlinearParams;
use crate::sweep::{PointSet, Sums};

/// Kept samples per chunk of a parallel sweep ([`Dataset::sweep_chunks`]): long enough
/// that the filters' warm-up before each costs a few per cent of it.
const CHUNK: usize = 1 << 16;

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
    /// Stream filtered signals computed from each sample's motion over the kept rows of
    /// every log, in order: `visit(row, fixed columns, weights, filtered)`.
    pub(super) fn sweep_lanes<const L: usize>(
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
    pub(super) fn chunks(&self) -> Vec<(usize, usize, std::ops::Range<usize>)> {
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
    pub(super) fn sweep_chunks<const L: usize, A: Send>(
        &self,
        lanes: impl Fn(&[[f64; 2]; 2]) -> [f64; L] + Sync,
        init: impl Fn() -> A + Sync,
        visit: impl Fn(&mut A, usize, &[Fixed; 2], [f64; 2], &[f64; L]) + Sync,
    ) -> Vec<A> {
        // Long data (many chunks, on every thread) filter each chunk's backward pass in
        // blocks, to hold a block's forward values per thread; short data (one chunk) as
        // one block, `filtfilt`'s own arithmetic.
        let blocks = self.chunked();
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
                    blocks,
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
    pub(super) fn friction_lanes<'s, const L: usize>(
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
    pub(super) fn sweep<const L: usize>(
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
    pub(super) fn sweep_joint<const L: usize>(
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
    pub(super) fn normal_equations<const P: usize, const L: usize>(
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
    pub(super) fn assemble_normal_equations(
        &self,
        t: &[f64; 26],
    ) -> (SMatrix<f64, NL, NL>, SVector<f64, NL>) {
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
    pub(super) fn projection_scale(&self) -> f64 {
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
}

/// Lanes per joint of [`Dataset::fused_linearisation`]: `φc, φs` at the base, then the
/// forward differences `Δφc, Δφs` of each neighbour.
const FUSED: usize = 2 + 2 * NN;

/// Columns per joint that the lanes are multiplied by: the lanes, `[Y_m1, Y_m2, Y_m4, v]`
/// and `y`. The sums are a full `FUSED × RIGHT` block (the lanes' products twice over)
/// so that the loop over a row is regular and the compiler vectorises it.
const RIGHT: usize = FUSED + 5;

impl Dataset {
    /// [`Dataset::solve_linear_at`] at the forward neighbours of `base` and then
    /// [`Dataset::projected_linearisation`] from them, in one sweep instead of two: the
    /// sweep gathers the weighted products of the base's friction columns and of the
    /// neighbours' forward differences `(φ(p_k) − φ(p_0))/h_k` with the fixed columns, `y`
    /// and one another, from which each neighbour's normal equations, and after its
    /// solution the Jacobian's `JᵀJ` and `Jᵀr`, are sums of products. The differences
    /// are taken per sample before filtering (the filter is linear), so no sum cancels
    /// what it is made of. `points[0]` is the base, `points[k + 1]` the neighbour a step
    /// `steps[k]` of the search variable away. `base` is the base's linear solution where
    /// it is known; otherwise it is solved from the same products, and its residual sum of
    /// squares returned (else `NaN`).
    pub(crate) fn fused_linearisation(
        &self,
        base: Option<&Solved>,
        points: &[NonlinearParams; 1 + NN],
        steps: [f64; NN],
    ) -> Result<Fused, FusedFailure> {
        let set = PointSet::new(points);
        let (form, sign) = (self.gaussian, self.sign);
        let lanes = |m: &[[f64; 2]; 2]| -> [f64; 2 * FUSED] {
            let mut out = [0.0; 2 * FUSED];
            for i in 0..2 {
                let sample = FrictionSample::new(form, sign, m[i][0], m[i][1]);
                let mut at = [(0.0, 0.0); 1 + NN];
                set.columns(&sample, |j, phi| at[j] = phi);
                let o = FUSED * i;
                out[o] = at[0].0;
                out[o + 1] = at[0].1;
                for k in 0..NN {
                    out[o + 2 + 2 * k] = (at[k + 1].0 - at[0].0) / steps[k];
                    out[o + 3 + 2 * k] = (at[k + 1].1 - at[0].1) / steps[k];
                }
            }
            out
        };
        let parts = self.sweep_chunks(
            lanes,
            || [[[0.0; RIGHT]; FUSED]; 2],
            |acc: &mut [[[f64; RIGHT]; FUSED]; 2], _, fixed, w, phi| {
                for i in 0..2 {
                    let cols = fixed[i].columns();
                    let mut right = [0.0; RIGHT];
                    right[..FUSED].copy_from_slice(&phi[FUSED * i..FUSED * (i + 1)]);
                    right[FUSED..FUSED + 4].copy_from_slice(&cols);
                    right[FUSED + 4] = fixed[i].y;
                    for (row, &za) in acc[i].iter_mut().zip(&right[..FUSED]) {
                        let wa = w[i] * za;
                        for (s, r) in row.iter_mut().zip(&right) {
                            *s += wa * r;
                        }
                    }
                }
            },
        );
        let mut sums = [[[0.0; RIGHT]; FUSED]; 2];
        for part in &parts {
            for (total, p) in sums.iter_mut().zip(part) {
                for (t, v) in total.iter_mut().flatten().zip(p.iter().flatten()) {
                    *t += v;
                }
            }
        }
        // Per joint, the weighted Gram matrix of z = [Y_m1, Y_m2, Y_m4, v, lanes] and its
        // products with y.
        const Z: usize = 4 + FUSED;
        let gram: [(SMatrix<f64, Z, Z>, SVector<f64, Z>); 2] = std::array::from_fn(|i| {
            let s = &sums[i];
            let mut g = SMatrix::<f64, Z, Z>::zeros();
            let mut gy = SVector::<f64, Z>::zeros();
            for r in 0..4 {
                for c in 0..4 {
                    g[(r, c)] = self.fixed_gram[i][r][c];
                }
                gy[r] = self.fixed_h[i][r];
            }
            for a in 0..FUSED {
                for c in 0..4 {
                    g[(4 + a, c)] = s[a][FUSED + c];
                    g[(c, 4 + a)] = s[a][FUSED + c];
                }
                gy[4 + a] = s[a][FUSED + 4];
                // The upper triangle, mirrored: both halves are the same sums.
                for b in a..FUSED {
                    g[(4 + a, 4 + b)] = s[a][b];
                    g[(4 + b, 4 + a)] = s[a][b];
                }
            }
            (g, gy)
        });
        // The linear solution of the base (`None`) or of neighbour `k`: its columns are the
        // base's plus h times the differences.
        let solve = |neighbour: Option<usize>| -> LinearSolution {
            let (h, dc, ds) = match neighbour {
                Some(k) => (steps[k], 6 + 2 * k, 7 + 2 * k),
                None => (0.0, 6, 7),
            };
            let (c0, s0) = (4, 5);
            let mut t = [0.0; 26];
            for (i, (g, gy)) in gram.iter().enumerate() {
                let b = 13 * i;
                for col in 0..4 {
                    t[b + col] = g[(c0, col)] + h * g[(dc, col)];
                    t[b + 4 + col] = g[(s0, col)] + h * g[(ds, col)];
                }
                t[b + 8] = gy[c0] + h * gy[dc];
                t[b + 9] = gy[s0] + h * gy[ds];
                t[b + 10] = g[(c0, s0)] + h * (g[(c0, ds)] + g[(dc, s0)]) + h * h * g[(dc, ds)];
                t[b + 11] = g[(c0, c0)] + 2.0 * h * g[(c0, dc)] + h * h * g[(dc, dc)];
                t[b + 12] = g[(s0, s0)] + 2.0 * h * g[(s0, ds)] + h * h * g[(ds, ds)];
            }
            let (g, hv) = self.assemble_normal_equations(&t);
            LinearSolution::new(&g, &hv, self.yy)
        };
        let (base, rss) = match base {
            Some(b) => (*b, f64::NAN),
            None => {
                let s = solve(None);
                if s.failure.is_some() {
                    return Err(FusedFailure::Base);
                }
                ((points[0], s.x), s.rss)
            }
        };
        let mut neighbours = [base; NN];
        for k in 0..NN {
            let s = solve(Some(k));
            if s.failure.is_some() {
                return Err(FusedFailure::Neighbour);
            }
            neighbours[k] = (points[k + 1], s.x);
        }
        // The Jacobian's column k is −√w scale (z · u_k), the residual √w scale (y − z · v).
        let x0 = &base.1;
        let [m1, m2, m4] = mass_slots();
        let scale2 = 1.0 / self.weighted_yy();
        let mut jtj = DMatrix::<f64>::zeros(NN, NN);
        let mut jtr = DVector::<f64>::zeros(NN);
        for (i, (g, gy)) in gram.iter().enumerate() {
            let [fc, fs, fv] = friction_slots(i);
            let coefficients = |x: &[f64; NL]| [x[m1], x[m2], x[m4], x[fv], x[fc], x[fs]];
            let b0 = coefficients(x0);
            let mut v = SVector::<f64, Z>::zeros();
            for (slot, value) in b0.iter().enumerate() {
                v[slot] = *value;
            }
            let u: [SVector<f64, Z>; NN] = std::array::from_fn(|k| {
                let bk = coefficients(&neighbours[k].1);
                let mut u = SVector::<f64, Z>::zeros();
                for slot in 0..6 {
                    u[slot] = (bk[slot] - b0[slot]) / steps[k];
                }
                u[6 + 2 * k] = bk[4];
                u[7 + 2 * k] = bk[5];
                u
            });
            let residual = gy - g * v;
            for a in 0..NN {
                let gu = g * u[a];
                for b in a..NN {
                    let value = scale2 * u[b].dot(&gu);
                    jtj[(a, b)] += value;
                    if a != b {
                        jtj[(b, a)] += value;
                    }
                }
                jtr[a] -= scale2 * u[a].dot(&residual);
            }
        }
        Ok(Fused {
            base,
            rss,
            neighbours,
            jtj,
            jtr,
        })
    }
}

/// What [`Dataset::fused_linearisation`] gives.
pub(crate) struct Fused {
    /// The base and its linear solution.
    pub base: Solved,
    /// The base's residual sum of squares, where the sweep solved it (else `NaN`).
    pub rss: f64,
    /// The neighbours and their linear solutions (the search needs only the Jacobian;
    /// the tests compare them).
    #[cfg_attr(not(test), allow(dead_code))]
    pub neighbours: [Solved; NN],
    /// `JᵀJ` of the projected residual.
    pub jtj: DMatrix<f64>,
    /// `Jᵀr`.
    pub jtr: DVector<f64>,
}

/// Why [`Dataset::fused_linearisation`] gave nothing: the base's or a neighbour's linear
/// problem failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FusedFailure {
    /// The base's.
    Base,
    /// A neighbour's.
    Neighbour,
}
