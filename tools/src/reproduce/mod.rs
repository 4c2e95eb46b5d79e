//! `scara reproduce`: the paper's simulation study (section IV.A) and, beside its hardware
//! tables (2–5), the same quantities from this simulation, with figures in the manner of
//! Figs. 2–9 and the stability certificate.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use nalgebra::Vector2;
use rayon::prelude::*;
use scara_models::certificate::{self, Certificate};
use scara_models::sim::integrate;
use scara_models::sim::Sample;
use scara_models::{
    state, ControlLaw, ControlLawKind, FrictionModel, FrictionParams, GaussianForm,
    ReferenceSignal, RobotParams, SignFunction, Sinusoid, Step, StepSettings, TrackingMetrics,
    Trajectory, Window,
};

use crate::output::Outputs;
use crate::plot::{self, Panel, Series};
use crate::scenario::{load_robot, RunSummary, Scenario, SETTLING_BAND};

const DEG: f64 = 180.0 / std::f64::consts::PI;
const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Options of `scara reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Directory for report.md and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Robot description (TOML); default: the paper's Table 1.
    #[arg(long, value_name = "FILE")]
    robot: Option<PathBuf>,
    /// Fitted parameters (TOML) replacing the robot's.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
}

/// Duration of a step run (s); its steady-state window is the last half.
const STEP_DURATION: f64 = 10.0;
const STEP_WINDOW: Window = Window {
    start: 5.0,
    end: STEP_DURATION,
};
/// Sinusoid runs last three periods; metrics over the last two, `t ∈ [2π, 6π]`.
const SINE_DURATION: f64 = 3.0 * TWO_PI;
const SINE_WINDOW: Window = Window {
    start: TWO_PI,
    end: SINE_DURATION,
};
const PAYLOADS: [f64; 3] = [0.0, 0.5, 1.0];
const COMPENSATIONS: [FrictionModel; 4] = FrictionModel::ALL;

/// The paper's hardware Tables 2, 4, 5: `[payload][joint][metric: RMSE, MAXE][PID, MPD, NRC]`
/// in degrees.
const PAPER_PAYLOAD_TABLES: [[[[f64; 3]; 2]; 2]; 3] = [
    [
        [[0.1721, 0.1623, 0.1081], [0.4870, 0.3520, 0.1850]],
        [[0.1496, 0.1344, 0.1041], [0.5875, 0.4840, 0.2730]],
    ],
    [
        [[0.1808, 0.0997, 0.0654], [0.4020, 0.3100, 0.1320]],
        [[0.1875, 0.1635, 0.1284], [0.6011, 0.5830, 0.2890]],
    ],
    [
        [[0.1970, 0.1190, 0.0683], [0.6150, 0.5120, 0.1640]],
        [[0.2405, 0.2106, 0.1326], [1.0100, 1.2700, 0.2940]],
    ],
];

/// The paper's hardware Table 3 (NRC, 0 kg): `[joint][none, Coulomb–viscous, full]` as
/// (RMSE, MAXE) in degrees. The paper has no Stribeck-only column.
const PAPER_FRICTION_TABLE: [[(f64, f64); 3]; 2] = [
    [(0.2331, 0.3518), (0.1723, 0.3480), (0.1081, 0.1850)],
    [(0.2401, 0.4840), (0.1596, 0.4250), (0.1041, 0.2730)],
];

/// The paper's simulated step: steady-state bands (deg) per controller.
const PAPER_STEP_BANDS: [(f64, f64); 3] = [(-0.01, 0.02), (-0.008, 0.009), (-0.002, 0.004)];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Study {
    Step,
    /// The NRC step without friction compensation: shows what the compensation does to the
    /// steady state.
    StepUncompensated,
    Sine {
        payload_index: usize,
    },
    Compensation {
        index: usize,
    },
    /// Table 3 with the other form of the Gaussian reversal term, in the plant and in the
    /// compensation: the printed form beside the default odd one.
    CompensationOtherForm {
        index: usize,
    },
}

struct Case {
    study: Study,
    kind: ControlLawKind,
    scenario: Scenario,
}

struct Outcome {
    study: Study,
    kind: ControlLawKind,
    scenario: Scenario,
    run: Trajectory,
    summary: RunSummary,
    certificate: Option<Certificate>,
}

fn cases(robot: RobotParams) -> Vec<Case> {
    let full = FrictionModel::StribeckGaussian;
    let mut cases = Vec::new();
    for kind in ControlLawKind::ALL {
        cases.push(Case {
            study: Study::Step,
            kind,
            scenario: Scenario::paper(
                kind,
                ReferenceSignal::Step(Step::default()),
                full,
                0.0,
                robot,
                STEP_DURATION,
            ),
        });
    }
    cases.push(Case {
        study: Study::StepUncompensated,
        kind: ControlLawKind::Nrc,
        scenario: Scenario::paper(
            ControlLawKind::Nrc,
            ReferenceSignal::Step(Step::default()),
            FrictionModel::None,
            0.0,
            robot,
            STEP_DURATION,
        ),
    });
    for (payload_index, &payload) in PAYLOADS.iter().enumerate() {
        for kind in ControlLawKind::ALL {
            cases.push(Case {
                study: Study::Sine { payload_index },
                kind,
                scenario: Scenario::paper(
                    kind,
                    ReferenceSignal::Sinusoid(Sinusoid::default()),
                    full,
                    payload,
                    robot,
                    SINE_DURATION,
                ),
            });
        }
    }
    // The full-model compensation at 0 kg is the NRC sinusoid run above; the others differ.
    for (index, &compensation) in COMPENSATIONS.iter().enumerate() {
        if compensation == full {
            continue;
        }
        cases.push(Case {
            study: Study::Compensation { index },
            kind: ControlLawKind::Nrc,
            scenario: Scenario::paper(
                ControlLawKind::Nrc,
                ReferenceSignal::Sinusoid(Sinusoid::default()),
                compensation,
                0.0,
                robot,
                SINE_DURATION,
            ),
        });
    }
    let other = RobotParams {
        friction: FrictionParams {
            gaussian: other_form(robot.friction.gaussian),
            ..robot.friction
        },
        ..robot
    };
    for (index, &compensation) in COMPENSATIONS.iter().enumerate() {
        cases.push(Case {
            study: Study::CompensationOtherForm { index },
            kind: ControlLawKind::Nrc,
            scenario: Scenario::paper(
                ControlLawKind::Nrc,
                ReferenceSignal::Sinusoid(Sinusoid::default()),
                compensation,
                0.0,
                other,
                SINE_DURATION,
            ),
        });
    }
    cases
}

/// What the form of the Gaussian term does to the plant on its own: computed for both forms
/// before the report is written.
struct FormCheck {
    form: GaussianForm,
    /// Largest |θ(t) + θ_mirror(t)| of PID on the sinusoid and on its negation, from rest
    /// (rad): 0 for a direction-symmetric plant.
    mirror: f64,
    /// Largest change of the angles when the RK4 step is halved from the default, for the
    /// arm driven open loop by τ = [2, 0] N·m from rest for 2 s (rad).
    halving: f64,
}

fn form_check(robot: RobotParams, form: GaussianForm) -> Result<FormCheck> {
    let robot = RobotParams {
        friction: FrictionParams {
            gaussian: form,
            ..robot.friction
        },
        ..robot
    };
    let sine = |sign: f64| {
        let mut s = Scenario::paper(
            ControlLawKind::Pid,
            ReferenceSignal::Sinusoid(Sinusoid {
                amplitude: Sinusoid::default().amplitude * sign,
                ..Sinusoid::default()
            }),
            FrictionModel::StribeckGaussian,
            0.0,
            robot,
            SINE_DURATION,
        );
        s.x0 = state(Vector2::zeros(), Vector2::zeros());
        s.run()
    };
    let (up, down) = (sine(1.0)?, sine(-1.0)?);
    let mirror = up
        .samples
        .iter()
        .zip(&down.samples)
        .map(|(a, b)| (a.x.fixed_rows::<2>(0) + b.x.fixed_rows::<2>(0)).amax())
        .fold(0.0, f64::max);
    let plant = Scenario::paper(
        ControlLawKind::Pid,
        ReferenceSignal::Step(Step::default()),
        FrictionModel::StribeckGaussian,
        0.0,
        robot,
        2.0,
    )
    .plant;
    let h = StepSettings::default().substep;
    let open_loop = |h: f64| {
        let n = (1e-3 / h).round() as usize;
        let mut x = state(Vector2::zeros(), Vector2::zeros());
        (0..2000)
            .map(|k| {
                x = integrate(&plant, k as f64 * 1e-3, &x, &Vector2::new(2.0, 0.0), h, n);
                x
            })
            .collect::<Vec<_>>()
    };
    let halving = open_loop(h)
        .iter()
        .zip(&open_loop(0.5 * h))
        .map(|(a, b)| (a.fixed_rows::<2>(0) - b.fixed_rows::<2>(0)).amax())
        .fold(0.0, f64::max);
    Ok(FormCheck {
        form,
        mirror,
        halving,
    })
}

/// The form of the Gaussian term that the study shows beside the robot's.
fn other_form(form: GaussianForm) -> GaussianForm {
    match form {
        GaussianForm::Odd => GaussianForm::Printed,
        GaussianForm::Printed => GaussianForm::Odd,
    }
}

fn execute(case: Case) -> Result<Outcome> {
    let run = case.scenario.run()?;
    let window = match case.study {
        Study::Step | Study::StepUncompensated => STEP_WINDOW,
        _ => SINE_WINDOW,
    };
    let summary = RunSummary::new(&case.scenario.reference, &run, window)?;
    let certificate = match &case.scenario.law {
        ControlLaw::Nrc(nrc) => Some(Certificate::evaluate(&case.scenario.plant, nrc, &run)),
        _ => None,
    };
    Ok(Outcome {
        study: case.study,
        kind: case.kind,
        scenario: case.scenario,
        run,
        summary,
        certificate,
    })
}

/// All outcomes of the study, looked up by what they are.
struct Results {
    outcomes: Vec<Outcome>,
    /// The robot's form of the Gaussian term, then the other.
    forms: [FormCheck; 2],
}

impl Results {
    fn get(&self, study: Study, kind: ControlLawKind) -> &Outcome {
        self.outcomes
            .iter()
            .find(|o| o.study == study && o.kind == kind)
            .expect("every case of the study was run")
    }

    fn sine(&self, payload_index: usize, kind: ControlLawKind) -> &Outcome {
        self.get(Study::Sine { payload_index }, kind)
    }

    /// NRC at 0 kg with compensation `index` of [`COMPENSATIONS`].
    fn compensation(&self, index: usize) -> &Outcome {
        if COMPENSATIONS[index] == FrictionModel::StribeckGaussian {
            self.sine(0, ControlLawKind::Nrc)
        } else {
            self.get(Study::Compensation { index }, ControlLawKind::Nrc)
        }
    }
}

/// Run `scara reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    let robot = load_robot(args.robot.as_deref(), args.params.as_deref(), None)?;
    let cases = cases(robot);
    let figures = FIGURES.len() as u64;
    let bar = ProgressBar::new(cases.len() as u64 + figures + 1).with_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message("simulating");
    let outcomes = cases
        .into_par_iter()
        .progress_with(bar.clone())
        .map(execute)
        .collect::<Result<Vec<_>>>()?;
    let forms = [robot.friction.gaussian, other_form(robot.friction.gaussian)]
        .map(|form| form_check(robot, form));
    let [a, b] = forms;
    let results = Results {
        outcomes,
        forms: [a?, b?],
    };

    // The folder is made once the runs have succeeded; the report and every figure are
    // then written together or not at all.
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create directory", args.out.display()))?;
    let outputs = Outputs::new();
    bar.set_message("plotting");
    FIGURES
        .par_iter()
        .map(|(name, draw)| {
            let r = draw(&results, &outputs, &args.out.join(name));
            bar.inc(1);
            r
        })
        .collect::<Result<Vec<_>>>()?;

    bar.set_message("report");
    let report = report(&results, &robot);
    outputs.stage_bytes(&args.out.join("report.md"), report.as_bytes())?;
    outputs.commit()?;
    bar.inc(1);
    bar.finish_and_clear();
    println!(
        "wrote {} ({} runs, {} figures)",
        args.out.join("report.md").display(),
        results.outcomes.len(),
        figures
    );
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Figures

type Figure = fn(&Results, &Outputs, &Path) -> Result<()>;

const FIGURES: [(&str, Figure); 9] = [
    ("fig02_03_step_response.png", fig_step),
    ("fig04_05_sine_tracking.png", fig_sine_tracking),
    ("fig06_07_sine_error.png", fig_sine_error),
    ("fig08_09_sine_torque.png", fig_sine_torque),
    ("fig19_20_friction_compensation.png", fig_compensation),
    ("fig21_22_payload_0kg.png", |r, o, p| {
        fig_payload(r, o, p, 0)
    }),
    ("fig23_24_payload_0.5kg.png", |r, o, p| {
        fig_payload(r, o, p, 1)
    }),
    ("fig25_26_payload_1kg.png", |r, o, p| {
        fig_payload(r, o, p, 2)
    }),
    ("certificate_phi.png", fig_phi),
];

/// A per-joint quantity of a recorded sample, for plotting.
type JointValue<'a> = &'a dyn Fn(&Sample, usize) -> f64;

fn joint_panels(
    title: &str,
    y_label: &str,
    outcomes: &[(&str, &Outcome)],
    value: impl Fn(&Sample, usize) -> f64,
    reference: Option<JointValue>,
) -> Vec<Panel> {
    (0..2)
        .map(|i| {
            let mut series: Vec<Series> = outcomes
                .iter()
                .map(|(label, o)| Series::new(*label, plot::curve(&o.run, |s| value(s, i))))
                .collect();
            if let (Some(reference), Some((_, first))) = (reference, outcomes.first()) {
                series.push(Series {
                    label: "reference".into(),
                    points: plot::curve(&first.run, |s| reference(s, i)),
                    dashed: true,
                });
            }
            Panel {
                title: format!("{title}, joint {}", i + 1),
                y_label: y_label.into(),
                series,
            }
        })
        .collect()
}

fn by_controller(results: &Results, study: Study) -> Vec<(&'static str, &Outcome)> {
    ControlLawKind::ALL
        .iter()
        .map(|&k| (k.label(), results.get(study, k)))
        .collect()
}

fn fig_step(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Step);
    let panels = joint_panels(
        "Step response (Figs. 2-3)",
        "angle (deg)",
        &o,
        |s, i| s.x[i] * DEG,
        Some(&|s, i| s.input.reference.q[i] * DEG),
    );
    plot::panels(out, path, &panels)
}

fn fig_sine_tracking(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index: 0 });
    let panels = joint_panels(
        "Sinusoid tracking (Figs. 4-5)",
        "angle (deg)",
        &o,
        |s, i| s.x[i] * DEG,
        Some(&|s, i| s.input.reference.q[i] * DEG),
    );
    plot::panels(out, path, &panels)
}

fn fig_sine_error(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index: 0 });
    let panels = joint_panels(
        "Tracking error (Figs. 6-7)",
        "e (deg)",
        &o,
        |s, i| s.error()[i] * DEG,
        None,
    );
    plot::panels(out, path, &panels)
}

fn fig_sine_torque(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index: 0 });
    let panels = joint_panels(
        "Control torque (Figs. 8-9)",
        "tau (N m)",
        &o,
        |s, i| s.tau[i],
        None,
    );
    plot::panels(out, path, &panels)
}

fn fig_compensation(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o: Vec<(&str, &Outcome)> = (0..COMPENSATIONS.len())
        .map(|k| (compensation_label(COMPENSATIONS[k]), r.compensation(k)))
        .collect();
    let panels = joint_panels(
        "NRC tracking error by friction compensation (Figs. 19-20)",
        "e (deg)",
        &o,
        |s, i| s.error()[i] * DEG,
        None,
    );
    plot::panels(out, path, &panels)
}

fn fig_payload(r: &Results, out: &Outputs, path: &Path, payload_index: usize) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index });
    let title = format!("Tracking error, {} kg payload", PAYLOADS[payload_index]);
    let panels = joint_panels(&title, "e (deg)", &o, |s, i| s.error()[i] * DEG, None);
    plot::panels(out, path, &panels)
}

fn fig_phi(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let mut series = Vec::new();
    for (k, &payload) in PAYLOADS.iter().enumerate() {
        let o = r.sine(k, ControlLawKind::Nrc);
        series.push(Series::new(
            format!("NRC, {payload} kg, full compensation"),
            phi_curve(o),
        ));
    }
    let none = COMPENSATIONS
        .iter()
        .position(|&c| c == FrictionModel::None)
        .expect("none is a compensation");
    series.push(Series::new(
        "NRC, 0 kg, no compensation",
        phi_curve(r.compensation(none)),
    ));
    let rho = r
        .sine(0, ControlLawKind::Nrc)
        .certificate
        .map_or(2.0, |c| c.rho);
    series.push(Series {
        label: format!("rho = {rho}"),
        points: vec![(0.0, rho), (SINE_DURATION, rho)],
        dashed: true,
    });
    plot::panels(
        out,
        path,
        &[Panel {
            title: "Lumped uncertainty |Phi| (26) along the sinusoid runs".into(),
            y_label: "|Phi| (N m)".into(),
            series,
        }],
    )
}

fn phi_curve(o: &Outcome) -> Vec<(f64, f64)> {
    let ControlLaw::Nrc(nrc) = &o.scenario.law else {
        return Vec::new();
    };
    plot::curve(&o.run, |s| {
        certificate::uncertainty(&o.scenario.plant, nrc, s).norm()
    })
}

fn compensation_label(c: FrictionModel) -> &'static str {
    match c {
        FrictionModel::None => "none",
        FrictionModel::CoulombViscous => "Coulomb-viscous",
        FrictionModel::Stribeck => "Stribeck (no Gaussian)",
        FrictionModel::StribeckGaussian => "modified Stribeck (full)",
    }
}

// ---------------------------------------------------------------------------------------
// Report

fn verdict(out: &mut String, agrees: bool, claim: &str, detail: &str) {
    let word = if agrees { "Agrees" } else { "Does not agree" };
    let _ = writeln!(out, "- **{word}.** Paper: {claim} Simulation: {detail}");
}

fn improvement(nrc: f64, other: f64) -> f64 {
    100.0 * (other - nrc) / other
}

fn show_time(t: Option<f64>) -> String {
    t.map_or("not reached".into(), |t| format!("{t:.3} s"))
}

fn sign_text(sign: SignFunction) -> String {
    match sign {
        SignFunction::Exact => "the exact sign".into(),
        SignFunction::Smooth {
            epsilon,
            accel_epsilon,
        } => format!(
            "tanh(v/ε) with ε = {epsilon} rad/s, and sgn(a) in the Gaussian amplitude ramped \
             over |a| < {accel_epsilon} rad/s²"
        ),
    }
}

fn report(r: &Results, robot: &RobotParams) -> String {
    let mut out = String::new();
    let plant = &r.sine(0, ControlLawKind::Nrc).scenario.plant;
    let steps = r.sine(0, ControlLawKind::Nrc).scenario.steps;
    let _ = writeln!(out, "# Reproduction of the paper's simulation study\n");
    let _ = writeln!(
        out,
        "Written by `scara reproduce` ({} {}). Every number below comes from this run; \
         rerun the command to regenerate it.\n",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(out, "## Set-up\n");
    let default_robot = *robot == RobotParams::default();
    let _ =
        writeln!(
        out,
        "- Plant: {} (m1 = {}, m2 = {}, m4 = {} kg), friction: the modified Stribeck model with \
         the Gaussian reversal term (16)–(17) with `l`, in the {} form (section 4 says why and \
         shows the other), sgn(v) evaluated as {}, acceleration \
         read through a first-order filter of τa = {} s; masses vary as Δm1 = Δm2 = {} sin t, \
         Δm4 = {} sin t kg (59)–(60); the payload is unknown to the controllers.",
        if default_robot { "the paper's Table 1" } else { "the given robot" },
        robot.m1,
        robot.m2,
        robot.m4,
        robot.friction.gaussian.name(),
        sign_text(plant.sign),
        plant.accel_filter_tau,
        plant.uncertainty.dm1,
        plant.uncertainty.dm4
    );
    let _ = writeln!(
        out,
        "- Integration: RK4 with {} s steps under a zero-order hold of {} s (the control period).",
        steps.substep, steps.control_period
    );
    let _ = writeln!(
        out,
        "- Controllers with the paper's gains: PID Kp = [120, 95], Ki = [0.1, 0.1], Kd = [20, 22]; \
         MPD and NRC S = diag(1, 1), P = diag(260, 195), D = diag(37, 25); NRC ρ = 2, γ = 1.55, \
         ε = 1.5. MPD and NRC compensate the full friction model unless stated, evaluated at the \
         measured velocity and the desired acceleration, with sgn(v) as {}.",
        sign_text(
            r.sine(0, ControlLawKind::Nrc)
                .scenario
                .law
                .nominal_model()
                .map_or(SignFunction::Exact, |m| m.sign)
        )
    );
    let _ = writeln!(
        out,
        "- Step (52): 10° on both joints from rest at 0, {STEP_DURATION} s; steady-state band over \
         t ∈ [{}, {}] s; settling time into a {} % band of the step; rise time 10–90 %.",
        STEP_WINDOW.start,
        STEP_WINDOW.end,
        SETTLING_BAND * 100.0
    );
    let _ = writeln!(
        out,
        "- Sinusoid (53): (π/6) sin t on both joints (30° amplitude, as on the paper's hardware) \
         from ê(0) = [0.1, 0.1, 0, 0]; {:.3} s (three periods); RMSE and MAXE (61)–(62) over the \
         last two periods, t ∈ [2π, 6π] s.",
        SINE_DURATION
    );
    let _ = writeln!(
        out,
        "\nThe paper's Tables 2–5 are **hardware results** from a physical robot with backlash, \
         encoder quantisation and current loops that this simulation does not have. They stand \
         beside the simulated figures for comparison, not as targets: the model is not tuned to \
         them.\n"
    );

    step_section(&mut out, r);
    sine_section(&mut out, r);
    payload_section(&mut out, r);
    compensation_section(&mut out, r);
    certificate_section(&mut out, r);

    let _ = writeln!(out, "## Figures\n");
    for (name, _) in FIGURES {
        let _ = writeln!(out, "![{name}]({name})\n");
    }
    out
}

fn step_section(out: &mut String, r: &Results) {
    let _ = writeln!(out, "## 1. Step response (simulation, Figs. 2–3)\n");
    let _ = writeln!(
        out,
        "| controller | joint | rise time | settling time | steady-state band (deg) | paper's band (deg) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for (k, kind) in ControlLawKind::ALL.iter().enumerate() {
        let s = &r.get(Study::Step, *kind).summary;
        for i in 0..2 {
            let (lo, hi) = s.tracking.band_deg[i];
            let (plo, phi) = PAPER_STEP_BANDS[k];
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {:.5} to {:.5} | {plo} to {phi} |",
                kind.label(),
                i + 1,
                show_time(s.rise_time.and_then(|t| t[i])),
                show_time(s.settling_time.and_then(|t| t[i])),
                lo,
                hi
            );
        }
    }
    let _ = writeln!(out);
    let settle = |kind| {
        r.get(Study::Step, kind)
            .summary
            .settling_time
            .map(|t| t.map(|v| v.unwrap_or(f64::INFINITY)))
            .unwrap_or([f64::INFINITY; 2])
    };
    let (pid, mpd, nrc) = (
        settle(ControlLawKind::Pid),
        settle(ControlLawKind::Mpd),
        settle(ControlLawKind::Nrc),
    );
    let faster = (0..2).all(|i| nrc[i] < pid[i] && nrc[i] < mpd[i]);
    verdict(
        out,
        faster,
        "the NRC responds in about 0.6 s, PID and MPD in more than 0.8 s.",
        &format!(
            "2 % settling times joint 1 / joint 2: NRC {:.3} / {:.3} s, MPD {:.3} / {:.3} s, \
             PID {:.3} / {:.3} s (10–90 % rise times in the table){}.",
            nrc[0],
            nrc[1],
            mpd[0],
            mpd[1],
            pid[0],
            pid[1],
            if faster {
                ""
            } else {
                "; the NRC is not the fastest on both joints"
            }
        ),
    );
    let width = |kind| {
        let b = r.get(Study::Step, kind).summary.tracking.band_deg;
        (0..2).map(|i| b[i].1 - b[i].0).fold(0.0, f64::max)
    };
    let (wp, wm, wn) = (
        width(ControlLawKind::Pid),
        width(ControlLawKind::Mpd),
        width(ControlLawKind::Nrc),
    );
    verdict(
        out,
        wn <= wm && wn <= wp,
        "the NRC has the narrowest steady-state error band (−0.002° to 0.004°, against MPD's \
         −0.008° to 0.009° and PID's −0.01° to 0.02°).",
        &format!("widest band over both joints: NRC {wn:.5}°, MPD {wm:.5}°, PID {wp:.5}°."),
    );
    let plain = r
        .get(Study::StepUncompensated, ControlLawKind::Nrc)
        .summary
        .tracking
        .band_deg;
    let nrc = r.get(Study::Step, ControlLawKind::Nrc);
    let crossings = |i: usize| {
        let e: Vec<f64> = nrc
            .run
            .samples
            .iter()
            .filter(|s| STEP_WINDOW.contains(s.t))
            .map(|s| s.error()[i])
            .collect();
        e.windows(2)
            .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
            .count()
    };
    let span = STEP_WINDOW.end - STEP_WINDOW.start;
    let _ = writeln!(
        out,
        "\nWith full friction compensation the model-based controllers do not come to rest: \
         the compensation, at the measured velocity and θ̈d = 0, and the plant's friction \
         (whose Gaussian term reads the plant's own acceleration) do not cancel near zero \
         velocity, and the NRC's error keeps crossing zero in the steady-state window \
         ({} times on joint 1, {} on joint 2 in {span} s, about {:.0} Hz), within the bands \
         above (try a 0.1 ms control period: `scara simulate --reference step \
         --control-period 1e-4 --substep 1e-5`). The same NRC without friction compensation \
         holds a band of {:.5}° to {:.5}° (joint 1) and {:.5}° to {:.5}° (joint 2).\n",
        crossings(0),
        crossings(1),
        crossings(0) as f64 / (2.0 * span),
        plain[0].0,
        plain[0].1,
        plain[1].0,
        plain[1].1
    );
}

fn sine_section(out: &mut String, r: &Results) {
    let _ = writeln!(out, "## 2. Sinusoid tracking (simulation, Figs. 4–9)\n");
    let _ = writeln!(out, "| controller | joint | RMSE (deg) | MAXE (deg) |");
    let _ = writeln!(out, "|---|---|---|---|");
    for kind in ControlLawKind::ALL {
        let t = &r.sine(0, kind).summary.tracking;
        for i in 0..2 {
            let _ = writeln!(
                out,
                "| {} | {} | {:.5} | {:.5} |",
                kind.label(),
                i + 1,
                t.rmse_deg[i],
                t.maxe_deg[i]
            );
        }
    }
    let _ = writeln!(out);
    let rmse = |kind| r.sine(0, kind).summary.tracking.rmse_deg;
    let (pid, mpd, nrc) = (
        rmse(ControlLawKind::Pid),
        rmse(ControlLawKind::Mpd),
        rmse(ControlLawKind::Nrc),
    );
    let smallest = (0..2).all(|i| nrc[i] < pid[i] && nrc[i] < mpd[i]);
    let mpd_gap = (0..2)
        .map(|i| improvement(nrc[i], mpd[i]))
        .fold(f64::NEG_INFINITY, f64::max);
    verdict(
        out,
        smallest,
        "the NRC has the smallest steady-state error (shown in figures only).",
        &format!(
            "RMSE joint 1 / joint 2: NRC {:.5} / {:.5}°, MPD {:.5} / {:.5}°, PID {:.5} / {:.5}°; \
             the NRC improves on the MPD by at most {mpd_gap:.2} %.",
            nrc[0], nrc[1], mpd[0], mpd[1], pid[0], pid[1]
        ),
    );
    let _ = writeln!(
        out,
        "\nWhy NRC and MPD are so close here: with ε = 1.5 the robust term −β/(η + ε) is \
         about (γ²ρ⁴/ε)‖σ‖²σ for small σ, cubic in the error; at the errors this simulation \
         reaches it is orders of magnitude below the PD terms.\n"
    );
}

fn payload_section(out: &mut String, r: &Results) {
    let _ = writeln!(
        out,
        "## 3. Payloads: the paper's hardware Tables 2, 4, 5 beside this simulation\n"
    );
    let _ = writeln!(
        out,
        "Degrees. \"hw\" is the paper's hardware figure, \"sim\" this simulation's. The last \
         column is the NRC's improvement over PID / MPD, (other − NRC)/other.\n"
    );
    let _ = writeln!(
        out,
        "| payload | joint | metric | PID hw | PID sim | MPD hw | MPD sim | NRC hw | NRC sim | NRC gain hw | NRC gain sim |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (p, &payload) in PAYLOADS.iter().enumerate() {
        for i in 0..2 {
            for (m, metric) in ["RMSE", "MAXE"].iter().enumerate() {
                let hw = PAPER_PAYLOAD_TABLES[p][i][m];
                let sim: Vec<f64> = ControlLawKind::ALL
                    .iter()
                    .map(|&k| {
                        let t = &r.sine(p, k).summary.tracking;
                        if m == 0 {
                            t.rmse_deg[i]
                        } else {
                            t.maxe_deg[i]
                        }
                    })
                    .collect();
                let _ = writeln!(
                    out,
                    "| {payload} kg | {} | {metric} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.1} % / {:.1} % | {:.1} % / {:.1} % |",
                    i + 1,
                    hw[0],
                    sim[0],
                    hw[1],
                    sim[1],
                    hw[2],
                    sim[2],
                    improvement(hw[2], hw[0]),
                    improvement(hw[2], hw[1]),
                    improvement(sim[2], sim[0]),
                    improvement(sim[2], sim[1]),
                );
            }
        }
    }
    let _ = writeln!(out);
    for (p, &payload) in PAYLOADS.iter().enumerate() {
        let t = |k| r.sine(p, k).summary.tracking;
        let nrc = t(ControlLawKind::Nrc);
        let mut misses = Vec::new();
        for other in [ControlLawKind::Pid, ControlLawKind::Mpd] {
            let o = t(other);
            for i in 0..2 {
                for (metric, a, b) in [
                    ("RMSE", nrc.rmse_deg[i], o.rmse_deg[i]),
                    ("MAXE", nrc.maxe_deg[i], o.maxe_deg[i]),
                ] {
                    if a >= b {
                        misses.push(format!(
                            "joint {} {metric} {a:.5}° against {} {b:.5}°",
                            i + 1,
                            other.label()
                        ));
                    }
                }
            }
        }
        let close_to_mpd = (0..2).all(|i| {
            let m = t(ControlLawKind::Mpd);
            improvement(nrc.rmse_deg[i], m.rmse_deg[i]).abs() < 1.0
                && improvement(nrc.maxe_deg[i], m.maxe_deg[i]).abs() < 1.0
        });
        let detail = if misses.is_empty() {
            "it does, in both metrics and on both joints.".to_owned()
        } else {
            format!("the NRC is not smaller in: {}.", misses.join("; "))
        };
        let detail = if close_to_mpd {
            format!("{detail} NRC and MPD agree within 1 % in every metric.")
        } else {
            detail
        };
        verdict(
            out,
            misses.is_empty(),
            &format!("at {payload} kg the NRC has a smaller RMSE and MAXE than PID and MPD on both joints."),
            &detail,
        );
    }
    let growth = |kind, i: usize| {
        let r0 = r.sine(0, kind).summary.tracking.rmse_deg[i];
        let r1 = r.sine(PAYLOADS.len() - 1, kind).summary.tracking.rmse_deg[i];
        100.0 * (r1 - r0) / r0
    };
    let g: Vec<[f64; 2]> = ControlLawKind::ALL
        .iter()
        .map(|&k| [growth(k, 0), growth(k, 1)])
        .collect();
    let nrc_least = (0..2).all(|i| g[2][i] <= g[0][i] && g[2][i] <= g[1][i]);
    verdict(
        out,
        nrc_least,
        "with payload the NRC's error grows only a little, the others' a lot (hardware: joint 2 \
         RMSE +27 % NRC, +57 % MPD, +61 % PID from 0 to 1 kg).",
        &format!(
            "RMSE growth from 0 to 1 kg, joint 1 / joint 2: NRC {:+.1} / {:+.1} %, MPD {:+.1} / \
             {:+.1} %, PID {:+.1} / {:+.1} %.",
            g[2][0], g[2][1], g[1][0], g[1][1], g[0][0], g[0][1]
        ),
    );
    let _ = writeln!(out);
}

fn compensation_section(out: &mut String, r: &Results) {
    let _ = writeln!(
        out,
        "## 4. Friction compensation inside the NRC: the paper's hardware Table 3 beside this simulation\n"
    );
    let _ = writeln!(
        out,
        "RMSE / MAXE in degrees, 0 kg. The paper has no Stribeck-only column.\n"
    );
    let form = r
        .sine(0, ControlLawKind::Nrc)
        .scenario
        .plant
        .robot
        .friction
        .gaussian;
    let other = other_form(form);
    let _ = writeln!(
        out,
        "| joint | compensation | hardware | simulation, {} form | simulation, {} form |",
        form.name(),
        other.name()
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for i in 0..2 {
        for (k, &c) in COMPENSATIONS.iter().enumerate() {
            let t = &r.compensation(k).summary.tracking;
            let o = &r
                .get(
                    Study::CompensationOtherForm { index: k },
                    ControlLawKind::Nrc,
                )
                .summary
                .tracking;
            let hw = match c {
                FrictionModel::None => Some(PAPER_FRICTION_TABLE[i][0]),
                FrictionModel::CoulombViscous => Some(PAPER_FRICTION_TABLE[i][1]),
                FrictionModel::Stribeck => None,
                FrictionModel::StribeckGaussian => Some(PAPER_FRICTION_TABLE[i][2]),
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {:.4} / {:.4} | {:.4} / {:.4} |",
                i + 1,
                compensation_label(c),
                hw.map_or("—".into(), |(a, b)| format!("{a:.4} / {b:.4}")),
                t.rmse_deg[i],
                t.maxe_deg[i],
                o.rmse_deg[i],
                o.maxe_deg[i]
            );
        }
    }
    let _ = writeln!(out);
    let idx = |c| COMPENSATIONS.iter().position(|&x| x == c).expect("listed");
    let default_form = |c| r.compensation(idx(c)).summary.tracking;
    let other_form_run = |c| {
        r.get(
            Study::CompensationOtherForm { index: idx(c) },
            ControlLawKind::Nrc,
        )
        .summary
        .tracking
    };
    for (label, t) in [
        (
            form.name(),
            &default_form as &dyn Fn(FrictionModel) -> TrackingMetrics,
        ),
        (other.name(), &other_form_run),
    ] {
        let (none, cv, full) = (
            t(FrictionModel::None),
            t(FrictionModel::CoulombViscous),
            t(FrictionModel::StribeckGaussian),
        );
        let ordered = (0..2).all(|i| {
            full.rmse_deg[i] < cv.rmse_deg[i]
                && cv.rmse_deg[i] < none.rmse_deg[i]
                && full.maxe_deg[i] < cv.maxe_deg[i]
                && cv.maxe_deg[i] < none.maxe_deg[i]
        });
        verdict(
            out,
            ordered,
            &format!(
                "({label} form) the full model beats Coulomb–viscous, which beats no \
                 compensation, in RMSE and MAXE on both joints."
            ),
            &format!(
                "RMSE joint 1 / joint 2: full {:.4} / {:.4}°, Coulomb–viscous {:.4} / {:.4}°, \
                 none {:.4} / {:.4}°{}.",
                full.rmse_deg[0],
                full.rmse_deg[1],
                cv.rmse_deg[0],
                cv.rmse_deg[1],
                none.rmse_deg[0],
                none.rmse_deg[1],
                if ordered {
                    ""
                } else {
                    "; the ordering does not hold in every metric and joint"
                }
            ),
        );
    }
    let _ = writeln!(
        out,
        "\nThe two forms of the Gaussian reversal term (17): as printed, `fg = s exp(−(v/v_i)²)` \
         is even in (v, a) while the rest of the law is odd, so the friction is not the same in \
         both directions (low when leaving a reversal at positive velocity, doubled when \
         leaving it at negative velocity). The project's default, the odd form \
         `fg = sgn(v) s exp(−(v/v_i)²)`, applies the term to the friction's magnitude, so \
         that F(−v, −a) = −F(v, a), as for any joint with symmetric bearings and gears. The \
         paper's own figures cannot tell which form its hardware had; the simulated table is \
         shown in both. What each form does to the plant alone, from this run:\n"
    );
    let _ = writeln!(
        out,
        "| form | PID on the sinusoid and on its negation, from rest: largest magnitude of \
         θ + θ_mirror (rad) | open loop, τ = [2, 0] N·m for 2 s: largest change of θ when the \
         RK4 step is halved from {} s (rad) |",
        StepSettings::default().substep
    );
    let _ = writeln!(out, "|---|---|---|");
    for f in &r.forms {
        let _ = writeln!(
            out,
            "| {} | {:.2e} | {:.2e} |",
            f.form.name(),
            f.mirror,
            f.halving
        );
    }
    let _ = writeln!(
        out,
        "\nIn simulation the compensated model is the plant's own friction law with the same \
         parameters, so full compensation is exact but for the acceleration it reads (θ̈d \
         instead of the plant's filtered acceleration); on hardware the model is only an \
         approximation.\n"
    );
}

fn certificate_section(out: &mut String, r: &Results) {
    let _ = writeln!(out, "## 5. Stability certificate (section III.B)\n");
    let base = r
        .sine(0, ControlLawKind::Nrc)
        .certificate
        .expect("the NRC run has a certificate");
    let _ = writeln!(
        out,
        "From (31)–(46): V̇ ≤ −λ‖ê‖² + κ with κ = 1/(4γ) + ε, so V decreases outside \
         ‖ê‖ = √(κ/λ), and λ̲‖ê‖² ≤ V ≤ λ̄‖ê‖² confine every solution ultimately to \
         ‖ê‖ ≤ d̄ = √(κ/λ)·√(λ̄/λ̲). The paper's (47)–(51) are garbled in print; this is the \
         bound they state. λ̄ keeps the ½ of V that (35) drops. All of this holds only if \
         ‖Φ‖ ≤ ρ along the run, which the simulation can check, since it knows the true plant.\n"
    );
    let _ = writeln!(out, "| constant | value |");
    let _ = writeln!(out, "|---|---|");
    for (name, value) in [
        (
            "γ̲ = min λ(M) over angles and masses (kg·m²)",
            base.gamma_low,
        ),
        (
            "γ̄ = max λ(M) over angles and masses (kg·m²)",
            base.gamma_high,
        ),
        ("λ = min(λmin(PS), λmin(D))", base.lambda),
        ("λ̲ (34)", base.lambda_low),
        ("λ̄ (38)", base.lambda_high),
        ("κ = 1/(4γ) + ε", base.kappa),
        ("√(κ/λ): V decreases outside this ‖ê‖", base.decrease_radius),
        ("d̄: predicted ultimate bound on ‖ê‖", base.ultimate_bound),
    ] {
        let _ = writeln!(out, "| {name} | {value:.4} |");
    }
    let _ = writeln!(out, "\nThe constants above are for the 0 kg plant; with payload γ̄ and d̄ grow slightly (per-run d̄ below).\n");
    let _ = writeln!(
        out,
        "| NRC run | max ‖Φ‖ (N·m) | share of samples with ‖Φ‖ > ρ | max ‖½(∂M/∂t)σ‖ (N·m) | max ‖ê‖ | max ‖ê‖, last half | d̄ |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    let mut rows: Vec<(String, Certificate)> = Vec::new();
    let step = r.get(Study::Step, ControlLawKind::Nrc);
    rows.push((
        "step, 0 kg, full compensation".into(),
        step.certificate.expect("NRC"),
    ));
    for (p, &payload) in PAYLOADS.iter().enumerate() {
        rows.push((
            format!("sinusoid, {payload} kg, full compensation"),
            r.sine(p, ControlLawKind::Nrc).certificate.expect("NRC"),
        ));
    }
    for (k, &c) in COMPENSATIONS.iter().enumerate() {
        if c != FrictionModel::StribeckGaussian {
            rows.push((
                format!("sinusoid, 0 kg, {} compensation", compensation_label(c)),
                r.compensation(k).certificate.expect("NRC"),
            ));
        }
    }
    for (name, c) in &rows {
        let _ = writeln!(
            out,
            "| {name} | {:.4} | {:.2} % | {:.4} | {:.4} | {:.2e} | {:.2} |",
            c.phi_max,
            100.0 * c.phi_exceed_fraction,
            c.mass_rate_term_max,
            c.error_norm_max,
            c.error_norm_final,
            c.ultimate_bound
        );
    }
    let _ = writeln!(out);
    let holds: Vec<&str> = rows
        .iter()
        .filter(|(_, c)| c.rho_holds())
        .map(|(n, _)| n.as_str())
        .collect();
    let fails: Vec<&str> = rows
        .iter()
        .filter(|(_, c)| !c.rho_holds())
        .map(|(n, _)| n.as_str())
        .collect();
    verdict(
        out,
        fails.is_empty(),
        "ρ = 2 bounds the uncertainty ‖Φ‖ (27).",
        &if fails.is_empty() {
            "it does in every NRC run.".to_owned()
        } else {
            format!(
                "it does in {} of {} runs; it does not in: {}. There the certificate does not apply.",
                holds.len(),
                rows.len(),
                fails.join("; ")
            )
        },
    );
    let worst_final = rows
        .iter()
        .map(|(_, c)| c.error_norm_final)
        .fold(0.0, f64::max);
    let _ = writeln!(
        out,
        "- The certificate is valid but very conservative: it predicts ‖ê‖ ≤ {:.2} (rad, rad/s) \
         ultimately, and the runs stay below {:.2e} in their last half, {:.0} times smaller. \
         Most of the gap is the ratio λ̄/λ̲ = {:.0}: λ̲ is set by the smallest eigenvalue of M, \
         λ̄ by the largest gain.",
        base.ultimate_bound,
        worst_final,
        base.ultimate_bound / worst_final,
        base.lambda_high / base.lambda_low
    );
    let _ = writeln!(
        out,
        "- The masses vary in time, so Ṁ has a part ∂M/∂t that the skew symmetry of Ṁ − 2C \
         (Theorem 1) does not remove; it adds ½(∂M/∂t)σ to Φ. The table shows its size: small \
         against ρ in these runs.\n"
    );
}
