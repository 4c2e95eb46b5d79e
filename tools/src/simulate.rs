//! `scara simulate`: one closed loop.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use scara_models::{ControlLawKind, FrictionModel, GaussianForm, MassUncertainty, StepSettings};

use crate::output::Outputs;
use crate::plot;
use crate::scenario::{
    friction_model, gaussian_form, last_half, load_robot, reference_signal, ReferenceKind,
    RunSummary, Scenario,
};

/// Options of `scara simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Control law.
    #[arg(long, value_enum, default_value = "nrc")]
    controller: ControllerArg,
    /// Reference signal (ignored with --trajectory).
    #[arg(long, value_enum, default_value = "sine")]
    reference: ReferenceKind,
    /// Replay this CSV trajectory (columns time, qd1, qd2 in s and rad) as the reference.
    #[arg(long, value_name = "FILE")]
    trajectory: Option<PathBuf>,
    /// Simulated time (s).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    duration: f64,
    /// Payload added to m4, unknown to the controller (kg).
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "KG",
        allow_negative_numbers = true
    )]
    payload: f64,
    /// Friction compensated by MPD and NRC (PID has none).
    #[arg(long, value_parser = friction_model(), default_value = "full")]
    friction_comp: FrictionModel,
    /// Friction acting in the plant.
    #[arg(long, value_parser = friction_model(), default_value = "full")]
    plant_friction: FrictionModel,
    /// Time-varying mass error of the plant: the paper's (59)–(60), or none.
    #[arg(long, value_enum, default_value = "paper")]
    uncertainty: UncertaintyArg,
    /// Robot description (TOML); default: the paper's Table 1.
    #[arg(long, value_name = "FILE")]
    robot: Option<PathBuf>,
    /// Fitted parameters (TOML, as written by identification) replacing the robot's.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Form of the Gaussian reversal term in the plant and in the compensation, in place
    /// of the robot's (default odd: the same friction in both directions; printed: (17)
    /// as printed).
    #[arg(long, value_parser = gaussian_form())]
    gaussian: Option<GaussianForm>,
    /// Gains file (`scara tune`'s output): NRC's rho, gamma, epsilon and the S, P, D of
    /// NRC and MPD.
    #[arg(long, value_name = "FILE")]
    gains: Option<PathBuf>,
    /// Control period (s).
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    control_period: f64,
    /// RK4 substep (s); must divide the control period.
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    substep: f64,
    /// Write the trajectory here (CSV: time,q1,q2,dq1,dq2,qd1,qd2,tau1,tau2; SI units).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write a PNG of tracking error and torque here.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// Control law on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControllerArg {
    /// PID.
    Pid,
    /// Model-based PD.
    Mpd,
    /// The paper's robust controller.
    Nrc,
}

impl From<ControllerArg> for ControlLawKind {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::Pid => ControlLawKind::Pid,
            ControllerArg::Mpd => ControlLawKind::Mpd,
            ControllerArg::Nrc => ControlLawKind::Nrc,
        }
    }
}

/// Mass uncertainty on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UncertaintyArg {
    /// Δm1 = Δm2 = 0.05 sin t, Δm4 = 0.3 sin t (kg).
    Paper,
    /// The plant's masses are the nominal ones.
    None,
}

/// Run `scara simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!("--duration must be positive, got {}", args.duration);
    }
    if !(args.payload.is_finite() && args.payload >= 0.0) {
        bail!("--payload must be zero or positive, got {}", args.payload);
    }
    let robot = load_robot(args.robot.as_deref(), args.params.as_deref(), args.gaussian)?;
    let gains = args
        .gains
        .as_deref()
        .map(crate::gains::GainsFile::from_toml_file)
        .transpose()?;
    let reference = reference_signal(args.reference, args.trajectory.as_deref())?;
    let mut scenario = Scenario::paper(
        args.controller.into(),
        reference,
        args.friction_comp,
        args.payload,
        robot,
        args.duration,
    );
    if let Some(g) = &gains {
        scenario.law = g.apply_to_law(&scenario.law, args.gains.as_deref())?;
    }
    scenario.plant.friction = args.plant_friction;
    if args.uncertainty == UncertaintyArg::None {
        scenario.plant.uncertainty = MassUncertainty::NONE;
    }
    scenario.steps = StepSettings {
        control_period: args.control_period,
        substep: args.substep,
    };
    let run = scenario.run()?;
    let window = last_half(args.duration);
    let summary = RunSummary::new(&scenario.reference, &run, window)?;

    // Both outputs, or neither.
    let outputs = Outputs::new();
    if let Some(path) = &args.out {
        outputs.stage(path, |temp| {
            let file = std::fs::File::create(temp)
                .with_context(|| format!("{}: cannot create", path.display()))?;
            run.write_csv(std::io::BufWriter::new(file))
                .with_context(|| format!("{}: cannot write", path.display()))
        })?;
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "{} tracking, {} reference, payload {} kg",
            scenario.law.kind().label(),
            match args.trajectory {
                Some(_) => "replayed",
                None => match args.reference {
                    ReferenceKind::Step => "step",
                    ReferenceKind::Sine => "sinusoid",
                },
            },
            args.payload
        );
        plot::error_and_torque(&outputs, path, &title, &run)?;
    }
    outputs.commit()?;
    print_summary(&scenario, &summary);
    Ok(())
}

fn print_summary(s: &Scenario, m: &RunSummary) {
    let w = m.tracking.window;
    say!(
        "{} on {} s, control period {} s, substep {} s",
        s.law.kind().label(),
        s.duration,
        s.steps.control_period,
        s.steps.substep
    );
    say!(
        "metrics over the last half, t in [{}, {}] s (degrees):",
        w.start,
        w.end
    );
    say!("  joint   RMSE        MAXE        band (min .. max)");
    for i in 0..2 {
        let (lo, hi) = m.tracking.band_deg[i];
        say!(
            "  {}       {:<11.5} {:<11.5} {:.5} .. {:.5}",
            i + 1,
            m.tracking.rmse_deg[i],
            m.tracking.maxe_deg[i],
            lo,
            hi
        );
    }
    if let (Some(rise), Some(settle)) = (m.rise_time, m.settling_time) {
        let show = |v: Option<f64>| v.map_or("not reached".to_owned(), |t| format!("{t:.3} s"));
        for i in 0..2 {
            say!(
                "  joint {}: rise time (10-90 %) {}, settling time (2 % band) {}",
                i + 1,
                show(rise[i]),
                show(settle[i])
            );
        }
    }
}
