//! Synthetic experiments: closed-loop runs of the model crate's plant with known true
//! parameters, logged as a real arm would log them (quantised encoders, noisy torques), in
//! the input format of identification.

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use scara_models::{
    simulate, state, ControlInput, ControlLaw, ControlLawKind, Controller, FourierSeries,
    FrictionParams, MassUncertainty, NominalModel, Plant, Reference, RobotParams, StepSettings,
};

use crate::error::IdentifyError;
use crate::log::ExperimentLog;

/// A built-in "real" robot that differs from the paper's nominal one, for demos and tests:
/// masses and every friction parameter moved by 10–30 %.
pub fn demo_truth() -> RobotParams {
    RobotParams {
        m1: 0.62,
        m2: 0.58,
        m4: 3.35,
        friction: FrictionParams {
            fc1: 0.28,
            fc2: 0.50,
            fs1: 0.46,
            fs2: 0.70,
            fv1: 0.05,
            fv2: 0.024,
            ws: 0.05,
            d: 1.35,
            c: 2.4,
            l: 0.25,
            ..FrictionParams::default()
        },
        ..RobotParams::default()
    }
}

/// How a synthetic experiment is run and logged.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSettings {
    /// Length of the log (s).
    pub duration: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// The true robot (its masses are constant: no `Δm(t)`, no payload).
    pub truth: RobotParams,
    /// Standard deviation of the Gaussian noise added to each logged torque (N·m).
    pub torque_noise: f64,
    /// Encoder resolution in counts per revolution; `None` logs exact angles.
    pub encoder_counts: Option<u64>,
    /// The controller closing the loop, with the paper's gains and the paper's nominal
    /// robot as its model.
    pub controller: ControlLawKind,
    /// Control period and integration step.
    pub steps: StepSettings,
}

impl Default for SynthSettings {
    fn default() -> Self {
        Self {
            duration: 20.0,
            seed: 1,
            truth: demo_truth(),
            torque_noise: 0.005,
            encoder_counts: Some(1 << 17),
            controller: ControlLawKind::Pid,
            steps: StepSettings::default(),
        }
    }
}

/// A controller that sees angles through an encoder of `counts` per revolution, as a
/// drive does. (Velocities are passed on as they are: the drive's estimate is not
/// modelled.)
struct Encoded<'a, C: Controller> {
    inner: &'a mut C,
    counts: Option<u64>,
}

fn quantise(q: f64, counts: Option<u64>) -> f64 {
    match counts {
        Some(n) => {
            let step = 2.0 * std::f64::consts::PI / n as f64;
            (q / step).round() * step
        }
        None => q,
    }
}

impl<C: Controller> Encoded<'_, C> {
    fn seen(&self, x: &ControlInput) -> ControlInput {
        ControlInput {
            q: x.q.map(|q| quantise(q, self.counts)),
            ..*x
        }
    }
}

impl<C: Controller> Controller for Encoded<'_, C> {
    fn torque(&self, x: &ControlInput) -> Vector2<f64> {
        self.inner.torque(&self.seen(x))
    }
    fn advance(&mut self, x: &ControlInput, dt: f64) {
        let seen = self.seen(x);
        self.inner.advance(&seen, dt);
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// Run the closed loop on `reference` and log it. The log's `qd1, qd2` columns hold the
/// reference; its torques are the applied torques plus noise (measurement noise only: the
/// plant feels the clean torque).
pub fn synthesize<R: Reference>(
    settings: &SynthSettings,
    reference: &R,
    name: &str,
) -> Result<ExperimentLog, IdentifyError> {
    if !(settings.torque_noise.is_finite() && settings.torque_noise >= 0.0) {
        return Err(IdentifyError::setting(
            "torque noise",
            "must be zero or positive",
        ));
    }
    if settings.encoder_counts == Some(0) {
        return Err(IdentifyError::setting("encoder counts", "must be positive"));
    }
    let plant = Plant {
        robot: settings.truth,
        uncertainty: MassUncertainty::NONE,
        payload: 0.0,
        ..Plant::default()
    };
    let mut law = ControlLaw::paper(settings.controller, NominalModel::default());
    let mut controller = Encoded {
        inner: &mut law,
        counts: settings.encoder_counts,
    };
    let r0 = reference.sample(0.0);
    let run = simulate(
        &plant,
        &mut controller,
        reference,
        settings.steps,
        state(r0.q, r0.dq),
        settings.duration,
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let noise = Normal::new(0.0, settings.torque_noise.max(f64::MIN_POSITIVE))
        .map_err(|e| IdentifyError::setting("torque noise", e.to_string()))?;
    let mut draw = || {
        if settings.torque_noise > 0.0 {
            noise.sample(&mut rng)
        } else {
            0.0
        }
    };
    let n = run.samples.len();
    let mut log = ExperimentLog {
        file: name.to_owned(),
        time: Vec::with_capacity(n),
        q: [Vec::with_capacity(n), Vec::with_capacity(n)],
        dq: None,
        tau: [Vec::with_capacity(n), Vec::with_capacity(n)],
        reference: Some([Vec::with_capacity(n), Vec::with_capacity(n)]),
        reversals: [0, 0],
    };
    for s in &run.samples {
        log.time.push(s.t);
        for i in 0..2 {
            log.q[i].push(quantise(s.x[i], settings.encoder_counts));
            log.tau[i].push(s.tau[i] + draw());
            if let Some(r) = log.reference.as_mut() {
                r[i].push(s.input.reference.q[i]);
            }
        }
    }
    Ok(log)
}

/// A fixed, reasonably exciting Fourier series (0.1 Hz base, five harmonics) for tests
/// and quick runs that do not want to wait for a design.
pub fn standard_excitation(variant: u64) -> FourierSeries {
    let w = 2.0 * std::f64::consts::PI * 0.1;
    let mut a = [
        vec![0.35, -0.2, 0.25, 0.15, -0.1],
        vec![-0.3, 0.35, 0.2, -0.25, 0.15],
    ];
    let b = [
        vec![0.2, 0.3, -0.15, 0.1, 0.12],
        vec![0.25, -0.1, 0.3, 0.15, -0.2],
    ];
    if variant % 2 == 1 {
        a.swap(0, 1);
    }
    let mut series = FourierSeries {
        base_omega: w,
        offset: Vector2::zeros(),
        a,
        b,
    };
    // Start at rest at the origin: Σ a = 0, offset = Σ b/(kω).
    for i in 0..2 {
        let sum: f64 = series.a[i][..4].iter().sum();
        series.a[i][4] = -sum;
        series.offset[i] = series.b[i]
            .iter()
            .enumerate()
            .map(|(k, b)| b / (w * (k + 1) as f64))
            .sum();
    }
    series
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_has_the_encoder_step() {
        let step = 2.0 * std::f64::consts::PI / 4096.0;
        let q = quantise(0.123456, Some(4096));
        assert!((q / step - (q / step).round()).abs() < 1e-9);
        assert!((q - 0.123456).abs() <= 0.5 * step);
        assert_eq!(quantise(0.3, None), 0.3);
    }

    #[test]
    fn synthetic_log_is_valid_input_and_tracks_the_reference() {
        let settings = SynthSettings {
            duration: 3.0,
            ..SynthSettings::default()
        };
        let series = standard_excitation(0);
        let r0 = series.sample(0.0);
        assert!(r0.q.norm() < 1e-12 && r0.dq.norm() < 1e-12);
        let log = synthesize(&settings, &series, "synth.csv").unwrap();
        assert_eq!(log.len(), 3001);
        let mut buf = Vec::new();
        log.write_csv(&mut buf).unwrap();
        let options = crate::log::LogOptions::default();
        let back = ExperimentLog::from_reader(buf.as_slice(), "synth.csv", &options).unwrap();
        assert!(back.reversals[0] >= 1 && back.reversals[1] >= 1);
        let r = back.reference.as_ref().unwrap();
        let worst = (0..back.len())
            .map(|k| (back.q[0][k] - r[0][k]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "PID tracks within 0.05 rad: {worst}");
        // Noise is there but small, and reproducible from the seed.
        let again = synthesize(&settings, &series, "synth.csv").unwrap();
        assert_eq!(again.tau, log.tau);
        let clean = synthesize(
            &SynthSettings {
                torque_noise: 0.0,
                encoder_counts: None,
                ..settings.clone()
            },
            &series,
            "clean.csv",
        )
        .unwrap();
        let diff: Vec<f64> = (0..log.len())
            .map(|k| log.tau[0][k] - clean.tau[0][k])
            .collect();
        let sd = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
        assert!(
            sd > 0.003 && sd < 0.2,
            "torque differs by noise and encoder effects: {sd}"
        );
    }
}
