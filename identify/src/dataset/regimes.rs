//! Where the samples of a [`Dataset`] are: in dwells at rest, which the fit leaves out,
//! or near velocity reversals, and how a residual's energy shares out between them.

use super::Dataset;
use crate::fit::FitSettings;
use crate::params::Estimate;

/// Where a residual's energy lies: in the dwells at rest and near velocity reversals,
/// each as `(share of Σ r², share of the rows)`. A share of energy well above the share
/// of rows says the residual concentrates there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegimeShares {
    /// Dwells at rest.
    pub rest: (f64, f64),
    /// Near velocity reversals, outside the dwells.
    pub reversal: (f64, f64),
    /// Number of dwells at rest (runs of consecutive rows at rest).
    pub dwells: usize,
    /// Number of runs of consecutive rows near reversals.
    pub reversals: usize,
}

/// Runs of consecutive rows in `rows` (increasing).
fn episodes(rows: &[u32]) -> usize {
    rows.windows(2).filter(|w| w[1] != w[0] + 1).count() + usize::from(!rows.is_empty())
}

/// What a dwell at rest is: a joint held by friction, where the friction is whatever
/// holds it (anything up to `fs`), not a function of the measured velocity, so that its
/// samples say nothing the friction law could fit. A dwell is a run of at least
/// `duration` seconds over which the joint's filtered velocity stays below `speed`.
/// A reversal at acceleration `a` crosses that band in `2 speed/|a|`: with the defaults
/// (0.01 rad/s, 0.1 s) every reversal at `|a| ≥ 0.2` rad/s² stays in the fit, and with it
/// the samples that inform the Gaussian term; a joint that sticks at a reversal for
/// longer is held, and leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestDwell {
    /// Largest filtered `|θ̇|` of a joint at rest (rad/s).
    pub speed: f64,
    /// Shortest dwell (s).
    pub duration: f64,
}

impl Default for RestDwell {
    fn default() -> Self {
        Self {
            speed: 0.01,
            duration: 0.1,
        }
    }
}

/// The kept samples `lo..hi` of one joint in dwells at rest, and those near a reversal
/// outside them (within half a period of the torque filter's `cutoff` (Hz) of a sign
/// change of the velocity `v`: as far as the parallel filter spreads a friction step), each
/// in increasing order.
pub(super) fn regimes(
    v: impl Fn(usize) -> f64,
    lo: usize,
    hi: usize,
    dt: f64,
    settings: &FitSettings,
    cutoff: f64,
) -> (Vec<usize>, Vec<usize>) {
    let mut rest = Vec::new();
    if let Some(dwell) = settings.rest {
        let shortest = (dwell.duration / dt).ceil().max(1.0) as usize;
        let mut run_start = None;
        for k in lo..=hi {
            let slow = k < hi && v(k).abs() < dwell.speed;
            match (slow, run_start) {
                (true, None) => run_start = Some(k),
                (false, Some(start)) => {
                    if k - start >= shortest {
                        rest.extend(start..k);
                    }
                    run_start = None;
                }
                _ => {}
            }
        }
    }
    let half = ((0.5 / cutoff) / dt).round() as usize;
    let mut near = vec![false; hi - lo];
    let mut last_sign = 0.0;
    for k in lo..hi {
        let s = v(k).signum();
        if v(k) != 0.0 {
            if last_sign != 0.0 && s != last_sign {
                let (a, b) = (k.saturating_sub(half).max(lo), (k + half).min(hi));
                near[a - lo..b - lo].iter_mut().for_each(|x| *x = true);
            }
            last_sign = s;
        }
    }
    let mut at_rest = rest.iter().peekable();
    let reversal = (lo..hi)
        .filter(|&k| {
            let resting = at_rest.next_if(|&&r| r == k).is_some();
            near[k - lo] && !resting
        })
        .collect();
    (rest, reversal)
}

impl Dataset {
    /// The weights that exclude the dwells at rest and nothing else; `None` without
    /// dwells.
    pub(super) fn rest_weights(&self) -> Option<[Vec<(u32, f64)>; 2]> {
        if self.rest.iter().all(Vec::is_empty) {
            return None;
        }
        Some([0, 1].map(|i| self.rest[i].iter().map(|&r| (r, 0.0)).collect()))
    }

    /// Rows fitted per joint: the kept rows outside the dwells at rest.
    pub fn fitted_rows(&self) -> [usize; 2] {
        [0, 1].map(|i| self.n - self.rest[i].len())
    }

    /// Residuals fitted (both joints): [`Dataset::residual_count`] less the rows in
    /// dwells at rest.
    pub fn fitted_count(&self) -> usize {
        self.fitted_rows().iter().sum()
    }

    /// Per joint, the kept rows in dwells at rest ([`RestDwell`]), in row order.
    pub fn rest_rows(&self) -> [&[u32]; 2] {
        [&self.rest[0][..], &self.rest[1][..]]
    }

    /// Per joint, the kept rows near a velocity reversal outside the dwells, in row
    /// order.
    pub fn reversal_rows(&self) -> [&[u32]; 2] {
        [&self.reversal[0][..], &self.reversal[1][..]]
    }

    /// Per joint, the share of the residual energy `Σ r²` of estimate `e` over all kept
    /// rows that falls in the dwells at rest and near reversals, with the share of the
    /// rows there: where the residual concentrates ([`RegimeShares`]).
    pub fn regime_shares(&self, e: &Estimate) -> [RegimeShares; 2] {
        let mut energy = [[0.0; 3]; 2];
        let mut next = [[0usize; 2]; 2];
        self.sweep::<4>(std::slice::from_ref(&e.nonlinear), |row, fixed, _, phi| {
            for i in 0..2 {
                let r = fixed[i].residual(i, &e.linear, (phi[2 * i], phi[2 * i + 1]));
                let lists = [&self.rest[i], &self.reversal[i]];
                let mut regime = 2;
                for (k, list) in lists.iter().enumerate() {
                    if list.get(next[i][k]).is_some_and(|&x| x as usize == row) {
                        next[i][k] += 1;
                        regime = regime.min(k);
                    }
                }
                energy[i][regime] += r * r;
            }
        });
        [0, 1].map(|i| {
            let total = energy[i].iter().sum::<f64>().max(f64::MIN_POSITIVE);
            let n = self.n.max(1) as f64;
            RegimeShares {
                dwells: episodes(&self.rest[i]),
                reversals: episodes(&self.reversal[i]),
                rest: (energy[i][0] / total, self.rest[i].len() as f64 / n),
                reversal: (energy[i][1] / total, self.reversal[i].len() as f64 / n),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episodes_count_runs_of_consecutive_rows() {
        assert_eq!(episodes(&[]), 0);
        assert_eq!(episodes(&[4]), 1);
        assert_eq!(episodes(&[1, 2, 3, 7, 8, 20]), 3);
    }
}
