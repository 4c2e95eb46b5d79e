//! Output-error refinement by multiple shooting (MODEL.md section 5): the model crate's
//! plant driven by the logged torques over short windows, each window started from the
//! state estimated at its start, fitted to the logged angles. It needs neither the
//! controller nor a reference, so it runs on any log.
//!
//! - **Windows.** The log (less the position filter's edge at each end) is cut into
//!   consecutive windows of [`ShootingSettings::window`] seconds. Short enough that the
//!   open-loop simulation of the arm (a double integrator with friction) stays near the
//!   log and depends smoothly on the parameters; long enough that a parameter's effect,
//!   which grows like `t²/2 · M⁻¹ Δτ` from the window's start, stands above the encoder's
//!   resolution after the window's initial angles and velocities are taken out.
//! - **Initial state.** Angles, velocities and the plant's filtered acceleration at a
//!   window's start come from the log as the separable fit prepares it (zero-phase
//!   low-pass of the angles, central differences, the plant's first-order acceleration
//!   filter run causally). They are wrong by filtering error and quantisation, so each
//!   window's initial angles and velocities are nuisance parameters, eliminated by
//!   variable projection: the window's residual is projected onto the orthogonal
//!   complement of its sensitivity to them (`S = ∂q/∂(q₀, q̇₀)`, forward differences, frozen
//!   within a round), and between rounds the offsets take their least-squares values
//!   and `S` is recomputed there. At convergence the offsets' step is zero and the
//!   projected residual is the residual at the fitted initial states.
//! - **Torque hold.** The logged torque at `t_k` is held over `[t_k, t_{k+1})` (the drive's
//!   zero-order hold; the half-sample shift of [`crate::FitSettings::zero_order_hold`] is
//!   the separable fit's way of saying the same). Where the drive's control period is
//!   known and shorter than the log's ([`ShootingSettings::control_period`]), the updates
//!   it made between logged samples are interpolated linearly between the logged torques.
//! - **Weights.** Per joint, the residual's scale is the median over windows of the
//!   window's RMS projected residual at the start (the encoder's resolution and the
//!   integrated torque noise, as the log shows them). Windows whose simulation departs
//!   from the log beyond a robust threshold (a stick–slip bifurcation the simulation takes
//!   and the arm did not) are down-weighted by their RMS: Huber's weight in the first
//!   round, Hampel's redescending one after, recomputed each round. No window may decide
//!   more than a quarter of a parameter combination alone: each window's leverage in the
//!   Gauss–Newton matrix is capped ([`leverage_caps`], bounded-influence weights), from
//!   each round's Jacobian and again at the end point's, where the covariance is formed.
//!   (An earlier draft also weighted each window by its simulated response to torque
//!   noise of the level the log's second differences show; on the baseline class those
//!   responses came out about ten times the windows' actual residuals at the truth,
//!   because the controller's own torque changes inflate that noise estimate, and the
//!   weights threw away most windows' information. It was removed.)
//! - **Search.** Levenberg–Marquardt ([`crate::lm`]) on the 13 parameters (`ln ωs` for
//!   `ωs`), from the separable estimate, forward-difference Jacobian, windows simulated in
//!   parallel (rayon).
//! - **Uncertainty.** Windows are natural clusters: the torque noise a window integrates
//!   and its quantisation are its own, and its initial state is eliminated. The covariance
//!   is a cluster-robust sandwich over windows with the jackknife (CR3) small-sample
//!   correction ([`stats::cluster_jackknife`]).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector, Vector2};
use rayon::prelude::*;
use scara_models::sim::integrate;
use scara_models::{FrictionModel, MassUncertainty, Plant, RobotParams, SignFunction, State};

use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::fit::{FitSettings, Progress};
use crate::lm::{self, Residuals};
use crate::log::ExperimentLog;
use crate::params::{Estimate, Parameter, NP};
use crate::refine::{from_u, to_u};
use crate::report::{FitReport, FitStatus, ParameterEstimate};
use crate::stats;

/// Number of nuisance parameters per window: initial angles and velocities.
const NZ: usize = 4;

/// How the multiple-shooting refinement cuts, simulates, weights and searches.
#[derive(Debug, Clone, PartialEq)]
pub struct ShootingSettings {
    /// Length of each window (s).
    pub window: f64,
    /// Largest RK4 step of the plant (s); each hold period is divided into equal steps no
    /// longer than this. The model crate's default step.
    pub max_step: f64,
    /// The drive's control period (s), where it is known and shorter than the log's
    /// sample period (a 1 kHz drive logged at 500 Hz): the torque updates between logged
    /// samples are interpolated linearly. `None`: each logged torque was held over its
    /// sample period.
    pub control_period: Option<f64>,
    /// Time constant of the plant's acceleration filter (s).
    pub accel_filter_tau: f64,
    /// Rounds at most: each re-estimates the windows' initial states and weights and runs
    /// the search from where the last ended.
    pub rounds: usize,
    /// Levenberg–Marquardt iterations per round at most.
    pub iterations: u64,
    /// Relative cost decrease of a step below which a round's search stops.
    pub tolerance: f64,
    /// A round's search also stops when a step moves every parameter by less than this
    /// many of its (cluster-robust) standard errors; the rounds stop when a whole round
    /// moved them by less than that.
    pub step_tolerance: f64,
    /// Huber threshold on a window's RMS residual, in multiples of the median over the
    /// windows in motion.
    pub huber_k: f64,
    /// Relative forward-difference step of the parameters (of the searched variable).
    pub difference_step: f64,
}

impl Default for ShootingSettings {
    fn default() -> Self {
        Self {
            window: 0.25,
            max_step: 1e-4,
            control_period: None,
            accel_filter_tau: Plant::default().accel_filter_tau,
            rounds: 4,
            iterations: 8,
            tolerance: 1e-9,
            step_tolerance: 0.05,
            huber_k: 3.0,
            difference_step: 1e-5,
        }
    }
}

impl ShootingSettings {
    fn validate(&self) -> Result<(), IdentifyError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(IdentifyError::setting(name, "must be positive"))
            }
        };
        positive("window", self.window)?;
        positive("max step", self.max_step)?;
        positive("acceleration filter", self.accel_filter_tau)?;
        positive("tolerance", self.tolerance)?;
        positive("Huber threshold", self.huber_k)?;
        positive("difference step", self.difference_step)?;
        if let Some(t) = self.control_period {
            positive("control period", t)?;
        }
        if !(self.step_tolerance.is_finite() && self.step_tolerance >= 0.0) {
            return Err(IdentifyError::setting(
                "step tolerance",
                "must be zero or positive",
            ));
        }
        if self.rounds == 0 {
            return Err(IdentifyError::setting("rounds", "at least one"));
        }
        Ok(())
    }

    /// One line saying what the simulation assumed, for reports and the fitted file.
    pub fn describe(&self) -> String {
        format!(
            "plant driven by the logged torques, each held over its sample period{}; \
             windows of {} s started at the filtered log's state, initial angles and velocities \
             eliminated by projection; RK4 steps of at most {} s; no mass uncertainty; \
             acceleration filter {} s; windows weighted by Huber (k = {}) on their RMS angle error",
            match self.control_period {
                Some(t) => format!(
                    " (drive updates every {t} s between logged samples interpolated linearly)"
                ),
                None => String::new(),
            },
            self.window,
            self.max_step,
            self.accel_filter_tau,
            self.huber_k
        )
    }
}

/// What the multiple-shooting refinement did, kept in the report next to the refined
/// parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ShootingRefinement {
    /// The separable estimate it started from.
    pub separable: Estimate,
    /// How the search ended.
    pub status: FitStatus,
    /// Rounds run (re-estimations of the initial states and weights).
    pub rounds: usize,
    /// Levenberg–Marquardt iterations over all rounds.
    pub iterations: u64,
    /// Simulations of all windows run (one per residual evaluation).
    pub simulations: usize,
    /// Window length (s).
    pub window: f64,
    /// Windows fitted.
    pub windows: usize,
    /// Windows with a Huber factor below 1 at the end.
    pub down_weighted: usize,
    /// Windows left out because the plant could not be simulated over them at the start.
    pub dropped: usize,
    /// RMS of the projected angle residual per joint at the start and at the end (rad).
    pub rms_angle: ([f64; 2], [f64; 2]),
    /// The per-joint residual scales the fit weighted by (rad).
    pub scale: [f64; 2],
    /// What the simulation assumed ([`ShootingSettings::describe`]).
    pub assumptions: String,
}

/// A log ready for simulation: its angles, the torque it was driven with, and the state
/// estimated at each sample.
struct ShotLog {
    /// Logged angles per sample (rad).
    q: Vec<[f64; 2]>,
    /// Logged torques per sample (N·m).
    tau: Vec<[f64; 2]>,
    /// Hold periods per sample period (1 unless the drive's updates are interpolated).
    holds: usize,
    /// RK4 steps per hold period, and their length (s).
    steps: usize,
    h: f64,
    /// Estimated state at each sample: filtered angle, velocity, filtered acceleration.
    state: Vec<State>,
}

impl ShotLog {
    fn new(
        log: &ExperimentLog,
        settings: &ShootingSettings,
        position_cutoff: f64,
        filter_order: usize,
    ) -> Result<Self, IdentifyError> {
        let dt = log.sample_period();
        let n = log.len();
        let holds = match settings.control_period {
            Some(tc) if dt / tc >= 1.5 => {
                let m = (dt / tc).round();
                if ((dt / tc) - m).abs() > 1e-6 * m {
                    return Err(IdentifyError::setting(
                        "control period",
                        format!(
                            "{tc} s does not divide the sample period {dt} s of {}",
                            log.file
                        ),
                    ));
                }
                m as usize
            }
            _ => 1,
        };
        let hold = dt / holds as f64;
        let steps = (hold / settings.max_step).ceil().max(1.0) as usize;
        // The state estimate as the separable fit's preparation makes it: angles low-passed
        // forwards and backwards, differentiated (or the logged velocities low-passed), the
        // acceleration through the plant's causal first-order filter.
        let filter = LowPass::butterworth(filter_order, position_cutoff, 1.0 / dt)?;
        let q_f = [0, 1].map(|i| filter.filtfilt(&log.q[i]));
        let v = [0, 1].map(|i| match &log.dq {
            Some(dq) => filter.filtfilt(&dq[i]),
            None => derivative(&q_f[i], dt),
        });
        let a = [0, 1].map(|i| derivative(&v[i], dt));
        let alpha = 1.0 - (-dt / settings.accel_filter_tau).exp();
        let mut af = [a[0][0], a[1][0]];
        let mut state = Vec::with_capacity(n);
        for k in 0..n {
            for i in 0..2 {
                af[i] += alpha * (a[i][k] - af[i]);
            }
            state.push(State::from([
                q_f[0][k], q_f[1][k], v[0][k], v[1][k], af[0], af[1],
            ]));
        }
        Ok(Self {
            q: (0..n).map(|k| [log.q[0][k], log.q[1][k]]).collect(),
            tau: (0..n).map(|k| [log.tau[0][k], log.tau[1][k]]).collect(),
            holds,
            steps,
            h: hold / steps as f64,
            state,
        })
    }

    /// How badly a window would start at sample `k`: the largest over the joints of the
    /// Gaussian reversal term's activity `exp(−(v/v_i)²)`, `v_i = |a| ωs (d + c)` (at the
    /// parameters `ws, d, c`), times the size of the acceleration's sign
    /// `1 − exp(−(a/ε_a)²)`. Near a reversal that the arm is leaving the law
    /// over-compensates and the filtered velocity and acceleration are poorest: a window
    /// started there diverges from an initial state a little wrong. At rest (no
    /// acceleration) and in motion (`|v| ≫ v_i`) it is near 0.
    fn start_badness(&self, k: usize, ws: f64, dc: f64) -> f64 {
        let x = &self.state[k];
        (0..2)
            .map(|i| {
                let (v, a) = (x[2 + i], x[4 + i]);
                let vi = a.abs() * ws * dc;
                let g = if vi > 0.0 {
                    (-(v / vi).powi(2)).exp()
                } else {
                    0.0
                };
                g * (1.0 - (-(a / ACCEL_SIGN_SCALE).powi(2)).exp())
            })
            .fold(0.0, f64::max)
    }

    /// The state one sample period after `x` at sample `k`, under the torques held from
    /// sample `k` (interpolated towards sample `k + 1` where the drive updated between),
    /// plus `d0` (and `d1` towards `k + 1`).
    #[inline]
    fn advance(&self, plant: &Plant, x: &State, k: usize, d0: [f64; 2], d1: [f64; 2]) -> State {
        let t0 = self.tau[k];
        let t1 = self.tau[(k + 1).min(self.tau.len() - 1)];
        let (a, b) = (
            [t0[0] + d0[0], t0[1] + d0[1]],
            [t1[0] + d1[0], t1[1] + d1[1]],
        );
        let mut x = *x;
        for j in 0..self.holds {
            let s = j as f64 / self.holds as f64;
            let tau = Vector2::new(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]));
            x = integrate(plant, 0.0, &x, &tau, self.h, self.steps);
        }
        x
    }
}

/// Half-width of the ramp of the acceleration's sign in the model crate's default sign
/// function (rad/s²).
const ACCEL_SIGN_SCALE: f64 = scara_models::friction::DEFAULT_ACCEL_EPSILON;

/// One window: its samples.
#[derive(Debug, Clone)]
struct Window {
    log: usize,
    /// First sample.
    start: usize,
    /// Samples, the first included.
    len: usize,
}

/// What stays fixed within a round for one window: the initial-state offsets, an
/// orthonormal basis of the scaled sensitivity to them and the triangular factor, and
/// its weight.
#[derive(Debug, Clone)]
struct Frozen {
    /// Offsets of the initial angles and velocities from the log's estimate.
    z: [f64; NZ],
    /// Columns of `Q` (each of the window's `2 len` scaled residuals).
    q: Vec<Vec<f64>>,
    /// `S = Q R` restricted to the kept columns: `r[j]` is row `j` of `R` over the kept
    /// columns, `kept[j]` the offset that column `j` of `Q` stands for.
    r: Vec<Vec<f64>>,
    kept: Vec<usize>,
    /// Weight of the window's residuals: `huber · leverage`.
    weight: f64,
    /// The Huber (or Hampel) factor on the window's standardised RMS residual.
    huber: f64,
    /// The factor that bounds the window's leverage ([`leverage_caps`]).
    leverage: f64,
}

impl Frozen {
    fn new() -> Self {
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
struct Linearised {
    /// Unscaled angle error at the (updated) offsets.
    error: Vec<f64>,
    /// Its sensitivity to the offsets, `−∂e/∂z` (at the offsets before the update).
    sensitivity: Vec<Vec<f64>>,
    /// The offsets the error is at.
    z: [f64; NZ],
}

/// The windows of a set of logs, their simulation and their frozen projections: the
/// problem data of the refinement.
struct Shooting<'a> {
    logs: Vec<ShotLog>,
    windows: Vec<Window>,
    robot: &'a RobotParams,
    sign: SignFunction,
    accel_filter_tau: f64,
    /// Per-joint residual scales (rad).
    scale: [f64; 2],
    frozen: Vec<Frozen>,
    difference_step: f64,
    simulations: &'a AtomicUsize,
    progress: Progress<'a>,
    expected: usize,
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
    fn linearise(&self, u: &[f64]) -> Vec<Option<Linearised>> {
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
    fn offsets(&self) -> Vec<usize> {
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
    fn freeze(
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
    fn projected_rms(&self, lin: &[Linearised]) -> [f64; 2] {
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

/// RMS of each joint's entries of interleaved residuals.
fn joint_rms(e: &[f64]) -> [f64; 2] {
    let mut s = [0.0; 2];
    for (k, x) in e.iter().enumerate() {
        s[k % 2] += x * x;
    }
    let n = (e.len() / 2).max(1) as f64;
    s.map(|v| (v / n).sqrt())
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Factors `f_w ≤ 1` such that no window's leverage `h_w = tr(H⁻¹ b_w f_w I_w)`, `H = Σ b_w
/// f_w I_w`, exceeds `cap` (`I_w` a window's information `J_wᵀ J_w` at unit weight, `b_w`
/// its weight): bounded-influence (Schweppe-type) weights. Near a stick–slip threshold a
/// window's angles are so sensitive to the parameters that even at a small weight it
/// decides some combination of them alone (leverage near 1, measured), and then both the
/// estimate and its jackknife hang on one window. A fixed point, a few passes.
fn leverage_caps(information: &[DMatrix<f64>], base: &[f64], cap: f64) -> Vec<f64> {
    let mut f = vec![1.0; information.len()];
    let Some(np) = information.first().map(|m| m.nrows()) else {
        return f;
    };
    for _ in 0..20 {
        let h = information
            .iter()
            .zip(base.iter().zip(&f))
            .fold(DMatrix::<f64>::zeros(np, np), |acc, (i, (b, f))| {
                acc + i * (b * f)
            });
        let Some(inv) = stats::scaled_cholesky_inverse(&h) else {
            return f;
        };
        let mut changed = false;
        for ((fw, i), b) in f.iter_mut().zip(information).zip(base) {
            let lev = b * *fw * (&inv * i).trace();
            if lev > cap * (1.0 + 1e-3) {
                *fw *= cap / lev;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    f
}

/// Largest leverage of one window ([`leverage_caps`]).
const LEVERAGE_CAP: f64 = 0.25;

/// Each window's share `J_wᵀ J_w` of the Gauss–Newton matrix, from the Jacobian's
/// columns (`offsets` as [`Shooting::offsets`]).
fn window_information(jac: &[Vec<f64>], offsets: &[usize]) -> Vec<DMatrix<f64>> {
    let np = jac.len();
    offsets
        .windows(2)
        .map(|win| {
            let (a, b) = (win[0], win[1]);
            DMatrix::from_fn(np, np, |p, q| {
                jac[p][a..b]
                    .iter()
                    .zip(&jac[q][a..b])
                    .map(|(x, y)| x * y)
                    .sum()
            })
        })
        .collect()
}

/// The cluster-robust covariance of the parameters from the Jacobian's columns and the
/// residuals, window by window (`offsets` as [`Shooting::offsets`]).
fn covariance(jac: &[Vec<f64>], residual: &[f64], offsets: &[usize]) -> Option<DMatrix<f64>> {
    let np = jac.len();
    if offsets.last() != Some(&residual.len()) || jac.iter().any(|c| c.len() != residual.len()) {
        return None;
    }
    let mut parts = Vec::with_capacity(offsets.len() - 1);
    let mut scores = Vec::with_capacity(offsets.len() - 1);
    for win in offsets.windows(2) {
        let (a, b) = (win[0], win[1]);
        parts.push(DMatrix::from_fn(np, np, |p, q| {
            jac[p][a..b]
                .iter()
                .zip(&jac[q][a..b])
                .map(|(x, y)| x * y)
                .sum()
        }));
        scores.push(DVector::from_fn(np, |p, _| {
            jac[p][a..b]
                .iter()
                .zip(&residual[a..b])
                .map(|(x, y)| x * y)
                .sum()
        }));
    }
    stats::cluster_jackknife(&parts, &scores).map(|c| c.covariance)
}

/// The windows of the logs: consecutive, about `settings.window` long, each boundary
/// moved within a quarter window of its nominal place to the sample where a window
/// starts best ([`ShotLog::start_badness`] at the separable estimate's `ωs, d, c`).
fn cut_windows(
    logs: &[ShotLog],
    edges: &[usize],
    dts: &[f64],
    settings: &ShootingSettings,
    start: &Estimate,
) -> Vec<Window> {
    let [ws, d, c, _] = start.nonlinear.to_array();
    let dc = d.abs() + c.abs();
    let mut windows = Vec::new();
    for (l, log) in logs.iter().enumerate() {
        let len = ((settings.window / dts[l]).round() as usize).max(4);
        let quarter = len / 4;
        let end = log.q.len() - edges[l];
        let best = |from: usize, to: usize, nominal: usize| -> usize {
            (from..to.max(from + 1))
                .min_by(|&a, &b| {
                    let (ba, bb) = (log.start_badness(a, ws, dc), log.start_badness(b, ws, dc));
                    ba.total_cmp(&bb)
                        .then(a.abs_diff(nominal).cmp(&b.abs_diff(nominal)))
                })
                .expect("a non-empty range")
        };
        let mut k = best(edges[l], edges[l] + quarter, edges[l]);
        while k + len + quarter < end {
            let nominal = k + len;
            let next = best(nominal - quarter, nominal + quarter + 1, nominal);
            windows.push(Window {
                log: l,
                start: k,
                len: next - k,
            });
            k = next;
        }
        // The rest, at least half a window, is a window of its own.
        if end - k >= len / 2 {
            windows.push(Window {
                log: l,
                start: k,
                len: end - k,
            });
        }
    }
    windows
}

/// Refine the separable fit `start` of `logs` by multiple shooting; see the module
/// documentation. `fit` gives the position filter (its cut-off and order) and the sign
/// function of the separable fit. Returns the report of the refined estimate: its
/// parameters, intervals and correlations from the windows' cluster-robust sandwich, the
/// separable fit's condition number and runs, and [`FitReport::shooting`] saying what was
/// done. The caller recomputes the filtered-torque residuals ([`FitReport::rms`]) if it
/// wants them for the refined estimate.
pub fn refine_by_shooting(
    logs: &[ExperimentLog],
    robot: &RobotParams,
    start: &FitReport,
    settings: &ShootingSettings,
    fit: &FitSettings,
    progress: Progress,
) -> Result<FitReport, IdentifyError> {
    settings.validate()?;
    let shot = logs
        .iter()
        .map(|l| ShotLog::new(l, settings, fit.position_cutoff, fit.filter_order))
        .collect::<Result<Vec<_>, _>>()?;
    let mut edges = Vec::with_capacity(logs.len());
    let mut dts = Vec::with_capacity(logs.len());
    for log in logs {
        let dt = log.sample_period();
        let filter = LowPass::butterworth(fit.filter_order, fit.position_cutoff, 1.0 / dt)?;
        edges.push(filter.edge_samples().min(log.len() / 4));
        dts.push(dt);
    }
    let windows = cut_windows(&shot, &edges, &dts, settings, &start.estimate);
    if windows.len() < 2 * NP {
        return Err(IdentifyError::setting(
            "window",
            format!(
                "{} windows of {} s: at least {} needed for 13 parameters and their covariance",
                windows.len(),
                settings.window,
                2 * NP
            ),
        ));
    }
    let simulations = AtomicUsize::new(0);
    let per_round = (2 + NZ) + settings.iterations as usize * (NP + 2);
    let mut problem = Shooting {
        frozen: vec![Frozen::new(); windows.len()],
        logs: shot,
        windows,
        robot,
        sign: fit.sign,
        accel_filter_tau: settings.accel_filter_tau,
        scale: [1.0; 2],
        difference_step: settings.difference_step,
        simulations: &simulations,
        progress,
        expected: settings.rounds * per_round + NP + 1,
    };
    progress("refine", 0.0);
    let mut u = to_u(&start.estimate);
    // Windows the plant cannot follow at the start are left out.
    let first = problem.linearise(&u);
    let before = problem.windows.len();
    let mut keep = first.iter().map(Option::is_some);
    problem
        .windows
        .retain(|_| keep.next().expect("one per window"));
    problem.frozen.truncate(problem.windows.len());
    let dropped = before - problem.windows.len();
    if problem.windows.len() < 2 * NP {
        return Err(IdentifyError::setting(
            "refine",
            "the plant cannot be simulated over the windows at the separable estimate",
        ));
    }
    let mut lin: Vec<Linearised> = first.into_iter().flatten().collect();
    let offsets = problem.offsets();
    // The last standard errors the search computed, for the rounds' stopping rule.
    // The last standard errors the search computed and the windows' information there.
    type Latest = Option<(Vec<f64>, Vec<DMatrix<f64>>)>;
    let latest: Arc<Mutex<Latest>> = Arc::new(Mutex::new(None));
    let standard_errors: lm::StandardErrors = {
        let offsets = offsets.clone();
        let latest = latest.clone();
        Arc::new(move |jac: &lm::Columns, r: &[f64]| {
            let c = covariance(jac, r, &offsets)?;
            let se: Vec<f64> = (0..jac.len()).map(|k| c[(k, k)].max(0.0).sqrt()).collect();
            *latest.lock().expect("lock") = Some((se.clone(), window_information(jac, &offsets)));
            Some(se)
        })
    };
    let rms_start = problem.freeze(&lin, settings.huber_k, true, false, None);
    let mut iterations = 0;
    let mut rounds = 0;
    let mut converged = false;
    let evaluations = AtomicUsize::new(0);
    while rounds < settings.rounds {
        rounds += 1;
        let mut solver = lm::LevenbergMarquardt::new(settings.tolerance, 1e-12)
            .with_standard_errors(standard_errors.clone());
        // The first round starts from the separable estimate, whose errors make the
        // windows through reversals far off: their scores inflate the standard errors,
        // which would stop the search at once.
        if settings.step_tolerance > 0.0 && rounds > 1 {
            solver = solver.with_standard_error_tolerance(settings.step_tolerance);
        }
        let m = lm::minimise_with(
            &problem,
            u.clone(),
            solver,
            settings.iterations,
            1,
            &evaluations,
        );
        iterations += m.iterations;
        let moved: Vec<f64> = m.u.iter().zip(&u).map(|(a, b)| a - b).collect();
        u = m.u;
        // Re-linearise the initial states and reweigh the windows at the new point.
        let next = problem.linearise(&u);
        if next.iter().any(Option::is_none) {
            // A window whose offsets' sensitivity diverges at the new point: stop with
            // the round's projections.
            break;
        }
        lin = next.into_iter().flatten().collect();
        let last = latest.lock().expect("lock").clone();
        problem.freeze(
            &lin,
            settings.huber_k,
            false,
            true,
            last.as_ref().map(|(_, i)| &i[..]),
        );
        // The round moved every parameter by less than the tolerance in its standard
        // errors: the initial states and weights no longer change the estimate.
        let within = last.is_some_and(|(se, _)| {
            moved
                .iter()
                .zip(&se)
                .all(|(d, s)| d.abs() <= ROUND_TOLERANCE * s)
        });
        if rounds > 1 && m.converged && within {
            converged = true;
            break;
        }
    }
    // Statistics at the end point, with the last round's projections and weights.
    let op = lm::NumericProblem::new(&problem, 1, &evaluations);
    let mut jac = op.columns(&u);
    let Some(mut residual) = problem.residuals(&u) else {
        return Err(IdentifyError::setting(
            "refine",
            "the plant cannot be simulated over the windows at the refined estimate",
        ));
    };
    // The leverage caps were set from the previous round's Jacobian; near a stick–slip
    // threshold a window's sensitivity can change several-fold between rounds, so the
    // caps are enforced again at the end point's Jacobian (whose rows already carry the
    // weights) before the covariance is formed.
    let info = window_information(&jac, &offsets);
    let caps = leverage_caps(&info, &vec![1.0; info.len()], LEVERAGE_CAP);
    for ((win, cap), f) in offsets.windows(2).zip(&caps).zip(problem.frozen.iter_mut()) {
        if *cap < 1.0 {
            let s = cap.sqrt();
            for col in jac.iter_mut() {
                col[win[0]..win[1]].iter_mut().for_each(|x| *x *= s);
            }
            residual[win[0]..win[1]].iter_mut().for_each(|x| *x *= s);
            f.leverage *= cap;
            f.weight *= cap;
        }
    }
    let cov = covariance(&jac, &residual, &offsets);
    let rms_end = problem.projected_rms(&lin);
    let found = from_u(&u);
    let (nonlinear, swapped_dc) = found.nonlinear.canonical();
    let estimate = Estimate { nonlinear, ..found };
    // d and c swapped: swap their rows and columns of the covariance too.
    let cov = cov.map(|mut c| {
        if swapped_dc {
            let (d, cc) = (Parameter::D.index(), Parameter::C.index());
            c.swap_rows(d, cc);
            c.swap_columns(d, cc);
        }
        c
    });
    let values = estimate.values();
    let se_u = stats::standard_errors(cov.as_ref(), NP);
    let parameters: Vec<ParameterEstimate> = Parameter::ALL
        .iter()
        .map(|&p| {
            let k = p.index();
            let se = p.spec().transform.std_error(values[k], se_u[k]);
            ParameterEstimate::new(p, values[k], se, false)
        })
        .collect();
    let correlation = stats::correlation_matrix(cov.as_ref(), NP);
    progress("refine", 1.0);
    let status = if converged {
        FitStatus::Converged
    } else {
        FitStatus::MaxIterations
    };
    Ok(FitReport {
        status: status.clone(),
        estimate,
        parameters,
        correlation,
        swapped_dc,
        shooting: Some(ShootingRefinement {
            separable: start.estimate,
            status,
            rounds,
            iterations,
            simulations: simulations.load(Ordering::Relaxed),
            window: settings.window,
            windows: problem.windows.len(),
            down_weighted: problem.frozen.iter().filter(|f| f.huber < 1.0).count(),
            dropped,
            rms_angle: (rms_start, rms_end),
            scale: problem.scale,
            assumptions: settings.describe(),
        }),
        // The checks are of the fit that ran them; `identify` checks this one after it.
        checks: None,
        ..start.clone()
    })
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

/// The rounds stop when one moved every parameter by less than this many standard errors.
const ROUND_TOLERANCE: f64 = 0.1;
