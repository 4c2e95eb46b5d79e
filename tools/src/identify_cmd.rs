//! `scara identify`, `scara synth`, `scara excite`: the identification workflow on the
//! command line. The methods live in `scara-identify`; this file reads arguments, shows
//! progress and writes files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector2;
use scara_identify::{
    demo_truth, design, fitted_params, fitted_toml, identify, standard_excitation, synthesize,
    ColumnMap, CurrentScaling, ExciteSettings, ExperimentLog, FitReport, FitSettings, FitStatus,
    Identification, LogOptions, RefineSettings, ShootingSettings, SynthSettings, TorqueComparison,
    PARAM_NAMES,
};
use scara_models::{ControlLaw, GaussianForm, Pid, RobotParams};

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
        shooting: (args.refine && !closed_loop).then(ShootingSettings::default),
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

fn summary(report: &FitReport) -> String {
    let mut s = format!(
        "status {}; {} residuals; regressor condition number {:.1}; RMS residual {:.4} / {:.4} N·m",
        report.status.name(),
        report.residuals,
        report.condition_number,
        report.rms[0],
        report.rms[1]
    );
    if let Some(v) = report.validation_rms {
        let _ = write!(s, "; validation {:.4} / {:.4} N·m", v[0], v[1]);
    }
    for p in &report.parameters {
        let _ = write!(
            s,
            "\n  {:4} = {:10.5} ± {:.5} {}",
            p.name, p.value, p.std_error, p.unit
        );
        if !p.determined {
            let _ = write!(s, "   NOT DETERMINED");
        }
    }
    if let Some(o) = &report.offset {
        let _ = write!(
            s,
            "\n  torque offset = {:.5} ± {:.5} / {:.5} ± {:.5} N·m (joint 1 / joint 2; {} fits{})",
            o.value[0],
            o.std_error[0],
            o.value[1],
            o.std_error[1],
            o.rounds,
            if o.converged { "" } else { ", not converged" }
        );
    }
    s += &checks_summary(report);
    s
}

/// The terminal's account of the checks, one line each: every undetermined parameter by
/// name with its reason and the experiment that would determine it, every finding of model
/// error, or that none was found.
fn checks_summary(report: &FitReport) -> String {
    let mut s = String::new();
    let Some(c) = &report.checks else {
        return s;
    };
    for p in report.undetermined() {
        let _ = write!(
            s,
            "\nnot determined: {}: {}",
            p.name,
            p.reason.as_deref().unwrap_or("no reason recorded")
        );
        if let Some(x) = &p.experiment {
            let _ = write!(s, "; to determine it: {x}");
        }
    }
    for f in &c.findings {
        let _ = write!(s, "\nmodel error ({}): {}", f.kind.name(), f.message);
    }
    if c.model_error() {
        if c.scale_factor > 1.0 {
            let _ = write!(
                s,
                "\nmodel error: every interval is widened by {:.2} for it",
                c.scale_factor
            );
        }
    } else {
        let _ = write!(
            s,
            "\nno model error found (residual {} the fit's on the log's simulated twin; the \
             halves agree)",
            match c.residual_ratio() {
                Some(r) => format!("{:.2} / {:.2} times", r[0], r[1]),
                None => "not compared with".to_owned(),
            }
        );
    }
    if let Some(Err(why)) = &c.twin {
        let _ = write!(s, "\nno twin: {why}");
    }
    if let Some(Err(why)) = &c.halves {
        let _ = write!(s, "\nno halves: {why}");
    }
    s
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

fn report_markdown(
    report: &FitReport,
    logs: &[PathBuf],
    validate: Option<&Path>,
    plots: usize,
) -> String {
    let mut s = String::from("# Identification report\n\n");
    let _ = writeln!(
        s,
        "Logs fitted: {}.",
        logs.iter()
            .map(|p| format!("`{}`", p.display()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(v) = validate {
        let _ = writeln!(s, "Held-out log: `{}`.", v.display());
    }
    let _ = writeln!(
        s,
        "\nStatus: **{}**. {} residuals, {} cost evaluations. Condition number of the \
         column-scaled regressor: {:.1}.\n",
        report.status.name(),
        report.residuals,
        report.evaluations,
        report.condition_number
    );
    s += "| parameter | value | std. error | 95 % interval | unit | note |\n|---|---|---|---|---|---|\n";
    for p in &report.parameters {
        let mut note = Vec::new();
        if let Some(n) = p.spec().note {
            note.push(n);
        }
        if p.at_bound {
            note.push("at a bound; interval ignores it");
        }
        if p.relative_error() > 0.1 {
            note.push("poorly determined (> 10 %)");
        }
        let flagged = p
            .reason
            .as_ref()
            .map(|r| format!("**not determined**: {r}"));
        if let Some(r) = &flagged {
            note.push(r);
        }
        let _ = writeln!(
            s,
            "| {} | {:.5} | {:.5} | [{:.5}, {:.5}] | {} | {} |",
            p.name,
            p.value,
            p.std_error,
            p.ci95.0,
            p.ci95.1,
            p.unit,
            note.join("; ")
        );
    }
    let _ = writeln!(
        s,
        "\nRMS of the filtered torque residual: joint 1 {:.5} N·m, joint 2 {:.5} N·m.",
        report.rms[0], report.rms[1]
    );
    if let Some(v) = report.validation_rms {
        let _ = writeln!(
            s,
            "On the held-out log: joint 1 {:.5} N·m, joint 2 {:.5} N·m.",
            v[0], v[1]
        );
    }
    if let Some(o) = &report.offset {
        let ci = o.ci95();
        let _ = writeln!(
            s,
            "\nTorque offset (logged torque less the model's; the parameters above are fitted to \
             the torques with it taken off): joint 1 {:.5} ± {:.5} N·m (95 %: [{:.5}, {:.5}]), \
             joint 2 {:.5} ± {:.5} N·m (95 %: [{:.5}, {:.5}]); {} fits{}. Its standard error \
             leaves out its correlation with the other parameters.",
            o.value[0],
            o.std_error[0],
            ci[0].0,
            ci[0].1,
            o.value[1],
            o.std_error[1],
            ci[1].0,
            ci[1].1,
            o.rounds,
            if o.converged { "" } else { ", not converged" }
        );
    }
    s += &checks_markdown(report);
    s += "\n## How to read this\n\n";
    s += "- The masses are identifiable because the CAD geometry and inertias (I1, I2, m3, c1, \
          c2, l1, l2, l3) are taken as known; without them only the base parameters a, b, δ \
          would be.\n";
    let _ = writeln!(
        s,
        "- d and c enter only through |d + c| and |d − c|: swapping them gives the same \
         torques. They are reported with c ≥ d; this fit {}.",
        if report.swapped_dc {
            "ended with d > c and swapped them"
        } else {
            "needed no swap"
        }
    );
    match &report.refinement {
        None if report.shooting.is_some() => {
            let r = report.shooting.as_ref().expect("checked");
            let _ = writeln!(
                s,
                "- Refined by multiple shooting ({}, {} rounds, {} iterations, {} windows of {} s, \
                 {} down-weighted, {} left out). Assumed: {}. Angle RMS, start → end: \
                 {:.2e} / {:.2e} → {:.2e} / {:.2e} rad. Standard errors: a cluster-robust \
                 (jackknife) sandwich over the windows.",
                r.status.name(),
                r.rounds,
                r.iterations,
                r.windows,
                r.window,
                r.down_weighted,
                r.dropped,
                r.assumptions,
                r.rms_angle.0[0],
                r.rms_angle.0[1],
                r.rms_angle.1[0],
                r.rms_angle.1[1]
            );
            s += "\n| parameter | separable fit |\n|---|---|\n";
            for (n, v) in PARAM_NAMES.iter().zip(r.separable.values()) {
                let _ = writeln!(s, "| {n} | {v:.5} |");
            }
        }
        None => {
            s += "- Standard errors come from the Jacobian at the optimum with a batch-means sandwich \
                  covariance (residuals are correlated after filtering). They cover noise, not the \
                  model error of the inverse-dynamics fit, which can bias ωs, d, c, l by a few per \
                  cent (up to 15 % on l): `--refine` removes most of it.\n";
        }
        Some(r) => {
            let _ = writeln!(
                s,
                "- Refined by output error ({}, {} iterations, {} closed-loop simulations). \
                 Assumed: {}. Output-error RMS, start → end: positions {:.2e} / {:.2e} → \
                 {:.2e} / {:.2e} rad, filtered torques {:.4} / {:.4} → {:.4} / {:.4} N·m.",
                r.status.name(),
                r.iterations,
                r.simulations,
                r.assumptions,
                r.rms_position.0[0],
                r.rms_position.0[1],
                r.rms_position.1[0],
                r.rms_position.1[1],
                r.rms_torque.0[0],
                r.rms_torque.0[1],
                r.rms_torque.1[0],
                r.rms_torque.1[1]
            );
            s += "- The refined standard errors come from the output error's Jacobian with an \
                  overlapping-batch-means sandwich covariance (2 s windows: output errors under \
                  a closed loop stay correlated for seconds). The simulated controller sees the \
                  encoder error taken from the log (logged angle minus its 150 Hz low-pass). These \
                  intervals are too narrow: on `scara synth` logs the truth lies inside only 4 \
                  to 6 of the 13 (seeds 11, 3, 5), with ωs, d, c, l biased by 2–3 % (the part of \
                  the encoder error a low-pass cannot separate from the motion is not \
                  simulated). Treat them as a lower bound on the uncertainty.\n";
            if r.status != FitStatus::Converged {
                s += "- The search stopped at its iteration limit: the closed loop's output is \
                      rough in the parameters near velocity reversals, and the last steps were \
                      still larger than 0.2 standard errors. The values are usable; rerun from \
                      them for a converged fit.\n";
            }
            s += "\n| parameter | separable fit |\n|---|---|\n";
            for (n, v) in PARAM_NAMES.iter().zip(r.separable.values()) {
                let _ = writeln!(s, "| {n} | {v:.5} |");
            }
        }
    }
    s += "\n## Correlation matrix\n\n|   |";
    for n in PARAM_NAMES {
        let _ = write!(s, " {n} |");
    }
    s += "\n|---|";
    s += &"---|".repeat(PARAM_NAMES.len());
    s += "\n";
    for (r, n) in PARAM_NAMES.iter().enumerate() {
        let _ = write!(s, "| {n} |");
        for c in 0..PARAM_NAMES.len() {
            let _ = write!(s, " {:.2} |", report.correlation[(r, c)]);
        }
        s += "\n";
    }
    s += "\n## Plots\n\n";
    for k in 1..=plots {
        let _ = writeln!(s, "![fit {k}](fit-{k}.png)\n");
    }
    if report.validation_rms.is_some() {
        s += "![validation](validation.png)\n";
    }
    s
}

/// The report's section on the checks: undetermined parameters with their experiments,
/// model error, the twin, the halves, the noise floor.
fn checks_markdown(report: &FitReport) -> String {
    let mut s = String::new();
    let Some(c) = &report.checks else {
        return s;
    };
    s += "\n## Checks\n\n";
    let undetermined: Vec<_> = report.undetermined().collect();
    if undetermined.is_empty() {
        s += "Every parameter is determined by the logs.\n";
    } else {
        s += "Not determined by the logs (their intervals are not to be trusted):\n\n";
        for p in undetermined {
            let _ = writeln!(
                s,
                "- **{}**: {}",
                p.name,
                p.reason.as_deref().unwrap_or("?")
            );
            if let Some(x) = &p.experiment {
                let _ = writeln!(s, "  To determine it: {x}.");
            }
        }
    }
    if c.model_error() {
        s += "\n**Model error**: the model does not fit these logs as it fits their simulated twin.\n\n";
        for f in &c.findings {
            let _ = writeln!(s, "- {}: {}", f.kind.name(), f.message);
        }
        if c.scale_factor > 1.0 {
            let _ = writeln!(
                s,
                "\nEvery interval is widened by {:.2} for it (the residual's ratio to the twin's).",
                c.scale_factor
            );
        }
    } else {
        s += "\nNo model error found.\n";
    }
    s += "\n| check | joint 1 | joint 2 |\n|---|---|---|\n";
    let _ = writeln!(
        s,
        "| residual RMS (N·m) | {:.5} | {:.5} |",
        c.rms[0], c.rms[1]
    );
    if let Some(Ok(t)) = &c.twin {
        let _ = writeln!(
            s,
            "| residual on the simulated twin (N·m) | {:.5} | {:.5} |",
            t.rms[0], t.rms[1]
        );
    }
    let _ = writeln!(
        s,
        "| floor of the log's noise alone (N·m) | {:.5} | {:.5} |",
        c.noise_floor[0], c.noise_floor[1]
    );
    if let Some(n) = c.noise.first() {
        let _ = writeln!(
            s,
            "| torque noise from the log (N·m) | {:.5} | {:.5} |",
            n.torque_sigma[0], n.torque_sigma[1]
        );
        let step = |x: Option<f64>| x.map_or("none found".to_owned(), |v| format!("{v:.3e}"));
        let _ = writeln!(
            s,
            "| encoder step from the log (rad) | {} | {} |",
            step(n.encoder_step[0]),
            step(n.encoder_step[1])
        );
    }
    for (name, i) in [("at rest", 0), ("near reversals", 1)] {
        let share = |r: &scara_identify::RegimeShares| if i == 0 { r.rest } else { r.reversal };
        let _ = writeln!(
            s,
            "| residual energy {name} / samples there | {:.0} % / {:.0} % | {:.0} % / {:.0} % |",
            100.0 * share(&c.regimes[0]).0,
            100.0 * share(&c.regimes[0]).1,
            100.0 * share(&c.regimes[1]).0,
            100.0 * share(&c.regimes[1]).1
        );
        if let Some(Ok(t)) = &c.twin {
            let _ = writeln!(
                s,
                "| the same on the twin | {:.0} % / {:.0} % | {:.0} % / {:.0} % |",
                100.0 * share(&t.regimes[0]).0,
                100.0 * share(&t.regimes[0]).1,
                100.0 * share(&t.regimes[1]).0,
                100.0 * share(&t.regimes[1]).1
            );
        }
    }
    if let Some(Err(why)) = &c.twin {
        let _ = writeln!(s, "\nNo twin: {why}.");
    }
    match &c.halves {
        Some(Ok(h)) => {
            s += "\nThe halves of the logs fitted separately (z: their difference over its \
                  standard error, the method's error on the twin counted for each half):\n\n\
                  | parameter | first half | second half | z |\n|---|---|---|---|\n";
            for (k, p) in report.parameters.iter().enumerate() {
                if let (Some(a), Some(b), Some(z)) = (h.first.get(k), h.second.get(k), h.z.get(k)) {
                    let _ = writeln!(s, "| {} | {:.5} | {:.5} | {:+.2} |", p.name, a.0, b.0, z);
                }
            }
        }
        Some(Err(why)) => {
            let _ = writeln!(s, "\nNo halves: {why}.");
        }
        None => {}
    }
    if c.widened_by_twin {
        s += "\nEach interval is widened by the fit's own error on the twin, added in \
              quadrature to its standard error (the twin was written with the fitted values, so \
              the fit's error there is known).\n";
    }
    s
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
