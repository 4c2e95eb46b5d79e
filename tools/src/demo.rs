//! `scara demo`: the whole workflow on a built-in robot that differs from the paper's.
//! Synthesize experiment logs from it, identify its friction and masses, package FMUs with
//! the fitted parameters, run the NRC closed loop through those FMUs, and write one report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, FromArgMatches};
use scara_fmu::import::{FmuArchive, Slave};
use scara_identify::demo_truth;
use scara_models::{
    ControlLawKind, FittedParams, FrictionModel, Reference, ReferenceSignal, RobotParams, Sinusoid,
    TrackingMetrics, Trajectory,
};

use crate::output::Outputs;
use crate::plot::{self, Panel, Series};
use crate::scenario::{last_half, Scenario};
use crate::{fmu_cmd, identify_cmd};

const DEG: f64 = 180.0 / std::f64::consts::PI;
/// Communication step of the FMU closed loop, equal to the control period (s).
const STEP: f64 = 1e-3;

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

    println!("1/4 synthesizing experiment logs");
    let seed = args.seed.to_string();
    let log_duration = args.log_duration.to_string();
    identify_cmd::run_synth(&options(
        "synth",
        &[
            "--out",
            path_str(&logs)?,
            "--seed",
            &seed,
            "--duration",
            &log_duration,
        ],
    )?)?;

    println!("2/4 identifying friction and masses");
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

    println!("3/4 packaging FMUs with the fitted parameters");
    fmu_cmd::run(&options(
        "fmu",
        &[
            "--out",
            path_str(&fmu_dir)?,
            "--params",
            path_str(&fitted_path)?,
        ],
    )?)?;

    println!("4/4 running the NRC closed loop through the FMUs");
    let through_fmus = fmu_closed_loop(&fmu_dir, args.duration)?;
    let sine = || ReferenceSignal::Sinusoid(Sinusoid::default());
    let nrc = |nominal: RobotParams, plant: RobotParams| {
        let mut s = Scenario::paper(
            ControlLawKind::Nrc,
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

    let figure = args.out.join("demo_tracking.png");
    let outputs = Outputs::new();
    plot_runs(&outputs, &figure, &runs)?;
    let report = report(args, &truth, &fitted_robot, &fitted, &runs)?;
    let report_path = args.out.join("report.md");
    outputs.stage_bytes(&report_path, report.as_bytes())?;
    outputs.commit()?;
    println!("wrote {}", report_path.display());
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

fn metrics(run: &Trajectory, duration: f64) -> Result<TrackingMetrics> {
    let (t, e1, e2) = (run.times(), run.errors(0), run.errors(1));
    Ok(TrackingMetrics::new(&t, [&e1, &e2], last_half(duration))?)
}

fn fmu_metrics(rows: &[FmuRow], duration: f64) -> Result<TrackingMetrics> {
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let e = |i: usize| rows.iter().map(|r| r.q[i] - r.qd[i]).collect::<Vec<_>>();
    let (e1, e2) = (e(0), e(1));
    Ok(TrackingMetrics::new(&t, [&e1, &e2], last_half(duration))?)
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

fn report(
    args: &DemoArgs,
    truth: &RobotParams,
    fitted_robot: &RobotParams,
    fitted: &FittedParams,
    runs: &Runs,
) -> Result<String> {
    let mut out = String::new();
    let paper = RobotParams::default();
    let _ = writeln!(out, "# scara demo: identify a robot, then run it as FMUs\n");
    let _ = writeln!(
        out,
        "Written by `scara demo --out {} --seed {} --log-duration {} --duration {}`. The \
         \"true\" robot is built in: the paper's Table 1 geometry with masses and every \
         friction parameter moved by 10–30 %. Nothing below was tuned to it.\n",
        args.out.display(),
        args.seed,
        args.log_duration,
        args.duration
    );
    let _ = writeln!(out, "## 1. Experiment logs\n");
    let _ = writeln!(
        out,
        "`logs/train.csv` and `logs/validate.csv`: {} s closed-loop runs of the true robot \
         under PID on two Fourier excitations, logged at 1 kHz with 2^17-count encoders and \
         σ = 0.005 N·m torque noise (`scara synth`); `logs/truth.toml` holds the truth.\n",
        args.log_duration
    );
    let _ = writeln!(out, "## 2. Identified parameters\n");
    let _ = writeln!(
        out,
        "From `scara identify` (full statistics, intervals and plots in \
         [`identify/report.md`](identify/report.md)); `fitted.toml` is the result.\n"
    );
    let _ = writeln!(
        out,
        "| parameter | paper's nominal | true | fitted | error of fit |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    let f = |r: &RobotParams| {
        let fr = &r.friction;
        [
            r.m1, r.m2, r.m4, fr.fc1, fr.fc2, fr.fs1, fr.fs2, fr.fv1, fr.fv2, fr.ws, fr.d, fr.c,
            fr.l,
        ]
    };
    let names = [
        "m1", "m2", "m4", "fc1", "fc2", "fs1", "fs2", "fv1", "fv2", "ws", "d", "c", "l",
    ];
    let (p, t, x) = (f(&paper), f(truth), f(fitted_robot));
    for k in 0..names.len() {
        let _ = writeln!(
            out,
            "| {} | {:.4} | {:.4} | {:.4} | {:+.1} % |",
            names[k],
            p[k],
            t[k],
            x[k],
            100.0 * (x[k] - t[k]) / t[k]
        );
    }
    if let Some(status) = fitted.fit.as_ref().and_then(|f| f.get("status")) {
        let _ = writeln!(out, "\nFit status: {status}.");
    }
    let _ = writeln!(out, "\n## 3. FMUs\n");
    let _ = writeln!(
        out,
        "`fmu/ScaraPlant.fmu`, `fmu/ScaraController.fmu`, `fmu/ScaraReference.fmu` and \
         `fmu/ScaraClosedLoop.ssp` (`scara fmu --params fitted.toml`): the fitted values are \
         the start values of the plant's parameters and of the controller's nominal model.\n"
    );
    let _ = writeln!(out, "## 4. The closed loop through the FMUs\n");
    let max_diff = runs
        .through_fmus
        .iter()
        .zip(&runs.twin_in_process.samples)
        .map(|(r, s)| (r.q[0] - s.x[0]).abs().max((r.q[1] - s.x[1]).abs()))
        .fold(0.0, f64::max);
    let max_tau_diff = runs
        .through_fmus
        .iter()
        .zip(&runs.twin_in_process.samples)
        .map(|(r, s)| (r.tau[0] - s.tau[0]).abs().max((r.tau[1] - s.tau[1]).abs()))
        .fold(0.0, f64::max);
    let _ = writeln!(
        out,
        "The three FMUs were loaded from their archives and stepped through their C \
         interface (reference → controller ⇄ plant, {STEP} s communication step) for {} s \
         of the paper's sinusoid under NRC. The same loop run in process (`scara simulate` \
         with `--params fitted.toml`) differs from it by at most {max_diff:.2e} rad in the \
         angles and {max_tau_diff:.2e} N·m in the torques.\n",
        args.duration
    );
    let window = last_half(args.duration);
    let _ = writeln!(
        out,
        "NRC tracking over t ∈ [{}, {}] s, degrees:\n",
        window.start, window.end
    );
    let _ = writeln!(
        out,
        "| run | RMSE joint 1 | RMSE joint 2 | MAXE joint 1 | MAXE joint 2 |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    let rows = [
        (
            "FMUs: fitted plant, controller with fitted model",
            fmu_metrics(&runs.through_fmus, args.duration)?,
        ),
        (
            "true robot, controller with fitted model",
            metrics(&runs.truth_fitted, args.duration)?,
        ),
        (
            "true robot, controller with the paper's model",
            metrics(&runs.truth_paper, args.duration)?,
        ),
    ];
    for (name, m) in &rows {
        let _ = writeln!(
            out,
            "| {name} | {:.5} | {:.5} | {:.5} | {:.5} |",
            m.rmse_deg[0], m.rmse_deg[1], m.maxe_deg[0], m.maxe_deg[1]
        );
    }
    let (fit, nominal) = (&rows[1].1, &rows[2].1);
    let better = (0..2).all(|i| fit.rmse_deg[i] < nominal.rmse_deg[i]);
    let _ = writeln!(
        out,
        "\nOn the true robot, the controller with the identified model tracks {} than with \
         the paper's nominal model (RMSE {:.5} / {:.5}° against {:.5} / {:.5}°).",
        if better { "better" } else { "not better" },
        fit.rmse_deg[0],
        fit.rmse_deg[1],
        nominal.rmse_deg[0],
        nominal.rmse_deg[1]
    );
    let twin_gap = runs
        .twin_in_process
        .samples
        .iter()
        .zip(&runs.truth_fitted.samples)
        .map(|(a, b)| (a.x[0] - b.x[0]).abs().max((a.x[1] - b.x[1]).abs()))
        .fold(0.0, f64::max);
    let _ = writeln!(
        out,
        "The FMU plant, as a digital twin of the true robot under the same controller, \
         predicts its angles to within {:.2e} rad ({:.4}°) over the run.\n",
        twin_gap,
        twin_gap * DEG
    );
    let _ = writeln!(out, "![tracking error](demo_tracking.png)");
    Ok(out)
}
