//! A closed-loop experiment as the paper sets it up: plant, controller, reference, initial
//! state, step sizes and duration, and the windows its metrics are taken over.

use std::path::Path;

use anyhow::{Context, Result};
use nalgebra::Vector2;
use scara_models::metrics::{self, Window};
use scara_models::{
    simulate, state, ControlLaw, ControlLawKind, FittedParams, FrictionModel, GaussianForm,
    NominalModel, Plant, Reference, ReferenceSignal, RobotParams, Sinusoid, State, Step,
    StepSettings, TabulatedTrajectory, TrackingMetrics, Trajectory,
};

/// The paper's initial error for the sinusoid, `ê(0) = [0.1, 0.1, 0, 0]` (rad, rad/s).
pub const SINE_INITIAL_ERROR: [f64; 2] = [0.1, 0.1];

/// Band of the settling time, as a fraction of the step (2 %).
pub const SETTLING_BAND: f64 = 0.02;

/// One closed-loop run and how to judge it.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The simulated arm.
    pub plant: Plant,
    /// The controller.
    pub law: ControlLaw,
    /// The reference.
    pub reference: ReferenceSignal,
    /// Initial plant state.
    pub x0: State,
    /// Step sizes.
    pub steps: StepSettings,
    /// Duration (s).
    pub duration: f64,
}

/// The robot of `--robot` (or the paper's), with `--params` applied, and the Gaussian
/// form of `--gaussian` in place of theirs.
pub fn load_robot(
    robot: Option<&Path>,
    params: Option<&Path>,
    gaussian: Option<GaussianForm>,
) -> Result<RobotParams> {
    let mut p = match robot {
        Some(path) => RobotParams::from_toml_file(path)?,
        None => RobotParams::default(),
    };
    if let Some(path) = params {
        let fitted = FittedParams::from_toml_file(path)?;
        p = p
            .with_fitted(&fitted)
            .map_err(|e| e.in_file(&path.display().to_string()))?;
    }
    if let Some(form) = gaussian {
        p.friction.gaussian = form;
    }
    Ok(p)
}

/// The values of `--gaussian`: the model crate's names of [`GaussianForm`].
pub fn gaussian_form() -> impl clap::builder::TypedValueParser<Value = GaussianForm> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(GaussianForm::ALL.map(GaussianForm::name))
        .map(|name| GaussianForm::from_name(&name).expect("clap admits only the names"))
}

/// `--friction-comp`/`--plant-friction`: a friction model by its name (`none`, `cv`,
/// `stribeck`, `full`), the names of [`FrictionModel::name`].
pub fn friction_model() -> impl clap::builder::TypedValueParser<Value = FrictionModel> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(FrictionModel::ALL.map(FrictionModel::name))
        .map(|name| FrictionModel::from_name(&name).expect("clap admits only the names"))
}

/// The paper's step (52) or sinusoid (53), or a replayed trajectory file.
pub fn reference_signal(kind: ReferenceKind, trajectory: Option<&Path>) -> Result<ReferenceSignal> {
    Ok(match (trajectory, kind) {
        (Some(path), _) => ReferenceSignal::Tabulated(TabulatedTrajectory::from_csv(path)?),
        (None, ReferenceKind::Step) => ReferenceSignal::Step(Step::default()),
        (None, ReferenceKind::Sine) => ReferenceSignal::Sinusoid(Sinusoid::default()),
    })
}

/// Which of the paper's references to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReferenceKind {
    /// 10° on both joints from rest at 0 (52).
    Step,
    /// (π/6) sin t on both joints, from ê(0) = [0.1, 0.1, 0, 0] (53).
    Sine,
}

/// The initial state the paper uses for each reference: rest at the step's initial value;
/// the sinusoid's value plus `ê(0)`; a replayed trajectory's own start.
pub fn initial_state(reference: &ReferenceSignal) -> State {
    match reference {
        ReferenceSignal::Step(s) => state(s.initial, Vector2::zeros()),
        ReferenceSignal::Sinusoid(_) => {
            let r = reference.sample(0.0);
            state(r.q + Vector2::from(SINE_INITIAL_ERROR), r.dq)
        }
        ReferenceSignal::Fourier(_) | ReferenceSignal::Tabulated(_) => {
            let r = reference.sample(0.0);
            state(r.q, r.dq)
        }
    }
}

impl Scenario {
    /// The paper's set-up: Table 1 robot (or `robot`), full friction, the paper's Δm(t),
    /// `payload` unknown to the controller, which compensates friction with `compensation`.
    pub fn paper(
        kind: ControlLawKind,
        reference: ReferenceSignal,
        compensation: FrictionModel,
        payload: f64,
        robot: RobotParams,
        duration: f64,
    ) -> Self {
        let plant = Plant {
            robot,
            payload,
            ..Plant::default()
        };
        let model = NominalModel {
            robot,
            compensation,
            ..NominalModel::default()
        };
        let x0 = initial_state(&reference);
        Self {
            plant,
            law: ControlLaw::paper(kind, model),
            reference,
            x0,
            steps: StepSettings::default(),
            duration,
        }
    }

    /// Run it.
    pub fn run(&self) -> Result<Trajectory> {
        self.law.validate()?;
        let mut law = self.law;
        simulate(
            &self.plant,
            &mut law,
            &self.reference,
            self.steps,
            self.x0,
            self.duration,
        )
        .context("simulation")
    }
}

/// What a run showed.
#[derive(Debug, Clone, Copy)]
pub struct RunSummary {
    /// RMSE, MAXE and error band over the steady-state window.
    pub tracking: TrackingMetrics,
    /// For a step: 10–90 % rise time per joint (s).
    pub rise_time: Option<[Option<f64>; 2]>,
    /// For a step: settling time into the 2 % band per joint (s).
    pub settling_time: Option<[Option<f64>; 2]>,
}

impl RunSummary {
    /// Metrics of `run` over `window`; step metrics where the reference is a step.
    pub fn new(reference: &ReferenceSignal, run: &Trajectory, window: Window) -> Result<Self> {
        let t = run.times();
        let e = [run.errors(0), run.errors(1)];
        let tracking = TrackingMetrics::new(&t, [&e[0], &e[1]], window)?;
        let (rise_time, settling_time) = match reference {
            ReferenceSignal::Step(s) => {
                let mut rise = [None; 2];
                let mut settle = [None; 2];
                for i in 0..2 {
                    let y: Vec<f64> = run.samples.iter().map(|s| s.x[i]).collect();
                    rise[i] = metrics::rise_time(&t, &y, s.initial[i], s.target[i]);
                    settle[i] =
                        metrics::settling_time(&t, &y, s.initial[i], s.target[i], SETTLING_BAND);
                }
                (Some(rise), Some(settle))
            }
            _ => (None, None),
        };
        Ok(Self {
            tracking,
            rise_time,
            settling_time,
        })
    }
}

/// The last half of a run: the default steady-state window.
pub fn last_half(duration: f64) -> Window {
    Window {
        start: 0.5 * duration,
        end: duration,
    }
}
