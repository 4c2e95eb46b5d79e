//! The machinery of a sweep over a prepared log: what the friction model reads at each
//! sample ([`Motion`]), the friction columns of several parameter sets at once
//! ([`PointSet`]), the robust weights read in order ([`Weights`]) and sums taken as a dot
//! product over stored columns would take them ([`Sums`]). [`crate::dataset`] runs the
//! sweeps.

use scara_models::friction::FrictionSample;

use crate::filter::derivative_at;
use crate::params::NN;
use crate::regressor::NonlinearParams;

/// What the friction regressor reads at each sample of a log, per joint: the velocity
/// (rad/s), and the acceleration of the Gaussian term (rad/s²), a causal first-order
/// low-pass of the differentiated velocity. The latter is kept only near the ends of the
/// log, where the filter's padding reads it out of order; elsewhere a sweep, which reads
/// the samples in order, runs the low-pass again: as cheap as reading it, and a third of
/// a dataset's memory less.
#[derive(Debug, Clone)]
pub(crate) struct Motion {
    /// Per sample, both joints (rad/s).
    pub(crate) velocity: Vec<[f64; 2]>,
    dt: f64,
    /// `1 − exp(−dt/τ)` of the low-pass; `None`: the acceleration itself.
    alpha: Option<f64>,
    /// The Gaussian term's acceleration at samples `0..head.len()`, and from `tail_start`.
    head: Vec<[f64; 2]>,
    tail_start: usize,
    tail: Vec<[f64; 2]>,
    /// The acceleration at every [`CHECKPOINT`]-th sample, from which a reader can start
    /// anywhere ([`Motion::reader_at`]) with the numbers of one that read from the start.
    checkpoints: Vec<[f64; 2]>,
}

/// Samples between the checkpoints of [`Motion`].
const CHECKPOINT: usize = 1 << 10;

impl Motion {
    /// `velocity` (per sample, both joints) and its low-pass of time constant `tau` (or
    /// none), kept at `edge` samples at each end.
    pub(crate) fn new(velocity: Vec<[f64; 2]>, dt: f64, tau: Option<f64>, edge: usize) -> Self {
        let n = velocity.len();
        let alpha = tau.map(|tau| 1.0 - (-dt / tau).exp());
        let head_len = edge.min(n);
        let tail_start = n.saturating_sub(edge).max(head_len);
        let mut motion = Self {
            velocity,
            dt,
            alpha,
            head: Vec::new(),
            tail_start,
            tail: Vec::new(),
            checkpoints: Vec::new(),
        };
        let (mut head, mut tail) = (
            Vec::with_capacity(head_len),
            Vec::with_capacity(n - tail_start),
        );
        let mut checkpoints = Vec::with_capacity(n.div_ceil(CHECKPOINT));
        let mut reader = motion.reader();
        for k in 0..n {
            let a = reader.filtered(&motion, k);
            if k % CHECKPOINT == 0 {
                checkpoints.push(a);
            }
            if k < head_len {
                head.push(a);
            } else if k >= tail_start {
                tail.push(a);
            }
        }
        (motion.head, motion.tail, motion.checkpoints) = (head, tail, checkpoints);
        motion
    }

    pub(crate) fn len(&self) -> usize {
        self.velocity.len()
    }

    /// The differentiated velocity of joint `i` at sample `k` (rad/s²).
    pub(crate) fn acceleration(&self, i: usize, k: usize) -> f64 {
        derivative_at(|j| self.velocity[j][i], self.len(), k, self.dt)
    }

    /// A reader of the samples: in order away from the ends.
    pub(crate) fn reader(&self) -> MotionReader {
        MotionReader {
            state: [0.0; 2],
            next: 0,
        }
    }

    /// A reader whose samples in order start at `k`: the same numbers as a
    /// [`Motion::reader`] that read every sample before.
    pub(crate) fn reader_at(&self, k: usize) -> MotionReader {
        if k == 0 || k < self.head.len() {
            // The stored head sets the state where it ends.
            return self.reader();
        }
        let c = (k - 1) / CHECKPOINT;
        let mut reader = MotionReader {
            state: self.checkpoints[c],
            next: c * CHECKPOINT + 1,
        };
        while reader.next < k {
            reader.filtered(self, reader.next);
        }
        reader
    }
}

/// The state of the Gaussian term's low-pass while a sweep reads a [`Motion`].
pub(crate) struct MotionReader {
    state: [f64; 2],
    /// The sample whose acceleration the state gives next.
    next: usize,
}

impl MotionReader {
    /// `[[v, a]; 2]` of sample `k`: anywhere within the kept ends, in order elsewhere.
    #[inline]
    pub(crate) fn at(&mut self, m: &Motion, k: usize) -> [[f64; 2]; 2] {
        let a = if k < m.head.len() {
            if k + 1 == m.head.len() {
                (self.state, self.next) = (m.head[k], k + 1);
            }
            m.head[k]
        } else if k >= m.tail_start {
            m.tail[k - m.tail_start]
        } else {
            self.filtered(m, k)
        };
        let v = m.velocity[k];
        [[v[0], a[0]], [v[1], a[1]]]
    }

    /// The low-passed acceleration at `k`, the next sample in order.
    #[inline]
    pub(crate) fn filtered(&mut self, m: &Motion, k: usize) -> [f64; 2] {
        assert_eq!(k, self.next, "samples in order away from the ends");
        for i in 0..2 {
            let a = m.acceleration(i, k);
            self.state[i] = match m.alpha {
                // Causal first-order low-pass `ẏ = (a − y)/τ`, exact for a signal held
                // over each step, starting at the first acceleration.
                Some(alpha) => {
                    let y = if k == 0 { a } else { self.state[i] };
                    y + alpha * (a - y)
                }
                None => a,
            };
        }
        self.next += 1;
        self.state
    }
}

/// Sums over the `n` rows of a column streamed row by row, in the association of a dot
/// product over stored columns: four interleaved partial sums over the first `4⌊n/4⌋`
/// rows (which lets the compiler vectorise a stored dot product), the rest in sequence.
pub(crate) struct Sums<const K: usize> {
    n4: usize,
    acc: [[f64; 4]; K],
    tail: [f64; K],
}

impl<const K: usize> Sums<K> {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n4: n - n % 4,
            acc: [[0.0; 4]; K],
            // `Iterator::sum` of floats starts from −0.
            tail: [-0.0; K],
        }
    }

    #[inline]
    pub(crate) fn add(&mut self, row: usize, terms: &[f64; K]) {
        if row < self.n4 {
            let l = row % 4;
            for (a, t) in self.acc.iter_mut().zip(terms) {
                a[l] += t;
            }
        } else {
            for (a, t) in self.tail.iter_mut().zip(terms) {
                *a += t;
            }
        }
    }

    pub(crate) fn totals(&self) -> [f64; K] {
        let mut out = [0.0; K];
        for k in 0..K {
            let a = &self.acc[k];
            out[k] = (a[0] + a[1]) + (a[2] + a[3]) + self.tail[k];
        }
        out
    }
}

/// Nonlinear parameter sets evaluated at each sample together: a set that shares `ωs`
/// with an earlier one shares its Stribeck Gaussian, one that shares `ωs, d, c` its
/// reversal Gaussian too (the neighbours of a forward difference differ from their base
/// in one parameter), so that each `exp` is taken once.
pub(crate) struct PointSet<'a> {
    points: &'a [NonlinearParams],
    inv_ws2: Vec<f64>,
    /// The point whose Stribeck Gaussian each point takes.
    stribeck_of: Vec<usize>,
    /// The point whose reversal Gaussian each point takes.
    reversal_of: Vec<usize>,
}

/// Most points a sweep evaluates together.
const MAX_POINTS: usize = 1 + 2 * NN;

impl<'a> PointSet<'a> {
    pub(crate) fn new(points: &'a [NonlinearParams]) -> Self {
        assert!(points.len() <= MAX_POINTS, "at most {MAX_POINTS} points");
        let first = |same: &dyn Fn(&NonlinearParams, &NonlinearParams) -> bool| -> Vec<usize> {
            (0..points.len())
                .map(|j| (0..j).find(|&k| same(&points[k], &points[j])).unwrap_or(j))
                .collect()
        };
        Self {
            points,
            inv_ws2: points.iter().map(|p| 1.0 / (p.ws * p.ws)).collect(),
            stribeck_of: first(&|a, b| a.ws == b.ws),
            reversal_of: first(&|a, b| a.ws == b.ws && a.d == b.d && a.c == b.c),
        }
    }

    /// `out(j, (φc, φs))` for each point `j` at `sample`.
    #[inline]
    pub(crate) fn columns(&self, sample: &FrictionSample, mut out: impl FnMut(usize, (f64, f64))) {
        let mut g = [0.0; MAX_POINTS];
        let mut big_g = [0.0; MAX_POINTS];
        for (j, p) in self.points.iter().enumerate() {
            g[j] = match self.stribeck_of[j] {
                k if k == j => sample.stribeck(self.inv_ws2[j]),
                k => g[k],
            };
            big_g[j] = match self.reversal_of[j] {
                k if k == j => sample.reversal(p.ws, p.d, p.c),
                k => big_g[k],
            };
            out(j, sample.columns_from(g[j], big_g[j], p.l));
        }
    }
}

/// The robust weights of both joints, read row by row in increasing order.
pub(crate) struct Weights<'a> {
    /// Each joint's rows weighing less than 1, with their weights; `None`: all weigh 1.
    pub(crate) lists: Option<[&'a [(u32, f64)]; 2]>,
    /// Position in each list of the next row weighing less than 1.
    pub(crate) next: [usize; 2],
}

impl Weights<'_> {
    /// The weights of `row`, which must follow the row asked before.
    #[inline]
    pub(crate) fn at(&mut self, row: usize) -> [f64; 2] {
        let Some(lists) = &self.lists else {
            return [1.0, 1.0];
        };
        let mut w = [1.0, 1.0];
        for i in 0..2 {
            if let Some(&(r, v)) = lists[i].get(self.next[i]) {
                debug_assert!(r as usize >= row, "rows in increasing order");
                if r as usize == row {
                    w[i] = v;
                    self.next[i] += 1;
                }
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reader_started_anywhere_reads_what_one_from_the_start_reads() {
        let n = 10_000;
        let velocity: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                [(3.0 * t).sin(), (0.5 * t).cos() * (7.0 * t).sin()]
            })
            .collect();
        let motion = Motion::new(velocity, 1e-3, Some(0.01), 40);
        let mut reader = motion.reader();
        let all: Vec<[[f64; 2]; 2]> = (0..n).map(|k| reader.at(&motion, k)).collect();
        for start in [0, 1, 39, 40, 41, 1023, 1024, 1025, 5000, n - 41, n - 1] {
            let mut r = motion.reader_at(start);
            for (k, expected) in all.iter().enumerate().skip(start) {
                assert_eq!(&r.at(&motion, k), expected, "from {start} at {k}");
            }
        }
    }
}
