//! Running the matrix: every (class, robot) log written, fitted and scored, in parallel
//! and reproducibly.

use std::time::Instant;

use rayon::prelude::*;
use scara_models::RobotParams;

use super::classes::{generate, true_values, ClassSpec, Experiment};
use super::metrics::{noise_floor, summarise, ClassSummary, FitOutcome, LogOutcome};
use crate::error::IdentifyError;
use crate::fit::{identify, FitSettings, Identification};
use crate::params::Estimate;
use crate::refine::RefineSettings;
use crate::shooting::ShootingSettings;

/// Which fit a row of the matrix reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// `scara_identify::identify`, the separable fit.
    Separable,
    /// The separable fit refined by output error (`--refine`), with the experiment's
    /// controller and gains.
    Refined,
    /// The separable fit refined by multiple shooting (`--refine`): the plant driven by
    /// the logged torques over short windows; needs no controller or reference, so it
    /// runs on every class.
    Shooting,
}

impl Method {
    /// Name for tables and files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Separable => "separable",
            Method::Refined => "refined",
            Method::Shooting => "shooting",
        }
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixSettings {
    /// The classes.
    pub classes: Vec<ClassSpec>,
    /// True robots per class (robot `k` is the same in every class).
    pub robots: usize,
    /// Seed of robots, trajectories and noise.
    pub seed: u64,
    /// Also refine, on the classes where the refinement can run
    /// ([`ClassSpec::refinable`]).
    pub refine: bool,
    /// Settings of the separable fit (`threads` is the fit's own; the matrix runs logs in
    /// parallel, so 1 is best).
    pub fit: FitSettings,
    /// Settings of the refinement; its controller is replaced by each class's.
    pub refine_settings: RefineSettings,
    /// Settings of the multiple-shooting refinement, run on every class; `None` leaves it
    /// out.
    pub shooting: Option<ShootingSettings>,
    /// Logs fitted at once (rayon threads).
    pub threads: usize,
}

impl Default for MatrixSettings {
    fn default() -> Self {
        Self {
            classes: super::classes::standard_classes(),
            robots: 10,
            seed: 1,
            refine: true,
            fit: FitSettings {
                threads: 1,
                ..FitSettings::default()
            },
            refine_settings: RefineSettings {
                threads: 1,
                ..RefineSettings::default()
            },
            shooting: Some(ShootingSettings::default()),
            threads: 2,
        }
    }
}

impl MatrixSettings {
    fn validate(&self) -> Result<(), IdentifyError> {
        let bad = |name: &str, reason: &str| IdentifyError::InvalidSetting {
            name: name.to_owned(),
            reason: reason.to_owned(),
        };
        if self.classes.is_empty() {
            return Err(bad("classes", "at least one class needed"));
        }
        if self.robots == 0 {
            return Err(bad("robots", "at least one robot per class needed"));
        }
        if self.threads == 0 {
            return Err(bad("threads", "at least one"));
        }
        for (k, c) in self.classes.iter().enumerate() {
            c.validate()?;
            if self.classes[..k].iter().any(|o| o.name == c.name) {
                return Err(bad("classes", &format!("{} is listed twice", c.name)));
            }
        }
        Ok(())
    }
}

/// The rows of one class and method.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassRun {
    /// The class.
    pub class: ClassSpec,
    /// The method.
    pub method: Method,
    /// One entry per robot, in robot order.
    pub logs: Vec<LogOutcome>,
    /// The class's statistics.
    pub summary: ClassSummary,
    /// Median over robots of each peak, per joint.
    pub peaks: super::classes::MotionPeaks,
}

/// The whole matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixResult {
    /// Robots per class.
    pub robots: usize,
    /// The seed.
    pub seed: u64,
    /// Rows, class by class in the settings' order: separable, refined, shooting.
    pub runs: Vec<ClassRun>,
    /// Wall time of the whole run (s).
    pub seconds: f64,
}

/// What one (class, robot) job returned.
struct JobResult {
    separable: LogOutcome,
    refined: Option<LogOutcome>,
    shooting: Option<LogOutcome>,
    peaks: Option<super::classes::MotionPeaks>,
}

/// The separable, refined and shooting outcomes of one log.
type Outcomes = (
    Result<FitOutcome, String>,
    Option<Result<FitOutcome, String>>,
    Option<Result<FitOutcome, String>>,
);

fn fit_outcome(
    experiment: &Experiment,
    truth: &[Option<f64>; crate::params::NP],
    settings: &MatrixSettings,
    refine_too: bool,
    control_period: f64,
) -> Outcomes {
    let robot = RobotParams::default();
    let logs = std::slice::from_ref(&experiment.log);
    let floor = match noise_floor(
        experiment.class.logging.torque_noise,
        experiment.class.logging.rate,
        &settings.fit,
    ) {
        Ok(f) => f,
        Err(e) => {
            let why = || Err(format!("no noise floor: {e}"));
            return (
                Err(e.to_string()),
                refine_too.then(why),
                settings.shooting.as_ref().map(|_| why()),
            );
        }
    };
    // The drive's period, known to whoever ran the experiment (as the gains are to the
    // closed-loop refinement): it matters where the log is slower than the drive.
    let fit_settings = FitSettings {
        drive_period: Some(control_period),
        ..settings.fit.clone()
    };
    let start = Instant::now();
    let fitted = identify(logs, None, &robot, &fit_settings, &|_, _| {});
    let separable_seconds = start.elapsed().as_secs_f64();
    let (report, data) = match fitted {
        Ok(Identification { report, data, .. }) => (report, data),
        Err(e) => {
            let why = || Err(format!("no separable fit: {e}"));
            return (
                Err(e.to_string()),
                refine_too.then(why),
                settings.shooting.as_ref().map(|_| why()),
            );
        }
    };
    // The residual at the truth through the same preprocessing, where the truth is
    // complete in the fit's terms.
    let rms_at_truth = truth.iter().all(Option::is_some).then(|| {
        let mut t = experiment.truth;
        t.friction.gaussian = robot.friction.gaussian;
        data.residual_rms(&Estimate::of(&t))
    });
    let separable = FitOutcome {
        status: report.status.name(),
        seconds: separable_seconds,
        parameters: report.parameters.clone(),
        rms: report.rms,
        rms_at_truth,
        floor,
        refine_iterations: None,
        model_error: model_error_kinds(&report),
        twin: twin_errors(&report),
        halves_z: halves_z(&report),
    };
    // A refinement's outcome: `identify` with the refinement asked for, as `scara identify
    // --refine` runs it (the separable fit, the refinement, the checks and the
    // refinement's own twin).
    let refined_outcome =
        |refined: FitSettings, iterations: fn(&crate::report::FitReport) -> Option<u64>| {
            let start = Instant::now();
            let result = identify(logs, None, &robot, &refined, &|_, _| {});
            let seconds = start.elapsed().as_secs_f64();
            result
                .map(|Identification { report: r, .. }| FitOutcome {
                    model_error: model_error_kinds(&r),
                    twin: twin_errors(&r),
                    halves_z: halves_z(&r),
                    status: r.status.name(),
                    refine_iterations: iterations(&r),
                    seconds,
                    rms: data.residual_rms(&r.estimate),
                    parameters: r.parameters,
                    rms_at_truth,
                    floor,
                })
                .map_err(|e| e.to_string())
        };
    let refined = refine_too.then(|| {
        let refine_settings = RefineSettings {
            controller: experiment.class.controller.law(),
            ..settings.refine_settings.clone()
        };
        refined_outcome(
            FitSettings {
                refine: Some(refine_settings),
                ..fit_settings.clone()
            },
            |r| r.refinement.as_ref().map(|x| x.iterations),
        )
    });
    let shooting = settings.shooting.as_ref().map(|s| {
        // The class's drive period: known to whoever ran the experiment, as the gains are
        // to the closed-loop refinement.
        let s = ShootingSettings {
            control_period: Some(control_period),
            ..s.clone()
        };
        refined_outcome(
            FitSettings {
                shooting: Some(s),
                ..fit_settings.clone()
            },
            |r| r.shooting.as_ref().map(|x| x.iterations),
        )
    });
    (Ok(separable), refined, shooting)
}

/// The kinds of the checks' findings of model error on `report`; `None` without checks.
fn model_error_kinds(report: &crate::report::FitReport) -> Option<Vec<String>> {
    let checks = report.checks.as_ref()?;
    Some(
        checks
            .findings
            .iter()
            .map(|f| f.kind.name().to_owned())
            .collect(),
    )
}

/// The halves' z-score per parameter, where the halves ran.
fn halves_z(report: &crate::report::FitReport) -> Option<Vec<f64>> {
    match report.checks.as_ref()?.halves.as_ref()? {
        Ok(h) => Some(h.z.clone()),
        Err(_) => None,
    }
}

/// The twin's error and the drive spread per parameter, where the checks' twin ran.
fn twin_errors(report: &crate::report::FitReport) -> Option<Vec<(f64, Option<f64>)>> {
    let checks = report.checks.as_ref()?;
    if let Some(own) = &checks.own_twin {
        return own
            .as_ref()
            .ok()
            .map(|o| o.error.iter().map(|e| (*e, None)).collect());
    }
    match &checks.twin {
        Some(Ok(t)) if checks.widened_by_twin => Some(
            t.error
                .iter()
                .enumerate()
                .map(|(k, e)| (*e, Some(t.spread(k))))
                .collect(),
        ),
        _ => None,
    }
}

fn job(class: &ClassSpec, robot: usize, settings: &MatrixSettings) -> JobResult {
    let refine_too = settings.refine && class.refinable();
    let experiment = match generate(class, robot, settings.seed) {
        Ok(e) => e,
        Err(e) => {
            let outcome = |why: String| LogOutcome {
                robot,
                file: super::classes::log_name(class, robot),
                truth: [None; crate::params::NP],
                fit: Err(why),
            };
            let why = format!("log not written: {e}");
            return JobResult {
                separable: outcome(why.clone()),
                refined: refine_too.then(|| outcome(why.clone())),
                shooting: settings.shooting.as_ref().map(|_| outcome(why)),
                peaks: None,
            };
        }
    };
    let truth = true_values(&experiment.truth, &class.mismatch);
    let (separable, refined, shooting) = fit_outcome(
        &experiment,
        &truth,
        settings,
        refine_too,
        class.timing().control_period,
    );
    let outcome = |fit| LogOutcome {
        robot,
        file: experiment.log.file.clone(),
        truth,
        fit,
    };
    JobResult {
        separable: outcome(separable),
        refined: refined.map(outcome),
        shooting: shooting.map(outcome),
        peaks: Some(experiment.peaks),
    }
}

/// Run the matrix. `progress` is told the name of each log when its job ends (from the
/// worker threads). The result is the same for the same settings, whatever the number of
/// threads (every random draw is seeded by class, robot and purpose); only the wall
/// times differ.
pub fn run_matrix(
    settings: &MatrixSettings,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<MatrixResult, IdentifyError> {
    settings.validate()?;
    let start = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build()
        .map_err(|e| IdentifyError::InvalidSetting {
            name: "threads".to_owned(),
            reason: e.to_string(),
        })?;
    let jobs: Vec<(usize, usize)> = (0..settings.classes.len())
        .flat_map(|c| (0..settings.robots).map(move |r| (c, r)))
        .collect();
    let results: Vec<JobResult> = pool.install(|| {
        jobs.par_iter()
            .map(|&(c, r)| {
                let class = &settings.classes[c];
                let result = job(class, r, settings);
                progress(&super::classes::log_name(class, r));
                result
            })
            .collect()
    });
    let mut runs = Vec::new();
    for (c, class) in settings.classes.iter().enumerate() {
        let of_class = &results[c * settings.robots..(c + 1) * settings.robots];
        let peaks: Vec<_> = of_class.iter().filter_map(|j| j.peaks).collect();
        let median = |f: &dyn Fn(&super::classes::MotionPeaks) -> [f64; 2]| {
            [0, 1].map(|i| {
                super::metrics::quantile(&peaks.iter().map(|p| f(p)[i]).collect::<Vec<_>>(), 0.5)
            })
        };
        let peaks = super::classes::MotionPeaks {
            velocity: median(&|p| p.velocity),
            acceleration: median(&|p| p.acceleration),
            reference_velocity: median(&|p| p.reference_velocity),
            reference_acceleration: median(&|p| p.reference_acceleration),
        };
        let separable: Vec<LogOutcome> = of_class.iter().map(|j| j.separable.clone()).collect();
        runs.push(ClassRun {
            class: *class,
            method: Method::Separable,
            summary: summarise(&separable),
            logs: separable,
            peaks,
        });
        if settings.refine && class.refinable() {
            let refined: Vec<LogOutcome> =
                of_class.iter().filter_map(|j| j.refined.clone()).collect();
            runs.push(ClassRun {
                class: *class,
                method: Method::Refined,
                summary: summarise(&refined),
                logs: refined,
                peaks,
            });
        }
        if settings.shooting.is_some() {
            let shot: Vec<LogOutcome> =
                of_class.iter().filter_map(|j| j.shooting.clone()).collect();
            runs.push(ClassRun {
                class: *class,
                method: Method::Shooting,
                summary: summarise(&shot),
                logs: shot,
                peaks,
            });
        }
    }
    Ok(MatrixResult {
        robots: settings.robots,
        seed: settings.seed,
        runs,
        seconds: start.elapsed().as_secs_f64(),
    })
}
