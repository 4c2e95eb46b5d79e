//! The checks on long logs: the twin and the halves on evenly spaced segments instead of
//! every sample, so that checking a long log costs a fraction of its fit.
//!
//! The twin's simulation and fit, and the fits of both halves, each cost about as much as
//! the fit itself on the whole log; what they measure does not need every sample. The
//! residual RMS and its shares at rest and near reversals are averages, which a few
//! segments estimate as well as the whole log; the halves' z-scores compare two
//! independent estimates with their own standard errors, which segments of each half give
//! as well (with less power: their errors are larger). One figure does depend on the
//! length: the method's error on the twin is its bias plus one draw of its noise, and the
//! noise of a fit of the segments is larger than that of a fit of the whole log. The error
//! that widens the whole log's intervals is therefore taken as the bias the segments'
//! error shows beyond their noise, with the noise of the whole log's fit in its place
//! ([`whole_log_error`]).

use crate::coarse::{segment_ranges, segments};
use crate::log::{ExperimentLog, LogOptions};

/// When and how the checks run on segments of long logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LongLog {
    /// Logs of more samples than this (all logs together) are checked on segments of
    /// about this many samples in total: the twin on that many, each half on half of
    /// that.
    pub above: usize,
    /// Samples of one segment.
    pub segment: usize,
}

impl Default for LongLog {
    /// Above 2^17 samples (131 s at 1 kHz), in segments of 2^14 (16 s at 1 kHz): the
    /// segments of the fit's own warm start (`FitSettings::coarse_samples`).
    fn default() -> Self {
        Self {
            above: 1 << 17,
            segment: 1 << 14,
        }
    }
}

/// The segments of `logs` the twin is written for; `None` where the logs are not long.
pub(crate) fn twin_segments(
    logs: &[ExperimentLog],
    long: Option<&LongLog>,
) -> Option<Vec<ExperimentLog>> {
    let long = long?;
    segments(logs, long.above, long.segment)
}

/// The first (`first`) or second halves of every log, each named after its log and half;
/// on long logs, evenly spaced segments of them (half of [`LongLog::above`] samples from
/// the halves together), and the number of segments.
pub(crate) fn halves(
    logs: &[ExperimentLog],
    long: Option<&LongLog>,
    first: bool,
) -> (Vec<ExperimentLog>, Option<usize>) {
    let options = LogOptions::default();
    let total: usize = logs.iter().map(ExperimentLog::len).sum();
    // The samples of each log's half.
    let half = |l: &ExperimentLog| {
        let mid = l.len() / 2;
        if first {
            0..mid
        } else {
            mid..l.len()
        }
    };
    let name = |l: &ExperimentLog| {
        let which = if first { "first" } else { "second" };
        format!("{} ({which} half)", l.file)
    };
    let lens: Vec<usize> = logs.iter().map(|l| half(l).len()).collect();
    // On a long log, segments cut from the log directly (not from a copy of its half).
    let ranges = long
        .filter(|l| total > l.above)
        .and_then(|l| segment_ranges(&lens, l.above / 2, l.segment));
    match ranges {
        Some(ranges) => {
            let n = ranges.len();
            let parts = ranges
                .into_iter()
                .map(|(k, r)| {
                    let start = half(&logs[k]).start;
                    let log = &logs[k];
                    log.slice(start + r.start..start + r.end, &name(log), &options)
                })
                .collect();
            (parts, Some(n))
        }
        None => (
            logs.iter()
                .map(|l| l.slice(half(l), &name(l), &options))
                .collect(),
            None,
        ),
    }
}

/// The method's error on the whole log from its error `error` on the segments' twin,
/// whose fit has standard error `se_segments`, where the whole log's fit has `se_whole`:
/// the bias beyond the segments' noise, `max(0, e² − se_seg²)` (its unbiased estimate),
/// and one standard error of the whole log's noise in place of the segments', added in
/// quadrature, with the sign of `e`. On the whole log, the error is the bias plus one draw
/// of that noise: this is its size on average.
pub(crate) fn whole_log_error(error: f64, se_segments: f64, se_whole: f64) -> f64 {
    if !(error.is_finite() && se_segments.is_finite() && se_whole.is_finite()) {
        return error;
    }
    let bias2 = (error * error - se_segments * se_segments).max(0.0);
    (bias2 + se_whole * se_whole).sqrt().copysign(error)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(n: usize) -> ExperimentLog {
        ExperimentLog {
            file: "long.csv".into(),
            time: (0..n).map(|k| k as f64 * 1e-3).collect(),
            q: [
                (0..n).map(|k| (k as f64 * 1e-3).sin()).collect(),
                (0..n).map(|k| (k as f64 * 1e-3).cos()).collect(),
            ],
            dq: None,
            tau: [vec![0.0; n], vec![1.0; n]],
            reference: None,
            reversals: [1, 1],
        }
    }

    #[test]
    fn short_logs_are_checked_whole() {
        let logs = [log(10_000)];
        let long = LongLog {
            above: 10_000,
            segment: 1_000,
        };
        assert!(twin_segments(&logs, Some(&long)).is_none());
        assert!(twin_segments(&logs, None).is_none());
        let (first, segments) = halves(&logs, Some(&long), true);
        assert!(segments.is_none());
        assert_eq!(first.len(), 1);
        assert_eq!(first[0].len(), 5_000);
        assert_eq!(first[0].file, "long.csv (first half)");
    }

    #[test]
    fn long_logs_are_checked_on_segments_of_each_half() {
        let logs = [log(100_000)];
        let long = LongLog {
            above: 20_000,
            segment: 2_500,
        };
        let twin = twin_segments(&logs, Some(&long)).expect("long");
        assert_eq!(twin.iter().map(ExperimentLog::len).sum::<usize>(), 20_000);
        let (first, n1) = halves(&logs, Some(&long), true);
        let (second, n2) = halves(&logs, Some(&long), false);
        assert_eq!((n1, n2), (Some(4), Some(4)));
        // Each half's segments lie within it, spread over it.
        assert!(first.iter().all(|s| s.time[s.len() - 1] < 50.0));
        assert!(second.iter().all(|s| s.time[0] >= 50.0));
        assert!(first[3].time[0] > 30.0 && second[0].time[0] < 70.0);
        assert!(first.iter().all(|s| s.file == "long.csv (first half)"));
    }

    #[test]
    fn the_whole_log_error_keeps_the_bias_and_takes_the_whole_logs_noise() {
        // All noise: the whole log's own standard error, with the sign.
        assert_eq!(whole_log_error(-0.5, 1.0, 0.1), -0.1);
        // A bias well beyond the segments' noise stays about as it was.
        let e = whole_log_error(10.0, 1.0, 0.1);
        assert!((e - (99.0_f64 + 0.01).sqrt()).abs() < 1e-12, "{e}");
        assert!(whole_log_error(f64::INFINITY, 1.0, 0.1).is_infinite());
    }
}
