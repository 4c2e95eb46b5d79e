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
//!   Gauss–Newton matrix is capped (bounded-influence weights), from
//!   each round's Jacobian and again at the end point's, where the covariance is formed.
//!   (An earlier draft also weighted each window by its simulated response to torque
//!   noise of the level the log's second differences show; on the baseline class those
//!   responses came out about ten times the windows' actual residuals at the truth,
//!   because the controller's own torque changes inflate that noise estimate, and the
//!   weights threw away most windows' information. It was removed.)
//! - **Search.** Levenberg–Marquardt (the `lm` module) on the 13 parameters (`ln ωs` for
//!   `ωs`), from the separable estimate, forward-difference Jacobian, windows simulated in
//!   parallel (rayon).
//! - **Uncertainty.** Windows are natural clusters: the torque noise a window integrates
//!   and its quantisation are its own, and its initial state is eliminated. The covariance
//!   is a cluster-robust sandwich over windows with the jackknife (CR3) small-sample
//!   correction ([`stats::cluster_jackknife`]).

mod problem;
mod window_stats;
mod windows;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use nalgebra::DMatrix;
use scara_models::{Plant, RobotParams};

use crate::error::IdentifyError;
use crate::filter::LowPass;
use crate::fit::{FitSettings, Progress};
use crate::lm::{self, Residuals};
use crate::log::ExperimentLog;
use crate::params::{Estimate, Parameter, NP};
use crate::refine::{from_u, to_u};
use crate::report::{FitReport, FitStatus, ParameterEstimate};
use crate::stats;

use problem::{Frozen, Linearised, Shooting};
use window_stats::{covariance, leverage_caps, window_information, LEVERAGE_CAP};
use windows::{cut_windows, ShotLog};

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
    let parameters = ParameterEstimate::from_search_covariance(&estimate, cov.as_ref());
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

/// The rounds stop when one moved every parameter by less than this many standard errors.
const ROUND_TOLERANCE: f64 = 0.1;
