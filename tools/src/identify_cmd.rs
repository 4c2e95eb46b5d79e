//! `scara identify`, `scara synth`, `scara excite`: the identification workflow on the
//! command line. The methods live in `scara-identify`; this file reads arguments, shows
//! progress and writes files.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector2;
use scara_identify::{
    demo_truth, design, fitted_params, fitted_toml, identify, standard_excitation, synthesize,
    ColumnMap, CurrentScaling, ExciteSettings, ExperimentLog, FitSettings, Identification,
    LogOptions, RefineSettings, ShootingSettings, SynthSettings, TorqueComparison,
};
use scara_models::{ControlLaw, GaussianForm, Pid, RobotParams};

use crate::identify_report::{report_markdown, summary};
use crate::output::{write_bytes, Outputs};
use crate::plot::{panels, Panel, Series};
use crate::scenario::{gaussian_form, load_robot};

/// Fit friction and nominal masses from experiment logs.
#[derive(Debug, clap::Args)]
pub struct IdentifyArgs {
    /// Experiment logs (CSV: time, q1, q2, tau1, tau2; optional dq1, dq2), fitted together.
    #[arg(required = true, value_name = "LOG.csv")]
    pub logs: Vec<PathBuf>,
    /// A held-out log: the fitted model's residual on it is reported.
    #[arg(long, value_name = "HELDOUT.csv")]
    pub validate: Option<PathBuf>,
    /// Robot file with the CAD geometry and inertias (default: the paper's Table 1).
    #[arg(long, value_name = "robot.toml")]
    pub robot: Option<PathBuf>,
    /// Form of the Gaussian reversal term to fit, in place of the robot file's (default
    /// odd; printed: (17) as printed). The fitted file records it.
    #[arg(long, value_parser = gaussian_form())]
    pub gaussian: Option<GaussianForm>,
    /// Where to write the fitted parameters (the `--params` format).
    #[arg(long, value_name = "fitted.toml")]
    pub out: PathBuf,
    /// Folder for report.md and PNG plots of measured against predicted torque.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Angles (and velocities) in the logs are in degrees.
    #[arg(long)]
    pub degrees: bool,
    /// Column names, as canonical=name pairs: `time=t,q1=theta1,tau1=T1`.
    #[arg(long, value_name = "MAP")]
    pub columns: Option<String>,
    /// Read motor currents i1, i2 instead of torques; needs --torque-constant and --gear-ratio.
    #[arg(long, requires_all = ["torque_constant", "gear_ratio"])]
    pub currents: bool,
    /// Motor torque constants k1,k2 (N·m/A), with --currents.
    #[arg(long, value_name = "K1,K2", value_delimiter = ',', num_args = 1..=2)]
    pub torque_constant: Option<Vec<f64>>,
    /// Gear ratios n1,n2 (motor turns per joint turn), with --currents.
    #[arg(long, value_name = "N1,N2", value_delimiter = ',', num_args = 1..=2)]
    pub gear_ratio: Option<Vec<f64>>,
    /// Cut-off of the zero-phase position filter before differentiation (Hz).
    #[arg(long, default_value_t = FitSettings::default().position_cutoff)]
    pub position_cutoff: f64,
    /// Cut-off of the parallel filter on measured and predicted torque (Hz).
    #[arg(long, default_value_t = FitSettings::default().torque_cutoff)]
    pub torque_cutoff: f64,
    /// Fit a constant torque offset per joint (a biased torque sensor or current
    /// measurement) beside the parameters, and report it; the parameters are then fitted
    /// to the torques with the offset taken off.
    #[arg(long)]
    pub offset: bool,
    /// Refine by output error: with the logged reference (columns qd1, qd2), simulate the
    /// closed loop with the controller of the experiment and fit positions and torques;
    /// without it, multiple shooting (the plant driven by the logged torques over short
    /// windows, fitted to the angles). See --refine-method.
    #[arg(long)]
    pub refine: bool,
    /// With --refine: `auto` (closed loop where every log has qd1, qd2, else shooting),
    /// `closed-loop` or `shooting`.
    #[arg(long, value_enum, default_value_t = RefineMethod::Auto, requires = "refine")]
    pub refine_method: RefineMethod,
    /// The drive's control period (s), where it is shorter than the log's sample period
    /// (a 1 kHz drive logged at 500 Hz): the fit then takes each logged torque as held for
    /// one control period (the motion at t_k answers to the torque half a control period
    /// before), its twin drives at that period, and multiple shooting interpolates the
    /// torque between logged samples. Without it each logged torque is taken as held over
    /// its sample period.
    #[arg(long, value_name = "SECONDS")]
    pub drive_period: Option<f64>,
    /// With --refine: the experiment's PID proportional gains (default: the paper's 120,95).
    #[arg(
        long,
        value_name = "KP1,KP2",
        value_delimiter = ',',
        num_args = 1..=2,
        requires = "refine"
    )]
    pub kp: Option<Vec<f64>>,
    /// With --refine: the PID integral gains (default: the paper's 0.1,0.1).
    #[arg(
        long,
        value_name = "KI1,KI2",
        value_delimiter = ',',
        num_args = 1..=2,
        requires = "refine"
    )]
    pub ki: Option<Vec<f64>>,
    /// With --refine: the PID derivative gains (default: the paper's 20,22).
    #[arg(
        long,
        value_name = "KD1,KD2",
        value_delimiter = ',',
        num_args = 1..=2,
        requires = "refine"
    )]
    pub kd: Option<Vec<f64>>,
}

/// Which output-error refinement `--refine` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RefineMethod {
    /// Closed loop where every log has the reference columns, otherwise shooting.
    Auto,
    /// Simulate the closed loop from the logged reference with the given PID gains.
    ClosedLoop,
    /// Multiple shooting from the logged torques; needs no controller or reference.
    Shooting,
}

/// Write closed-loop experiment logs of a robot with known true parameters.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Output folder: train.csv, validate.csv (held out), truth.toml.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Length of each log (s).
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Seed of the torque noise (the validation log uses seed + 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The true robot (default: a built-in robot 10–30 % away from the paper's).
    #[arg(long, value_name = "truth.toml")]
    pub truth: Option<PathBuf>,
    /// Form of the true robot's Gaussian reversal term, in place of its file's.
    #[arg(long, value_parser = gaussian_form())]
    pub gaussian: Option<GaussianForm>,
    /// Standard deviation of the torque noise (N·m).
    #[arg(long, value_name = "SIGMA", default_value_t = 0.005)]
    pub torque_noise: f64,
    /// Encoder counts per revolution (0: exact angles).
    #[arg(long, value_name = "N", default_value_t = 1 << 17)]
    pub encoder_counts: u64,
}

/// Write a Fourier-series excitation trajectory with a well-conditioned regressor.
#[derive(Debug, clap::Args)]
pub struct ExciteArgs {
    /// Output CSV: time, qd1, qd2, dqd1, dqd2, ddqd1, ddqd2.
    #[arg(long, value_name = "traj.csv")]
    pub out: PathBuf,
    /// Length (s).
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Harmonics per joint.
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Base frequency (Hz).
    #[arg(long, default_value_t = 0.1)]
    pub base_freq: f64,
    /// Largest |angle| per joint, q1,q2 (rad).
    #[arg(long, value_name = "Q1,Q2", value_delimiter = ',', num_args = 1..=2, default_values_t = ExciteSettings::default().position_limit)]
    pub position_limit: Vec<f64>,
    /// Largest |velocity| per joint, v1,v2 (rad/s).
    #[arg(long, value_name = "V1,V2", value_delimiter = ',', num_args = 1..=2, default_values_t = ExciteSettings::default().velocity_limit)]
    pub velocity_limit: Vec<f64>,
    /// Seed of the design's random start.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Robot file for the regressor (default: the paper's Table 1).
    #[arg(long, value_name = "robot.toml")]
    pub robot: Option<PathBuf>,
    /// Sampling rate of the CSV (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
}

fn pair(v: &Option<Vec<f64>>, name: &str) -> Result<[f64; 2]> {
    match v.as_deref() {
        Some([a, b]) => Ok([*a, *b]),
        _ => bail!("--{name} needs two values"),
    }
}

fn spinner(message: &str) -> ProgressBar {
    let bar = ProgressBar::new(100);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg:12} [{bar:30}] {percent:>3} %")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(message.to_owned());
    bar
}

/// `scara identify`.
pub fn run_identify(args: &IdentifyArgs) -> Result<()> {
    let robot = load_robot(args.robot.as_deref(), None, args.gaussian)?;
    let options = LogOptions {
        degrees: args.degrees,
        columns: match &args.columns {
            Some(spec) => ColumnMap::parse(spec)?,
            None => ColumnMap::default(),
        },
        currents: if args.currents {
            Some(CurrentScaling {
                torque_constant: pair(&args.torque_constant, "torque-constant")?,
                gear_ratio: pair(&args.gear_ratio, "gear-ratio")?,
            })
        } else {
            None
        },
        // Only the refinement reads the reference columns.
        reference: args.refine,
        ..LogOptions::default()
    };
    // Everything is read and checked before anything is written.
    let logs = args
        .logs
        .iter()
        .map(|p| ExperimentLog::read(p, &options))
        .collect::<Result<Vec<_>, _>>()?;
    let validation = args
        .validate
        .as_ref()
        .map(|p| ExperimentLog::read(p, &options))
        .transpose()?;
    let closed_loop = args.refine
        && match args.refine_method {
            RefineMethod::ClosedLoop => true,
            RefineMethod::Shooting => false,
            RefineMethod::Auto => logs.iter().all(|l| l.reference.is_some()),
        };
    let refine = if closed_loop {
        let mut pid = Pid::default();
        for (gains, arg, name) in [
            (&mut pid.kp, &args.kp, "kp"),
            (&mut pid.ki, &args.ki, "ki"),
            (&mut pid.kd, &args.kd, "kd"),
        ] {
            if arg.is_some() {
                let [a, b] = pair(arg, name)?;
                *gains = Vector2::new(a, b);
            }
        }
        Some(RefineSettings {
            controller: ControlLaw::Pid(pid),
            ..RefineSettings::default()
        })
    } else {
        None
    };
    let settings = FitSettings {
        position_cutoff: args.position_cutoff,
        torque_cutoff: args.torque_cutoff,
        refine,
        offset: args.offset,
        drive_period: args.drive_period,
        shooting: (args.refine && !closed_loop).then(|| ShootingSettings {
            control_period: args.drive_period,
            ..ShootingSettings::default()
        }),
        ..FitSettings::default()
    };
    let bar = spinner("prepare");
    let progress = |stage: &str, fraction: f64| {
        bar.set_message(stage.to_owned());
        bar.set_position((fraction * 100.0) as u64);
    };
    let result = identify(&logs, validation.as_ref(), &robot, &settings, &progress);
    bar.finish_and_clear();
    let Identification {
        report,
        data,
        held_out,
    } = result?;
    if let Some(why) = report.status.failure() {
        bail!("the fit failed: {why}; nothing written");
    }
    let fitted = fitted_params(&report);
    // A file the model would refuse is not a result: say why and write nothing.
    robot.with_fitted(&fitted).map_err(|e| {
        anyhow::anyhow!("the fit gave values the model refuses ({e}); nothing written")
    })?;
    let text = fitted_toml(&fitted)?;
    let outputs = Outputs::new();
    outputs.stage_bytes(&args.out, text.as_bytes())?;
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
        let fitted = data.comparison(&logs, &report.estimate)?;
        for (k, c) in fitted.iter().enumerate() {
            plot_comparison(&outputs, &dir.join(format!("fit-{}.png", k + 1)), c)?;
        }
        let validated = match (&held_out, &validation) {
            (Some(v), Some(log)) => {
                Some(v.comparison(std::slice::from_ref(log), &report.estimate)?)
            }
            _ => None,
        };
        if let Some(v) = validated.as_ref().and_then(|v| v.first()) {
            plot_comparison(&outputs, &dir.join("validation.png"), v)?;
        }
        let md = report_markdown(&report, &args.logs, args.validate.as_deref(), fitted.len());
        outputs.stage_bytes(&dir.join("report.md"), md.as_bytes())?;
    }
    outputs.commit()?;
    say!("{}", summary(&report));
    say!("wrote {}", args.out.display());
    if let Some(dir) = &args.report {
        say!("wrote {}", dir.join("report.md").display());
    }
    Ok(())
}

fn plot_comparison(out: &Outputs, path: &Path, c: &TorqueComparison) -> Result<()> {
    let mut list = Vec::new();
    for i in 0..2 {
        let at = |v: &[f64]| {
            c.time
                .iter()
                .copied()
                .zip(v.iter().copied())
                .collect::<Vec<_>>()
        };
        list.push(Panel {
            title: format!("{}: joint {} torque, filtered", c.file, i + 1),
            y_label: "torque (N·m)".to_owned(),
            series: vec![
                Series::new("measured", at(&c.measured[i])),
                Series::new("predicted", at(&c.predicted[i])),
            ],
        });
        let residual: Vec<f64> = c.measured[i]
            .iter()
            .zip(&c.predicted[i])
            .map(|(m, p)| m - p)
            .collect();
        list.push(Panel {
            title: format!("joint {} residual (measured − predicted)", i + 1),
            y_label: "torque (N·m)".to_owned(),
            series: vec![Series::new("residual", at(&residual))],
        });
    }
    panels(out, path, &list)
}

/// `scara synth`.
pub fn run_synth(args: &SynthArgs) -> Result<()> {
    let mut truth = match &args.truth {
        Some(p) => RobotParams::from_toml_file(p)?,
        None => demo_truth(),
    };
    if let Some(form) = args.gaussian {
        truth.friction.gaussian = form;
    }
    let settings = SynthSettings {
        duration: args.duration,
        seed: args.seed,
        truth,
        torque_noise: args.torque_noise,
        encoder_counts: (args.encoder_counts > 0).then_some(args.encoder_counts),
        ..SynthSettings::default()
    };
    let bar = spinner("simulate");
    let train = synthesize(&settings, &standard_excitation(0), "train.csv");
    bar.set_position(50);
    let held_out = SynthSettings {
        seed: args.seed.wrapping_add(1),
        ..settings.clone()
    };
    let validate = synthesize(&held_out, &standard_excitation(1), "validate.csv");
    bar.finish_and_clear();
    let (train, validate) = (train?, validate?);
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    let outputs = Outputs::new();
    for (name, log) in [("train.csv", &train), ("validate.csv", &validate)] {
        let mut buf = Vec::new();
        log.write_csv(&mut buf)?;
        outputs.stage_bytes(&args.out.join(name), &buf)?;
    }
    let truth_text = toml::to_string(&settings.truth)?;
    outputs.stage_bytes(&args.out.join("truth.toml"), truth_text.as_bytes())?;
    outputs.commit()?;
    say!(
        "wrote {}/train.csv, validate.csv ({} s each, PID, {} counts/rev, σ = {} N·m) and truth.toml",
        args.out.display(),
        args.duration,
        args.encoder_counts,
        args.torque_noise
    );
    Ok(())
}

/// `scara excite`.
pub fn run_excite(args: &ExciteArgs) -> Result<()> {
    let robot = load_robot(args.robot.as_deref(), None, None)?;
    let settings = ExciteSettings {
        harmonics: args.harmonics,
        base_freq: args.base_freq,
        position_limit: pair(&Some(args.position_limit.clone()), "position-limit")?,
        velocity_limit: pair(&Some(args.velocity_limit.clone()), "velocity-limit")?,
        seed: args.seed,
        ..ExciteSettings::default()
    };
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!("--duration must be positive");
    }
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be positive");
    }
    let bar = spinner("design");
    let excitation = design(&settings, &robot);
    bar.finish_and_clear();
    let excitation = excitation?;
    let mut buf = Vec::new();
    scara_identify::excite::write_csv(&excitation.series, args.duration, args.rate, &mut buf)?;
    write_bytes(&args.out, &buf)?;
    say!(
        "wrote {}: condition number {:.1}, peak |q| {:.3} / {:.3} rad, peak |dq| {:.3} / {:.3} rad/s",
        args.out.display(),
        excitation.condition_number,
        excitation.peak_position[0],
        excitation.peak_position[1],
        excitation.peak_velocity[0],
        excitation.peak_velocity[1]
    );
    Ok(())
}
