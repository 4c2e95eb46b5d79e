//! The refinement's problem: the windows, their simulation from their initial states, and
//! what a round freezes for each (the projection that eliminates its initial angles and
//! velocities, and its robust and bounded-influence weight).

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::DMatrix;
use rayon::prelude::*;
use scara_models::{FrictionModel, MassUncertainty, Plant, RobotParams, SignFunction};

use super::window_stats::{joint_rms, leverage_caps, median, LEVERAGE_CAP};
use super::windows::{ShotLog, Window};
use super::NZ;
use crate::fit::Progress;
use crate::lm::Residuals;
use crate::refine::from_u;

/// What stays fixed within a round for one window: the initial-state offsets, an
/// orthonormal basis of the scaled sensitivity to them and the triangular factor, and
/// its weight.
#[derive(Debug, Clone)]
pub(super) struct Frozen {
    /// Offsets of the initial angles and velocities from the log's estimate.
    z: [f64; NZ],
    /// Columns of `Q` (each of the window's `2 len` scaled residuals).
    q: Vec<Vec<f64>>,
    /// `S = Q R` restricted to the kept columns: `r[j]` is row `j` of `R` over the kept
    /// columns, `kept[j]` the offset that column `j` of `Q` stands for.
    r: Vec<Vec<f64>>,
    kept: Vec<usize>,
    /// Weight of the window's residuals: `huber · leverage`.
    pub(super) weight: f64,
    /// The Huber (or Hampel) factor on the window's standardised RMS residual.
    pub(super) huber: f64,
    /// The factor that bounds the window's leverage ([`leverage_caps`]).
    pub(super) leverage: f64,
}

impl Frozen {
    pub(super) fn new() -> Self {
        Self {
            z: [0.0; NZ],
            q: Vec::new(),
            r: Vec::new(),
            kept: Vec::new(),
            weight: 1.0,
            huber: 1.0,
            leverage: 1.0,
        }
    }

    /// `r − Q Qᵀ r` in place; returns `Qᵀ r`.
    fn project(&self, r: &mut [f64]) -> Vec<f64> {
        let mut coef = Vec::with_capacity(self.q.len());
        for col in &self.q {
            let c: f64 = col.iter().zip(r.iter()).map(|(a, b)| a * b).sum();
            for (x, a) in r.iter_mut().zip(col) {
                *x -= c * a;
            }
            coef.push(c);
        }
        coef
    }

    /// The least-squares offsets `δz = R⁻¹ Qᵀ r` for the coefficients `Qᵀ r`.
    fn offsets(&self, coef: &[f64]) -> [f64; NZ] {
        let m = coef.len();
        let mut x = vec![0.0; m];
        for j in (0..m).rev() {
            let s: f64 = (j + 1..m).map(|c| self.r[j][c] * x[c]).sum();
            x[j] = (coef[j] - s) / self.r[j][j];
        }
        let mut dz = [0.0; NZ];
        for (j, &k) in self.kept.iter().enumerate() {
            dz[k] = x[j];
        }
        dz
    }
}

/// An orthonormal basis of the columns of `s` by modified Gram–Schmidt, twice, dropping
/// columns that are (numerically) combinations of earlier ones; `(Q, R, kept)` as in
/// [`Frozen`].
fn orthonormal_basis(s: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<usize>) {
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut kept = Vec::new();
    let mut coefficients: Vec<Vec<f64>> = Vec::new();
    for (k, col) in s.iter().enumerate() {
        let norm0 = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut v = col.clone();
        let mut c = vec![0.0; q.len()];
        for _ in 0..2 {
            for (j, b) in q.iter().enumerate() {
                let d: f64 = b.iter().zip(&v).map(|(a, x)| a * x).sum();
                for (x, a) in v.iter_mut().zip(b) {
                    *x -= d * a;
                }
                c[j] += d;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm0 > 0.0 && norm > 1e-9 * norm0 {
            for x in &mut v {
                *x /= norm;
            }
            c.push(norm);
            q.push(v);
            kept.push(k);
            coefficients.push(c);
        }
    }
    // Row j of R over the kept columns: the coefficient of Q_j in each kept column.
    let m = q.len();
    let r = (0..m)
        .map(|j| {
            (0..m)
                .map(|c| coefficients[c].get(j).copied().unwrap_or(0.0))
                .collect()
        })
        .collect();
    (q, r, kept)
}

/// One window's state at the start of a round.
pub(super) struct Linearised {
    /// Unscaled angle error at the (updated) offsets.
    error: Vec<f64>,
    /// Its sensitivity to the offsets, `−∂e/∂z` (at the offsets before the update).
    sensitivity: Vec<Vec<f64>>,
    /// The offsets the error is at.
    z: [f64; NZ],
}

/// The windows of a set of logs, their simulation and their frozen projections: the
/// problem data of the refinement.
pub(super) struct Shooting<'a> {
    pub(super) logs: Vec<ShotLog>,
    pub(super) windows: Vec<Window>,
    pub(super) robot: &'a RobotParams,
    pub(super) sign: SignFunction,
    pub(super) accel_filter_tau: f64,
    /// Per-joint residual scales (rad).
    pub(super) scale: [f64; 2],
    pub(super) frozen: Vec<Frozen>,
    pub(super) difference_step: f64,
    pub(super) simulations: &'a AtomicUsize,
    pub(super) progress: Progress<'a>,
    pub(super) expected: usize,
}

impl Shooting<'_> {
    fn plant(&self, u: &[f64]) -> Option<Plant> {
        let robot = from_u(u).apply(self.robot);
        robot.validate().ok()?;
        Some(Plant {
            robot,
            friction: FrictionModel::StribeckGaussian,
            sign: self.sign,
            uncertainty: MassUncertainty::NONE,
            payload: 0.0,
            accel_filter_tau: self.accel_filter_tau,
        })
    }

    /// Logged less simulated angles over window `w` from its estimated state offset by
    /// `z`, with `perturbation[k]` added to the torque of the window's sample `k`,
    /// unscaled, samples in order, joints interleaved; `None` if the simulation diverged.
    fn window_error(
        &self,
        plant: &Plant,
        w: &Window,
        z: &[f64; NZ],
        perturbation: Option<&[[f64; 2]]>,
    ) -> Option<Vec<f64>> {
        let log = &self.logs[w.log];
        let mut x = log.state[w.start];
        for (k, dz) in z.iter().enumerate() {
            x[k] += dz;
        }
        let d = |j: usize| perturbation.map_or([0.0; 2], |p| p[j.min(p.len() - 1)]);
        let mut out = Vec::with_capacity(2 * w.len);
        for j in 0..w.len {
            if j > 0 {
                x = log.advance(plant, &x, w.start + j - 1, d(j - 1), d(j));
                if !x.iter().all(|v| v.is_finite()) {
                    return None;
                }
            }
            let m = log.q[w.start + j];
            out.push(m[0] - x[0]);
            out.push(m[1] - x[1]);
        }
        Some(out)
    }

    /// Scale a window's interleaved angle errors by the joints' scales.
    fn scaled(&self, mut e: Vec<f64>) -> Vec<f64> {
        let inv = [1.0 / self.scale[0], 1.0 / self.scale[1]];
        for (k, x) in e.iter_mut().enumerate() {
            *x *= inv[k % 2];
        }
        e
    }

    /// Each window at `u`: its error at its offsets, their sensitivity, the offsets
    /// moved to their least-squares values (Gauss–Newton with backtracking); `None` for
    /// windows that could not be simulated.
    pub(super) fn linearise(&self, u: &[f64]) -> Vec<Option<Linearised>> {
        let Some(plant) = self.plant(u) else {
            return (0..self.windows.len()).map(|_| None).collect();
        };
        self.count(1 + NZ + 1);
        self.windows
            .par_iter()
            .zip(&self.frozen)
            .map(|(w, f)| {
                let base = self.window_error(&plant, w, &f.z, None)?;
                let mut cols: Vec<Vec<f64>> = Vec::with_capacity(NZ);
                for k in 0..NZ {
                    // Angles by a micro-radian, velocities by ten: far below the friction's
                    // smoothing scale (1e-3 rad/s), far above rounding.
                    let h = if k < 2 { 1e-6 } else { 1e-5 };
                    let mut z = f.z;
                    z[k] += h;
                    let e = self.window_error(&plant, w, &z, None)?;
                    // q_sim rises by S δz where e = q_log − q_sim falls.
                    cols.push(base.iter().zip(&e).map(|(b, x)| (b - x) / h).collect());
                }
                // The offsets' Gauss–Newton step in the scaled metric, halved until the
                // window's error falls (a window through a reversal is far from linear in
                // its initial velocity).
                let scaled_cols: Vec<Vec<f64>> =
                    cols.iter().map(|c| self.scaled(c.clone())).collect();
                let (q, r, kept) = orthonormal_basis(&scaled_cols);
                let basis = Frozen {
                    q,
                    r,
                    kept,
                    ..Frozen::new()
                };
                let mut projected = self.scaled(base.clone());
                let coef = basis.project(&mut projected);
                let dz = basis.offsets(&coef);
                let norm = |e: &[f64]| self.scaled(e.to_vec()).iter().map(|x| x * x).sum::<f64>();
                let before = norm(&base);
                let (mut z, mut error) = (f.z, base);
                let mut step = 1.0;
                for _ in 0..4 {
                    let mut trial = f.z;
                    for (t, d) in trial.iter_mut().zip(dz) {
                        *t += step * d;
                    }
                    if let Some(e) = self.window_error(&plant, w, &trial, None) {
                        if norm(&e) < before {
                            (z, error) = (trial, e);
                            break;
                        }
                    }
                    step *= 0.5;
                }
                Some(Linearised {
                    error,
                    sensitivity: cols,
                    z,
                })
            })
            .collect()
    }

    fn count(&self, n: usize) {
        let done = self.simulations.fetch_add(n, Ordering::Relaxed) + n;
        (self.progress)("refine", (done as f64 / self.expected as f64).min(0.99));
    }

    /// Offsets of the first residual of each window in the residual vector, and the end.
    pub(super) fn offsets(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.windows.len() + 1);
        let mut o = 0;
        out.push(0);
        for w in &self.windows {
            o += 2 * w.len;
            out.push(o);
        }
        out
    }

    /// Freeze a round at the point of `lin`: the per-joint scales (on the first round
    /// only), the offsets, the projections and the weights. Returns the RMS projected
    /// residual per joint (rad) over all windows.
    pub(super) fn freeze(
        &mut self,
        lin: &[Linearised],
        huber_k: f64,
        first: bool,
        redescend: bool,
        information: Option<&[DMatrix<f64>]>,
    ) -> [f64; 2] {
        if first {
            // Both joints' angles are in radians: unit scales to find the scales, the
            // median over the windows of each joint's RMS projected residual.
            let rms: Vec<[f64; 2]> = lin
                .par_iter()
                .map(|l| {
                    let (q, _, _) = orthonormal_basis(&l.sensitivity);
                    let mut p = l.error.clone();
                    Frozen { q, ..Frozen::new() }.project(&mut p);
                    joint_rms(&p)
                })
                .collect();
            self.scale = [0, 1].map(|i| {
                let mut v: Vec<f64> = rms.iter().map(|r| r[i]).collect();
                median(&mut v).max(1e-12)
            });
        }
        let frozen: Vec<(Frozen, f64)> = lin
            .par_iter()
            .map(|l| {
                let cols: Vec<Vec<f64>> = l
                    .sensitivity
                    .iter()
                    .map(|c| self.scaled(c.clone()))
                    .collect();
                let (q, r, kept) = orthonormal_basis(&cols);
                let f = Frozen {
                    z: l.z,
                    q,
                    r,
                    kept,
                    ..Frozen::new()
                };
                let mut p = self.scaled(l.error.clone());
                f.project(&mut p);
                let rms = (p.iter().map(|x| x * x).sum::<f64>() / p.len().max(1) as f64).sqrt();
                (f, rms)
            })
            .collect();
        // Robust weights by window on the RMS residual in units of the window's expected
        // level: Huber, or Hampel's three-part redescending weights.
        let standardised: Vec<f64> = frozen.iter().map(|(_, rms)| *rms).collect();
        let a = huber_k * median(&mut standardised.clone()).max(f64::MIN_POSITIVE);
        let (b, c) = (HAMPEL_B * a, HAMPEL_C * a);
        let old: Vec<f64> = self.frozen.iter().map(|f| f.weight).collect();
        let mut frozen: Vec<Frozen> = frozen
            .into_iter()
            .zip(&standardised)
            .map(|((mut f, _), &t)| {
                f.huber = if t <= a {
                    1.0
                } else if !redescend || t <= b {
                    a / t
                } else if t < c {
                    a / t * (c - t) / (c - b)
                } else {
                    0.0
                };
                f.weight = f.huber;
                f
            })
            .collect();
        // Bounded influence: the windows' information from the last Jacobian (taken with
        // the old weights, which are divided out), each window's leverage capped.
        if let Some(info) = information.filter(|i| i.len() == frozen.len()) {
            let unweighted: Vec<DMatrix<f64>> = info
                .iter()
                .zip(&old)
                .map(|(h, w)| if *w > 0.0 { h / *w } else { h * 0.0 })
                .collect();
            let base: Vec<f64> = frozen.iter().map(|f| f.weight).collect();
            for (f, cap) in frozen
                .iter_mut()
                .zip(leverage_caps(&unweighted, &base, LEVERAGE_CAP))
            {
                f.leverage = cap;
                f.weight *= cap;
            }
        }
        self.frozen = frozen;
        self.projected_rms(lin)
    }

    /// RMS projected residual per joint (rad) of `lin` under the frozen projections.
    pub(super) fn projected_rms(&self, lin: &[Linearised]) -> [f64; 2] {
        let mut sum = [0.0; 2];
        let mut n = 0usize;
        for (l, (f, w)) in lin.iter().zip(self.frozen.iter().zip(&self.windows)) {
            let mut p = self.scaled(l.error.clone());
            f.project(&mut p);
            let joint = joint_rms(&p);
            for i in 0..2 {
                sum[i] += (joint[i] * self.scale[i]).powi(2) * w.len as f64;
            }
            n += w.len;
        }
        sum.map(|s| (s / n.max(1) as f64).sqrt())
    }
}

impl Residuals for Shooting<'_> {
    /// The projected, scaled and weighted angle errors of every window, window by window.
    fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
        let plant = self.plant(u)?;
        self.count(1);
        let parts: Option<Vec<Vec<f64>>> = self
            .windows
            .par_iter()
            .zip(&self.frozen)
            .map(|(w, f)| {
                let mut r = self.scaled(self.window_error(&plant, w, &f.z, None)?);
                f.project(&mut r);
                let s = f.weight.sqrt();
                for x in &mut r {
                    *x *= s;
                }
                Some(r)
            })
            .collect();
        Some(parts?.concat())
    }

    fn step(&self, u: &[f64], k: usize) -> f64 {
        self.difference_step * u[k].abs().max(1e-2)
    }
}

/// Hampel's redescending weights by window: Huber's `a/t` up to `b = HAMPEL_B · a`, falling
/// linearly to zero at `c = HAMPEL_C · a`, zero beyond (`a` the Huber threshold, `t` a
/// window's RMS residual in units of its expected level). A stick–slip bifurcation that the
/// simulation takes and the arm did not (or the reverse) leaves a window 30 to 400 times
/// the median even at the true parameters (measured on the baseline class from the true
/// states: the logged torque's noise decides the outcome); with Huber's weight alone such
/// a window still outweighs dozens of ordinary ones.
const HAMPEL_B: f64 = 2.0;
const HAMPEL_C: f64 = 4.0;
