//! Output-error refinement (MODEL.md section 5): simulate the closed loop with the model
//! crate's plant from the logged reference and the controller that ran the experiment,
//! and fit the logged positions and torques directly.
//!
//! The separable fit compares torques with a model evaluated on filtered, differentiated
//! positions; near velocity reversals no filtered acceleration follows the friction's
//! steps, and that model error biases `ωs, d, c, l` by a few per cent, more than their
//! intervals cover. A simulation needs no derivatives: at the true parameters it
//! reproduces the log up to noise, so the output error is unbiased. It starts from the
//! separable estimate, which puts it in the right basin, and runs Levenberg–Marquardt on
//! all 13 parameters with a forward-difference Jacobian, one closed-loop simulation per
//! parameter, spread over threads.
//!
//! Statistics: output errors under a closed loop are correlated for seconds, so the
//! covariance is a sandwich whose middle is an overlapping-batch-means estimate of the
//! score's long-run covariance ([`RefineSettings::covariance_block`]), not `σ² (JᵀJ)⁻¹`.
//! The search stops when its steps fall below a fraction of those (sandwich) standard
//! errors ([`RefineSettings::step_tolerance`]), or the cost rejects a step that small:
//! the closed loop with switching friction is rough in the parameters, and the cost's
//! jitter hides the gains of smaller steps.
//! (The white-noise standard errors `σ² (JᵀJ)⁻¹` are 3 to 30 times smaller than the
//! sandwich's; measured in them, the rule asked for steps far below that jitter, and the
//! search could spend its iterations on rejected steps.)
//!
//! What it assumes, and the settings that change it ([`RefineSettings`]): the controller
//! and its gains (the paper's PID by default), that the controller read the angles with
//! the encoder error found in the log (the logged angle minus its zero-phase low-pass,
//! [`RefineSettings::measurement_error_cutoff`]) and the exact velocities,
//! that the torque was held over each sample period (a zero-order hold at the log's
//! rate), that the arm starts at the first logged angles, moving at the reference's
//! velocity, with the controller's state (PID's integral) at zero, and the plant's
//! acceleration filter of the model crate.

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, Vector2};
use scara_models::sim::integrate;
use scara_models::{
    state, ControlInput, ControlLaw, ControlLawKind, Controller, MassUncertainty, NominalModel,
    Plant, ReferenceSample, RobotParams,
};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::checks::noise::LogNoise;
use crate::error::IdentifyError;
use crate::filter::LowPass;
use crate::fit::Progress;
use crate::lm::{self, Residuals};
use crate::log::{ExperimentLog, LogOptions};
use crate::params::{Estimate, NP, PARAMETERS};
use crate::report::{FitReport, FitStatus, ParameterEstimate};
use crate::stats;

/// How the refinement simulates the experiment and searches.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSettings {
    /// The controller that closed the loop in the experiment, with its gains and (for
    /// the model-based laws) its nominal model. Default: the paper's PID, `Kp = [120,
    /// 95]`, `Ki = [0.1, 0.1]`, `Kd = [20, 22]`, as `scara synth` runs it.
    pub controller: ControlLaw,
    /// RK4 steps of the plant per sample period of the log.
    pub substeps: usize,
    /// Encoder counts per revolution through which the simulated controller reads the
    /// angles; `None` reads them exactly.
    pub encoder_counts: Option<u64>,
    /// Time constant of the plant's acceleration filter (s).
    pub accel_filter_tau: f64,
    /// Levenberg–Marquardt iterations at most.
    pub iterations: u64,
    /// Relative cost decrease of a step below which the search stops.
    pub tolerance: f64,
    /// The search also stops when a step moves every parameter by less than this many
    /// of its standard errors (the same batch-means sandwich as the reported ones, at the
    /// point the step starts from), or the cost rejects a step that small: the closed
    /// loop's output is rough in the parameters, so the cost does not resolve smaller
    /// steps, and they change nothing a statistic can see.
    pub step_tolerance: f64,
    /// Threads for the simulations of the Jacobian.
    pub threads: usize,
    /// Window of the overlapping-batch-means covariance estimate (s): several times the
    /// correlation time of the output errors, which under the PID loop is of the order of
    /// a second for the positions.
    pub covariance_block: f64,
    /// Cut-off of the zero-phase low-pass through which the torque errors pass (Hz).
    /// The friction's switch on the sign of the acceleration makes the closed loop
    /// chatter briefly at reversals; a perturbation of 1e-6 rad/s there changes the
    /// torque by 0.01 N·m for a few samples, which would make the torque error rough in
    /// the parameters. The positions need no filter.
    pub torque_cutoff: f64,
    /// Cut-off (Hz) of the zero-phase low-pass that separates the logged angles into the
    /// arm's smooth motion and the encoder's measurement error; the simulated controller
    /// sees its simulated angle plus that logged error, as the experiment's controller saw
    /// the true angle plus it. `None` feeds the simulated angles (through
    /// [`RefineSettings::encoder_counts`]). The error is taken from the log once, so it
    /// does not make the output error rough in the parameters, as quantising the simulated
    /// angle would.
    pub measurement_error_cutoff: Option<f64>,
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self {
            controller: ControlLaw::paper(ControlLawKind::Pid, NominalModel::default()),
            substeps: 10,
            encoder_counts: None,
            accel_filter_tau: Plant::default().accel_filter_tau,
            iterations: 16,
            tolerance: 1e-6,
            step_tolerance: 0.2,
            threads: 2,
            covariance_block: 2.0,
            torque_cutoff: 8.0,
            measurement_error_cutoff: Some(150.0),
        }
    }
}

impl RefineSettings {
    fn validate(&self) -> Result<(), IdentifyError> {
        if self.substeps == 0 {
            return Err(IdentifyError::setting("substeps", "at least one"));
        }
        if self.encoder_counts == Some(0) {
            return Err(IdentifyError::setting("encoder counts", "must be positive"));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(IdentifyError::setting("tolerance", "must be positive"));
        }
        if !(self.covariance_block.is_finite() && self.covariance_block > 0.0) {
            return Err(IdentifyError::setting(
                "covariance block",
                "must be positive",
            ));
        }
        if !(self.accel_filter_tau.is_finite() && self.accel_filter_tau > 0.0) {
            return Err(IdentifyError::setting(
                "acceleration filter",
                "must be positive",
            ));
        }
        Ok(())
    }

    /// One line saying what the simulation assumed, for reports and the fitted file.
    pub fn describe(&self) -> String {
        let law = match &self.controller {
            ControlLaw::Pid(p) => format!(
                "PID Kp = [{}, {}], Ki = [{}, {}], Kd = [{}, {}]",
                p.kp[0], p.kp[1], p.ki[0], p.ki[1], p.kd[0], p.kd[1]
            ),
            ControlLaw::Mpd(_) => "model-based PD (paper's gains, nominal model)".to_owned(),
            ControlLaw::Nrc(_) => "robust controller (paper's gains, nominal model)".to_owned(),
        };
        format!(
            "{law}; torque held over each sample; {} RK4 steps per sample; encoder {}; \
             start at the first logged angles with the reference velocity, controller state zero; \
             torque errors low-passed at {} Hz",
            self.substeps,
            match (self.measurement_error_cutoff, self.encoder_counts) {
                (Some(fc), _) => format!("error from the log (above {fc} Hz)"),
                (None, Some(n)) => format!("{n} counts/rev"),
                (None, None) => "exact".to_owned(),
            },
            self.torque_cutoff
        )
    }
}

/// What the refinement did, kept in the report next to the refined parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// The separable estimate it started from.
    pub separable: Estimate,
    /// How the search ended.
    pub status: FitStatus,
    /// Levenberg–Marquardt iterations.
    pub iterations: u64,
    /// Closed-loop simulations run.
    pub simulations: usize,
    /// RMS of the position output error per joint at the start and at the end (rad).
    pub rms_position: ([f64; 2], [f64; 2]),
    /// RMS of the torque output error per joint at the start and at the end (N·m).
    pub rms_torque: ([f64; 2], [f64; 2]),
    /// What the simulation assumed ([`RefineSettings::describe`]).
    pub assumptions: String,
}

/// Angles (rad) and torques (N·m) per joint, simulated or their errors.
type Channels = ([Vec<f64>; 2], [Vec<f64>; 2]);

/// One log ready for simulation.
struct Experiment {
    dt: f64,
    torque_filter: LowPass,
    q: [Vec<f64>; 2],
    tau: [Vec<f64>; 2],
    reference: Vec<ReferenceSample>,
    /// Logged angle minus its low-passed value per joint (rad): the encoder's error.
    measurement_error: Option<[Vec<f64>; 2]>,
}

impl Experiment {
    fn new(log: &ExperimentLog, settings: &RefineSettings) -> Result<Self, IdentifyError> {
        let Some(r) = &log.reference else {
            return Err(IdentifyError::data(
                &log.file,
                1,
                Some("qd1"),
                "the output-error refinement needs the reference columns qd1, qd2",
            ));
        };
        let dt = log.sample_period();
        let n = log.len();
        let d = |x: &[f64], k: usize| -> f64 {
            // Five-point central difference inside, one-sided at the ends.
            if k >= 2 && k + 2 < n {
                (x[k - 2] - 8.0 * x[k - 1] + 8.0 * x[k + 1] - x[k + 2]) / (12.0 * dt)
            } else if k == 0 {
                (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * dt)
            } else if k + 1 == n {
                (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * dt)
            } else {
                (x[k + 1] - x[k - 1]) / (2.0 * dt)
            }
        };
        let dq: [Vec<f64>; 2] = [0, 1].map(|i| (0..n).map(|k| d(&r[i], k)).collect());
        let reference = (0..n)
            .map(|k| ReferenceSample {
                q: Vector2::new(r[0][k], r[1][k]),
                dq: Vector2::new(dq[0][k], dq[1][k]),
                ddq: Vector2::new(d(&dq[0], k), d(&dq[1], k)),
            })
            .collect();
        let measurement_error = match settings.measurement_error_cutoff {
            Some(fc) => {
                let f = LowPass::butterworth(4, fc, 1.0 / dt)?;
                Some([0, 1].map(|i| {
                    let smooth = f.filtfilt(&log.q[i]);
                    log.q[i].iter().zip(&smooth).map(|(a, b)| a - b).collect()
                }))
            }
            None => None,
        };
        Ok(Self {
            measurement_error,
            dt,
            torque_filter: LowPass::butterworth(4, settings.torque_cutoff, 1.0 / dt)?,
            q: log.q.clone(),
            tau: log.tau.clone(),
            reference,
        })
    }

    /// Simulated angles and torques at the log's samples; `None` if the simulation
    /// diverged.
    fn simulate(&self, plant: &Plant, settings: &RefineSettings) -> Option<Channels> {
        let n = self.reference.len();
        let mut controller = settings.controller;
        controller.reset();
        let h = self.dt / settings.substeps as f64;
        let mut x = state(
            Vector2::new(self.q[0][0], self.q[1][0]),
            self.reference[0].dq,
        );
        let mut q = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut tau = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for k in 0..n {
            let seen = match &self.measurement_error {
                Some(e) => Vector2::new(x[0] + e[0][k], x[1] + e[1][k]),
                None => Vector2::new(
                    quantise(x[0], settings.encoder_counts),
                    quantise(x[1], settings.encoder_counts),
                ),
            };
            let input = ControlInput {
                q: seen,
                dq: Vector2::new(x[2], x[3]),
                reference: self.reference[k],
            };
            let t = controller.torque(&input);
            for i in 0..2 {
                q[i].push(x[i]);
                tau[i].push(t[i]);
            }
            if k + 1 == n {
                break;
            }
            x = integrate(plant, k as f64 * self.dt, &x, &t, h, settings.substeps);
            if !x.iter().all(|v| v.is_finite()) {
                return None;
            }
            controller.advance(&input, self.dt);
        }
        Some((q, tau))
    }
}

fn quantise(q: f64, counts: Option<u64>) -> f64 {
    match counts {
        Some(n) => {
            let step = 2.0 * std::f64::consts::PI / n as f64;
            (q / step).round() * step
        }
        None => q,
    }
}

/// The output-error problem in `u` = the 13 values in report order, each through its
/// transform of the parameter table (`ln ωs` in place of `ωs`); residuals are position and torque errors divided by per-channel scales.
struct OutputError<'a> {
    experiments: &'a [Experiment],
    robot: &'a RobotParams,
    settings: &'a RefineSettings,
    /// `[q1, q2, τ1, τ2]` scales (rad, N·m).
    scale: [f64; 4],
    simulations: &'a AtomicUsize,
    progress: Progress<'a>,
    expected: usize,
}

/// The search vector of an estimate: its values in report order, each through its
/// transform ([`crate::params::Transform`]).
pub(crate) fn to_u(e: &Estimate) -> Vec<f64> {
    PARAMETERS
        .iter()
        .zip(e.values())
        .map(|(p, v)| p.transform.forward(v))
        .collect()
}

/// The estimate of a search vector ([`to_u`]).
pub(crate) fn from_u(u: &[f64]) -> Estimate {
    let mut values = [0.0; NP];
    for ((v, p), x) in values.iter_mut().zip(&PARAMETERS).zip(u) {
        *v = p.transform.inverse(*x);
    }
    Estimate::from_values(&values)
}

impl OutputError<'_> {
    fn plant(&self, u: &[f64]) -> Option<Plant> {
        let robot = from_u(u).apply(self.robot);
        robot.validate().ok()?;
        Some(Plant {
            robot,
            uncertainty: MassUncertainty::NONE,
            payload: 0.0,
            accel_filter_tau: self.settings.accel_filter_tau,
            ..Plant::default()
        })
    }

    /// Position and torque errors per experiment, unscaled.
    fn errors(&self, u: &[f64]) -> Option<Vec<Channels>> {
        let plant = self.plant(u)?;
        let done = self.simulations.fetch_add(1, Ordering::Relaxed) + 1;
        (self.progress)("refine", (done as f64 / self.expected as f64).min(0.99));
        self.experiments
            .iter()
            .map(|e| {
                let (q, tau) = e.simulate(&plant, self.settings)?;
                let diff = |a: &[f64], b: &[f64]| -> Vec<f64> {
                    a.iter().zip(b).map(|(x, y)| x - y).collect()
                };
                let filtered = |i: usize| e.torque_filter.filtfilt(&diff(&e.tau[i], &tau[i]));
                Some((
                    [diff(&e.q[0], &q[0]), diff(&e.q[1], &q[1])],
                    [filtered(0), filtered(1)],
                ))
            })
            .collect()
    }
}

impl Residuals for OutputError<'_> {
    fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
        let errors = self.errors(u)?;
        // Rows sample by sample: q1, q2, τ1, τ2.
        let mut r = Vec::new();
        for (q, tau) in &errors {
            for k in 0..q[0].len() {
                r.push(q[0][k] / self.scale[0]);
                r.push(q[1][k] / self.scale[1]);
                r.push(tau[0][k] / self.scale[2]);
                r.push(tau[1][k] / self.scale[3]);
            }
        }
        Some(r)
    }

    fn step(&self, u: &[f64], k: usize) -> f64 {
        // Wide enough to step over the remaining roughness of the closed loop.
        1e-3 * u[k].abs().max(1e-2)
    }
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

fn channel_rms(errors: &[Channels]) -> ([f64; 2], [f64; 2]) {
    let all = |f: &dyn Fn(&Channels) -> &Vec<f64>| -> f64 {
        let v: Vec<f64> = errors.iter().flat_map(|e| f(e).iter().copied()).collect();
        rms(&v)
    };
    (
        [all(&|e| &e.0[0]), all(&|e| &e.0[1])],
        [all(&|e| &e.1[0]), all(&|e| &e.1[1])],
    )
}

/// Refine the separable fit `start` of `logs` by output error; see the module
/// documentation. Returns the report of the refined estimate: its parameters, intervals
/// and correlations from the output error's Jacobian, the separable fit's condition
/// number and runs, and [`FitReport::refinement`] saying what was done. The caller
/// recomputes the filtered-torque residuals ([`FitReport::rms`]) if it wants them for
/// the refined estimate.
pub fn refine(
    logs: &[ExperimentLog],
    robot: &RobotParams,
    start: &FitReport,
    settings: &RefineSettings,
    progress: Progress,
) -> Result<FitReport, IdentifyError> {
    settings.validate()?;
    let experiments = logs
        .iter()
        .map(|l| Experiment::new(l, settings))
        .collect::<Result<Vec<_>, _>>()?;
    let simulations = AtomicUsize::new(0);
    let u0 = to_u(&start.estimate);
    let expected = (settings.iterations as usize + 2) * (NP + 2);
    let mut problem = OutputError {
        experiments: &experiments,
        robot,
        settings,
        scale: [1.0; 4],
        simulations: &simulations,
        progress,
        expected,
    };
    progress("refine", 0.0);
    let Some(first) = problem.errors(&u0) else {
        return Err(IdentifyError::setting(
            "refine",
            "the closed loop diverges at the separable estimate: check the controller settings",
        ));
    };
    let (q0, t0) = channel_rms(&first);
    // Each channel weighted by its error at the start, so that neither the positions
    // (rad) nor the torques (N·m) dominate by their unit.
    problem.scale = [q0[0], q0[1], t0[0], t0[1]].map(|s| s.max(1e-12));
    let lengths: Vec<usize> = experiments.iter().map(|e| e.reference.len()).collect();
    let block_seconds = settings.covariance_block;
    let blocks: Vec<usize> = experiments
        .iter()
        .map(|e| ((block_seconds / e.dt).round() as usize).clamp(1, e.reference.len() / 4))
        .collect();
    // Output errors under a closed loop are correlated for seconds: a sandwich whose
    // middle is an overlapping-batch-means estimate over windows of `blocks` samples.
    let covariance = move |jac: &[Vec<f64>], residual: &[f64]| -> Option<DMatrix<f64>> {
        if jac.len() == NP && residual.len() == 4 * lengths.iter().sum::<usize>() {
            let hess = DMatrix::<f64>::from_fn(NP, NP, |a, b| {
                jac[a].iter().zip(&jac[b]).map(|(x, y)| x * y).sum()
            });
            let meat = stats::overlapping_batch_means(jac, residual, 4, &lengths, &blocks);
            stats::sandwich(&hess, &meat)
        } else {
            None
        }
    };
    let covariance = std::sync::Arc::new(covariance);
    // The stopping rule measures steps in the standard errors that will be reported.
    let standard_errors: lm::StandardErrors = {
        let covariance = covariance.clone();
        std::sync::Arc::new(move |jac: &lm::Columns, residual: &[f64]| {
            let c = covariance(jac, residual)?;
            Some((0..NP).map(|k| c[(k, k)].max(0.0).sqrt()).collect())
        })
    };
    let evaluations = AtomicUsize::new(0);
    let m = lm::minimise_with(
        &problem,
        u0.clone(),
        lm::LevenbergMarquardt::new(settings.tolerance, 1e-6)
            .with_standard_error_tolerance(settings.step_tolerance)
            .stopping_at_rejected_steps_within_noise()
            .with_standard_errors(standard_errors),
        settings.iterations,
        settings.threads,
        &evaluations,
    );
    // The d/c convention: the same torques with c ≥ d.
    let found = from_u(&m.u);
    let (nonlinear, swapped_dc) = found.nonlinear.canonical();
    let estimate = Estimate { nonlinear, ..found };
    // The search vector of the canonical estimate (re-encoded only where it changed).
    let u = if swapped_dc {
        to_u(&estimate)
    } else {
        m.u.clone()
    };
    // Statistics from the Jacobian at the optimum (batch-means sandwich, as in the
    // separable fit: output errors are strongly correlated in time).
    let op = lm::NumericProblem::new(&problem, settings.threads, &evaluations);
    let jac = op.columns(&u);
    let residual = problem.residuals(&u).unwrap_or_default();
    let cov = covariance(&jac, &residual);
    let parameters = ParameterEstimate::from_search_covariance(&estimate, cov.as_ref());
    let correlation = stats::correlation_matrix(cov.as_ref(), NP);
    let end = problem.errors(&u).unwrap_or_default();
    let (q1, t1) = channel_rms(&end);
    progress("refine", 1.0);
    let status = match &m.error {
        Some(e) => FitStatus::SearchFailed(e.clone()),
        None if m.converged => FitStatus::Converged,
        None => FitStatus::MaxIterations,
    };
    Ok(FitReport {
        status: status.clone(),
        estimate,
        parameters,
        correlation,
        swapped_dc,
        refinement: Some(Refinement {
            separable: start.estimate,
            status,
            iterations: m.iterations,
            simulations: simulations.load(Ordering::Relaxed),
            rms_position: (q0, q1),
            rms_torque: (t0, t1),
            assumptions: settings.describe(),
        }),
        // The start's checks judged the start's parameters, not these.
        checks: None,
        ..start.clone()
    })
}

/// A closed-loop twin of `log`: the experiment run again on the plant `robot` (the fitted
/// values) by the controller of `settings` on the logged reference, its angles seen and
/// recorded through an encoder of `noise`'s resolution, its torques recorded with white
/// noise of `noise`'s deviation (seeded by `seed`), reference columns kept. The
/// refinement assumes this experiment, so its error on the twin is its own error on a log
/// like this one where the truth is known (the twin of [`crate::checks::twin`] replays the
/// logged torque instead, which suits a method that does not simulate the loop).
pub fn closed_loop_twin(
    log: &ExperimentLog,
    robot: &RobotParams,
    settings: &RefineSettings,
    noise: &LogNoise,
    seed: u64,
) -> Result<ExperimentLog, IdentifyError> {
    // The twin's controller reads its own quantised angles, not the log's encoder error.
    let settings = RefineSettings {
        measurement_error_cutoff: None,
        encoder_counts: noise.counts(),
        ..settings.clone()
    };
    settings.validate()?;
    robot.validate()?;
    let experiment = Experiment::new(log, &settings)?;
    let plant = Plant {
        robot: *robot,
        uncertainty: MassUncertainty::NONE,
        payload: 0.0,
        accel_filter_tau: settings.accel_filter_tau,
        ..Plant::default()
    };
    let Some((q, tau)) = experiment.simulate(&plant, &settings) else {
        return Err(IdentifyError::setting(
            "closed-loop twin",
            format!(
                "the closed loop of {} diverges at the fitted values",
                log.file
            ),
        ));
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = ExperimentLog {
        file: format!("closed-loop twin of {}", log.file),
        time: log.time.clone(),
        q: q.map(|joint| {
            joint
                .iter()
                .map(|&x| quantise(x, settings.encoder_counts))
                .collect()
        }),
        dq: None,
        tau: [Vec::new(), Vec::new()],
        reference: log.reference.clone(),
        reversals: [0, 0],
    };
    for i in 0..2 {
        let sigma = noise.torque_sigma[i];
        let normal = Normal::new(0.0, sigma.max(f64::MIN_POSITIVE))
            .map_err(|e| IdentifyError::setting("closed-loop twin", e.to_string()))?;
        out.tau[i] = tau[i]
            .iter()
            .map(|&t| {
                if sigma > 0.0 {
                    t + normal.sample(&mut rng)
                } else {
                    t
                }
            })
            .collect();
    }
    let name = out.file.clone();
    Ok(out.slice(0..log.len(), &name, &LogOptions::default()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_vector_round_trips() {
        let e = Estimate::of(&crate::synth::demo_truth());
        let back = from_u(&to_u(&e));
        for (a, b) in back.values().iter().zip(e.values()) {
            assert!((a - b).abs() < 1e-12 * b.abs().max(1.0));
        }
    }

    #[test]
    fn a_log_without_reference_is_refused_with_its_name() {
        let settings = crate::synth::SynthSettings {
            duration: 1.0,
            ..Default::default()
        };
        let mut log =
            crate::synth::synthesize(&settings, &crate::synth::standard_excitation(0), "x.csv")
                .unwrap();
        log.reference = None;
        let e = Experiment::new(&log, &RefineSettings::default())
            .err()
            .unwrap();
        assert!(
            e.to_string().contains("x.csv") && e.to_string().contains("qd1"),
            "{e}"
        );
    }

    #[test]
    fn the_truth_reproduces_a_noise_free_log() {
        // The simulation of the refinement is the experiment itself at the truth.
        let settings = crate::synth::SynthSettings {
            duration: 4.0,
            torque_noise: 0.0,
            encoder_counts: None,
            ..Default::default()
        };
        let log =
            crate::synth::synthesize(&settings, &crate::synth::standard_excitation(0), "t.csv")
                .unwrap();
        let e = Experiment::new(&log, &RefineSettings::default()).unwrap();
        let plant = Plant {
            robot: settings.truth,
            uncertainty: MassUncertainty::NONE,
            ..Plant::default()
        };
        let (q, tau) = e.simulate(&plant, &RefineSettings::default()).unwrap();
        for i in 0..2 {
            let dq: Vec<f64> = q[i].iter().zip(&log.q[i]).map(|(a, b)| a - b).collect();
            let raw: Vec<f64> = tau[i].iter().zip(&log.tau[i]).map(|(a, b)| a - b).collect();
            let dt = e.torque_filter.filtfilt(&raw);
            // Below the noise of the tests' logs (encoder step / √12 = 1.4e-5 rad at
            // 2^17 counts, σ = 0.005 N·m): only the differentiated reference velocity and
            // the chatter at reversals that it perturbs differ from the experiment.
            assert!(rms(&dq) < 5e-6, "joint {i}: position {}", rms(&dq));
            assert!(rms(&dt) < 1e-3, "joint {i}: torque {}", rms(&dt));
        }
    }
}
