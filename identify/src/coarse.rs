//! A warm start for long logs: the multi-start search of the separable fit (MODEL.md
//! section 5) run on evenly spaced segments of the logs, so that the search over all
//! samples starts in the basin the segments found and needs a few iterations only.
//!
//! The outer search spends most of a fit telling the starts' basins apart, and every one
//! of its evaluations is a sweep over all samples: on a 1,000 s log at 1 kHz, 4 starts of
//! 4 iterations each are most of the time. Segments totalling about
//! [`FitSettings::coarse_samples`] samples (131 s at 1 kHz by default) are plenty to tell
//! basins apart; the estimate, its statistics and the robust weights still come from
//! every sample: the segments only choose where the full search starts. Logs shorter than
//! that are fitted as before.

use std::sync::atomic::AtomicUsize;

use crate::error::IdentifyError;
use crate::fit::{FitSettings, Progress};
use crate::log::ExperimentLog;
use crate::regressor::NonlinearParams;
use crate::search::{multi_start, SearchRun};
use crate::Dataset;
use scara_models::RobotParams;

/// Samples of one segment at least: long enough that the filters' edges, trimmed at both
/// of its ends, take a few per cent of it (16 s at 1 kHz).
const MIN_SEGMENT: usize = 1 << 14;

/// Evenly spaced segments of `logs` totalling about `target` samples, each at least
/// `min_len` long; `None` where the logs hold no more than `target` samples.
pub(crate) fn segments(
    logs: &[ExperimentLog],
    target: usize,
    min_len: usize,
) -> Option<Vec<ExperimentLog>> {
    let lens: Vec<usize> = logs.iter().map(ExperimentLog::len).collect();
    let ranges = segment_ranges(&lens, target, min_len)?;
    Some(
        ranges
            .into_iter()
            .map(|(l, range)| logs[l].segment(range))
            .collect(),
    )
}

/// The segments of [`segments`] for logs of `lens` samples: each as the index of its log
/// and its samples there.
pub(crate) fn segment_ranges(
    lens: &[usize],
    target: usize,
    min_len: usize,
) -> Option<Vec<(usize, std::ops::Range<usize>)>> {
    let total: usize = lens.iter().sum();
    if total <= target || min_len == 0 {
        return None;
    }
    let count = target.div_ceil(min_len).max(1);
    let len = (target / count).max(min_len);
    let mut out = Vec::new();
    for (l, &n) in lens.iter().enumerate() {
        // This log's share of the segments, by length; at least one where it is long
        // enough to hold one.
        let k = ((count * n) as f64 / total as f64).round() as usize;
        let k = k.max(usize::from(n >= len)).min(n / len.max(1));
        for j in 0..k {
            // Segment j centred on the middle of the j-th of k equal parts of the log.
            let centre = (2 * j + 1) * n / (2 * k);
            let start = centre.saturating_sub(len / 2).min(n - len);
            out.push((l, start..start + len));
        }
    }
    (!out.is_empty()).then_some(out)
}

/// Where the search over all samples starts, as the segments' search found it.
pub(crate) struct CoarseStart {
    /// The segments' estimate of the nonlinear parameters (in the `c ≥ d` convention).
    pub start: NonlinearParams,
    /// The segments' multi-start runs.
    pub runs: Vec<SearchRun>,
    /// Cost evaluations of the segments' search.
    pub evaluations: usize,
}

/// The multi-start search of the separable fit on evenly spaced segments of `logs` (see
/// the module documentation), whose end is where the search over all samples should
/// start; `None` where the logs are short enough to search as they are. Only the search:
/// the segments' statistics, which nothing reads, are not computed.
pub(crate) fn coarse_fit(
    logs: &[ExperimentLog],
    robot: &RobotParams,
    settings: &FitSettings,
    progress: Progress,
) -> Result<Option<CoarseStart>, IdentifyError> {
    let Some(target) = settings.coarse_samples else {
        return Ok(None);
    };
    let Some(parts) = segments(logs, target, MIN_SEGMENT) else {
        return Ok(None);
    };
    // Without robust rounds: the search over all samples starts unweighted, and starts
    // nearest where it will end.
    let coarse_settings = FitSettings {
        coarse_samples: None,
        refine: None,
        robust_rounds: 0,
        ..settings.clone()
    };
    let mut coarse = Dataset::prepare(&parts, robot, &coarse_settings)?;
    coarse.reset_weights();
    let evaluations = AtomicUsize::new(0);
    let outcome = multi_start(
        &mut coarse,
        &coarse_settings,
        &|stage, fraction| progress(&format!("{stage} (segments)"), fraction),
        &evaluations,
    );
    Ok(Some(CoarseStart {
        start: outcome.end.canonical().0,
        runs: outcome.runs,
        evaluations: evaluations.into_inner(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(n: usize) -> ExperimentLog {
        ExperimentLog {
            file: "long.csv".into(),
            time: (0..n).map(|k| k as f64 * 1e-3).collect(),
            q: [
                (0..n).map(|k| k as f64).collect(),
                (0..n).map(|k| -(k as f64)).collect(),
            ],
            dq: None,
            tau: [vec![0.0; n], vec![1.0; n]],
            reference: None,
            reversals: [1, 1],
        }
    }

    #[test]
    fn short_logs_have_no_segments() {
        assert!(segments(&[log(1000), log(2000)], 3000, 500).is_none());
        assert!(segments(&[log(1000)], 999, 0).is_none());
    }

    #[test]
    fn segments_are_evenly_spaced_slices_of_about_the_target() {
        let logs = [log(100_000), log(50_000)];
        let parts = segments(&logs, 30_000, 5_000).expect("long enough");
        let total: usize = parts.iter().map(ExperimentLog::len).sum();
        assert_eq!(total, 30_000);
        // Four of the six segments from the longer log, spaced over all of it.
        let starts: Vec<f64> = parts.iter().map(|p| p.time[0]).collect();
        assert_eq!(parts.len(), 6);
        assert!(starts[0] > 5.0 && starts[3] > 80.0, "{starts:?}");
        for p in &parts {
            assert_eq!(p.len(), 5_000);
            // A slice: angles and torques as in the log at the same times.
            let k = (p.time[0] / 1e-3).round() as usize;
            assert_eq!(p.q[0][0], k as f64);
            assert_eq!(p.file, "long.csv");
        }
    }

    #[test]
    fn a_log_shorter_than_a_segment_gives_none_of_them() {
        let parts = segments(&[log(100_000), log(3_000)], 20_000, 5_000).expect("long enough");
        assert!(parts
            .iter()
            .all(|p| p.time.len() == 5_000 && p.q[1][0] <= 0.0));
        assert_eq!(parts.len(), 4);
    }
}
