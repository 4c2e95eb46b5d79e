//! The logs made ready for simulation and cut into windows: each log's angles, torques and
//! estimated states, the plant advanced over one sample period under the held torques, and
//! the window boundaries placed where a window starts best.

use nalgebra::Vector2;
use scara_models::sim::integrate;
use scara_models::{Plant, State};

use super::ShootingSettings;
use crate::error::IdentifyError;
use crate::filter::{derivative, LowPass};
use crate::log::ExperimentLog;
use crate::params::Estimate;

/// Shortest drive control period, in steps of the simulation: each drive update is at
/// least one step, so this bounds the simulation's work at four times that of holding
/// each logged torque over its sample period.
const MIN_PERIOD_IN_STEPS: f64 = 0.25;
/// A log ready for simulation: its angles, the torque it was driven with, and the state
/// estimated at each sample.
pub(super) struct ShotLog {
    /// Logged angles per sample (rad).
    pub(super) q: Vec<[f64; 2]>,
    /// Logged torques per sample (N·m).
    tau: Vec<[f64; 2]>,
    /// Hold periods per sample period (1 unless the drive's updates are interpolated).
    holds: usize,
    /// RK4 steps per hold period, and their length (s).
    steps: usize,
    h: f64,
    /// Estimated state at each sample: filtered angle, velocity, filtered acceleration.
    pub(super) state: Vec<State>,
}

impl ShotLog {
    pub(super) fn new(
        log: &ExperimentLog,
        settings: &ShootingSettings,
        position_cutoff: f64,
        filter_order: usize,
    ) -> Result<Self, IdentifyError> {
        let dt = log.sample_period();
        let n = log.len();
        let holds = match settings.control_period {
            Some(tc) if dt / tc >= 1.5 => {
                let m = (dt / tc).round();
                if tc < MIN_PERIOD_IN_STEPS * settings.max_step {
                    return Err(IdentifyError::setting(
                        "control period",
                        format!(
                            "{tc} s is shorter than {MIN_PERIOD_IN_STEPS} of the simulation's \
                             step {} s: leave it out for a drive that fast (each logged torque \
                             is then held over its sample period)",
                            settings.max_step
                        ),
                    ));
                }
                if ((dt / tc) - m).abs() > 1e-6 * m {
                    return Err(IdentifyError::setting(
                        "control period",
                        format!(
                            "{tc} s does not divide the sample period {dt} s of {}",
                            log.file
                        ),
                    ));
                }
                m as usize
            }
            _ => 1,
        };
        let hold = dt / holds as f64;
        let steps = (hold / settings.max_step).ceil().max(1.0) as usize;
        // The state estimate as the separable fit's preparation makes it: angles low-passed
        // forwards and backwards, differentiated (or the logged velocities low-passed), the
        // acceleration through the plant's causal first-order filter.
        let filter = LowPass::butterworth(filter_order, position_cutoff, 1.0 / dt)?;
        let q_f = [0, 1].map(|i| filter.filtfilt(&log.q[i]));
        let v = [0, 1].map(|i| match &log.dq {
            Some(dq) => filter.filtfilt(&dq[i]),
            None => derivative(&q_f[i], dt),
        });
        let a = [0, 1].map(|i| derivative(&v[i], dt));
        let alpha = 1.0 - (-dt / settings.accel_filter_tau).exp();
        let mut af = [a[0][0], a[1][0]];
        let mut state = Vec::with_capacity(n);
        for k in 0..n {
            for i in 0..2 {
                af[i] += alpha * (a[i][k] - af[i]);
            }
            state.push(State::from([
                q_f[0][k], q_f[1][k], v[0][k], v[1][k], af[0], af[1],
            ]));
        }
        Ok(Self {
            q: (0..n).map(|k| [log.q[0][k], log.q[1][k]]).collect(),
            tau: (0..n).map(|k| [log.tau[0][k], log.tau[1][k]]).collect(),
            holds,
            steps,
            h: hold / steps as f64,
            state,
        })
    }

    /// How badly a window would start at sample `k`: the largest over the joints of the
    /// Gaussian reversal term's activity `exp(−(v/v_i)²)`, `v_i = |a| ωs (d + c)` (at the
    /// parameters `ws, d, c`), times the size of the acceleration's sign
    /// `1 − exp(−(a/ε_a)²)`. Near a reversal that the arm is leaving the law
    /// over-compensates and the filtered velocity and acceleration are poorest: a window
    /// started there diverges from an initial state a little wrong. At rest (no
    /// acceleration) and in motion (`|v| ≫ v_i`) it is near 0.
    fn start_badness(&self, k: usize, ws: f64, dc: f64) -> f64 {
        let x = &self.state[k];
        (0..2)
            .map(|i| {
                let (v, a) = (x[2 + i], x[4 + i]);
                let vi = a.abs() * ws * dc;
                let g = if vi > 0.0 {
                    (-(v / vi).powi(2)).exp()
                } else {
                    0.0
                };
                g * (1.0 - (-(a / ACCEL_SIGN_SCALE).powi(2)).exp())
            })
            .fold(0.0, f64::max)
    }

    /// The state one sample period after `x` at sample `k`, under the torques held from
    /// sample `k` (interpolated towards sample `k + 1` where the drive updated between),
    /// plus `d0` (and `d1` towards `k + 1`).
    #[inline]
    pub(super) fn advance(
        &self,
        plant: &Plant,
        x: &State,
        k: usize,
        d0: [f64; 2],
        d1: [f64; 2],
    ) -> State {
        let t0 = self.tau[k];
        let t1 = self.tau[(k + 1).min(self.tau.len() - 1)];
        let (a, b) = (
            [t0[0] + d0[0], t0[1] + d0[1]],
            [t1[0] + d1[0], t1[1] + d1[1]],
        );
        let mut x = *x;
        for j in 0..self.holds {
            let s = j as f64 / self.holds as f64;
            let tau = Vector2::new(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]));
            x = integrate(plant, 0.0, &x, &tau, self.h, self.steps);
        }
        x
    }
}

/// Half-width of the ramp of the acceleration's sign in the model crate's default sign
/// function (rad/s²).
const ACCEL_SIGN_SCALE: f64 = scara_models::friction::DEFAULT_ACCEL_EPSILON;

/// One window: its samples.
#[derive(Debug, Clone)]
pub(super) struct Window {
    pub(super) log: usize,
    /// First sample.
    pub(super) start: usize,
    /// Samples, the first included.
    pub(super) len: usize,
}

/// The windows of the logs: consecutive, about `settings.window` long, each boundary
/// moved within a quarter window of its nominal place to the sample where a window
/// starts best ([`ShotLog::start_badness`] at the separable estimate's `ωs, d, c`).
pub(super) fn cut_windows(
    logs: &[ShotLog],
    edges: &[usize],
    dts: &[f64],
    settings: &ShootingSettings,
    start: &Estimate,
) -> Vec<Window> {
    let [ws, d, c, _] = start.nonlinear.to_array();
    let dc = d.abs() + c.abs();
    let mut windows = Vec::new();
    for (l, log) in logs.iter().enumerate() {
        let len = ((settings.window / dts[l]).round() as usize).max(4);
        let quarter = len / 4;
        let end = log.q.len() - edges[l];
        let best = |from: usize, to: usize, nominal: usize| -> usize {
            (from..to.max(from + 1))
                .min_by(|&a, &b| {
                    let (ba, bb) = (log.start_badness(a, ws, dc), log.start_badness(b, ws, dc));
                    ba.total_cmp(&bb)
                        .then(a.abs_diff(nominal).cmp(&b.abs_diff(nominal)))
                })
                .expect("a non-empty range")
        };
        let mut k = best(edges[l], edges[l] + quarter, edges[l]);
        while k + len + quarter < end {
            let nominal = k + len;
            let next = best(nominal - quarter, nominal + quarter + 1, nominal);
            windows.push(Window {
                log: l,
                start: k,
                len: next - k,
            });
            k = next;
        }
        // The rest, at least half a window, is a window of its own.
        if end - k >= len / 2 {
            windows.push(Window {
                log: l,
                start: k,
                len: end - k,
            });
        }
    }
    windows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drive_period_is_refused_where_it_does_not_divide_the_samples_or_is_too_short() {
        let n = 2000;
        let log = ExperimentLog {
            file: "log.csv".into(),
            time: (0..n).map(|k| k as f64 * 1e-3).collect(),
            q: [
                (0..n).map(|k| (k as f64 * 1e-3).sin()).collect(),
                (0..n).map(|k| (k as f64 * 2e-3).cos()).collect(),
            ],
            dq: None,
            tau: [vec![0.1; n], vec![-0.1; n]],
            reference: None,
            reversals: [1, 1],
        };
        let with = |tc: Option<f64>| ShootingSettings {
            control_period: tc,
            ..ShootingSettings::default()
        };
        assert!(ShotLog::new(&log, &with(None), 25.0, 4).is_ok());
        // A 2 kHz drive logged at 1 kHz: two updates per sample.
        assert_eq!(
            ShotLog::new(&log, &with(Some(5e-4)), 25.0, 4)
                .unwrap()
                .holds,
            2
        );
        for (tc, why) in [(3e-4, "does not divide"), (1e-6, "shorter than")] {
            let e = ShotLog::new(&log, &with(Some(tc)), 25.0, 4)
                .err()
                .expect("refused");
            assert!(e.to_string().contains(why), "{tc}: {e}");
        }
    }
}
