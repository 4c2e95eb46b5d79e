//! What the study found: every table's numbers and every claim's verdict, computed from the
//! runs before anything is written. [`super::render`] turns this into Markdown.

use scara_models::certificate::Certificate;
use scara_models::{
    ControlLaw, ControlLawKind, FrictionModel, GaussianForm, ModelBasedPd, Pid, Plant, Reference,
    ReferenceSignal, RobotParams, RobustController, SignFunction, Sinusoid, Step, StepSettings,
    Window,
};

use super::claims::{
    compensation_order_misses, growth_percent, improvement, nrc_at_most_both, nrc_below_both,
    nrc_misses, nrc_within_of_mpd, rho_failures, tightness, widest_band, zero_crossings, ByLaw,
    Claim, Errors, Metric, Miss, OrderMiss, Tightness,
};
use super::paper;
use super::study::{
    other_form, window, FormCheck, Results, Study, COMPENSATIONS, PAYLOADS, STEP_WINDOW,
};
use crate::scenario::{Scenario, SETTLING_BAND};

/// NRC and MPD count as the same where they differ by less than this (%).
const SAME_WITHIN_PERCENT: f64 = 1.0;
/// Below this share of ρ the mass-rate term counts as small.
const SMALL_SHARE_OF_RHO: f64 = 0.1;

/// Everything the report says, as data.
#[derive(Debug, Clone)]
pub struct Findings {
    /// What ran: plant, controllers with their gains, references, steps, windows.
    pub setup: SetUp,
    /// Section 1.
    pub step: StepFindings,
    /// Section 2.
    pub sine: SineFindings,
    /// Section 3.
    pub payloads: PayloadFindings,
    /// Section 4.
    pub compensation: CompensationFindings,
    /// Section 5.
    pub certificate: CertificateFindings,
}

/// The settings of the runs, read from the scenarios that ran.
#[derive(Debug, Clone)]
pub struct SetUp {
    /// The plant of the NRC sinusoid at 0 kg (robot, friction, signs, filter, Δm).
    pub plant: Plant,
    /// Whether the robot is the paper's Table 1.
    pub paper_robot: bool,
    /// Control period and RK4 step.
    pub steps: StepSettings,
    /// PID as it ran.
    pub pid: Pid,
    /// MPD as it ran.
    pub mpd: ModelBasedPd,
    /// NRC as it ran.
    pub nrc: RobustController,
    /// Whether all three have the paper's gains.
    pub paper_gains: bool,
    /// Sign function of the controllers' friction compensation.
    pub nominal_sign: SignFunction,
    /// The step (52).
    pub step: Step,
    /// Length of a step run (s).
    pub step_duration: f64,
    /// Steady-state window of the step.
    pub step_window: Window,
    /// Band of the settling time, as a fraction of the step.
    pub settling_band: f64,
    /// The sinusoid (53).
    pub sine: Sinusoid,
    /// `ê(0) = [e1, e2, ė1, ė2]` of the sinusoid runs (rad, rad/s).
    pub sine_initial_error: [f64; 4],
    /// Length of a sinusoid run (s).
    pub sine_duration: f64,
    /// Window of RMSE and MAXE.
    pub sine_window: Window,
}

impl SetUp {
    /// The set-up of the scenarios that `scenario` finds, by study and controller.
    pub fn new<'a>(scenario: impl Fn(Study, ControlLawKind) -> &'a Scenario) -> Self {
        let sine = scenario(Study::Sine { payload_index: 0 }, ControlLawKind::Nrc);
        let step = scenario(Study::Step, ControlLawKind::Nrc);
        let ControlLaw::Pid(pid) =
            scenario(Study::Sine { payload_index: 0 }, ControlLawKind::Pid).law
        else {
            unreachable!("the PID case runs PID")
        };
        let ControlLaw::Mpd(mpd) =
            scenario(Study::Sine { payload_index: 0 }, ControlLawKind::Mpd).law
        else {
            unreachable!("the MPD case runs MPD")
        };
        let ControlLaw::Nrc(nrc) = sine.law else {
            unreachable!("the NRC case runs NRC")
        };
        let gains = |pd: &ModelBasedPd| (pd.s, pd.p, pd.d);
        let paper_nrc = RobustController::default();
        let paper_gains = pid == Pid::default()
            && gains(&mpd) == gains(&ModelBasedPd::default())
            && gains(&nrc.pd) == gains(&paper_nrc.pd)
            && (nrc.rho, nrc.gamma, nrc.epsilon)
                == (paper_nrc.rho, paper_nrc.gamma, paper_nrc.epsilon);
        let ReferenceSignal::Step(step_reference) = step.reference else {
            unreachable!("the step case follows a step")
        };
        let ReferenceSignal::Sinusoid(sine_reference) = sine.reference else {
            unreachable!("the sinusoid case follows a sinusoid")
        };
        let r0 = sine.reference.sample(0.0);
        let x0 = sine.x0;
        Self {
            plant: sine.plant,
            paper_robot: sine.plant.robot == RobotParams::default(),
            steps: sine.steps,
            pid,
            mpd,
            nrc,
            paper_gains,
            nominal_sign: nrc.pd.model.sign,
            step: step_reference,
            step_duration: step.duration,
            step_window: window(Study::Step),
            settling_band: SETTLING_BAND,
            sine: sine_reference,
            sine_initial_error: [
                x0[0] - r0.q[0],
                x0[1] - r0.q[1],
                x0[2] - r0.dq[0],
                x0[3] - r0.dq[1],
            ],
            sine_duration: sine.duration,
            sine_window: window(Study::Sine { payload_index: 0 }),
        }
    }
}

/// Section 1: the step.
#[derive(Debug, Clone)]
pub struct StepFindings {
    /// One row per controller and joint.
    pub rows: Vec<StepRow>,
    /// "The NRC settles fastest."
    pub settling: Claim<Settling>,
    /// "The NRC has the narrowest steady-state band."
    pub band: Claim<Bands>,
    /// Why the model-based controllers do not come to rest.
    pub cycle: SteadyStateCycle,
}

/// The step metrics of one controller on one joint.
#[derive(Debug, Clone, Copy)]
pub struct StepRow {
    /// The controller.
    pub kind: ControlLawKind,
    /// Joint (0 or 1).
    pub joint: usize,
    /// 10–90 % rise time (s), if reached.
    pub rise: Option<f64>,
    /// Settling time into the band (s), if reached.
    pub settling: Option<f64>,
    /// Smallest and largest steady-state error (deg).
    pub band: (f64, f64),
    /// The paper's band for this controller (deg).
    pub paper_band: (f64, f64),
}

/// Settling times against the paper's response times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// The paper: the NRC responds in about this long (s) ...
    pub paper_nrc: f64,
    /// ... PID and MPD in more than this (s).
    pub paper_others: f64,
    /// Settling time per joint (s; infinite where never settled).
    pub times: ByLaw<[f64; 2]>,
}

/// Steady-state band widths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bands {
    /// The paper's bands (deg).
    pub paper: ByLaw<(f64, f64)>,
    /// Widest band over both joints (deg).
    pub widths: ByLaw<f64>,
}

/// The NRC's steady-state limit cycle with full compensation, and the band without it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyStateCycle {
    /// Zero crossings of each joint's error in the window.
    pub crossings: [usize; 2],
    /// The window's length (s).
    pub span: f64,
    /// Joint 1's crossings as a frequency, two per period (Hz).
    pub frequency: f64,
    /// The NRC's band without friction compensation, per joint (deg).
    pub uncompensated_band: [(f64, f64); 2],
}

/// Section 2: the sinusoid at 0 kg.
#[derive(Debug, Clone)]
pub struct SineFindings {
    /// RMSE and MAXE per controller.
    pub errors: ByLaw<Errors>,
    /// "The NRC has the smallest error."
    pub smallest: Claim<Smallest>,
}

/// RMSE per controller, and how much the NRC gains on the MPD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smallest {
    /// RMSE per joint (deg).
    pub rmse: ByLaw<[f64; 2]>,
    /// The NRC's largest improvement on the MPD over the joints (%).
    pub mpd_gap: f64,
}

/// Section 3: payloads, beside the paper's hardware Tables 2, 4, 5.
#[derive(Debug, Clone)]
pub struct PayloadFindings {
    /// One row per payload, joint and metric.
    pub rows: Vec<PayloadRow>,
    /// "At each payload the NRC is smaller than PID and MPD", one per payload.
    pub smaller: Vec<Claim<Smaller>>,
    /// "With payload the NRC's error grows least."
    pub growth: Claim<Growth>,
}

/// One line of Tables 2, 4, 5 and the simulation's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadRow {
    /// Payload (kg).
    pub payload: f64,
    /// Joint (0 or 1).
    pub joint: usize,
    /// Which metric.
    pub metric: Metric,
    /// The paper's hardware value (deg).
    pub hardware: ByLaw<f64>,
    /// This simulation's (deg).
    pub simulation: ByLaw<f64>,
    /// The NRC's improvement on [PID, MPD] in the hardware (%).
    pub hardware_gain: [f64; 2],
    /// The same in simulation (%).
    pub simulation_gain: [f64; 2],
}

/// Where the NRC is not smaller at one payload.
#[derive(Debug, Clone, PartialEq)]
pub struct Smaller {
    /// Payload (kg).
    pub payload: f64,
    /// Every metric and joint where it is not.
    pub misses: Vec<Miss>,
    /// Whether NRC and MPD are within [`SAME_WITHIN_PERCENT`] everywhere.
    pub same_as_mpd: bool,
}

/// RMSE growth from the lightest to the heaviest payload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Growth {
    /// From this payload (kg) ...
    pub from: f64,
    /// ... to this one (kg).
    pub to: f64,
    /// The paper's hardware growth per joint (%).
    pub hardware: ByLaw<[f64; 2]>,
    /// This simulation's per joint (%).
    pub simulation: ByLaw<[f64; 2]>,
}

/// Section 4: friction compensation inside the NRC, in both forms of the Gaussian term.
#[derive(Debug, Clone)]
pub struct CompensationFindings {
    /// Payload of these runs (kg).
    pub payload: f64,
    /// The robot's form, then the other.
    pub forms: [GaussianForm; 2],
    /// One row per joint and compensation.
    pub rows: Vec<CompensationRow>,
    /// "Full beats Coulomb–viscous beats none", in each form.
    pub ordering: [Claim<Ordering>; 2],
    /// What each form does to the plant alone.
    pub checks: [FormCheck; 2],
}

/// One line of Table 3 and the simulation's, in both forms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensationRow {
    /// Joint (0 or 1).
    pub joint: usize,
    /// The compensation.
    pub compensation: FrictionModel,
    /// The paper's hardware (RMSE, MAXE) (deg), where it has the column.
    pub hardware: Option<(f64, f64)>,
    /// (RMSE, MAXE) in the robot's form and in the other (deg).
    pub simulation: [(f64, f64); 2],
}

/// Table 3's ordering in one form.
#[derive(Debug, Clone, PartialEq)]
pub struct Ordering {
    /// The form.
    pub form: GaussianForm,
    /// Errors without compensation.
    pub none: Errors,
    /// Errors with Coulomb–viscous compensation.
    pub coulomb_viscous: Errors,
    /// Errors with the full model.
    pub full: Errors,
    /// The steps of the ordering that fail.
    pub misses: Vec<OrderMiss>,
}

/// Section 5: the stability certificate.
#[derive(Debug, Clone)]
pub struct CertificateFindings {
    /// Payload of `base`'s plant (kg).
    pub payload: f64,
    /// The constants, for the NRC sinusoid at that payload.
    pub base: Certificate,
    /// Every NRC run of the robot's form.
    pub runs: Vec<CertificateRun>,
    /// "ρ bounds ‖Φ‖": the indices of `runs` where it does not.
    pub rho: Claim<RhoBound>,
    /// The prediction against the runs.
    pub tightness: Tightness,
    /// The term time-varying masses add to Φ, against ρ.
    pub mass_rate: MassRate,
}

/// The largest `‖½(∂M/∂t)σ‖` over the runs, against ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassRate {
    /// Its largest value as a share of ρ.
    pub share_of_rho: f64,
    /// Whether that is below [`SMALL_SHARE_OF_RHO`].
    pub small: bool,
}

/// One NRC run's certificate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertificateRun {
    /// `true` for the step, `false` for the sinusoid.
    pub step: bool,
    /// Payload (kg).
    pub payload: f64,
    /// Friction compensation.
    pub compensation: FrictionModel,
    /// What the run showed.
    pub certificate: Certificate,
}

/// Where ρ fails to bound ‖Φ‖.
#[derive(Debug, Clone, PartialEq)]
pub struct RhoBound {
    /// The design bound (N·m).
    pub rho: f64,
    /// Indices into [`CertificateFindings::runs`].
    pub failures: Vec<usize>,
}

impl Findings {
    /// The findings of a finished study.
    pub fn new(r: &Results) -> Self {
        Self {
            setup: SetUp::new(|study, kind| &r.get(study, kind).scenario),
            step: step_findings(r),
            sine: sine_findings(r),
            payloads: payload_findings(r),
            compensation: compensation_findings(r),
            certificate: certificate_findings(r),
        }
    }
}

fn step_findings(r: &Results) -> StepFindings {
    let summary = |kind| &r.get(Study::Step, kind).summary;
    let mut rows = Vec::new();
    for (k, kind) in ControlLawKind::ALL.into_iter().enumerate() {
        let s = summary(kind);
        for joint in 0..2 {
            rows.push(StepRow {
                kind,
                joint,
                rise: s.rise_time.and_then(|t| t[joint]),
                settling: s.settling_time.and_then(|t| t[joint]),
                band: s.tracking.band_deg[joint],
                paper_band: paper::STEP_BANDS[k],
            });
        }
    }
    let times = ByLaw::new(|kind| {
        summary(kind)
            .settling_time
            .map(|t| t.map(|v| v.unwrap_or(f64::INFINITY)))
            .unwrap_or([f64::INFINITY; 2])
    });
    let widths = ByLaw::new(|kind| widest_band(summary(kind).tracking.band_deg));
    let nrc = r.get(Study::Step, ControlLawKind::Nrc);
    let crossings = [0, 1].map(|i| {
        let e: Vec<f64> = nrc
            .run
            .samples
            .iter()
            .filter(|s| STEP_WINDOW.contains(s.t))
            .map(|s| s.error()[i])
            .collect();
        zero_crossings(&e)
    });
    let span = STEP_WINDOW.end - STEP_WINDOW.start;
    StepFindings {
        rows,
        settling: Claim {
            holds: nrc_below_both(&times),
            evidence: Settling {
                paper_nrc: paper::STEP_TIME_NRC,
                paper_others: paper::STEP_TIME_OTHERS,
                times,
            },
        },
        band: Claim {
            holds: widths.nrc <= widths.mpd && widths.nrc <= widths.pid,
            evidence: Bands {
                paper: ByLaw::from_array(paper::STEP_BANDS),
                widths,
            },
        },
        cycle: SteadyStateCycle {
            crossings,
            span,
            frequency: crossings[0] as f64 / (2.0 * span),
            uncompensated_band: r
                .get(Study::StepUncompensated, ControlLawKind::Nrc)
                .summary
                .tracking
                .band_deg,
        },
    }
}

fn sine_errors(r: &Results, payload_index: usize) -> ByLaw<Errors> {
    ByLaw::new(|kind| Errors::from(&r.sine(payload_index, kind).summary.tracking))
}

fn sine_findings(r: &Results) -> SineFindings {
    let errors = sine_errors(r, 0);
    let rmse = ByLaw::new(|kind| errors.get(kind).rmse);
    let mpd_gap = (0..2)
        .map(|i| improvement(rmse.nrc[i], rmse.mpd[i]))
        .fold(f64::NEG_INFINITY, f64::max);
    SineFindings {
        errors,
        smallest: Claim {
            holds: nrc_below_both(&rmse),
            evidence: Smallest { rmse, mpd_gap },
        },
    }
}

/// The paper's hardware errors at payload `PAYLOADS[p]`.
fn hardware_errors(p: usize) -> ByLaw<Errors> {
    let t = &paper::PAYLOAD_TABLES[p];
    let column = |kind| match kind {
        ControlLawKind::Pid => 0,
        ControlLawKind::Mpd => 1,
        ControlLawKind::Nrc => 2,
    };
    ByLaw::new(|kind| {
        let c = column(kind);
        Errors {
            rmse: [t[0][0][c], t[1][0][c]],
            maxe: [t[0][1][c], t[1][1][c]],
        }
    })
}

fn payload_findings(r: &Results) -> PayloadFindings {
    let mut rows = Vec::new();
    let mut smaller = Vec::new();
    for (p, &payload) in PAYLOADS.iter().enumerate() {
        let (hw, sim) = (hardware_errors(p), sine_errors(r, p));
        for joint in 0..2 {
            for metric in Metric::ALL {
                let hardware = ByLaw::new(|k| hw.get(k).get(metric, joint));
                let simulation = ByLaw::new(|k| sim.get(k).get(metric, joint));
                let gain = |v: &ByLaw<f64>| [improvement(v.nrc, v.pid), improvement(v.nrc, v.mpd)];
                rows.push(PayloadRow {
                    payload,
                    joint,
                    metric,
                    hardware,
                    simulation,
                    hardware_gain: gain(&hardware),
                    simulation_gain: gain(&simulation),
                });
            }
        }
        let misses = nrc_misses(&sim);
        smaller.push(Claim {
            holds: misses.is_empty(),
            evidence: Smaller {
                payload,
                misses,
                same_as_mpd: nrc_within_of_mpd(&sim, SAME_WITHIN_PERCENT),
            },
        });
    }
    let last = PAYLOADS.len() - 1;
    let grow = |first: &ByLaw<Errors>, last: &ByLaw<Errors>| {
        ByLaw::new(|k| [0, 1].map(|i| growth_percent(first.get(k).rmse[i], last.get(k).rmse[i])))
    };
    let simulation = grow(&sine_errors(r, 0), &sine_errors(r, last));
    let hardware = grow(&hardware_errors(0), &hardware_errors(last));
    PayloadFindings {
        rows,
        smaller,
        growth: Claim {
            holds: nrc_at_most_both(&simulation),
            evidence: Growth {
                from: PAYLOADS[0],
                to: PAYLOADS[last],
                hardware,
                simulation,
            },
        },
    }
}

fn compensation_findings(r: &Results) -> CompensationFindings {
    let nrc = &r.sine(0, ControlLawKind::Nrc).scenario;
    let form = nrc.plant.robot.friction.gaussian;
    let forms = [form, other_form(form)];
    let errors = |k: usize, other: bool| {
        let o = if other {
            r.compensation_other_form(k)
        } else {
            r.compensation(k)
        };
        Errors::from(&o.summary.tracking)
    };
    let mut rows = Vec::new();
    for joint in 0..2 {
        for (k, &compensation) in COMPENSATIONS.iter().enumerate() {
            let hardware = match compensation {
                FrictionModel::None => Some(paper::FRICTION_TABLE[joint][0]),
                FrictionModel::CoulombViscous => Some(paper::FRICTION_TABLE[joint][1]),
                FrictionModel::Stribeck => None,
                FrictionModel::StribeckGaussian => Some(paper::FRICTION_TABLE[joint][2]),
            };
            let pair = |e: Errors| (e.rmse[joint], e.maxe[joint]);
            rows.push(CompensationRow {
                joint,
                compensation,
                hardware,
                simulation: [pair(errors(k, false)), pair(errors(k, true))],
            });
        }
    }
    let index = |c| COMPENSATIONS.iter().position(|&x| x == c).expect("listed");
    let ordering = [false, true].map(|other| {
        let of = |c| errors(index(c), other);
        let (none, coulomb_viscous, full) = (
            of(FrictionModel::None),
            of(FrictionModel::CoulombViscous),
            of(FrictionModel::StribeckGaussian),
        );
        let misses = compensation_order_misses(&none, &coulomb_viscous, &full);
        Claim {
            holds: misses.is_empty(),
            evidence: Ordering {
                form: forms[usize::from(other)],
                none,
                coulomb_viscous,
                full,
                misses,
            },
        }
    });
    CompensationFindings {
        payload: nrc.plant.payload,
        forms,
        rows,
        ordering,
        checks: r.forms,
    }
}

fn certificate_findings(r: &Results) -> CertificateFindings {
    let base_run = r.sine(0, ControlLawKind::Nrc);
    let certificate = |o: &super::study::Outcome| o.certificate.expect("an NRC run");
    let run = |o: &super::study::Outcome| CertificateRun {
        step: matches!(o.scenario.reference, ReferenceSignal::Step(_)),
        payload: o.scenario.plant.payload,
        compensation: o
            .scenario
            .law
            .nominal_model()
            .map_or(FrictionModel::None, |m| m.compensation),
        certificate: certificate(o),
    };
    let mut runs = vec![run(r.get(Study::Step, ControlLawKind::Nrc))];
    for p in 0..PAYLOADS.len() {
        runs.push(run(r.sine(p, ControlLawKind::Nrc)));
    }
    for (k, &c) in COMPENSATIONS.iter().enumerate() {
        if c != FrictionModel::StribeckGaussian {
            runs.push(run(r.compensation(k)));
        }
    }
    let base = certificate(base_run);
    let certificates: Vec<Certificate> = runs.iter().map(|c| c.certificate).collect();
    let failures = rho_failures(&certificates);
    let share_of_rho = certificates
        .iter()
        .map(|c| c.mass_rate_term_max)
        .fold(0.0, f64::max)
        / base.rho;
    CertificateFindings {
        payload: base_run.scenario.plant.payload,
        base,
        rho: Claim {
            holds: failures.is_empty(),
            evidence: RhoBound {
                rho: base.rho,
                failures,
            },
        },
        tightness: tightness(&base, &certificates),
        mass_rate: MassRate {
            share_of_rho,
            small: share_of_rho < SMALL_SHARE_OF_RHO,
        },
        runs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::study::{cases, find};

    #[test]
    fn the_set_up_is_read_from_the_scenarios() {
        let cases = cases(RobotParams::default());
        let setup = SetUp::new(|s, k| &find(&cases, s, k).scenario);
        assert!(setup.paper_gains && setup.paper_robot);
        assert_eq!(setup.nrc, RobustController::default());
        assert_eq!(setup.sine_initial_error, [0.1, 0.1, 0.0, 0.0]);
        assert_eq!(setup.step_window, STEP_WINDOW);

        let mut changed = cases.clone();
        for c in &mut changed {
            if let ControlLaw::Nrc(nrc) = &mut c.scenario.law {
                nrc.pd.p[0] = 300.0;
            }
        }
        let setup = SetUp::new(|s, k| &find(&changed, s, k).scenario);
        assert!(!setup.paper_gains);
        assert_eq!(setup.nrc.pd.p[0], 300.0);
        assert_eq!(setup.mpd.p[0], 260.0);
    }

    #[test]
    fn the_papers_hardware_errors_are_read_by_controller() {
        let hw = hardware_errors(2);
        assert_eq!(hw.pid.maxe[1], 1.0100);
        assert_eq!(hw.mpd.maxe[1], 1.2700);
        assert_eq!(hw.nrc.rmse[0], 0.0683);
    }
}
