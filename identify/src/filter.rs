//! Zero-phase low-pass filtering (forward–backward Butterworth) and differentiation of
//! uniformly sampled signals.
//!
//! Velocities and accelerations come from encoder positions: differentiating raw
//! quantised positions amplifies the quantisation noise with each derivative, so the
//! positions are low-pass filtered first. Running the filter forwards and then backwards
//! cancels its phase: the filtered signal does not lag, so a velocity reversal stays where
//! it happened (MODEL.md section 5).

use crate::error::IdentifyError;

/// One second-order section in transposed direct form II, `a0 = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

/// Run the cascade of `sections` over `L` independent signals at once, forwards or
/// backwards through `buf`, in place, each section starting from its steady state for a
/// constant input equal to the first sample it sees (every section has DC gain 1, so
/// that is the first sample for all of them). Interleaving the signals' recursions, and
/// the sections within one sample, lets the processor overlap them: the fit's inner loop
/// runs this once per cost evaluation.
fn cascade_lanes<const L: usize>(sections: &[Biquad], buf: &mut [[f64; L]], backward: bool) {
    const MAX: usize = 4;
    assert!(sections.len() <= MAX, "at most order 8");
    let Some(&x0) = (if backward { buf.last() } else { buf.first() }) else {
        return;
    };
    let ns = sections.len();
    let mut z1 = [[0.0; L]; MAX];
    let mut z2 = [[0.0; L]; MAX];
    for (s, sec) in sections.iter().enumerate() {
        let [_, b1, b2] = sec.b;
        let [a1, a2] = sec.a;
        for l in 0..L {
            z2[s][l] = (b2 - a2) * x0[l];
            z1[s][l] = (b1 - a1) * x0[l] + z2[s][l];
        }
    }
    let mut step = |v: &mut [f64; L]| {
        for (s, sec) in sections.iter().enumerate().take(ns) {
            let [b0, b1, b2] = sec.b;
            let [a1, a2] = sec.a;
            for l in 0..L {
                let input = v[l];
                let y = b0 * input + z1[s][l];
                // Grouped so that only one multiply and one subtraction wait for y.
                z1[s][l] = (b1 * input + z2[s][l]) - a1 * y;
                z2[s][l] = b2 * input - a2 * y;
                v[l] = y;
            }
        }
    };
    if backward {
        buf.iter_mut().rev().for_each(&mut step);
    } else {
        buf.iter_mut().for_each(&mut step);
    }
}

/// A digital Butterworth low-pass filter of even order, as cascaded second-order
/// sections, designed by the bilinear transform with pre-warped cut-off.
///
/// ```
/// use scara_identify::filter::LowPass;
/// let f = LowPass::butterworth(4, 10.0, 1000.0)?;
/// let x: Vec<f64> = (0..2000).map(|k| (k as f64 * 1e-3).sin()).collect();
/// let y = f.filtfilt(&x);
/// // A 0.16 Hz sine passes a 10 Hz zero-phase filter unchanged, without lag.
/// assert!((y[1000] - x[1000]).abs() < 1e-6);
/// # Ok::<(), scara_identify::IdentifyError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LowPass {
    sections: Vec<Biquad>,
    /// Samples of reflected signal added at each end before filtering.
    pad: usize,
    /// Cut-off frequency (Hz).
    pub cutoff: f64,
    /// Sampling rate (Hz).
    pub sample_rate: f64,
}

impl LowPass {
    /// A Butterworth filter of `order` (even, 2 to 8) with `cutoff` Hz at `sample_rate` Hz.
    pub fn butterworth(order: usize, cutoff: f64, sample_rate: f64) -> Result<Self, IdentifyError> {
        if !(2..=8).contains(&order) || order % 2 != 0 {
            return Err(IdentifyError::setting(
                "filter order",
                format!("must be 2, 4, 6 or 8, got {order}"),
            ));
        }
        if !(sample_rate.is_finite() && sample_rate > 0.0) {
            return Err(IdentifyError::setting("sample rate", "must be positive"));
        }
        if !(cutoff.is_finite() && cutoff > 0.0 && cutoff < 0.45 * sample_rate) {
            return Err(IdentifyError::setting(
                "cut-off",
                format!(
                    "{cutoff} Hz must be positive and below 0.45 × the sampling rate ({} Hz)",
                    0.45 * sample_rate
                ),
            ));
        }
        let k = (std::f64::consts::PI * cutoff / sample_rate).tan();
        let n = order as f64;
        let sections = (0..order / 2)
            .map(|j| {
                // Analog prototype pole pair at angle θ from the negative real axis.
                let theta = std::f64::consts::PI * (2.0 * j as f64 + 1.0) / (2.0 * n);
                let q = 1.0 / (2.0 * theta.cos());
                let norm = 1.0 / (1.0 + k / q + k * k);
                let b0 = k * k * norm;
                Biquad {
                    b: [b0, 2.0 * b0, b0],
                    a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
                }
            })
            .collect();
        // The start-up transient of a trend (the state starts at rest for a constant) has
        // decayed by about 1e-6 after six periods of the cut-off.
        let pad = (6.0 * sample_rate / cutoff).ceil() as usize;
        Ok(Self {
            sections,
            pad,
            cutoff,
            sample_rate,
        })
    }

    /// Filter forwards then backwards: zero phase, squared magnitude response. The ends
    /// are padded with the signal reflected through its end values (as `filtfilt` does),
    /// which keeps a trend going and makes the edge transient small; trim the edges anyway.
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let lanes: Vec<[f64; 1]> = x.iter().map(|v| [*v]).collect();
        self.filtfilt_lanes(&lanes)
            .into_iter()
            .map(|[v]| v)
            .collect()
    }

    /// [`LowPass::filtfilt`] of `L` signals stored side by side, sample by sample.
    pub fn filtfilt_lanes<const L: usize>(&self, x: &[[f64; L]]) -> Vec<[f64; L]> {
        let n = x.len();
        if n < 2 {
            return x.to_vec();
        }
        let pad = self.pad.min(n - 1);
        let mut buf = Vec::with_capacity(n + 2 * pad);
        let (first, last) = (x[0], x[n - 1]);
        let reflect = |end: [f64; L], v: [f64; L]| {
            let mut r = [0.0; L];
            for l in 0..L {
                r[l] = 2.0 * end[l] - v[l];
            }
            r
        };
        buf.extend((1..=pad).rev().map(|k| reflect(first, x[k])));
        buf.extend_from_slice(x);
        buf.extend((1..=pad).map(|k| reflect(last, x[n - 1 - k])));
        cascade_lanes(&self.sections, &mut buf, false);
        cascade_lanes(&self.sections, &mut buf, true);
        buf.drain(..pad);
        buf.truncate(n);
        buf
    }

    /// [`LowPass::filtfilt_lanes`] of the signal `input(0), …, input(n − 1)`, computed
    /// straight into `scratch` (padding included) so that a caller that filters many
    /// signals of one length allocates nothing; returns the filtered signal, a slice of
    /// `scratch`.
    pub fn filtfilt_lanes_with<'s, const L: usize>(
        &self,
        n: usize,
        input: impl Fn(usize) -> [f64; L],
        scratch: &'s mut Vec<[f64; L]>,
    ) -> &'s [[f64; L]] {
        let pad = if n < 2 { 0 } else { self.pad.min(n - 1) };
        scratch.clear();
        scratch.resize(n + 2 * pad, [0.0; L]);
        for (k, v) in scratch[pad..pad + n].iter_mut().enumerate() {
            *v = input(k);
        }
        if n < 2 {
            return &scratch[..];
        }
        let reflect = |end: [f64; L], v: [f64; L]| {
            let mut r = [0.0; L];
            for l in 0..L {
                r[l] = 2.0 * end[l] - v[l];
            }
            r
        };
        let (first, last) = (scratch[pad], scratch[pad + n - 1]);
        for k in 1..=pad {
            scratch[pad - k] = reflect(first, scratch[pad + k]);
            scratch[pad + n - 1 + k] = reflect(last, scratch[pad + n - 1 - k]);
        }
        cascade_lanes(&self.sections, scratch, false);
        cascade_lanes(&self.sections, scratch, true);
        &scratch[pad..pad + n]
    }

    /// Samples at each end that the edge transient of [`LowPass::filtfilt`] may disturb.
    pub fn edge_samples(&self) -> usize {
        (2.0 * self.sample_rate / self.cutoff).ceil() as usize
    }
}

/// Central-difference derivative of a signal sampled every `dt` seconds; one-sided at the
/// two ends.
pub fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mut d = Vec::with_capacity(n);
    d.push((x[1] - x[0]) / dt);
    d.extend(x.windows(3).map(|w| (w[2] - w[0]) / (2.0 * dt)));
    d.push((x[n - 1] - x[n - 2]) / dt);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(f: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 / fs).sin())
            .collect()
    }

    fn amplitude(y: &[f64]) -> f64 {
        let mid = &y[y.len() / 4..3 * y.len() / 4];
        mid.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn butterworth_passes_the_band_and_halves_power_twice_at_cutoff() {
        let fs = 1000.0;
        let f = LowPass::butterworth(4, 20.0, fs).unwrap();
        // Forward–backward squares the magnitude: |H(fc)|² = 1/2 → amplitude 0.5 at cut-off.
        let at_cut = amplitude(&f.filtfilt(&sine(20.0, fs, 4000)));
        assert!((at_cut - 0.5).abs() < 0.01, "gain at cut-off {at_cut}");
        let pass = amplitude(&f.filtfilt(&sine(2.0, fs, 4000)));
        assert!((pass - 1.0).abs() < 1e-4, "pass-band gain {pass}");
        // Fourth order, twice: −160 dB/decade; at 5× the cut-off about 5^-8.
        let stop = amplitude(&f.filtfilt(&sine(100.0, fs, 4000)));
        assert!(stop < 1e-5, "stop-band gain {stop}");
    }

    #[test]
    fn filtfilt_has_no_lag_and_keeps_a_ramp_at_the_edges() {
        let f = LowPass::butterworth(4, 10.0, 1000.0).unwrap();
        let x = sine(0.5, 1000.0, 3000);
        let y = f.filtfilt(&x);
        // A lagging filter would shift the zero crossing at k = 1000.
        assert!(y[1000].abs() < 1e-4 && y[999] > 0.0 && y[1001] < 0.0);
        let ramp: Vec<f64> = (0..500).map(|k| 0.3 + 0.01 * k as f64).collect();
        let yr = f.filtfilt(&ramp);
        let worst = yr
            .iter()
            .zip(&ramp)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "ramp error at the edges {worst}");
    }

    #[test]
    fn lanes_filter_like_single_signals() {
        let f = LowPass::butterworth(4, 15.0, 1000.0).unwrap();
        let a = sine(3.0, 1000.0, 1500);
        let b: Vec<f64> = (0..1500)
            .map(|k| if (k / 200) % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let lanes: Vec<[f64; 2]> = a.iter().zip(&b).map(|(x, y)| [*x, *y]).collect();
        let out = f.filtfilt_lanes(&lanes);
        let (fa, fb) = (f.filtfilt(&a), f.filtfilt(&b));
        for k in 0..1500 {
            assert!((out[k][0] - fa[k]).abs() < 1e-14 && (out[k][1] - fb[k]).abs() < 1e-14);
        }
    }

    #[test]
    fn filtering_into_scratch_is_filtfilt() {
        let f = LowPass::butterworth(4, 8.0, 1000.0).unwrap();
        let a = sine(1.5, 1000.0, 2500);
        let lanes: Vec<[f64; 1]> = a.iter().map(|x| [*x]).collect();
        let expected = f.filtfilt_lanes(&lanes);
        let mut scratch = Vec::new();
        for _ in 0..2 {
            let got = f.filtfilt_lanes_with(a.len(), |k| [a[k]], &mut scratch);
            assert_eq!(got.len(), a.len());
            assert!(got.iter().zip(&expected).all(|(x, y)| x[0] == y[0]));
        }
    }

    #[test]
    fn bad_designs_are_rejected() {
        assert!(LowPass::butterworth(3, 10.0, 1000.0).is_err());
        assert!(LowPass::butterworth(4, 600.0, 1000.0).is_err());
        assert!(LowPass::butterworth(4, -1.0, 1000.0).is_err());
    }

    #[test]
    fn derivative_of_a_parabola_is_exact_inside() {
        let dt = 0.01;
        let x: Vec<f64> = (0..50).map(|k| (k as f64 * dt).powi(2)).collect();
        let d = derivative(&x, dt);
        for (k, v) in d.iter().enumerate().take(49).skip(1) {
            assert!((v - 2.0 * k as f64 * dt).abs() < 1e-12);
        }
    }
}
