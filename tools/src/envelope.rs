//! The operating envelope `scara tune` designs for and `scara campaign` draws from: the
//! reference (scaled in amplitude and speed), the payload range and the paper's mass
//! uncertainty, and the robot drawn from the fit.

use std::path::PathBuf;

use anyhow::{bail, Result};
use nalgebra::Vector2;
use scara_models::{
    FrictionModel, MassUncertainty, ModelBasedPd, NominalModel, Plant, ReferenceSignal,
    RobotParams, Sinusoid, Step,
};

use crate::scenario::{initial_state, reference_signal, ReferenceKind};
use crate::simulate::UncertaintyArg;

/// Envelope options, shared by `scara tune` and `scara campaign` so that the campaign
/// checks the envelope the gains were designed for.
#[derive(Debug, Clone, clap::Args)]
pub struct EnvelopeArgs {
    /// Reference: the paper's sinusoid or step, scaled in amplitude and speed (ignored
    /// with --trajectory).
    #[arg(long, value_enum, default_value = "sine")]
    pub reference: ReferenceKind,
    /// Replay this CSV trajectory (time, qd1, qd2) instead, unscaled.
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// Payloads range from 0 to this (kg), unknown to the controllers.
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "KG",
        allow_negative_numbers = true
    )]
    pub payload_max: f64,
    /// Amplitudes range from this fraction of the reference's to all of it.
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "FRACTION",
        allow_negative_numbers = true
    )]
    pub amplitude_min: f64,
    /// Speeds range from this fraction of the reference's to all of it (a sinusoid's
    /// frequency; a step has none).
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "FRACTION",
        allow_negative_numbers = true
    )]
    pub speed_min: f64,
    /// Time-varying mass error of the plant: the paper's (59)–(60), or none.
    #[arg(long, value_enum, default_value = "paper")]
    pub uncertainty: UncertaintyArg,
}

/// The envelope, checked.
#[derive(Debug, Clone)]
pub struct Envelope {
    /// The options it came from.
    pub args: EnvelopeArgs,
    /// The unscaled reference.
    pub base: ReferenceSignal,
}

/// One operating condition: a robot, a payload, a scaled reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// Payload (kg).
    pub payload: f64,
    /// Amplitude scale in `[amplitude_min, 1]`.
    pub amplitude: f64,
    /// Speed scale in `[speed_min, 1]`.
    pub speed: f64,
}

impl Envelope {
    /// Check the options and load the reference.
    pub fn new(args: &EnvelopeArgs) -> Result<Self> {
        if !(args.payload_max.is_finite() && args.payload_max >= 0.0) {
            bail!(
                "--payload-max must be zero or positive, got {}",
                args.payload_max
            );
        }
        for (name, v) in [
            ("--amplitude-min", args.amplitude_min),
            ("--speed-min", args.speed_min),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                bail!("{name} must be in (0, 1], got {v}");
            }
        }
        let base = reference_signal(args.reference, args.trajectory.as_deref())?;
        Ok(Self {
            args: args.clone(),
            base,
        })
    }

    /// The mass uncertainty of the plant.
    pub fn mass_uncertainty(&self) -> MassUncertainty {
        match self.args.uncertainty {
            UncertaintyArg::Paper => MassUncertainty::default(),
            UncertaintyArg::None => MassUncertainty::NONE,
        }
    }

    /// A condition from three numbers in `[0, 1]` (a uniform draw or a search point).
    pub fn condition(&self, u: [f64; 3]) -> Condition {
        let a = &self.args;
        let lerp = |lo: f64, hi: f64, x: f64| lo + (hi - lo) * x.clamp(0.0, 1.0);
        Condition {
            payload: lerp(0.0, a.payload_max, u[0]),
            amplitude: lerp(a.amplitude_min, 1.0, u[1]),
            speed: lerp(a.speed_min, 1.0, u[2]),
        }
    }

    /// The reference of a condition: a sinusoid or step scaled; a replayed trajectory as
    /// it is.
    pub fn reference(&self, c: &Condition) -> ReferenceSignal {
        match &self.base {
            ReferenceSignal::Sinusoid(s) => ReferenceSignal::Sinusoid(Sinusoid {
                amplitude: s.amplitude * c.amplitude,
                omega: s.omega * c.speed,
                ..*s
            }),
            ReferenceSignal::Step(s) => ReferenceSignal::Step(Step {
                target: s.initial + (s.target - s.initial) * c.amplitude,
                ..*s
            }),
            other => other.clone(),
        }
    }

    /// The time span one pass of a condition's reference takes (s): a sinusoid's slowest
    /// period, a step's first two seconds, a replayed trajectory's length.
    pub fn span(&self, c: &Condition) -> f64 {
        match self.reference(c) {
            ReferenceSignal::Sinusoid(s) => 2.0 * std::f64::consts::PI / s.omega.min().max(1e-9),
            ReferenceSignal::Tabulated(t) => t.end_time().max(1e-3),
            _ => 2.0,
        }
    }

    /// The plant: `robot` under a condition's payload and the mass uncertainty.
    pub fn plant(&self, robot: RobotParams, c: &Condition) -> Plant {
        Plant {
            robot,
            payload: c.payload,
            uncertainty: self.mass_uncertainty(),
            ..Plant::default()
        }
    }

    /// The largest initial error `‖ê(0)‖` of the envelope's references (the sinusoid's
    /// `[0.1, 0.1, 0, 0]`; 0 for a step or a replayed trajectory, which start on the
    /// reference).
    pub fn initial_error(&self) -> f64 {
        let c = self.condition([0.0, 1.0, 1.0]);
        let r = self.reference(&c);
        let x0 = initial_state(&r);
        let s = scara_models::Reference::sample(&r, 0.0);
        Vector2::new(x0[0] - s.q[0], x0[1] - s.q[1])
            .norm()
            .hypot(Vector2::new(x0[2] - s.dq[0], x0[3] - s.dq[1]).norm())
    }
}

/// The paper's MPD on the nominal robot (full friction compensated), with `S`, `P`, `D`.
pub fn nominal_pd(nominal: &RobotParams, s_p_d: Option<&ModelBasedPd>) -> ModelBasedPd {
    let model = NominalModel {
        robot: *nominal,
        compensation: FrictionModel::StribeckGaussian,
        ..NominalModel::default()
    };
    match s_p_d {
        Some(g) => ModelBasedPd { model, ..*g },
        None => ModelBasedPd {
            model,
            ..ModelBasedPd::default()
        },
    }
}
