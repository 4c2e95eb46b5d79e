//! `ScaraReference`: step, sinusoid or Fourier-series reference `θd`, `θ̇d`, `θ̈d` at the
//! current communication point.

use nalgebra::Vector2;
use scara_models::reference::{FourierRanges, SinusoidRanges, StepRanges};
use scara_models::{FourierSeries, Reference, ReferenceKind, ReferenceSample, Sinusoid, Step};
use serde::{Deserialize, Serialize};

use crate::enumerations::item_value;
use crate::error::FmuModelError;
use crate::model::FmuModel;
use crate::variables::{
    enumeration, output, parameter, Causality, Table, Unit, Variability, Variable,
};

/// Harmonics per joint of the Fourier-series reference.
pub const HARMONICS: usize = 5;

/// Parameters and time of the reference FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceFmu {
    /// Which signal is output (the variable `reference`).
    #[serde(
        serialize_with = "item_value::serialize",
        deserialize_with = "item_value::deserialize::<ReferenceFmu, _, _>"
    )]
    pub kind: ReferenceKind,
    /// The step.
    pub step: Step,
    /// The sinusoid.
    pub sine: Sinusoid,
    /// Base angular frequency of the Fourier series (rad/s).
    pub fourier_omega: f64,
    /// Offsets of the Fourier series (rad).
    pub fourier_offset: [f64; 2],
    /// Sine coefficients `a[joint][k]` (rad/s).
    pub fourier_a: [[f64; HARMONICS]; 2],
    /// Cosine coefficients `b[joint][k]` (rad/s).
    pub fourier_b: [[f64; HARMONICS]; 2],
    /// Current time (s).
    pub time: f64,
    /// The reference at `time`.
    pub out: ReferenceOutputs,
}

/// The reference's outputs: desired angles, velocities and accelerations. In FMU states
/// they are `[qd1, qd2, dqd1, dqd2, ddqd1, ddqd2]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 6]", into = "[f64; 6]")]
pub struct ReferenceOutputs {
    /// Desired joint 1 angle (rad).
    pub qd1: f64,
    /// Desired joint 2 angle (rad).
    pub qd2: f64,
    /// Desired joint 1 velocity (rad/s).
    pub dqd1: f64,
    /// Desired joint 2 velocity (rad/s).
    pub dqd2: f64,
    /// Desired joint 1 acceleration (rad/s²).
    pub ddqd1: f64,
    /// Desired joint 2 acceleration (rad/s²).
    pub ddqd2: f64,
}

impl From<ReferenceSample> for ReferenceOutputs {
    fn from(r: ReferenceSample) -> Self {
        ReferenceOutputs {
            qd1: r.q[0],
            qd2: r.q[1],
            dqd1: r.dq[0],
            dqd2: r.dq[1],
            ddqd1: r.ddq[0],
            ddqd2: r.ddq[1],
        }
    }
}

impl From<[f64; 6]> for ReferenceOutputs {
    fn from([qd1, qd2, dqd1, dqd2, ddqd1, ddqd2]: [f64; 6]) -> Self {
        ReferenceOutputs {
            qd1,
            qd2,
            dqd1,
            dqd2,
            ddqd1,
            ddqd2,
        }
    }
}

impl From<ReferenceOutputs> for [f64; 6] {
    fn from(r: ReferenceOutputs) -> Self {
        [r.qd1, r.qd2, r.dqd1, r.dqd2, r.ddqd1, r.ddqd2]
    }
}

impl Default for ReferenceFmu {
    fn default() -> Self {
        Self {
            kind: ReferenceKind::Sinusoid,
            step: Step::default(),
            sine: Sinusoid::default(),
            fourier_omega: 0.5,
            fourier_offset: [0.0; 2],
            fourier_a: [[0.0; HARMONICS]; 2],
            fourier_b: [[0.0; HARMONICS]; 2],
            time: 0.0,
            out: ReferenceOutputs::default(),
        }
    }
}

impl ReferenceFmu {
    fn fourier(&self) -> FourierSeries {
        FourierSeries {
            base_omega: self.fourier_omega,
            offset: Vector2::from(self.fourier_offset),
            a: self.fourier_a.map(|c| c.to_vec()),
            b: self.fourier_b.map(|c| c.to_vec()),
        }
    }

    /// The reference at `t` (s) under the current parameters.
    pub fn sample(&self, t: f64) -> ReferenceSample {
        match self.kind {
            ReferenceKind::Step => self.step.sample(t),
            ReferenceKind::Sinusoid => self.sine.sample(t),
            ReferenceKind::Fourier => self.fourier().sample(t),
        }
    }
}

macro_rules! p {
    ($range:expr, $($path:ident).+ [$i:literal], $desc:literal) => {
        parameter(
            $range.name,
            $range,
            $desc,
            |m: &ReferenceFmu| m.$($path).+[$i],
            |m: &mut ReferenceFmu, v| m.$($path).+[$i] = v,
        )
    };
    ($range:expr, $($path:ident).+, $desc:literal) => {
        parameter(
            $range.name,
            $range,
            $desc,
            |m: &ReferenceFmu| m.$($path).+,
            |m: &mut ReferenceFmu, v| m.$($path).+ = v,
        )
    };
}

/// A Fourier coefficient row: named as [`FourierSeries::validate`] reports it.
macro_rules! coefficient {
    ($name:literal, $field:ident, $j:literal, $k:literal, $desc:literal) => {
        parameter(
            $name,
            FourierSeries::RANGES.coefficient,
            $desc,
            |m: &ReferenceFmu| m.$field[$j][$k],
            |m: &mut ReferenceFmu, v| m.$field[$j][$k] = v,
        )
    };
}

const STEP: StepRanges = Step::RANGES;
const SINE: SinusoidRanges = Sinusoid::RANGES;
const FOURIER: FourierRanges = FourierSeries::RANGES;

macro_rules! out {
    ($name:literal, $field:ident, $unit:expr, $desc:literal) => {
        output(
            $name,
            Causality::Output,
            $unit,
            Variability::Discrete,
            $desc,
            |m: &ReferenceFmu| m.out.$field,
        )
    };
}

/// The variable table, in value-reference order: adding a variable is adding its row.
static VARIABLES: &[Variable<ReferenceFmu>] = &[
    out!(
        "qd1",
        qd1,
        Unit::Rad,
        "Desired joint 1 angle at the current communication point"
    ),
    out!(
        "qd2",
        qd2,
        Unit::Rad,
        "Desired joint 2 angle at the current communication point"
    ),
    out!(
        "dqd1",
        dqd1,
        Unit::RadPerS,
        "Desired joint 1 velocity at the current communication point"
    ),
    out!(
        "dqd2",
        dqd2,
        Unit::RadPerS,
        "Desired joint 2 velocity at the current communication point"
    ),
    out!(
        "ddqd1",
        ddqd1,
        Unit::RadPerS2,
        "Desired joint 1 acceleration at the current communication point"
    ),
    out!(
        "ddqd2",
        ddqd2,
        Unit::RadPerS2,
        "Desired joint 2 acceleration at the current communication point"
    ),
    enumeration!(
        "reference",
        "Reference signal (step, sinusoid or Fourier series)",
        kind
    ),
    p!(
        STEP.initial[0],
        step.initial[0],
        "Step: joint 1 angle before step_time"
    ),
    p!(
        STEP.initial[1],
        step.initial[1],
        "Step: joint 2 angle before step_time"
    ),
    p!(
        STEP.target[0],
        step.target[0],
        "Step: joint 1 angle from step_time on"
    ),
    p!(
        STEP.target[1],
        step.target[1],
        "Step: joint 2 angle from step_time on"
    ),
    p!(STEP.start, step.start, "Step: time of the step"),
    p!(
        SINE.amplitude[0],
        sine.amplitude[0],
        "Sinusoid: joint 1 amplitude"
    ),
    p!(
        SINE.amplitude[1],
        sine.amplitude[1],
        "Sinusoid: joint 2 amplitude"
    ),
    p!(
        SINE.omega[0],
        sine.omega[0],
        "Sinusoid: joint 1 angular frequency"
    ),
    p!(
        SINE.omega[1],
        sine.omega[1],
        "Sinusoid: joint 2 angular frequency"
    ),
    p!(SINE.phase[0], sine.phase[0], "Sinusoid: joint 1 phase"),
    p!(SINE.phase[1], sine.phase[1], "Sinusoid: joint 2 phase"),
    p!(SINE.offset[0], sine.offset[0], "Sinusoid: joint 1 offset"),
    p!(SINE.offset[1], sine.offset[1], "Sinusoid: joint 2 offset"),
    p!(
        FOURIER.base_omega,
        fourier_omega,
        "Fourier series: base angular frequency"
    ),
    p!(
        FOURIER.offset[0],
        fourier_offset[0],
        "Fourier series: joint 1 offset"
    ),
    p!(
        FOURIER.offset[1],
        fourier_offset[1],
        "Fourier series: joint 2 offset"
    ),
    coefficient!(
        "fourier_a1_1",
        fourier_a,
        0,
        0,
        "Fourier series: joint 1 sine coefficient of harmonic 1"
    ),
    coefficient!(
        "fourier_a1_2",
        fourier_a,
        0,
        1,
        "Fourier series: joint 1 sine coefficient of harmonic 2"
    ),
    coefficient!(
        "fourier_a1_3",
        fourier_a,
        0,
        2,
        "Fourier series: joint 1 sine coefficient of harmonic 3"
    ),
    coefficient!(
        "fourier_a1_4",
        fourier_a,
        0,
        3,
        "Fourier series: joint 1 sine coefficient of harmonic 4"
    ),
    coefficient!(
        "fourier_a1_5",
        fourier_a,
        0,
        4,
        "Fourier series: joint 1 sine coefficient of harmonic 5"
    ),
    coefficient!(
        "fourier_b1_1",
        fourier_b,
        0,
        0,
        "Fourier series: joint 1 cosine coefficient of harmonic 1"
    ),
    coefficient!(
        "fourier_b1_2",
        fourier_b,
        0,
        1,
        "Fourier series: joint 1 cosine coefficient of harmonic 2"
    ),
    coefficient!(
        "fourier_b1_3",
        fourier_b,
        0,
        2,
        "Fourier series: joint 1 cosine coefficient of harmonic 3"
    ),
    coefficient!(
        "fourier_b1_4",
        fourier_b,
        0,
        3,
        "Fourier series: joint 1 cosine coefficient of harmonic 4"
    ),
    coefficient!(
        "fourier_b1_5",
        fourier_b,
        0,
        4,
        "Fourier series: joint 1 cosine coefficient of harmonic 5"
    ),
    coefficient!(
        "fourier_a2_1",
        fourier_a,
        1,
        0,
        "Fourier series: joint 2 sine coefficient of harmonic 1"
    ),
    coefficient!(
        "fourier_a2_2",
        fourier_a,
        1,
        1,
        "Fourier series: joint 2 sine coefficient of harmonic 2"
    ),
    coefficient!(
        "fourier_a2_3",
        fourier_a,
        1,
        2,
        "Fourier series: joint 2 sine coefficient of harmonic 3"
    ),
    coefficient!(
        "fourier_a2_4",
        fourier_a,
        1,
        3,
        "Fourier series: joint 2 sine coefficient of harmonic 4"
    ),
    coefficient!(
        "fourier_a2_5",
        fourier_a,
        1,
        4,
        "Fourier series: joint 2 sine coefficient of harmonic 5"
    ),
    coefficient!(
        "fourier_b2_1",
        fourier_b,
        1,
        0,
        "Fourier series: joint 2 cosine coefficient of harmonic 1"
    ),
    coefficient!(
        "fourier_b2_2",
        fourier_b,
        1,
        1,
        "Fourier series: joint 2 cosine coefficient of harmonic 2"
    ),
    coefficient!(
        "fourier_b2_3",
        fourier_b,
        1,
        2,
        "Fourier series: joint 2 cosine coefficient of harmonic 3"
    ),
    coefficient!(
        "fourier_b2_4",
        fourier_b,
        1,
        3,
        "Fourier series: joint 2 cosine coefficient of harmonic 4"
    ),
    coefficient!(
        "fourier_b2_5",
        fourier_b,
        1,
        4,
        "Fourier series: joint 2 cosine coefficient of harmonic 5"
    ),
];

impl FmuModel for ReferenceFmu {
    const MODEL_IDENTIFIER: &'static str = "ScaraReference";
    const DESCRIPTION: &'static str =
        "Reference trajectory (step, sinusoid or Fourier series) with its first two derivatives";
    const DIRECT_FEEDTHROUGH: bool = false;

    fn table() -> Table<Self> {
        Table::new(VARIABLES)
    }

    fn with_defaults() -> Self {
        Self::default()
    }

    fn validate(&self) -> Result<(), FmuModelError> {
        Ok(match self.kind {
            ReferenceKind::Step => self.step.validate(),
            ReferenceKind::Sinusoid => self.sine.validate(),
            ReferenceKind::Fourier => self.fourier().validate(),
        }?)
    }

    fn check_state(&self, time: f64) -> Result<(), FmuModelError> {
        // The reference keeps its own copy of the instance's time (see `do_step`).
        if self.time.to_bits() != time.to_bits() {
            return Err(FmuModelError::TimeMismatch {
                own: self.time,
                instance: time,
            });
        }
        Ok(())
    }

    fn start(&mut self, start_time: f64) {
        self.time = start_time;
    }

    fn update_outputs(&mut self) {
        self.out = self.sample(self.time).into();
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuModelError> {
        self.time = t + h;
        Ok(())
    }
}
