//! The runs of the study: which closed loops, how long, over which windows, and their
//! outcomes looked up by what they are.

use anyhow::Result;
use nalgebra::Vector2;
use scara_models::certificate::Certificate;
use scara_models::sim::integrate;
use scara_models::{
    state, ControlLaw, ControlLawKind, FrictionModel, FrictionParams, GaussianForm,
    ReferenceSignal, RobotParams, Sinusoid, Step, StepSettings, Trajectory, Window,
};

use crate::scenario::{RunSummary, Scenario};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Duration of a step run (s); its steady-state window is the last half.
pub const STEP_DURATION: f64 = 10.0;
/// Steady-state window of the step runs.
pub const STEP_WINDOW: Window = Window {
    start: 5.0,
    end: STEP_DURATION,
};
/// Sinusoid runs last three periods; metrics over the last two, `t ∈ [2π, 6π]`.
pub const SINE_DURATION: f64 = 3.0 * TWO_PI;
/// Window of the sinusoid's RMSE and MAXE.
pub const SINE_WINDOW: Window = Window {
    start: TWO_PI,
    end: SINE_DURATION,
};
/// Payloads of Tables 2, 4, 5 (kg).
pub const PAYLOADS: [f64; 3] = [0.0, 0.5, 1.0];
/// Friction compensations of Table 3, and the Stribeck law without the Gaussian term.
pub const COMPENSATIONS: [FrictionModel; 4] = FrictionModel::ALL;
/// Length of the open-loop run of the form check (s), and its torque (N·m).
const OPEN_LOOP_DURATION: f64 = 2.0;
const OPEN_LOOP_TORQUE: [f64; 2] = [2.0, 0.0];

/// What a run is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Study {
    /// The step (52) with full compensation, Figs. 2–3.
    Step,
    /// The NRC step without friction compensation: shows what the compensation does to the
    /// steady state.
    StepUncompensated,
    /// The sinusoid (53) with full compensation at payload `PAYLOADS[payload_index]`.
    Sine { payload_index: usize },
    /// NRC on the sinusoid at 0 kg with compensation `COMPENSATIONS[index]` (not the full
    /// model: that run is `Sine { payload_index: 0 }`).
    Compensation { index: usize },
    /// Table 3 with the other form of the Gaussian reversal term, in the plant and in the
    /// compensation: the printed form beside the default odd one.
    CompensationOtherForm { index: usize },
}

/// One closed loop of the study, before it runs.
#[derive(Debug, Clone)]
pub struct Case {
    /// What it is for.
    pub study: Study,
    /// Its controller.
    pub kind: ControlLawKind,
    /// Plant, law, reference, steps and duration.
    pub scenario: Scenario,
}

/// A case after it ran.
pub struct Outcome {
    /// What it is for.
    pub study: Study,
    /// Its controller.
    pub kind: ControlLawKind,
    /// What ran.
    pub scenario: Scenario,
    /// The recorded run.
    pub run: Trajectory,
    /// Its metrics over the study's window.
    pub summary: RunSummary,
    /// The stability certificate, for NRC runs.
    pub certificate: Option<Certificate>,
}

/// The steady-state window of a study's runs.
pub fn window(study: Study) -> Window {
    match study {
        Study::Step | Study::StepUncompensated => STEP_WINDOW,
        _ => SINE_WINDOW,
    }
}

/// Every case of the study, for the robot `robot`.
pub fn cases(robot: RobotParams) -> Vec<Case> {
    let full = FrictionModel::StribeckGaussian;
    let step = || ReferenceSignal::Step(Step::default());
    let sine = || ReferenceSignal::Sinusoid(Sinusoid::default());
    let mut cases = Vec::new();
    let mut add = |study, kind, reference, compensation, payload, robot, duration| {
        cases.push(Case {
            study,
            kind,
            scenario: Scenario::paper(kind, reference, compensation, payload, robot, duration),
        })
    };
    for kind in ControlLawKind::ALL {
        add(Study::Step, kind, step(), full, 0.0, robot, STEP_DURATION);
    }
    add(
        Study::StepUncompensated,
        ControlLawKind::Nrc,
        step(),
        FrictionModel::None,
        0.0,
        robot,
        STEP_DURATION,
    );
    for (payload_index, &payload) in PAYLOADS.iter().enumerate() {
        for kind in ControlLawKind::ALL {
            let study = Study::Sine { payload_index };
            add(study, kind, sine(), full, payload, robot, SINE_DURATION);
        }
    }
    // The full-model compensation at 0 kg is the NRC sinusoid run above; the others differ.
    for (index, &compensation) in COMPENSATIONS.iter().enumerate() {
        if compensation == full {
            continue;
        }
        let study = Study::Compensation { index };
        add(
            study,
            ControlLawKind::Nrc,
            sine(),
            compensation,
            0.0,
            robot,
            SINE_DURATION,
        );
    }
    let other = with_form(robot, other_form(robot.friction.gaussian));
    for (index, &compensation) in COMPENSATIONS.iter().enumerate() {
        let study = Study::CompensationOtherForm { index };
        add(
            study,
            ControlLawKind::Nrc,
            sine(),
            compensation,
            0.0,
            other,
            SINE_DURATION,
        );
    }
    cases
}

/// The case of `study` run by `kind`.
#[cfg(test)]
pub fn find(cases: &[Case], study: Study, kind: ControlLawKind) -> &Case {
    cases
        .iter()
        .find(|c| c.study == study && c.kind == kind)
        .expect("every case of the study exists")
}

/// Run a case and measure it.
pub fn execute(case: Case) -> Result<Outcome> {
    let run = case.scenario.run()?;
    let summary = RunSummary::new(&case.scenario.reference, &run, window(case.study))?;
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

/// The form of the Gaussian term that the study shows beside the robot's.
pub fn other_form(form: GaussianForm) -> GaussianForm {
    match form {
        GaussianForm::Odd => GaussianForm::Printed,
        GaussianForm::Printed => GaussianForm::Odd,
    }
}

fn with_form(robot: RobotParams, form: GaussianForm) -> RobotParams {
    RobotParams {
        friction: FrictionParams {
            gaussian: form,
            ..robot.friction
        },
        ..robot
    }
}

/// What the form of the Gaussian term does to the plant on its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormCheck {
    /// The form checked.
    pub form: GaussianForm,
    /// Largest |θ(t) + θ_mirror(t)| of PID on the sinusoid and on its negation, from rest
    /// (rad): 0 for a direction-symmetric plant.
    pub mirror: f64,
    /// The RK4 step that the halving check starts from (s).
    pub substep: f64,
    /// Open-loop torque of the halving check (N·m).
    pub torque: [f64; 2],
    /// Length of the halving check's run (s).
    pub duration: f64,
    /// Largest change of the angles when the RK4 step is halved from `substep`, for the
    /// arm driven open loop by `torque` from rest for `duration` (rad).
    pub halving: f64,
}

/// Mirror and step-halving checks of the plant with the Gaussian term in `form`.
pub fn form_check(robot: RobotParams, form: GaussianForm) -> Result<FormCheck> {
    let robot = with_form(robot, form);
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
        OPEN_LOOP_DURATION,
    )
    .plant;
    let h = StepSettings::default().substep;
    let period = 1e-3;
    let periods = (OPEN_LOOP_DURATION / period).round() as usize;
    let torque = Vector2::from(OPEN_LOOP_TORQUE);
    let open_loop = |h: f64| {
        let n = (period / h).round() as usize;
        let mut x = state(Vector2::zeros(), Vector2::zeros());
        (0..periods)
            .map(|k| {
                x = integrate(&plant, k as f64 * period, &x, &torque, h, n);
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
        substep: h,
        torque: OPEN_LOOP_TORQUE,
        duration: OPEN_LOOP_DURATION,
        halving,
    })
}

/// All outcomes of the study, looked up by what they are.
pub struct Results {
    /// One per case.
    pub outcomes: Vec<Outcome>,
    /// The robot's form of the Gaussian term, then the other.
    pub forms: [FormCheck; 2],
}

impl Results {
    /// The outcome of `study` run by `kind`.
    pub fn get(&self, study: Study, kind: ControlLawKind) -> &Outcome {
        self.outcomes
            .iter()
            .find(|o| o.study == study && o.kind == kind)
            .expect("every case of the study was run")
    }

    /// The sinusoid at payload `PAYLOADS[payload_index]` under `kind`.
    pub fn sine(&self, payload_index: usize, kind: ControlLawKind) -> &Outcome {
        self.get(Study::Sine { payload_index }, kind)
    }

    /// NRC at 0 kg with compensation `index` of [`COMPENSATIONS`], robot's form.
    pub fn compensation(&self, index: usize) -> &Outcome {
        if COMPENSATIONS[index] == FrictionModel::StribeckGaussian {
            self.sine(0, ControlLawKind::Nrc)
        } else {
            self.get(Study::Compensation { index }, ControlLawKind::Nrc)
        }
    }

    /// NRC at 0 kg with compensation `index` of [`COMPENSATIONS`], the other form.
    pub fn compensation_other_form(&self, index: usize) -> &Outcome {
        self.get(Study::CompensationOtherForm { index }, ControlLawKind::Nrc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_study_has_twenty_runs_each_found_by_what_it_is() {
        let cases = cases(RobotParams::default());
        assert_eq!(cases.len(), 20);
        for c in &cases {
            let found = find(&cases, c.study, c.kind);
            assert!(
                std::ptr::eq(found, c),
                "{:?} {:?} is unique",
                c.study,
                c.kind
            );
        }
        let other = find(
            &cases,
            Study::CompensationOtherForm { index: 0 },
            ControlLawKind::Nrc,
        );
        assert_eq!(
            other.scenario.plant.robot.friction.gaussian,
            GaussianForm::Printed
        );
        assert_eq!(window(Study::Step), STEP_WINDOW);
        assert_eq!(window(Study::Sine { payload_index: 2 }), SINE_WINDOW);
    }
}
