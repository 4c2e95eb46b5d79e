//! What a log says about its own measurement noise: the torque noise from the
//! high-frequency part of the logged torque, the encoder resolution from the steps of the
//! logged angles, and the residual that these two alone leave after the fit's
//! preprocessing (a floor that the inverse-dynamics model error of the method comes on
//! top of, see [`super::twin`]).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::fit::FitSettings;
use crate::log::ExperimentLog;

/// The measurement noise of a log, estimated from the log alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogNoise {
    /// Standard deviation of the white part of each logged torque (N·m).
    pub torque_sigma: [f64; 2],
    /// Encoder step of each joint (rad), where the logged angles lie on a grid; `None`
    /// where they do not (exact or interpolated angles).
    pub encoder_step: [Option<f64>; 2],
}

impl LogNoise {
    /// The estimates of `log`: [`torque_sigma`] and [`encoder_step`] per joint.
    pub fn of(log: &ExperimentLog) -> Self {
        Self {
            torque_sigma: [0, 1].map(|i| torque_sigma(&log.tau[i])),
            encoder_step: [0, 1].map(|i| encoder_step(&log.q[i])),
        }
    }

    /// Encoder counts per revolution, from the finer of the two joints' steps.
    pub fn counts(&self) -> Option<u64> {
        let step = self
            .encoder_step
            .iter()
            .flatten()
            .copied()
            .fold(f64::INFINITY, f64::min);
        step.is_finite()
            .then(|| (std::f64::consts::TAU / step).round() as u64)
            .filter(|&c| c >= 2)
    }
}

/// The standard deviation (N·m) of the white part of a torque signal from its second
/// differences `d_k = τ_{k+1} − 2τ_k + τ_{k−1}`: for white noise of variance σ² they have
/// variance 6σ², and a smooth torque adds `τ̈ Δt²`, negligible at the rates of a log
/// (10 N·m/s² at 1 kHz: 1e-5 N·m). The robust scale `1.4826 · median |d|` ignores the few
/// large second differences of torque steps. What it measures is all of the torque's
/// sample-to-sample jitter: sensor noise, and the part of a controller's response to
/// encoder steps that changes from sample to sample.
pub fn torque_sigma(tau: &[f64]) -> f64 {
    if tau.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = tau
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    let mid = d.len() / 2;
    let median = *d.select_nth_unstable_by(mid, f64::total_cmp).1;
    1.4826 * median / 6f64.sqrt()
}

/// The encoder step (rad) of a logged angle: the smallest non-zero change between
/// samples, accepted if at least 99 % of all non-zero changes are whole multiples of it
/// (within 2 % of a step); `None` otherwise. Changes below `1e-9` of the angle's range
/// are taken as rounding of the file, not motion.
pub fn encoder_step(q: &[f64]) -> Option<f64> {
    let range = q.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-3);
    let changes: Vec<f64> = q
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 1e-9 * range)
        .collect();
    let step = changes.iter().copied().fold(f64::INFINITY, f64::min);
    if !step.is_finite() || changes.len() < 10 {
        return None;
    }
    let on_grid = changes
        .iter()
        .filter(|d| {
            let m = *d / step;
            (m - m.round()).abs() < 0.02
        })
        .count();
    (on_grid as f64 >= 0.99 * changes.len() as f64).then_some(step)
}

/// `√(Σ h_k²)` for `h` the impulse response of the fit's torque preprocessing under
/// `settings` for a log sampled every `dt` seconds: the zero-order-hold average where
/// set ([`FitSettings::hold_weights`]), then the zero-phase
/// parallel filter `torque_filter`. White torque noise of σ leaves `σ` times this.
pub fn torque_chain_gain(torque_filter: &LowPass, settings: &FitSettings, dt: f64) -> f64 {
    // Long enough that the response has died out well inside: 20 edge lengths.
    let n = 20 * torque_filter.edge_samples() + 1;
    let mid = n / 2;
    let mut x = vec![0.0; n];
    let (w_prev, w_now) = settings.hold_weights(dt);
    x[mid] = w_now;
    x[mid + 1] = w_prev;
    let h = torque_filter.filtfilt(&x);
    h.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The filtered-torque residual RMS (N·m) that the noise of a log alone leaves after the
/// fit's preprocessing, per joint: the torque noise `σ` through the half-sample hold
/// average and the parallel filter, `σ √(Σ h_k²)`, and the encoder's quantisation (a
/// uniform error of one step, independent from sample to sample) through the position
/// filter, two differences and the parallel filter, times the inertia `inertia[i]`
/// (kg·m²) that turns an acceleration error into a torque error; the two added in
/// quadrature. The quantisation part is computed on a seeded random sequence of 20 000
/// samples.
pub fn noise_floor(
    noise: &LogNoise,
    rate: f64,
    inertia: [f64; 2],
    settings: &FitSettings,
) -> Result<[f64; 2], IdentifyError> {
    let torque_filter = LowPass::butterworth(settings.filter_order, settings.torque_cutoff, rate)?;
    let position_filter =
        LowPass::butterworth(settings.filter_order, settings.position_cutoff, rate)?;
    let torque_gain = torque_chain_gain(&torque_filter, settings, 1.0 / rate);
    // Acceleration noise per unit of encoder step.
    let len = 20_000.max(8 * torque_filter.edge_samples());
    let mut rng = ChaCha8Rng::seed_from_u64(0x5ca7a);
    let e: Vec<f64> = (0..len).map(|_| rng.random_range(-0.5..0.5)).collect();
    let dt = 1.0 / rate;
    let smooth = position_filter.filtfilt(&e);
    let acceleration = derivative(&derivative(&smooth, dt), dt);
    let filtered = torque_filter.filtfilt(&acceleration);
    let edge = torque_filter
        .edge_samples()
        .max(position_filter.edge_samples());
    let inner = &filtered[edge.min(len / 4)..len - edge.min(len / 4)];
    let per_step = (inner.iter().map(|v| v * v).sum::<f64>() / inner.len() as f64).sqrt();
    Ok([0, 1].map(|i| {
        let t = noise.torque_sigma[i] * torque_gain;
        let q = noise.encoder_step[i].map_or(0.0, |s| s * per_step * inertia[i]);
        (t * t + q * q).sqrt()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn torque_noise_is_read_from_second_differences_under_a_smooth_torque() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let normal = Normal::new(0.0, 0.005).unwrap();
        let tau: Vec<f64> = (0..20_000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                1.5 * (0.7 * t).sin() + 0.4 * (3.1 * t).cos() + normal.sample(&mut rng)
            })
            .collect();
        let s = torque_sigma(&tau);
        assert!((s - 0.005).abs() < 0.0003, "{s}");
        assert_eq!(torque_sigma(&[1.0, 2.0]), 0.0);
    }

    #[test]
    fn the_encoder_step_is_found_on_a_grid_and_not_without_one() {
        let step = std::f64::consts::TAU / 4096.0;
        let q: Vec<f64> = (0..5000)
            .map(|k| ((0.3 * (k as f64 * 1e-3).sin()) / step).round() * step)
            .collect();
        let found = encoder_step(&q).unwrap();
        assert!((found / step - 1.0).abs() < 1e-9, "{found} vs {step}");
        let exact: Vec<f64> = (0..5000).map(|k| 0.3 * (k as f64 * 1e-3).sin()).collect();
        assert_eq!(encoder_step(&exact), None);
        let noise = LogNoise {
            torque_sigma: [0.0; 2],
            encoder_step: [Some(found), None],
        };
        assert_eq!(noise.counts(), Some(4096));
    }

    #[test]
    fn the_floor_grows_with_torque_noise_and_encoder_step() {
        let settings = FitSettings::default();
        let quiet = LogNoise {
            torque_sigma: [0.001, 0.001],
            encoder_step: [None, None],
        };
        let loud = LogNoise {
            torque_sigma: [0.01, 0.001],
            encoder_step: [None, Some(1e-3)],
        };
        let a = noise_floor(&quiet, 1000.0, [1.0, 0.5], &settings).unwrap();
        let b = noise_floor(&loud, 1000.0, [1.0, 0.5], &settings).unwrap();
        // White noise through the hold average and an 8 Hz filter at 1 kHz: about an
        // eighth of σ.
        assert!(a[0] > 0.05 * 0.001 && a[0] < 0.2 * 0.001, "{a:?}");
        assert!((b[0] / a[0] - 10.0).abs() < 1e-9);
        assert!(b[1] > a[1]);
    }
}
