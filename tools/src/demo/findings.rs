//! What the demo found, as data: the fitted parameters against the truth, how closely the
//! FMU loop reproduces the in-process loop, and whether the identified model tracks better.
//! [`super::render`] turns it into Markdown.

use std::path::PathBuf;

use anyhow::Result;
use scara_models::{
    ControlLawKind, FittedParams, RobotParams, TrackingMetrics, Trajectory, Window,
};

use super::{FmuRow, Runs};
use crate::scenario::last_half;

/// Where a robot keeps one parameter.
type Field = fn(&RobotParams) -> f64;

/// The identifiable parameters (`MODEL.md` section 5) and where a robot keeps each.
const PARAMETERS: [(&str, Field); 13] = [
    ("m1", |r| r.m1),
    ("m2", |r| r.m2),
    ("m4", |r| r.m4),
    ("fc1", |r| r.friction.fc1),
    ("fc2", |r| r.friction.fc2),
    ("fs1", |r| r.friction.fs1),
    ("fs2", |r| r.friction.fs2),
    ("fv1", |r| r.friction.fv1),
    ("fv2", |r| r.friction.fv2),
    ("ws", |r| r.friction.ws),
    ("d", |r| r.friction.d),
    ("c", |r| r.friction.c),
    ("l", |r| r.friction.l),
];

/// How the demo ran: its options and the settings of the steps it ran.
#[derive(Debug, Clone)]
pub struct Settings {
    /// `--out`.
    pub out: PathBuf,
    /// `--seed`.
    pub seed: u64,
    /// `--log-duration` (s).
    pub log_duration: f64,
    /// `--duration` (s).
    pub duration: f64,
    /// The controller closing the loop of the synthetic experiments.
    pub log_controller: ControlLawKind,
    /// Sampling rate of the logs (Hz).
    pub log_rate: f64,
    /// Encoder counts per revolution of the logs (0: exact angles).
    pub encoder_counts: u64,
    /// Standard deviation of the logged torque noise (N·m).
    pub torque_noise: f64,
    /// The controller of the closed loops the report compares.
    pub law: ControlLawKind,
    /// Communication step of the FMU loop (s).
    pub communication_step: f64,
}

/// One identified parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterRow {
    /// Its name in `fitted.toml`.
    pub name: &'static str,
    /// The paper's nominal value.
    pub paper: f64,
    /// The true robot's.
    pub truth: f64,
    /// The fitted value.
    pub fitted: f64,
    /// `(fitted − truth)/truth` (%).
    pub error_percent: f64,
}

/// Which closed loop a tracking row is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopRun {
    /// The FMUs: fitted plant, controller with the fitted model.
    Fmus,
    /// The true robot under the controller with the fitted model.
    TruthFitted,
    /// The true robot under the controller with the paper's model.
    TruthPaper,
}

/// The largest differences of the FMU loop from the same loop in process.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// In the angles (rad).
    pub angle: f64,
    /// In the torques (N·m).
    pub torque: f64,
}

/// "The identified model tracks the true robot better than the paper's."
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Better {
    /// Whether its RMSE is smaller on both joints.
    pub holds: bool,
    /// RMSE with the fitted model per joint (deg).
    pub fitted: [f64; 2],
    /// RMSE with the paper's model per joint (deg).
    pub paper: [f64; 2],
}

/// Everything the demo's report says.
#[derive(Debug, Clone)]
pub struct DemoFindings {
    /// How it ran.
    pub settings: Settings,
    /// The identified parameters.
    pub parameters: Vec<ParameterRow>,
    /// The fit's status as `fitted.toml` states it.
    pub fit_status: Option<String>,
    /// FMU loop against the in-process loop.
    pub fmu_gap: Gap,
    /// Window of the tracking metrics.
    pub window: Window,
    /// Tracking of each loop over `window`.
    pub tracking: Vec<(LoopRun, TrackingMetrics)>,
    /// Whether identification pays on the true robot.
    pub better: Better,
    /// Largest angle difference of the fitted plant from the true robot under the same
    /// controller (rad).
    pub twin_gap: f64,
}

/// The largest difference between two runs of both joints, sample by sample.
pub fn largest_gap(
    a: impl IntoIterator<Item = [f64; 2]>,
    b: impl IntoIterator<Item = [f64; 2]>,
) -> f64 {
    a.into_iter()
        .zip(b)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max)
}

/// `(fitted − truth)/truth` in percent.
pub fn error_percent(fitted: f64, truth: f64) -> f64 {
    100.0 * (fitted - truth) / truth
}

/// Whether `a` is below `b` on both joints.
pub fn below_on_both_joints(a: [f64; 2], b: [f64; 2]) -> bool {
    (0..2).all(|i| a[i] < b[i])
}

fn metrics(run: &Trajectory, window: Window) -> Result<TrackingMetrics> {
    let (t, e1, e2) = (run.times(), run.errors(0), run.errors(1));
    Ok(TrackingMetrics::new(&t, [&e1, &e2], window)?)
}

fn fmu_metrics(rows: &[FmuRow], window: Window) -> Result<TrackingMetrics> {
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let e = |i: usize| rows.iter().map(|r| r.q[i] - r.qd[i]).collect::<Vec<_>>();
    let (e1, e2) = (e(0), e(1));
    Ok(TrackingMetrics::new(&t, [&e1, &e2], window)?)
}

impl DemoFindings {
    /// The findings of the demo's runs.
    pub fn new(
        settings: Settings,
        truth: &RobotParams,
        fitted_robot: &RobotParams,
        fitted: &FittedParams,
        runs: &Runs,
    ) -> Result<Self> {
        let paper = RobotParams::default();
        let parameters = PARAMETERS
            .iter()
            .map(|&(name, value)| ParameterRow {
                name,
                paper: value(&paper),
                truth: value(truth),
                fitted: value(fitted_robot),
                error_percent: error_percent(value(fitted_robot), value(truth)),
            })
            .collect();
        let angles = |s: &scara_models::sim::Sample| [s.x[0], s.x[1]];
        let twin = &runs.twin_in_process.samples;
        let fmu_gap = Gap {
            angle: largest_gap(
                runs.through_fmus.iter().map(|r| r.q),
                twin.iter().map(angles),
            ),
            torque: largest_gap(
                runs.through_fmus.iter().map(|r| r.tau),
                twin.iter().map(|s| [s.tau[0], s.tau[1]]),
            ),
        };
        let window = last_half(settings.duration);
        let tracking = vec![
            (LoopRun::Fmus, fmu_metrics(&runs.through_fmus, window)?),
            (LoopRun::TruthFitted, metrics(&runs.truth_fitted, window)?),
            (LoopRun::TruthPaper, metrics(&runs.truth_paper, window)?),
        ];
        let (with_fit, with_paper) = (tracking[1].1.rmse_deg, tracking[2].1.rmse_deg);
        let twin_gap = largest_gap(
            twin.iter().map(angles),
            runs.truth_fitted.samples.iter().map(angles),
        );
        Ok(Self {
            settings,
            parameters,
            fit_status: fitted
                .fit
                .as_ref()
                .and_then(|f| f.get("status"))
                .map(ToString::to_string),
            fmu_gap,
            window,
            tracking,
            better: Better {
                holds: below_on_both_joints(with_fit, with_paper),
                fitted: with_fit,
                paper: with_paper,
            },
            twin_gap,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_errors_and_comparisons_on_hand_made_numbers() {
        assert_eq!(
            largest_gap([[0.0, 1.0], [2.0, 3.0]], [[0.5, 1.0], [2.0, 1.0]]),
            2.0
        );
        // Only common samples count.
        assert_eq!(largest_gap([[0.0, 0.0]], [[1.0, 0.0], [9.0, 9.0]]), 1.0);
        assert_eq!(largest_gap(Vec::<[f64; 2]>::new(), Vec::new()), 0.0);
        assert!((error_percent(3.3533, 3.35) - 0.0985).abs() < 1e-3);
        assert_eq!(error_percent(0.9, 1.0).round(), -10.0);
        assert!(below_on_both_joints([0.019, 0.021], [0.031, 0.025]));
        assert!(!below_on_both_joints([0.019, 0.026], [0.031, 0.025]));
    }

    #[test]
    fn the_parameter_table_names_each_field_once() {
        let r = RobotParams::default();
        let names: Vec<&str> = PARAMETERS.iter().map(|p| p.0).collect();
        for (k, name) in names.iter().enumerate() {
            assert!(!names[k + 1..].contains(name), "{name} twice");
        }
        let values: Vec<f64> = PARAMETERS.iter().map(|p| p.1(&r)).collect();
        assert_eq!(values[..3], [r.m1, r.m2, r.m4]);
        assert_eq!(
            values[9..],
            [r.friction.ws, r.friction.d, r.friction.c, r.friction.l]
        );
    }
}
