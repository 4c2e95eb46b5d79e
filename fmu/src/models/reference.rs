//! `ScaraReference`: step, sinusoid or Fourier-series reference `θd`, `θ̇d`, `θ̈d` at the
//! current communication point.

use nalgebra::Vector2;
use scara_models::ranges::short;
use scara_models::reference::{FourierRanges, SinusoidRanges, StepRanges};
use scara_models::{FourierSeries, Reference, ReferenceSample, Sinusoid, Step};
use serde::{Deserialize, Serialize};

use super::plant::finite;
use crate::model::FmuModel;
use crate::variables::{
    choice, output, parameter, Causality, Unit, Variability, Variable, REFERENCE_KIND,
};

/// Harmonics per joint of the Fourier-series reference.
pub const HARMONICS: usize = 5;

/// Parameters and time of the reference FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceFmu {
    /// 1 step, 2 sinusoid, 3 Fourier series (items of [`REFERENCE_KIND`]).
    pub kind: i32,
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
    /// `[qd1, qd2, dqd1, dqd2, ddqd1, ddqd2]` at `time`.
    pub out: [f64; 6],
}

impl Default for ReferenceFmu {
    fn default() -> Self {
        Self {
            kind: 2,
            step: Step::default(),
            sine: Sinusoid::default(),
            fourier_omega: 0.5,
            fourier_offset: [0.0; 2],
            fourier_a: [[0.0; HARMONICS]; 2],
            fourier_b: [[0.0; HARMONICS]; 2],
            time: 0.0,
            out: [0.0; 6],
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
            1 => self.step.sample(t),
            3 => self.fourier().sample(t),
            _ => self.sine.sample(t),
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
    ($name:literal, $i:literal, $unit:expr, $desc:literal) => {
        output(
            $name,
            Causality::Output,
            $unit,
            Variability::Discrete,
            $desc,
            |m: &ReferenceFmu| m.out[$i],
        )
    };
}

static VARIABLES: [Variable<ReferenceFmu>; 43] = [
    out!(
        "qd1",
        0,
        Unit::Rad,
        "Desired joint 1 angle at the current communication point"
    ),
    out!(
        "qd2",
        1,
        Unit::Rad,
        "Desired joint 2 angle at the current communication point"
    ),
    out!(
        "dqd1",
        2,
        Unit::RadPerS,
        "Desired joint 1 velocity at the current communication point"
    ),
    out!(
        "dqd2",
        3,
        Unit::RadPerS,
        "Desired joint 2 velocity at the current communication point"
    ),
    out!(
        "ddqd1",
        4,
        Unit::RadPerS2,
        "Desired joint 1 acceleration at the current communication point"
    ),
    out!(
        "ddqd2",
        5,
        Unit::RadPerS2,
        "Desired joint 2 acceleration at the current communication point"
    ),
    choice(
        "reference",
        &REFERENCE_KIND,
        "Reference signal (step, sinusoid or Fourier series)",
        |m| m.kind,
        |m, v| m.kind = v,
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

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn with_defaults() -> Self {
        Self::default()
    }

    fn validate(&self) -> Result<(), String> {
        match self.kind {
            1 => self.step.validate(),
            3 => self.fourier().validate(),
            _ => self.sine.validate(),
        }
        .map_err(|e| e.to_string())
    }

    fn check_state(&self, time: f64) -> Result<(), String> {
        // The reference keeps its own copy of the instance's time (see `do_step`).
        if self.time.to_bits() != time.to_bits() {
            return Err(format!(
                "the reference's time {} s is not the instance's time {} s",
                short(self.time),
                short(time)
            ));
        }
        finite("out", &self.out)
    }

    fn start(&mut self, start_time: f64) {
        self.time = start_time;
    }

    fn update_outputs(&mut self) -> Result<(), String> {
        let r = self.sample(self.time);
        self.out = [r.q[0], r.q[1], r.dq[0], r.dq[1], r.ddq[0], r.ddq[1]];
        finite("out", &self.out).map_err(|e| format!("the reference is not finite ({e})"))
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.time = t + h;
        Ok(())
    }
}
