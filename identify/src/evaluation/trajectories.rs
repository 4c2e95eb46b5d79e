//! Reference trajectories of the evaluation classes: random Fourier series scaled to a
//! peak velocity or acceleration, and point-to-point moves with dwells at rest.

use nalgebra::Vector2;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use scara_models::{FourierSeries, Reference, ReferenceSample};

use crate::error::IdentifyError;

/// One quintic move of both joints from `from` to `to` over `[start, end]`, at rest at
/// both ends (zero velocity and acceleration), followed by a dwell until the next move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Start of the move (s).
    pub start: f64,
    /// End of the move (s).
    pub end: f64,
    /// Angles at the start (rad).
    pub from: Vector2<f64>,
    /// Angles at the end (rad).
    pub to: Vector2<f64>,
}

/// Point-to-point moves with dwells at rest: the arm holds `moves[0].from` until the first
/// move starts, each move ends at rest and the arm dwells there until the next starts.
///
/// Each move follows `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = (t − start)/(end − start)`: the
/// quintic with zero velocity and acceleration at both ends, so the reference is `C²`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointToPoint {
    /// The moves, in time order, not overlapping.
    pub moves: Vec<Move>,
}

impl PointToPoint {
    /// Random moves to targets uniform in `±limit` (rad) until `duration` (s), from rest
    /// at the origin: each move as slow as `peak_velocity` (rad/s) and `peak_acceleration`
    /// (rad/s²) on the joint that moves furthest require, at least `min_move` seconds;
    /// dwells uniform in `dwell` (s). The first dwell is at the origin.
    #[allow(clippy::too_many_arguments)]
    pub fn random(
        rng: &mut ChaCha8Rng,
        limit: [f64; 2],
        peak_velocity: f64,
        peak_acceleration: f64,
        min_move: f64,
        dwell: (f64, f64),
        duration: f64,
    ) -> Result<Self, IdentifyError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(limit.iter().all(|l| ok(*l))
            && ok(peak_velocity)
            && ok(peak_acceleration)
            && ok(min_move)
            && dwell.0 >= 0.0
            && dwell.1 >= dwell.0
            && dwell.1.is_finite()
            && ok(duration))
        {
            return Err(IdentifyError::InvalidSetting {
                name: "point-to-point".to_owned(),
                reason: "limits, peaks, move time and duration must be positive, dwells ordered"
                    .to_owned(),
            });
        }
        let mut moves = Vec::new();
        let mut at = Vector2::zeros();
        let mut t = rng.random_range(dwell.0..=dwell.1);
        while t < duration {
            let to = Vector2::new(
                rng.random_range(-limit[0]..=limit[0]),
                rng.random_range(-limit[1]..=limit[1]),
            );
            let dist = (to - at).amax();
            // Quintic peaks: velocity 1.875 Δ/T at mid-move, acceleration 10/√3 Δ/T².
            let time = (1.875 * dist / peak_velocity)
                .max((10.0 / 3f64.sqrt() * dist / peak_acceleration).sqrt())
                .max(min_move);
            moves.push(Move {
                start: t,
                end: t + time,
                from: at,
                to,
            });
            at = to;
            t += time + rng.random_range(dwell.0..=dwell.1);
        }
        Ok(Self { moves })
    }
}

impl Reference for PointToPoint {
    fn sample(&self, t: f64) -> ReferenceSample {
        // The last move that started by t (moves are sorted by start).
        let k = self.moves.partition_point(|m| m.start <= t);
        let Some(m) = k.checked_sub(1).map(|k| &self.moves[k]) else {
            return ReferenceSample {
                q: self.moves.first().map_or(Vector2::zeros(), |m| m.from),
                ..ReferenceSample::default()
            };
        };
        if t >= m.end {
            return ReferenceSample {
                q: m.to,
                ..ReferenceSample::default()
            };
        }
        let span = m.end - m.start;
        let tau = (t - m.start) / span;
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / span;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (span * span);
        let delta = m.to - m.from;
        ReferenceSample {
            q: m.from + delta * s,
            dq: delta * ds,
            ddq: delta * dds,
        }
    }
}

/// What each joint of a random Fourier excitation is scaled to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FourierPeak {
    /// Peak reference velocity (rad/s).
    Velocity(f64),
    /// Peak reference acceleration (rad/s²).
    Acceleration(f64),
}

/// Largest `|θd|`, `|θ̇d|`, `|θ̈d|` of each joint over `[0, duration]`, sampled every ms.
pub fn reference_peaks<R: Reference + ?Sized>(r: &R, duration: f64) -> [Vector2<f64>; 3] {
    let mut peaks = [Vector2::<f64>::zeros(); 3];
    let n = (duration / 1e-3).round() as usize;
    for k in 0..=n {
        let s = r.sample(k as f64 * 1e-3);
        for i in 0..2 {
            peaks[0][i] = peaks[0][i].max(s.q[i].abs());
            peaks[1][i] = peaks[1][i].max(s.dq[i].abs());
            peaks[2][i] = peaks[2][i].max(s.ddq[i].abs());
        }
    }
    peaks
}

/// A random Fourier series with `harmonics` harmonics of `base_hz` per joint, coefficients
/// uniform in `±k^(−decay)` (rad/s, before scaling) for harmonic `k`, from rest at the origin (`Σ a = 0`, offset
/// `Σ b/(kω)`), then scaled to `peak` over `duration`; then, if a joint leaves `±limit`
/// (rad), scaled down to touch it (the returned peaks say what was reached).
pub fn random_fourier(
    rng: &mut ChaCha8Rng,
    base_hz: f64,
    harmonics: usize,
    decay: f64,
    peak: FourierPeak,
    limit: [f64; 2],
    duration: f64,
) -> Result<FourierSeries, IdentifyError> {
    if !(base_hz.is_finite()
        && base_hz > 0.0
        && harmonics >= 2
        && decay.is_finite()
        && duration > 0.0)
    {
        return Err(IdentifyError::InvalidSetting {
            name: "Fourier excitation".to_owned(),
            reason: "base frequency and duration must be positive, at least 2 harmonics".to_owned(),
        });
    }
    let w = std::f64::consts::TAU * base_hz;
    let mut a: [Vec<f64>; 2] = Default::default();
    let mut b: [Vec<f64>; 2] = Default::default();
    for i in 0..2 {
        for k in 1..=harmonics {
            let scale = (k as f64).powf(-decay);
            a[i].push(rng.random_range(-scale..=scale));
            b[i].push(rng.random_range(-scale..=scale));
        }
        // Start at rest: the last sine coefficient cancels the others.
        let sum: f64 = a[i][..harmonics - 1].iter().sum();
        a[i][harmonics - 1] = -sum;
    }
    let build = |a: &[Vec<f64>; 2], b: &[Vec<f64>; 2]| {
        let offset = Vector2::from_fn(|i, _| {
            b[i].iter()
                .enumerate()
                .map(|(k, b)| b / (w * (k + 1) as f64))
                .sum()
        });
        FourierSeries {
            base_omega: w,
            offset,
            a: a.clone(),
            b: b.clone(),
        }
    };
    // Each joint scaled on its own: the series is linear in its coefficients (offset
    // included), so scaling keeps it at rest at the origin at t = 0.
    let peaks = reference_peaks(&build(&a, &b), duration);
    for i in 0..2 {
        let s = match peak {
            FourierPeak::Velocity(v) => v / peaks[1][i],
            FourierPeak::Acceleration(acc) => acc / peaks[2][i],
        };
        let s = s.min(limit[i] / peaks[0][i].max(f64::MIN_POSITIVE));
        a[i].iter_mut().chain(b[i].iter_mut()).for_each(|c| *c *= s);
    }
    let series = build(&a, &b);
    series.validate()?;
    Ok(series)
}
