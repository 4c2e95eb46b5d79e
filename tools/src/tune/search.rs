//! The worst `‖Φ‖` (26) over the fit's 95 % confidence region and the operating envelope:
//! uniform samples, then Nelder–Mead (argmin) from the largest, on a point that is
//! projected back into the region.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DVector, Vector2, Vector4};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use scara_models::certificate::uncertainty_at;
use scara_models::{ControlInput, ModelBasedPd, Reference};

use crate::envelope::{Condition, Envelope};
use crate::fit_region::FitRegion;

/// Length of a search vector: 13 whitened parameter deviations, 3 envelope fractions
/// (payload, amplitude, speed), the time fraction of the reference's span, the phase of the
/// mass error, the error `[e1, e2, ė1, ė2]`, and the filtered acceleration's deviation
/// from `θ̈d` (as fractions of [`Search::accel_deviation`]).
const DIM: usize = 24;

/// One operating point of the search, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Whitened parameter deviation, `‖z‖ ≤ c`.
    pub z: DVector<f64>,
    /// Payload, amplitude and speed.
    pub condition: Condition,
    /// Time on the reference (s).
    pub t: f64,
    /// `sin(ω t)` of the mass error, in `[−1, 1]`.
    pub phase: f64,
    /// Tracking error `e` (rad) and `ė` (rad/s), `‖ê‖ ≤ r`.
    pub error: Vector4<f64>,
    /// What the controller sees there.
    pub input: ControlInput,
    /// The plant's filtered acceleration, which its friction reads (rad/s²).
    pub af: Vector2<f64>,
    /// `‖Φ‖` there (N·m); 0 where the parameters are not a valid robot.
    pub phi: f64,
}

/// What the search needs.
pub struct Search<'a> {
    /// The fit.
    pub region: &'a FitRegion,
    /// The envelope.
    pub envelope: &'a Envelope,
    /// The controller's PD part and nominal model.
    pub pd: &'a ModelBasedPd,
    /// Radius of the error ball `‖ê‖ ≤ r`.
    pub error_radius: f64,
    /// How far the plant's filtered acceleration may be from `θ̈d`, per joint (rad/s²):
    /// in a closed loop it follows the actual `θ̈`, which transients and a high-gain
    /// robust term shake far from the reference's.
    pub accel_deviation: f64,
}

/// What the search found.
pub struct Found {
    /// The worst point.
    pub worst: Point,
    /// The largest `‖Φ‖` among the uniform samples alone (before local maximisation).
    pub sampled_max: f64,
    /// What the controller sees at every sample: where the torque limits are checked.
    pub inputs: Vec<ControlInput>,
    /// Samples drawn and Nelder–Mead iterations run.
    pub samples: usize,
    /// Nelder–Mead iterations run in all.
    pub iterations: u64,
}

fn project(v: &mut [f64], radius: f64) {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > radius {
        v.iter_mut().for_each(|x| *x *= radius / n);
    }
}

impl Search<'_> {
    /// Decode a search vector into a point (projected into the region) and evaluate it.
    pub fn decode(&self, u: &[f64]) -> Point {
        let mut z = u[..13].to_vec();
        project(&mut z, self.region.radius95());
        let condition = self.envelope.condition([u[13], u[14], u[15]]);
        let t = u[16].clamp(0.0, 1.0) * self.envelope.span(&condition);
        let phase = u[17].clamp(-1.0, 1.0);
        let mut e = u[18..22].to_vec();
        project(&mut e, self.error_radius);
        let error = Vector4::new(e[0], e[1], e[2], e[3]);
        let r = self.envelope.reference(&condition).sample(t);
        let input = ControlInput {
            q: r.q + Vector2::new(e[0], e[1]),
            dq: r.dq + Vector2::new(e[2], e[3]),
            reference: r,
        };
        let af = r.ddq
            + Vector2::new(u[22].clamp(-1.0, 1.0), u[23].clamp(-1.0, 1.0)) * self.accel_deviation;
        let z = DVector::from_vec(z);
        let phi = match self.region.robot(&self.region.at(&z)) {
            Some(robot) => {
                let plant = self.envelope.plant(robot, &condition);
                let truth = plant.inertia_constants_at_phase(phase);
                uncertainty_at(&plant, &truth, self.pd, &input, &af).norm()
            }
            None => 0.0,
        };
        Point {
            z,
            condition,
            t,
            phase,
            error,
            input,
            af,
            phi: if phi.is_finite() { phi } else { 0.0 },
        }
    }

    /// A uniform draw: the parameters on the surface of the ellipsoid four times in five
    /// (a norm of a function nearly affine in them peaks there), inside it otherwise; the
    /// error on the surface of its ball half the time.
    fn draw(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let mut u = vec![0.0; DIM];
        let c = self.region.radius95();
        let ball = |u: &mut [f64], radius: f64, surface: bool, rng: &mut ChaCha8Rng| {
            for x in u.iter_mut() {
                *x = StandardNormal.sample(rng);
            }
            let n = u.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
            let r = if surface {
                radius
            } else {
                radius * rng.random::<f64>().powf(1.0 / u.len() as f64)
            };
            u.iter_mut().for_each(|x| *x *= r / n);
        };
        let on_surface = rng.random_bool(0.8);
        ball(&mut u[..13], c, on_surface, rng);
        for k in 13..17 {
            u[k] = rng.random::<f64>();
        }
        u[17] = rng.random_range(-1.0..=1.0);
        let on_surface = rng.random_bool(0.5);
        ball(&mut u[18..22], self.error_radius, on_surface, rng);
        u[22] = rng.random_range(-1.0..=1.0);
        u[23] = rng.random_range(-1.0..=1.0);
        u
    }

    /// Draw `samples` points, then maximise locally from the `starts` largest.
    pub fn run(&self, samples: usize, starts: usize, iterations: u64, seed: u64) -> Found {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut drawn: Vec<(f64, Vec<f64>)> = Vec::with_capacity(samples);
        let mut inputs = Vec::with_capacity(samples);
        for _ in 0..samples {
            let u = self.draw(&mut rng);
            let p = self.decode(&u);
            inputs.push(p.input);
            drawn.push((p.phi, u));
        }
        drawn.sort_by(|a, b| b.0.total_cmp(&a.0));
        let sampled_max = drawn.first().map_or(0.0, |d| d.0);
        let mut best = drawn
            .first()
            .map(|d| d.1.clone())
            .unwrap_or_else(|| vec![0.0; DIM]);
        let mut best_phi = sampled_max;
        let mut total_iterations = 0;
        let c = self.region.radius95();
        for (_, u0) in drawn.iter().take(starts) {
            let mut simplex = vec![u0.clone()];
            for k in 0..DIM {
                let mut u = u0.clone();
                u[k] += match k {
                    0..13 => 0.25 * c,
                    13..18 | 22..24 => 0.1,
                    18..22 => 0.25 * self.error_radius.max(1e-6),
                    _ => 0.1,
                };
                simplex.push(u);
            }
            let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-10) else {
                continue;
            };
            let Ok(result) = Executor::new(Negated(self), solver)
                .configure(|s| s.max_iters(iterations))
                .run()
            else {
                continue;
            };
            total_iterations += result.state().get_iter();
            if let Some(u) = result.state().get_best_param() {
                let phi = self.decode(u).phi;
                if phi > best_phi {
                    best_phi = phi;
                    best = u.clone();
                }
            }
        }
        Found {
            worst: self.decode(&best),
            sampled_max,
            inputs,
            samples,
            iterations: total_iterations,
        }
    }
}

/// `−‖Φ‖`, for a minimiser.
struct Negated<'a, 'b>(&'a Search<'b>);

impl CostFunction for Negated<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(-self.0.decode(u).phi)
    }
}
