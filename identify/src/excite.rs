//! Excitation trajectories: a finite Fourier series per joint (Swevers et al.), chosen so
//! that the identification regressor is well conditioned, within position and velocity
//! limits, starting at rest at the origin.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DMatrix, SMatrix, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use scara_models::{FourierSeries, GaussianForm, Reference, RobotParams, SignFunction};

use crate::error::IdentifyError;
use crate::params::{friction_slots, mass_slots, NL};
use crate::regressor::{friction_columns, MassRegressor, NonlinearParams};

/// What an excitation must satisfy.
#[derive(Debug, Clone, PartialEq)]
pub struct ExciteSettings {
    /// Harmonics per joint.
    pub harmonics: usize,
    /// Base frequency (Hz); the trajectory repeats every `1/base_freq` seconds.
    pub base_freq: f64,
    /// Largest |angle| per joint (rad).
    pub position_limit: [f64; 2],
    /// Largest |velocity| per joint (rad/s).
    pub velocity_limit: [f64; 2],
    /// Seed of the random starting coefficients.
    pub seed: u64,
    /// Nelder–Mead iterations of the design.
    pub iterations: u64,
}

impl Default for ExciteSettings {
    fn default() -> Self {
        Self {
            harmonics: 5,
            base_freq: 0.1,
            position_limit: [1.2, 1.5],
            velocity_limit: [1.5, 2.0],
            seed: 1,
            iterations: 1500,
        }
    }
}

impl ExciteSettings {
    fn validate(&self) -> Result<(), IdentifyError> {
        if !(1..=20).contains(&self.harmonics) {
            return Err(IdentifyError::setting("harmonics", "must be 1 to 20"));
        }
        if !(self.base_freq.is_finite() && self.base_freq > 0.0) {
            return Err(IdentifyError::setting("base frequency", "must be positive"));
        }
        for v in self.position_limit.iter().chain(&self.velocity_limit) {
            if !(v.is_finite() && *v > 0.0) {
                return Err(IdentifyError::setting(
                    "position and velocity limits",
                    "must be positive",
                ));
            }
        }
        Ok(())
    }
}

/// A designed excitation and how good it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The series: `θd(0) = 0`, `θ̇d(0) = 0`.
    pub series: FourierSeries,
    /// Condition number of the column-scaled regressor along one period.
    pub condition_number: f64,
    /// Largest |angle| and |velocity| reached per joint (rad, rad/s).
    pub peak_position: [f64; 2],
    /// Largest |velocity| per joint (rad/s).
    pub peak_velocity: [f64; 2],
}

/// Precomputed sine and cosine tables on a grid over one period.
struct Grid {
    omega: f64,
    h: usize,
    /// `sin(k ω t_j)`, `cos(k ω t_j)`, row j, column k−1.
    sin: Vec<Vec<f64>>,
    cos: Vec<Vec<f64>>,
}

/// The design problem: shape coefficients in, condition number out.
struct Design<'a> {
    grid: Grid,
    settings: &'a ExciteSettings,
    regressor: MassRegressor,
    friction: NonlinearParams,
    gaussian: GaussianForm,
}

impl Design<'_> {
    /// Coefficients from the free variables: per joint `a_1..a_{N−1}` and `b_1..b_N`;
    /// `a_N = −Σ a_k` makes `θ̇d(0) = 0`, the offset makes `θd(0) = 0`, and each joint is
    /// scaled to touch its tighter limit.
    fn series(&self, u: &[f64]) -> (FourierSeries, [f64; 2], [f64; 2]) {
        let h = self.grid.h;
        let mut a: [Vec<f64>; 2] = Default::default();
        let mut b: [Vec<f64>; 2] = Default::default();
        let per_joint = 2 * h - 1;
        let mut offset = Vector2::zeros();
        let mut peaks = ([0.0; 2], [0.0; 2]);
        for i in 0..2 {
            let v = &u[i * per_joint..(i + 1) * per_joint];
            let mut ai: Vec<f64> = v[..h - 1].to_vec();
            ai.push(-ai.iter().sum::<f64>());
            let bi: Vec<f64> = v[h - 1..].to_vec();
            let q0: f64 = bi
                .iter()
                .enumerate()
                .map(|(k, b)| b / (self.grid.omega * (k + 1) as f64))
                .sum();
            // Peaks over the grid, before scaling.
            let (mut pq, mut pv) = (0.0_f64, 0.0_f64);
            for j in 0..self.grid.sin.len() {
                let (s, c) = (&self.grid.sin[j], &self.grid.cos[j]);
                let mut q = q0;
                let mut dq = 0.0;
                for k in 0..h {
                    let w = self.grid.omega * (k + 1) as f64;
                    q += (ai[k] * s[k] - bi[k] * c[k]) / w;
                    dq += ai[k] * c[k] + bi[k] * s[k];
                }
                pq = pq.max(q.abs());
                pv = pv.max(dq.abs());
            }
            let scale = (self.settings.position_limit[i] / pq.max(1e-12))
                .min(self.settings.velocity_limit[i] / pv.max(1e-12));
            a[i] = ai.iter().map(|x| x * scale).collect();
            b[i] = bi.iter().map(|x| x * scale).collect();
            offset[i] = q0 * scale;
            peaks.0[i] = pq * scale;
            peaks.1[i] = pv * scale;
        }
        (
            FourierSeries {
                base_omega: self.grid.omega,
                offset,
                a,
                b,
            },
            peaks.0,
            peaks.1,
        )
    }

    /// Condition number of the column-scaled regressor of `[m1, m2, m4, fc, fs, fv]`
    /// along the grid, friction at the robot's nominal `ωs, d, c, l`.
    fn condition(&self, series: &FourierSeries) -> f64 {
        let mut g = SMatrix::<f64, NL, NL>::zeros();
        let period = 2.0 * std::f64::consts::PI / self.grid.omega;
        let n = self.grid.sin.len();
        for j in 0..n {
            let r = series.sample(period * j as f64 / n as f64);
            let (_, y) = self.regressor.eval(r.q[1], &r.dq, &r.ddq);
            for i in 0..2 {
                let (pc, ps) = friction_columns(
                    &self.friction,
                    self.gaussian,
                    SignFunction::default(),
                    r.dq[i],
                    r.ddq[i],
                );
                let mut row = [0.0; NL];
                for (j, slot) in mass_slots().into_iter().enumerate() {
                    row[slot] = y[j][i];
                }
                let [coulomb, stat, viscous] = friction_slots(i);
                row[coulomb] = pc;
                row[stat] = ps;
                row[viscous] = r.dq[i];
                for p in 0..NL {
                    for q in 0..NL {
                        g[(p, q)] += row[p] * row[q];
                    }
                }
            }
        }
        // A singular design is as bad as any: capped so that the search's ln stays finite.
        crate::stats::scaled_condition_number(&DMatrix::from_column_slice(NL, NL, g.as_slice()))
            .min(1e12)
    }
}

impl CostFunction for Design<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        let (series, _, _) = self.series(u);
        Ok(self.condition(&series).ln())
    }
}

/// Design an excitation for the geometry and nominal friction of `robot`.
pub fn design(settings: &ExciteSettings, robot: &RobotParams) -> Result<Excitation, IdentifyError> {
    settings.validate()?;
    robot.validate()?;
    let omega = 2.0 * std::f64::consts::PI * settings.base_freq;
    let h = settings.harmonics;
    // Enough points per period to resolve the highest harmonic and the reversals.
    let points = (40 * h).max(200);
    let period = 1.0 / settings.base_freq;
    let (mut sin, mut cos) = (Vec::with_capacity(points), Vec::with_capacity(points));
    for j in 0..points {
        let t = period * j as f64 / points as f64;
        sin.push((1..=h).map(|k| (omega * k as f64 * t).sin()).collect());
        cos.push((1..=h).map(|k| (omega * k as f64 * t).cos()).collect());
    }
    let problem = Design {
        grid: Grid { omega, h, sin, cos },
        settings,
        regressor: MassRegressor::new(robot),
        friction: NonlinearParams::of(robot),
        gaussian: robot.friction.gaussian,
    };
    let dim = 2 * (2 * h - 1);
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let normal = Normal::new(0.0, 1.0).expect("unit normal");
    let u0: Vec<f64> = (0..dim).map(|_| normal.sample(&mut rng)).collect();
    let mut simplex = vec![u0.clone()];
    for k in 0..dim {
        let mut u = u0.clone();
        u[k] += 0.5;
        simplex.push(u);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-8)
        .expect("a positive tolerance is valid");
    let best = Executor::new(&problem, solver)
        .configure(|s| s.max_iters(settings.iterations))
        .run()
        .ok()
        .and_then(|r| r.state().get_best_param().cloned())
        .unwrap_or(u0);
    let (series, peak_position, peak_velocity) = problem.series(&best);
    series.validate()?;
    Ok(Excitation {
        condition_number: problem.condition(&series),
        series,
        peak_position,
        peak_velocity,
    })
}

impl CostFunction for &Design<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        (*self).cost(u)
    }
}

/// Write `series` sampled at `rate` Hz over `duration` seconds as CSV with columns
/// `time,qd1,qd2,dqd1,dqd2,ddqd1,ddqd2` (s, rad, rad/s, rad/s²): the `time,qd1,qd2` that
/// `scara simulate` replays, and the derivatives for checking.
pub fn write_csv<W: std::io::Write>(
    series: &FourierSeries,
    duration: f64,
    rate: f64,
    out: W,
) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(["time", "qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2"])?;
    let n = (duration * rate).round() as usize;
    for k in 0..=n {
        let t = k as f64 / rate;
        let r = series.sample(t);
        w.write_record(
            [t, r.q[0], r.q[1], r.dq[0], r.dq[1], r.ddq[0], r.ddq[1]]
                .iter()
                .enumerate()
                .map(|(c, v)| {
                    if c == 0 {
                        format!("{v:.6}")
                    } else {
                        format!("{v:.12e}")
                    }
                }),
        )?;
    }
    w.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_respects_limits_starts_at_rest_and_beats_a_random_start() {
        let settings = ExciteSettings {
            iterations: 400,
            ..ExciteSettings::default()
        };
        let robot = RobotParams::default();
        let e = design(&settings, &robot).unwrap();
        let r0 = e.series.sample(0.0);
        assert!(r0.q.norm() < 1e-12 && r0.dq.norm() < 1e-12, "{r0:?}");
        // Limits hold on a grid finer than the design's, to a small margin.
        for k in 0..20_000 {
            let r = e.series.sample(k as f64 * 5e-4);
            for i in 0..2 {
                assert!(r.q[i].abs() <= settings.position_limit[i] * 1.01);
                assert!(r.dq[i].abs() <= settings.velocity_limit[i] * 1.01);
            }
        }
        // One limit is reached on each joint.
        for i in 0..2 {
            let touches = (e.peak_position[i] - settings.position_limit[i]).abs() < 1e-9
                || (e.peak_velocity[i] - settings.velocity_limit[i]).abs() < 1e-9;
            assert!(touches);
        }
        let untuned = design(
            &ExciteSettings {
                iterations: 0,
                ..settings.clone()
            },
            &robot,
        )
        .unwrap();
        assert!(
            e.condition_number < untuned.condition_number,
            "designed {} vs random {}",
            e.condition_number,
            untuned.condition_number
        );
        let mut buf = Vec::new();
        write_csv(&e.series, 1.0, 100.0, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(text.lines().count(), 102);
        assert!(text.starts_with("time,qd1,qd2,dqd1,dqd2,ddqd1,ddqd2\n"));
    }

    #[test]
    fn bad_settings_are_rejected() {
        let bad = ExciteSettings {
            harmonics: 0,
            ..ExciteSettings::default()
        };
        assert!(design(&bad, &RobotParams::default()).is_err());
        let bad = ExciteSettings {
            velocity_limit: [1.0, -1.0],
            ..ExciteSettings::default()
        };
        assert!(design(&bad, &RobotParams::default()).is_err());
    }
}
