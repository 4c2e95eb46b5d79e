//! `scara demo`: the whole workflow on a built-in robot that differs from the paper's.
//! Synthesize experiment logs from it, identify its friction and masses, package FMUs with
//! the fitted parameters, run the NRC closed loop through those FMUs, and write one report:
//! the runs here, what they show in [`findings`], the Markdown in [`render`].

mod findings;
mod render;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, FromArgMatches};
use scara_fmu::import::{FmuArchive, Slave};
use scara_identify::{demo_truth, SynthSettings};
use scara_models::{
    ControlLawKind, FittedParams, FrictionModel, Reference, ReferenceSignal, RobotParams, Sinusoid,
    Trajectory,
};

use crate::output::Outputs;
use crate::plot::{self, Panel, Series};
use crate::scenario::Scenario;
use crate::{fmu_cmd, identify_cmd};
use findings::{DemoFindings, Settings};

const DEG: f64 = 180.0 / std::f64::consts::PI;
/// Communication step of the FMU closed loop, equal to the control period (s).
const STEP: f64 = 1e-3;
/// The controller of the closed loops the demo compares (the controller FMU's default).
const LAW: ControlLawKind = ControlLawKind::Nrc;

/// Options of `scara demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Folder for everything the demo writes (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    out: PathBuf,
    /// Seed of the synthetic measurement noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Length of each synthetic log (s).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    log_duration: f64,
    /// Length of the closed-loop runs through the FMUs (s).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    duration: f64,
}

/// Parse `argv` as the options of one of the other subcommands, so that the demo runs each
/// step exactly as a user would, defaults included.
fn options<T: Args + FromArgMatches>(name: &'static str, argv: &[&str]) -> Result<T> {
    let command = T::augment_args(clap::Command::new(name).no_binary_name(true));
    let matches = command.try_get_matches_from(argv)?;
    Ok(T::from_arg_matches(&matches)?)
}

fn path_str(p: &Path) -> Result<&str> {
    p.to_str()
        .with_context(|| format!("{}: path is not valid UTF-8", p.display()))
}

/// Run `scara demo`.
pub fn run(args: &DemoArgs) -> Result<()> {
    for (name, v) in [
        ("--duration", args.duration),
        ("--log-duration", args.log_duration),
    ] {
        if !(v.is_finite() && v > 0.0) {
            anyhow::bail!("{name} must be positive, got {v}");
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create directory", args.out.display()))?;
    let logs = args.out.join("logs");
    let fitted_path = args.out.join("fitted.toml");
    let fmu_dir = args.out.join("fmu");
    let identify_dir = args.out.join("identify");

    say!("1/4 synthesizing experiment logs");
    let seed = args.seed.to_string();
    let log_duration = args.log_duration.to_string();
    let synth: identify_cmd::SynthArgs = options(
        "synth",
        &[
            "--out",
            path_str(&logs)?,
            "--seed",
            &seed,
            "--duration",
            &log_duration,
        ],
    )?;
    identify_cmd::run_synth(&synth)?;

    say!("2/4 identifying friction and masses");
    identify_cmd::run_identify(&options(
        "identify",
        &[
            path_str(&logs.join("train.csv"))?,
            "--validate",
            path_str(&logs.join("validate.csv"))?,
            "--out",
            path_str(&fitted_path)?,
            "--report",
            path_str(&identify_dir)?,
        ],
    )?)?;
    let fitted = FittedParams::from_toml_file(&fitted_path)?;
    let fitted_robot = RobotParams::default().with_fitted(&fitted)?;

    say!("3/4 packaging FMUs with the fitted parameters");
    fmu_cmd::run(&options(
        "fmu",
        &[
            "--out",
            path_str(&fmu_dir)?,
            "--params",
            path_str(&fitted_path)?,
        ],
    )?)?;

    say!("4/4 running the NRC closed loop through the FMUs");
    let through_fmus = fmu_closed_loop(&fmu_dir, args.duration)?;
    let sine = || ReferenceSignal::Sinusoid(Sinusoid::default());
    let nrc = |nominal: RobotParams, plant: RobotParams| {
        let mut s = Scenario::paper(
            LAW,
            sine(),
            FrictionModel::StribeckGaussian,
            0.0,
            nominal,
            args.duration,
        );
        s.plant.robot = plant;
        s.run()
    };
    let truth = demo_truth();
    let runs = Runs {
        twin_in_process: nrc(fitted_robot, fitted_robot)?,
        truth_fitted: nrc(fitted_robot, truth)?,
        truth_paper: nrc(RobotParams::default(), truth)?,
        through_fmus,
    };

    // `scara synth` closes its loops with these; the demo runs it with their defaults.
    let synth_defaults = SynthSettings::default();
    let settings = Settings {
        out: args.out.clone(),
        seed: args.seed,
        log_duration: args.log_duration,
        duration: args.duration,
        log_controller: synth_defaults.controller,
        log_rate: 1.0 / synth_defaults.steps.control_period,
        encoder_counts: synth.encoder_counts,
        torque_noise: synth.torque_noise,
        law: LAW,
        communication_step: STEP,
    };
    let findings = DemoFindings::new(settings, &truth, &fitted_robot, &fitted, &runs)?;

    let outputs = Outputs::new();
    plot_runs(&outputs, &args.out.join(render::FIGURE), &runs)?;
    let report = render::report(&findings);
    let report_path = args.out.join("report.md");
    outputs.stage_bytes(&report_path, report.as_bytes())?;
    outputs.commit()?;
    say!("wrote {}", report_path.display());
    Ok(())
}

/// The four closed-loop runs the report compares.
struct Runs {
    /// Reference, controller and plant FMUs stepped together, 1 ms communication step.
    through_fmus: Vec<FmuRow>,
    /// The same loop in process: fitted plant, controller with the fitted model.
    twin_in_process: Trajectory,
    /// The true robot under NRC with the fitted nominal model.
    truth_fitted: Trajectory,
    /// The true robot under NRC with the paper's nominal model.
    truth_paper: Trajectory,
}

/// One communication point of the FMU loop: time, plant outputs, reference, torque.
struct FmuRow {
    t: f64,
    q: [f64; 2],
    qd: [f64; 2],
    tau: [f64; 2],
}

fn vrs(slave: &Slave, names: &[&str]) -> Result<Vec<u32>> {
    names
        .iter()
        .map(|n| slave.vr(n).map_err(anyhow::Error::from))
        .collect()
}

/// Step reference → controller ⇄ plant through the C interface of the packaged FMUs.
fn fmu_closed_loop(dir: &Path, duration: f64) -> Result<Vec<FmuRow>> {
    let open = |id: &str| FmuArchive::open(&dir.join(format!("{id}.fmu")));
    let (ref_fmu, ctl_fmu, plant_fmu) = (
        open("ScaraReference")?,
        open("ScaraController")?,
        open("ScaraPlant")?,
    );
    let mut reference = ref_fmu.instantiate("reference", 0.0, duration)?;
    let mut controller = ctl_fmu.instantiate("controller", 0.0, duration)?;
    let mut plant = plant_fmu.instantiate("plant", 0.0, duration)?;

    // The paper's sinusoid (the reference FMU's default) from ê(0) = [0.1, 0.1, 0, 0].
    let r0 = Sinusoid::default().sample(0.0);
    let starts = vrs(&plant, &["q1_start", "q2_start", "dq1_start", "dq2_start"])?;
    plant.set_real(&starts, &[r0.q[0] + 0.1, r0.q[1] + 0.1, r0.dq[0], r0.dq[1]])?;
    for s in [&mut reference, &mut controller, &mut plant] {
        s.exit_initialization()?;
    }

    let ref_out = vrs(
        &reference,
        &["qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2"],
    )?;
    let plant_out = vrs(&plant, &["q1", "q2", "dq1", "dq2"])?;
    let plant_in = vrs(&plant, &["tau1", "tau2"])?;
    let ctl_in = vrs(
        &controller,
        &[
            "q1", "q2", "dq1", "dq2", "qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2",
        ],
    )?;
    let ctl_out = vrs(&controller, &["tau1", "tau2"])?;

    let n = (duration / STEP).round() as usize;
    let mut rows = Vec::with_capacity(n + 1);
    let (mut y, mut r, mut tau) = ([0.0; 4], [0.0; 6], [0.0; 2]);
    let mut u = [0.0; 10];
    for k in 0..=n {
        let t = k as f64 * STEP;
        plant.get_real(&plant_out, &mut y)?;
        reference.get_real(&ref_out, &mut r)?;
        u[..4].copy_from_slice(&y);
        u[4..].copy_from_slice(&r);
        controller.set_real(&ctl_in, &u)?;
        controller.get_real(&ctl_out, &mut tau)?;
        rows.push(FmuRow {
            t,
            q: [y[0], y[1]],
            qd: [r[0], r[1]],
            tau,
        });
        if k == n {
            break;
        }
        plant.set_real(&plant_in, &tau)?;
        plant.do_step(t, STEP)?;
        controller.do_step(t, STEP)?;
        reference.do_step(t, STEP)?;
    }
    Ok(rows)
}

/// The figure leaves out the first second: the initial error of 0.1 rad would hide the
/// differences between the runs.
const PLOT_FROM: f64 = 1.0;

fn plot_runs(out: &Outputs, path: &Path, runs: &Runs) -> Result<()> {
    let late = |points: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        points.into_iter().filter(|p| p.0 >= PLOT_FROM).collect()
    };
    let panels: Vec<Panel> = (0..2)
        .map(|i| Panel {
            title: format!(
                "NRC tracking error on the sinusoid after t = {PLOT_FROM} s, joint {}",
                i + 1
            ),
            y_label: "e (deg)".into(),
            series: vec![
                Series::new(
                    "true robot, paper's nominal model",
                    late(plot::curve(&runs.truth_paper, |s| s.error()[i] * DEG)),
                ),
                Series::new(
                    "true robot, fitted nominal model",
                    late(plot::curve(&runs.truth_fitted, |s| s.error()[i] * DEG)),
                ),
                Series::new(
                    "FMUs (fitted plant and controller)",
                    late(
                        runs.through_fmus
                            .iter()
                            .map(|r| (r.t, (r.q[i] - r.qd[i]) * DEG))
                            .collect(),
                    ),
                ),
            ],
        })
        .collect();
    plot::panels(out, path, &panels)
}
