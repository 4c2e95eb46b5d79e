//! A constant torque offset per joint (`--offset`, issue 8 item 4): a torque sensor or a
//! current measurement with a bias, which the friction law would otherwise absorb (into
//! `fc` and `fs`, whose columns are odd in the velocity, and into the masses through the
//! mean of the accelerations).
//!
//! The offset `o` enters the model as one more linear column per joint (a constant), free
//! of any bound: `τ_logged = τ_model + o`. It is fitted by alternation with the separable
//! fit: fit the logs with `o` taken off their torques, move `o` by the weighted mean of the
//! fit's residual (a secant step from the second round on), and repeat until the mean is
//! zero to a hundredth of its standard error. For fixed nonlinear parameters the cost is convex in the linear parameters and
//! `o` together and each step lowers it (block coordinate descent), so the fixed point is
//! the joint optimum; each step fits everything else again. The parallel filter and the
//! half-sample hold average pass a constant unchanged, so shifting the logged torque by
//! `o` shifts the fitted torque by `o` exactly.
//!
//! The standard error is that of the weighted mean residual from block means
//! ([`crate::Dataset::residual_mean`]) with the other parameters held at their estimates:
//! it leaves out the offset's correlation with them, small for a motion that goes back
//! and forth (the Coulomb column `sgn v` and the accelerations average to about zero) and
//! larger for a motion that favours one direction.

use scara_models::RobotParams;

use crate::dataset::Dataset;
use crate::error::IdentifyError;
use crate::fit::{fit_with_progress, FitSettings, Progress};
use crate::log::ExperimentLog;

/// Largest number of fits of the alternation.
const MAX_ROUNDS: usize = 12;
/// The alternation stops when the residual's mean is below this share of its standard
/// error on both joints.
const STOP_SHARE: f64 = 1e-2;

/// The fitted torque offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueOffset {
    /// Offset per joint: logged torque less the model's (N·m).
    pub value: [f64; 2],
    /// Its standard error per joint (N·m), see the module documentation.
    pub std_error: [f64; 2],
    /// Fits the alternation took.
    pub rounds: usize,
    /// Whether the residual's mean fell below 1 % of its standard error within
    /// 12 fits.
    pub converged: bool,
}

impl TorqueOffset {
    /// 95 % interval per joint (N·m).
    pub fn ci95(&self) -> [(f64, f64); 2] {
        [0, 1].map(|i| {
            let h = 1.96 * self.std_error[i];
            (self.value[i] - h, self.value[i] + h)
        })
    }
}

/// `log` with `offset` (N·m per joint) taken off its torques.
pub fn without_offset(log: &ExperimentLog, offset: [f64; 2]) -> ExperimentLog {
    let mut out = log.clone();
    for i in 0..2 {
        out.tau[i].iter_mut().for_each(|t| *t -= offset[i]);
    }
    out
}

/// Fit the torque offset of `logs` with the separable fit of `settings` (without its
/// refinement and checks, which [`crate::identify`] runs afterwards on the logs with the
/// offset taken off): see the module documentation.
pub fn fit_offset(
    logs: &[ExperimentLog],
    robot: &RobotParams,
    settings: &FitSettings,
    progress: Progress,
) -> Result<TorqueOffset, IdentifyError> {
    let inner = FitSettings {
        offset: false,
        refine: None,
        checks: None,
        ..settings.clone()
    };
    if logs.is_empty() {
        return Err(IdentifyError::setting("logs", "at least one log needed"));
    }
    let mut value = [0.0; 2];
    let mut std_error = [f64::INFINITY; 2];
    // The previous round's offset and residual mean, for the secant step.
    let mut previous: Option<([f64; 2], [f64; 2])> = None;
    for round in 1..=MAX_ROUNDS {
        progress("offset", (round - 1) as f64 / MAX_ROUNDS as f64);
        let shifted: Vec<ExperimentLog> = logs.iter().map(|l| without_offset(l, value)).collect();
        let mut data = Dataset::prepare(&shifted, robot, &inner)?;
        let report = fit_with_progress(&mut data, &inner, &|_, _| {});
        let mean = data.residual_mean(&report.estimate, settings.covariance_block);
        let done = (0..2).all(|i| mean[i].0.abs() <= STOP_SHARE * mean[i].1 || mean[i].0 == 0.0);
        let at = value;
        for i in 0..2 {
            std_error[i] = mean[i].1;
            if done {
                continue;
            }
            // The mean falls with the offset at slope −1 where the constant is orthogonal
            // to the other columns and more gently where the friction columns take part
            // of it back: a secant step on the last two rounds, the plain step (slope −1)
            // where the secant is not a falling slope of at most −1 in size.
            let plain = value[i] + mean[i].0;
            value[i] = match previous {
                Some((o, m)) if at[i] != o[i] => {
                    let slope = (mean[i].0 - m[i]) / (at[i] - o[i]);
                    if slope.is_finite() && (-1.0..-0.05).contains(&slope) {
                        at[i] - mean[i].0 / slope
                    } else {
                        plain
                    }
                }
                _ => plain,
            };
        }
        previous = Some((at, mean.map(|m| m.0)));
        if done {
            progress("offset", 1.0);
            return Ok(TorqueOffset {
                value,
                std_error,
                rounds: round,
                converged: true,
            });
        }
    }
    progress("offset", 1.0);
    Ok(TorqueOffset {
        value,
        std_error,
        rounds: MAX_ROUNDS,
        converged: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taking_an_offset_off_shifts_every_torque_and_nothing_else() {
        let log = ExperimentLog {
            file: "t.csv".into(),
            time: vec![0.0, 0.001, 0.002],
            q: [vec![0.0, 0.1, 0.2], vec![0.0, -0.1, -0.2]],
            dq: None,
            tau: [vec![1.0, 2.0, 3.0], vec![-1.0, 0.0, 1.0]],
            reference: None,
            reversals: [0, 0],
        };
        let out = without_offset(&log, [0.5, -0.25]);
        assert_eq!(out.tau[0], [0.5, 1.5, 2.5]);
        assert_eq!(out.tau[1], [-0.75, 0.25, 1.25]);
        assert_eq!(out.q, log.q);
        assert_eq!(out.time, log.time);
    }
}
