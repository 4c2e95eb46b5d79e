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

/// Most sections a cascade has (order 8).
const MAX_SECTIONS: usize = 4;

/// A cascade of `sections` running over `L` independent signals at once, in transposed
/// direct form II. Interleaving the signals' recursions, and the sections within one
/// sample, lets the processor overlap them: the fit's inner loop runs this several times
/// per cost evaluation.
struct Cascade<'a, const L: usize> {
    sections: &'a [Biquad],
    z1: [[f64; L]; MAX_SECTIONS],
    z2: [[f64; L]; MAX_SECTIONS],
}

impl<'a, const L: usize> Cascade<'a, L> {
    /// Each section in its steady state for a constant input `x0` (every section has DC
    /// gain 1, so that is the input of all of them).
    fn new(sections: &'a [Biquad], x0: &[f64; L]) -> Self {
        assert!(sections.len() <= MAX_SECTIONS, "at most order 8");
        let mut z1 = [[0.0; L]; MAX_SECTIONS];
        let mut z2 = [[0.0; L]; MAX_SECTIONS];
        for (s, sec) in sections.iter().enumerate() {
            let [_, b1, b2] = sec.b;
            let [a1, a2] = sec.a;
            for l in 0..L {
                z2[s][l] = (b2 - a2) * x0[l];
                z1[s][l] = (b1 - a1) * x0[l] + z2[s][l];
            }
        }
        Self { sections, z1, z2 }
    }

    /// Filter one sample of every signal, in place.
    #[inline]
    fn step(&mut self, v: &mut [f64; L]) {
        for (s, sec) in self.sections.iter().enumerate() {
            let [b0, b1, b2] = sec.b;
            let [a1, a2] = sec.a;
            let (z1, z2) = (&mut self.z1[s], &mut self.z2[s]);
            for l in 0..L {
                let input = v[l];
                let y = b0 * input + z1[l];
                // Grouped so that only one multiply and one subtraction wait for y.
                z1[l] = (b1 * input + z2[l]) - a1 * y;
                z2[l] = b2 * input - a2 * y;
                v[l] = y;
            }
        }
    }
}

/// Run the cascade of `sections` over `L` signals forwards or backwards through `buf`, in
/// place, starting from the steady state of the first sample it sees.
fn cascade_lanes<const L: usize>(sections: &[Biquad], buf: &mut [[f64; L]], backward: bool) {
    let Some(x0) = (if backward { buf.last() } else { buf.first() }) else {
        return;
    };
    let mut cascade = Cascade::new(sections, x0);
    if backward {
        buf.iter_mut().rev().for_each(|v| cascade.step(v));
    } else {
        buf.iter_mut().for_each(|v| cascade.step(v));
    }
}

/// `2 end − v` lane by lane: the signal reflected through its end value.
fn reflect<const L: usize>(end: &[f64; L], v: &[f64; L]) -> [f64; L] {
    let mut r = [0.0; L];
    for l in 0..L {
        r[l] = 2.0 * end[l] - v[l];
    }
    r
}

/// Outputs computed per block of [`LowPass::filtfilt_blocks`]: long enough that the
/// warm-up of each block costs a few per cent of a sweep, short enough that a block of
/// many lanes stays small (3 MB at 20 lanes).
const BLOCK: usize = 1 << 14;

/// Ranges of up to this many outputs are filtered as one block, with the arithmetic of
/// `filtfilt` itself (a 65 s log at 1 kHz).
const SINGLE_BLOCK: usize = 1 << 16;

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
    /// Samples after which the slowest pole's transient has decayed below double
    /// precision (`|p|^warm_up < 1e-18`, with a margin of one half).
    warm_up: usize,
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
        let sections: Vec<Biquad> = (0..order / 2)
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
        let slowest = sections
            .iter()
            .map(|s: &Biquad| pole_radius(s.a))
            .fold(0.0_f64, f64::max);
        let warm_up = (1.5 * 1e-18_f64.ln() / slowest.ln()).ceil() as usize;
        Ok(Self {
            sections,
            pad,
            warm_up,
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
        buf.extend((1..=pad).rev().map(|k| reflect(&first, &x[k])));
        buf.extend_from_slice(x);
        buf.extend((1..=pad).map(|k| reflect(&last, &x[n - 1 - k])));
        cascade_lanes(&self.sections, &mut buf, false);
        cascade_lanes(&self.sections, &mut buf, true);
        buf.drain(..pad);
        buf.truncate(n);
        buf
    }

    /// The zero-phase output of [`LowPass::filtfilt_lanes`] of the signal `input(0), …,
    /// input(n − 1)` at the samples `range`, streamed: `visit(k, y_k)` for `k` ascending,
    /// with no `n`-length buffer. The forward pass runs once over the whole (padded)
    /// signal, as in `filtfilt`; the backward pass runs over blocks of outputs, each
    /// started a warm-up `W` beyond its end (`|p|^W < 1e-18` for the slowest pole `p`),
    /// from the steady state there, instead of from the end of the signal. The backward
    /// recursion forgets its start by that factor, so the outputs equal `filtfilt`'s to
    /// rounding; a range of up to 65 536 outputs is one block, filtered with `filtfilt`'s
    /// own arithmetic.
    /// `input` is called for `0` and `n − 1`, then for the samples within
    /// [`LowPass::padding`] of the start whose reflection pads it, then for every sample
    /// in order, then for those near the end whose reflection pads it: samples more than
    /// the padding away from both ends are read once each, in order.
    pub fn filtfilt_blocks<const L: usize>(
        &self,
        n: usize,
        range: std::ops::Range<usize>,
        input: impl FnMut(usize) -> [f64; L],
        visit: impl FnMut(usize, &[f64; L]),
    ) {
        self.filtfilt_range(n, range, false, false, input, visit);
    }

    /// [`LowPass::filtfilt_blocks`] of a range that may lie anywhere in the signal: the
    /// forward pass too starts a warm-up `W` before the range, from the steady state
    /// there (or at the padded signal's start, if that is nearer), so that the cost is
    /// that of the range, not of everything before it. The outputs equal `filtfilt`'s to
    /// rounding, as the backward pass's blocks do. `input` is called as for
    /// `filtfilt_blocks`, except that the samples in order start a warm-up before the
    /// range (the padding's reflections only where the warm-up reaches into them). With
    /// `in_blocks`, the backward pass runs in blocks however short the range, so that the
    /// forward values held take a block's room, not the range's (3 MB, not 11 MB, for a
    /// range of 65 536 outputs of 20 lanes); the outputs move by rounding only.
    pub(crate) fn filtfilt_chunk<const L: usize>(
        &self,
        n: usize,
        range: std::ops::Range<usize>,
        in_blocks: bool,
        input: impl FnMut(usize) -> [f64; L],
        visit: impl FnMut(usize, &[f64; L]),
    ) {
        self.filtfilt_range(n, range, true, in_blocks, input, visit);
    }

    /// [`LowPass::filtfilt_blocks`] (`warm_forward` false: the forward pass from the
    /// padded signal's start) or [`LowPass::filtfilt_chunk`] (true); `in_blocks` as there.
    fn filtfilt_range<const L: usize>(
        &self,
        n: usize,
        range: std::ops::Range<usize>,
        warm_forward: bool,
        in_blocks: bool,
        mut input: impl FnMut(usize) -> [f64; L],
        mut visit: impl FnMut(usize, &[f64; L]),
    ) {
        assert!(range.end <= n, "range within the signal");
        if range.is_empty() {
            return;
        }
        if n < 2 {
            let y = input(0);
            visit(0, &y);
            return;
        }
        let pad = self.pad.min(n - 1);
        let total = n + 2 * pad;
        let (first, last) = (input(0), input(n - 1));
        // The padded signal, as `filtfilt_lanes` builds it.
        let mut padded = |j: usize| -> [f64; L] {
            if j < pad {
                reflect(&first, &input(pad - j))
            } else if j < pad + n {
                input(j - pad)
            } else {
                reflect(&last, &input(n - 1 - (j + 1 - pad - n)))
            }
        };
        // Forward outputs of samples `base..base + ahead.len()` (padded indices).
        let (start, end) = (pad + range.start, pad + range.end);
        let first_read = if warm_forward {
            start.saturating_sub(self.warm_up)
        } else {
            0
        };
        // The forward pass from the steady state of its first sample, read once. The
        // padding (n ≥ 2) or the warm-up puts that sample before the range.
        debug_assert!(first_read < start, "a sample before the range");
        let mut v0 = padded(first_read);
        let mut forward = Cascade::new(&self.sections, &v0);
        forward.step(&mut v0);
        let mut next = first_read + 1;
        while next < start {
            let mut v = padded(next);
            forward.step(&mut v);
            next += 1;
        }
        let block = if end - start <= SINGLE_BLOCK && !in_blocks {
            end - start
        } else {
            BLOCK
        };
        let mut ahead: Vec<[f64; L]> = Vec::with_capacity(block + self.warm_up);
        let mut base = start;
        while base < end {
            let stop = (base + block).min(end);
            let horizon = (stop + self.warm_up).min(total);
            while next < horizon {
                let mut v = padded(next);
                forward.step(&mut v);
                ahead.push(v);
                next += 1;
            }
            let mut backward = Cascade::new(&self.sections, &ahead[horizon - 1 - base]);
            for v in ahead[stop - base..horizon - base].iter().rev() {
                backward.step(&mut v.clone());
            }
            // The block's outputs replace its forward values; those of the warm-up stay
            // for the next block.
            for v in ahead[..stop - base].iter_mut().rev() {
                backward.step(v);
            }
            for (k, y) in ahead[..stop - base].iter().enumerate() {
                visit(base - pad + k, y);
            }
            ahead.drain(..stop - base);
            base = stop;
        }
    }

    /// Samples before a range at which [`LowPass::filtfilt_chunk`]'s forward pass starts.
    pub(crate) fn warm_up(&self) -> usize {
        self.warm_up
    }

    /// Samples of reflected signal added at each end of a signal of `n` samples.
    pub fn padding(&self, n: usize) -> usize {
        self.pad.min(n.saturating_sub(1))
    }

    /// Samples at each end that the edge transient of [`LowPass::filtfilt`] may disturb.
    pub fn edge_samples(&self) -> usize {
        (2.0 * self.sample_rate / self.cutoff).ceil() as usize
    }
}

/// Largest modulus of the roots of `z² + a1 z + a2`.
fn pole_radius([a1, a2]: [f64; 2]) -> f64 {
    let disc = a1 * a1 - 4.0 * a2;
    if disc < 0.0 {
        a2.sqrt()
    } else {
        (a1.abs() + disc.sqrt()) / 2.0
    }
}

/// Central-difference derivative of a signal sampled every `dt` seconds; one-sided at the
/// two ends.
pub fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    (0..x.len())
        .map(|k| derivative_at(|j| x[j], x.len(), k, dt))
        .collect()
}

/// [`derivative`] at sample `k` of the signal `x(0), …, x(n − 1)`, for callers that do not
/// keep the signal or its derivative.
#[inline]
pub fn derivative_at(x: impl Fn(usize) -> f64, n: usize, k: usize, dt: f64) -> f64 {
    if n < 2 {
        0.0
    } else if k == 0 {
        (x(1) - x(0)) / dt
    } else if k + 1 == n {
        (x(n - 1) - x(n - 2)) / dt
    } else {
        (x(k + 1) - x(k - 1)) / (2.0 * dt)
    }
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
    fn blocks_filter_like_the_whole_signal() {
        // Long enough for several blocks, at a cut-off as low as the torque filter's.
        let f = LowPass::butterworth(4, 8.0, 1000.0).unwrap();
        let n = SINGLE_BLOCK + 3 * BLOCK + 1234;
        let x: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                [
                    (1.3 * t).sin() + 0.3 * (17.0 * t).cos(),
                    if (k / 700) % 2 == 0 { 1.0 } else { -1.0 },
                ]
            })
            .collect();
        let whole = f.filtfilt_lanes(&x);
        let range = 250..n - 250;
        let mut seen = range.start;
        let mut worst = 0.0_f64;
        f.filtfilt_blocks(
            n,
            range.clone(),
            |k| x[k],
            |k, y| {
                assert_eq!(k, seen);
                seen += 1;
                for l in 0..2 {
                    worst = worst.max((y[l] - whole[k][l]).abs());
                }
            },
        );
        assert_eq!(seen, range.end);
        // Rounding, not truncation: two recursions through poles at radius 0.98 that
        // started apart accumulate different rounding errors of a few 1e-14 (doubling the
        // warm-up changes nothing but which ones).
        assert!(
            worst < 1e-13,
            "blocks differ from the whole signal by {worst}"
        );
        // One block reaching the end: the same arithmetic as filtfilt.
        let short = &x[..20_000];
        let whole = f.filtfilt_lanes(short);
        f.filtfilt_blocks(
            short.len(),
            300..19_700,
            |k| short[k],
            |k, y| {
                assert_eq!(y, &whole[k]);
            },
        );
    }

    #[test]
    fn a_chunk_anywhere_filters_like_the_whole_signal() {
        let f = LowPass::butterworth(4, 8.0, 1000.0).unwrap();
        let n = 300_000;
        let x: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (0.7 * t).sin() + 0.3 * (11.0 * t).cos() + if k % 5000 < 2500 { 0.2 } else { -0.2 }
            })
            .collect();
        let whole = f.filtfilt(&x);
        // Ranges of one block, of one or several within a sweep's chunk (40 000 outputs),
        // and longer than a chunk; the backward pass of the short ones whole or in blocks.
        let ranges = [
            0..1000,
            5..70_000,
            120_000..190_000,
            200_000..240_000,
            250_000..n,
            n - 10..n,
        ];
        for (range, in_blocks) in ranges
            .into_iter()
            .flat_map(|r| [(r.clone(), false), (r, true)])
        {
            let mut got = Vec::new();
            // Reads in order, away from the ends (the padding's reflections read up to
            // `padding` samples from each end), start a warm-up before the range.
            let middle = f.padding(n) + 1..n - f.padding(n) - 1;
            let mut last_middle = None::<usize>;
            f.filtfilt_chunk(
                n,
                range.clone(),
                in_blocks,
                |k| {
                    if middle.contains(&k) {
                        if let Some(prev) = last_middle {
                            assert!(k == prev + 1, "in order: {prev} then {k}");
                        } else {
                            assert!(k + f.warm_up() >= range.start, "warm-up only");
                        }
                        last_middle = Some(k);
                    }
                    [x[k]]
                },
                |k, y| got.push((k, y[0])),
            );
            assert_eq!(got.len(), range.len());
            for (k, y) in got {
                assert!(
                    (y - whole[k]).abs() < 1e-13,
                    "{range:?} at {k}: {y} vs {}",
                    whole[k]
                );
            }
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
