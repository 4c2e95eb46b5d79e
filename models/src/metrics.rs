//! Tracking metrics: RMSE and MAXE (61)–(62) over a stated window, settling time within a
//! stated band, and the steady-state error band.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// A time window `[start, end]` (s) over which a metric is taken.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// First time included (s).
    pub start: f64,
    /// Last time included (s).
    pub end: f64,
}

impl Window {
    /// Whether time `t` (s) lies in the window, both ends included.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && t <= self.end
    }

    /// Indices of the samples of `t` inside the window; an error if there are none.
    fn select(&self, t: &[f64]) -> Result<Vec<usize>, ModelError> {
        let idx: Vec<usize> = (0..t.len()).filter(|&k| self.contains(t[k])).collect();
        if idx.is_empty() {
            return Err(ModelError::setting(
                "window",
                format!("no samples in [{}, {}] s", self.start, self.end),
            ));
        }
        Ok(idx)
    }
}

/// Root mean square of `e` over the window (62).
pub fn rmse(t: &[f64], e: &[f64], w: Window) -> Result<f64, ModelError> {
    let idx = w.select(t)?;
    let sum: f64 = idx.iter().map(|&k| e[k] * e[k]).sum();
    Ok((sum / idx.len() as f64).sqrt())
}

/// Largest `|e|` over the window (61).
pub fn maxe(t: &[f64], e: &[f64], w: Window) -> Result<f64, ModelError> {
    Ok(w.select(t)?.iter().map(|&k| e[k].abs()).fold(0.0, f64::max))
}

/// Smallest and largest `e` over the window: the steady-state band.
pub fn band(t: &[f64], e: &[f64], w: Window) -> Result<(f64, f64), ModelError> {
    let idx = w.select(t)?;
    Ok(idx
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &k| {
            (lo.min(e[k]), hi.max(e[k]))
        }))
}

/// First time after which `y` stays within `band × |target − initial|` of `target` to the
/// end of the record; `None` if it is outside at the last sample.
pub fn settling_time(t: &[f64], y: &[f64], initial: f64, target: f64, band: f64) -> Option<f64> {
    let tol = band * (target - initial).abs();
    let last_outside = (0..y.len()).rev().find(|&k| (y[k] - target).abs() > tol);
    match last_outside {
        None => Some(t[0]),
        Some(k) if k + 1 < y.len() => Some(t[k + 1]),
        Some(_) => None,
    }
}

/// Time `y` takes to go from 10 % to 90 % of the way from `initial` to `target`; `None` if
/// it never reaches 90 %.
pub fn rise_time(t: &[f64], y: &[f64], initial: f64, target: f64) -> Option<f64> {
    let span = target - initial;
    let reach = |frac: f64| {
        (0..y.len())
            .find(|&k| (y[k] - initial) * span.signum() >= frac * span.abs())
            .map(|k| t[k])
    };
    Some(reach(0.9)? - reach(0.1)?)
}

/// Root mean square and maximum absolute error of both joints in degrees, with the band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingMetrics {
    /// Window the figures are taken over.
    pub window: Window,
    /// RMSE per joint (deg).
    pub rmse_deg: [f64; 2],
    /// MAXE per joint (deg).
    pub maxe_deg: [f64; 2],
    /// Smallest and largest error per joint (deg).
    pub band_deg: [(f64, f64); 2],
}

impl TrackingMetrics {
    /// Metrics of joint errors `e[i]` (rad) at times `t` over `window`.
    pub fn new(t: &[f64], e: [&[f64]; 2], window: Window) -> Result<Self, ModelError> {
        let deg = 180.0 / std::f64::consts::PI;
        let mut m = Self {
            window,
            rmse_deg: [0.0; 2],
            maxe_deg: [0.0; 2],
            band_deg: [(0.0, 0.0); 2],
        };
        for i in 0..2 {
            m.rmse_deg[i] = rmse(t, e[i], window)? * deg;
            m.maxe_deg[i] = maxe(t, e[i], window)? * deg;
            let (lo, hi) = band(t, e[i], window)?;
            m.band_deg[i] = (lo * deg, hi * deg);
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rmse_and_maxe_of_a_known_signal() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        let e: Vec<f64> = t
            .iter()
            .map(|t| (2.0 * std::f64::consts::PI * t).sin())
            .collect();
        let w = Window {
            start: 0.0,
            end: 1.0,
        };
        assert!((rmse(&t, &e, w).unwrap() - 0.5_f64.sqrt()).abs() < 1e-3);
        assert!((maxe(&t, &e, w).unwrap() - 1.0).abs() < 1e-5);
        let (lo, hi) = band(&t, &e, w).unwrap();
        assert!((lo + 1.0).abs() < 1e-5 && (hi - 1.0).abs() < 1e-5);
        assert!(rmse(
            &t,
            &e,
            Window {
                start: 2.0,
                end: 3.0
            }
        )
        .is_err());
    }

    #[test]
    fn settling_time_of_a_first_order_response() {
        let t: Vec<f64> = (0..=5000).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / 0.5).exp()).collect();
        // 2 % band: t = −τ ln 0.02 = 1.956 s.
        let ts = settling_time(&t, &y, 0.0, 1.0, 0.02).unwrap();
        assert!((ts - 1.956).abs() < 2e-3, "{ts}");
        assert_eq!(settling_time(&t, &y, 0.0, 2.0, 0.02), None);
        // 10–90 % rise of a first-order lag: τ ln 9 = 1.0986 s.
        let tr = rise_time(&t, &y, 0.0, 1.0).unwrap();
        assert!((tr - 1.0986).abs() < 2e-3, "{tr}");
        assert_eq!(rise_time(&t, &y, 0.0, 2.0), None);
    }
}
