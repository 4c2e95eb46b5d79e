//! A simulated twin of a log: the same motion and the same kind of record, written by the
//! model crate's plant with the fitted parameters, so that the method's own error on a
//! log like this one can be measured where the truth is known (a parametric bootstrap).
//!
//! The twin cannot rerun the experiment: the controller that wrote the log is unknown to
//! the fit. It drives the plant with the logged torque itself, low-passed at the position
//! filter's cut-off (the motion's bandwidth), plus a PD correction with the paper's PID
//! gains towards the logged angles (low-passed the same way, with their derivatives),
//! which keeps the plant on the logged path where the fitted model and the logged torque
//! disagree. Where the fitted model is right, the correction is small and the twin's
//! motion is the log's: the same reversals, the same dwells, the same accelerations. It
//! runs at the log's rate (control period = log period, the torque held over it), sees
//! its angles through an encoder of the resolution found in the log, and records them as
//! the log did, with white torque noise of the standard deviation found in the log.
//!
//! What the twin measures is the method's error **under its own model**: differentiation
//! of quantised angles, friction steps that no filtered acceleration follows, the
//! parallel filter, the search. It cannot see what the model lacks; that is what the
//! comparisons of the real log's residual with the twin's are for ([`super`]).

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use scara_models::{
    simulate, state, ControlInput, Controller, MassUncertainty, Plant, Reference, ReferenceSample,
    RobotParams, StepSettings,
};

use super::noise::LogNoise;
use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::log::{ExperimentLog, LogOptions};

/// Proportional gains of the twin's path correction (N·m/rad): the paper's PID.
const KP: [f64; 2] = [120.0, 95.0];
/// Derivative gains of the twin's path correction (N·m·s/rad): the paper's PID.
const KD: [f64; 2] = [20.0, 22.0];
/// Longest RK4 step of the twin's plant (s): the model crate's default.
const RK4_STEP: f64 = 1e-4;

/// How the twin drives its plant along the logged path: the stiffness of its path
/// correction and the bandwidth of its feedforward. The defaults (the paper's PID gains,
/// the feedforward low-passed at the position filter's cut-off) make a twin whose loop is
/// as stiff as the paper's PID, the experiment of `scara synth`; a log written under a
/// softer or a model-based loop moves differently near reversals and dwells, and a twin
/// driven otherwise can follow it better (identify/BENCHMARKS.md, "The twin's drive").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwinDrive {
    /// Factor on the path correction's gains (the paper's PID gains); positive, at most 10.
    pub gain_scale: f64,
    /// Cut-off of the feedforward torque's low-pass as a multiple of the position filter's
    /// (kept below 0.45 of the log's sample rate); at least 1.
    pub feedforward_cutoff: f64,
}

impl Default for TwinDrive {
    fn default() -> Self {
        Self {
            gain_scale: 1.0,
            feedforward_cutoff: 1.0,
        }
    }
}

impl TwinDrive {
    /// A fifth of the paper PID's stiffness and the feedforward low-passed at four times
    /// the position filter's cut-off: a twin that follows logs of softer and of
    /// model-based loops better than the default does, and logs of the paper's PID worse
    /// (identify/BENCHMARKS.md, "The twin's drive"). The checks drive a third twin so
    /// ([`super::CheckSettings::drive_spread`]) to see how much the method's error on a
    /// log depends on the loop that wrote it.
    pub const SOFT: TwinDrive = TwinDrive {
        gain_scale: 0.2,
        feedforward_cutoff: 4.0,
    };

    /// Check both factors.
    pub fn validate(&self) -> Result<(), IdentifyError> {
        if !(self.gain_scale.is_finite() && self.gain_scale > 0.0 && self.gain_scale <= 10.0) {
            return Err(IdentifyError::setting(
                "twin gain scale",
                format!("{} must be positive and at most 10", self.gain_scale),
            ));
        }
        if !(self.feedforward_cutoff.is_finite() && self.feedforward_cutoff >= 1.0) {
            return Err(IdentifyError::setting(
                "twin feedforward cut-off",
                format!("{} must be at least 1", self.feedforward_cutoff),
            ));
        }
        Ok(())
    }
}

/// The logged path, low-passed, as a reference: angle, velocity and acceleration at each
/// log sample.
struct LoggedPath {
    dt: f64,
    q: [Vec<f64>; 2],
    dq: [Vec<f64>; 2],
    ddq: [Vec<f64>; 2],
}

impl Reference for LoggedPath {
    /// Linear interpolation between the logged samples (the twin's drive may run
    /// faster than the log).
    fn sample(&self, t: f64) -> ReferenceSample {
        let last = self.q[0].len() - 1;
        let f = (t / self.dt).max(0.0);
        // A time within a rounding error of a sample is that sample.
        let near = f.round();
        let f = if (f - near).abs() < 1e-9 { near } else { f };
        let k0 = (f.floor() as usize).min(last);
        let k1 = (k0 + 1).min(last);
        let w = (f - k0 as f64).clamp(0.0, 1.0);
        let at = |v: &[Vec<f64>; 2]| {
            Vector2::new(
                (1.0 - w) * v[0][k0] + w * v[0][k1],
                (1.0 - w) * v[1][k0] + w * v[1][k1],
            )
        };
        ReferenceSample {
            q: at(&self.q),
            dq: at(&self.dq),
            ddq: at(&self.ddq),
        }
    }
}

/// The logged torque (low-passed) as feedforward, plus a PD correction towards the
/// logged path, on angles seen through the log's encoder.
struct Replay<'a> {
    torque: &'a [Vec<f64>; 2],
    step: Option<f64>,
    /// Factor on [`KP`] and [`KD`].
    gain_scale: f64,
    /// Control periods per log sample: the torque between two logged samples is
    /// interpolated linearly.
    per_sample: usize,
    k: usize,
}

impl Controller for Replay<'_> {
    fn torque(&self, x: &ControlInput) -> Vector2<f64> {
        let last = self.torque[0].len() - 1;
        let k0 = (self.k / self.per_sample).min(last);
        let k1 = (k0 + 1).min(last);
        let frac = (self.k % self.per_sample) as f64 / self.per_sample as f64;
        let seen = |q: f64| match self.step {
            Some(s) => (q / s).round() * s,
            None => q,
        };
        Vector2::from_fn(|i, _| {
            let e = seen(x.q[i]) - x.reference.q[i];
            let de = x.dq[i] - x.reference.dq[i];
            let t = &self.torque[i];
            let g = self.gain_scale;
            (1.0 - frac) * t[k0] + frac * t[k1] - g * KP[i] * e - g * KD[i] * de
        })
    }

    fn advance(&mut self, _x: &ControlInput, _dt: f64) {
        self.k += 1;
    }

    fn reset(&mut self) {
        self.k = 0;
    }
}

/// The number of drive periods of `drive_period` (s) in a log sample of `dt` (s): 1 unless
/// the drive is faster than the log by a whole factor.
fn drive_steps_per_sample(dt: f64, drive_period: Option<f64>) -> usize {
    match drive_period {
        Some(h) if h < dt => {
            let m = (dt / h).round();
            if m >= 2.0 && (m * h - dt).abs() <= 1e-9 * dt {
                m as usize
            } else {
                1
            }
        }
        _ => 1,
    }
}

/// The twin of `log` for the robot `fitted` (CAD geometry with the fitted values, and the
/// fitted Gaussian form), with the log's `noise`; `cutoff` is the position filter's (Hz),
/// `seed` that of the twin's torque noise. With a `drive_period` that divides the log's
/// sample period, the twin's drive runs at it (the torque between logged samples
/// interpolated) and the log records every few of its periods, as the experiment's did;
/// `drive` sets the correction's stiffness and the feedforward's bandwidth. The twin is
/// named after the log.
pub fn twin_log(
    log: &ExperimentLog,
    fitted: &RobotParams,
    noise: &LogNoise,
    cutoff: f64,
    drive_period: Option<f64>,
    drive: &TwinDrive,
    seed: u64,
) -> Result<ExperimentLog, IdentifyError> {
    drive.validate()?;
    let n = log.len();
    let dt = log.sample_period();
    let filter = LowPass::butterworth(4, cutoff, 1.0 / dt)?;
    let smooth = |v: &Vec<f64>| filter.filtfilt(v);
    let q = [smooth(&log.q[0]), smooth(&log.q[1])];
    let dq = [derivative(&q[0], dt), derivative(&q[1], dt)];
    let ddq = [derivative(&dq[0], dt), derivative(&dq[1], dt)];
    let path = LoggedPath { dt, q, dq, ddq };
    // The feedforward's low-pass: the position filter, or a wider one.
    let wide;
    let feedforward = if drive.feedforward_cutoff == 1.0 {
        &filter
    } else {
        wide = LowPass::butterworth(
            4,
            (cutoff * drive.feedforward_cutoff).min(0.45 / dt),
            1.0 / dt,
        )?;
        &wide
    };
    let torque = [
        feedforward.filtfilt(&log.tau[0]),
        feedforward.filtfilt(&log.tau[1]),
    ];
    let step = noise.counts().map(|c| std::f64::consts::TAU / c as f64);
    let per_sample = drive_steps_per_sample(dt, drive_period);
    let mut controller = Replay {
        torque: &torque,
        step,
        gain_scale: drive.gain_scale,
        per_sample,
        k: 0,
    };
    let plant = Plant {
        robot: *fitted,
        uncertainty: MassUncertainty::NONE,
        payload: 0.0,
        ..Plant::default()
    };
    let control_period = dt / per_sample as f64;
    let substeps = (control_period / RK4_STEP).ceil().max(1.0);
    let steps = StepSettings {
        control_period,
        substep: control_period / substeps,
    };
    let start = path.sample(0.0);
    let run = simulate(
        &plant,
        &mut controller,
        &path,
        steps,
        state(start.q, start.dq),
        (n - 1) as f64 * dt,
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = noise
        .torque_sigma
        .map(|s| Normal::new(0.0, s.max(f64::MIN_POSITIVE)).expect("a positive deviation"));
    let mut out = ExperimentLog {
        file: format!("twin of {}", log.file),
        time: log.time.clone(),
        q: [Vec::with_capacity(n), Vec::with_capacity(n)],
        dq: None,
        tau: [Vec::with_capacity(n), Vec::with_capacity(n)],
        reference: None,
        reversals: [0, 0],
    };
    for s in run.samples.iter().step_by(per_sample).take(n) {
        for i in 0..2 {
            let q = match step {
                Some(st) => (s.x[i] / st).round() * st,
                None => s.x[i],
            };
            out.q[i].push(q);
            let e = if noise.torque_sigma[i] > 0.0 {
                normal[i].sample(&mut rng)
            } else {
                0.0
            };
            out.tau[i].push(s.tau[i] + e);
        }
    }
    if out.q[0].len() != n {
        return Err(IdentifyError::setting(
            "twin",
            format!("{} samples simulated of {n}", out.q[0].len()),
        ));
    }
    let name = out.file.clone();
    Ok(out.slice(0..n, &name, &LogOptions::default()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{demo_truth, standard_excitation, synthesize, SynthSettings};

    #[test]
    fn the_twin_of_a_log_at_the_truth_follows_its_path_and_torque() {
        let settings = SynthSettings {
            duration: 6.0,
            ..SynthSettings::default()
        };
        let log = synthesize(&settings, &standard_excitation(0), "t.csv").unwrap();
        let noise = LogNoise::of(&log);
        assert_eq!(noise.counts(), Some(1 << 17));
        let twin = twin_log(
            &log,
            &demo_truth(),
            &noise,
            25.0,
            None,
            &TwinDrive::default(),
            1,
        )
        .unwrap();
        assert_eq!(twin.len(), log.len());
        assert_eq!(twin.time, log.time);
        let rms = |a: &[f64], b: &[f64]| {
            (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
        };
        for i in 0..2 {
            // On the path to within a few encoder steps, the torque to within its noise
            // and the friction steps that the low-passed feedforward smooths.
            let dq = rms(&twin.q[i], &log.q[i]);
            let dt = rms(&twin.tau[i], &log.tau[i]);
            assert!(dq < 2e-3, "joint {i}: {dq} rad");
            assert!(dt < 0.1, "joint {i}: {dt} N·m");
            assert!(twin.reversals[i] > 0);
        }
    }

    #[test]
    fn a_softer_drive_leaves_the_path_further_and_bad_drives_are_refused() {
        let settings = SynthSettings {
            duration: 4.0,
            ..SynthSettings::default()
        };
        let log = synthesize(&settings, &standard_excitation(1), "t.csv").unwrap();
        let noise = LogNoise::of(&log);
        let mut wrong = demo_truth();
        wrong.friction.fs1 *= 1.3;
        wrong.friction.fs2 *= 1.3;
        let deviation = |drive: TwinDrive| {
            let twin = twin_log(&log, &wrong, &noise, 25.0, None, &drive, 1).unwrap();
            (0..twin.len())
                .map(|k| (twin.q[0][k] - log.q[0][k]).abs())
                .fold(0.0_f64, f64::max)
        };
        let stiff = deviation(TwinDrive::default());
        let soft = deviation(TwinDrive::SOFT);
        // A fifth of the stiffness lets the wrong robot stray further from the path.
        assert!(soft > 2.0 * stiff, "{soft} against {stiff}");
        for drive in [
            TwinDrive {
                gain_scale: 0.0,
                ..TwinDrive::default()
            },
            TwinDrive {
                gain_scale: f64::NAN,
                ..TwinDrive::default()
            },
            TwinDrive {
                feedforward_cutoff: 0.5,
                ..TwinDrive::default()
            },
        ] {
            let e = twin_log(&log, &wrong, &noise, 25.0, None, &drive, 1).unwrap_err();
            assert!(e.to_string().contains("twin"), "{e}");
        }
    }
}
