//! The plant's right-hand side `ẋ = f(t, x, τ)` over any dual number, for exact
//! directional derivatives by forward-mode automatic differentiation (`num-dual`): one
//! evaluation with `Dual64` seeds gives `∂f/∂x · δx + ∂f/∂τ · δτ` to rounding.
//!
//! This is `scara_models::Plant::derivative` written once more, generic over the scalar,
//! operation for operation in the same order: over `f64` it returns the same bits as
//! `Plant::derivative` (the tests check that for every friction law, Gaussian form and sign
//! function), so the derivative is the derivative of exactly the function the FMU
//! integrates. Branches (`sgn`, the cut-offs of `exp` and `tanh`, the Gaussian's `v_i = 0`
//! cases) are taken on the real part, as the `f64` code takes them; at a kink of the exact
//! sign the derivative is the one-sided one of the branch taken.

use num_dual::DualNum;
use scara_models::friction::sgn;
use scara_models::{FrictionModel, FrictionParams, GaussianForm, Plant, SignFunction};

/// A scalar the right-hand side can be evaluated over: `f64`, or a dual number of `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}

impl<D: DualNum<Primitive = f64> + Copy> Scalar for D {}

/// `ẋ = f(t, x, τ)` of `plant` (whose `sign` is the one it runs with).
pub fn derivative<D: Scalar>(plant: &Plant, t: f64, x: &[D; 6], tau: &[D; 2]) -> [D; 6] {
    let k = plant.inertia_constants(t);
    let (s2, c2) = x[1].sin_cos();
    let (dq, af) = ([x[2], x[3]], [x[4], x[5]]);
    let (bc, h) = (c2 * k.b, s2 * k.b);
    let (m11, m12, m22) = (bc * 2.0 + k.a, bc + k.delta, D::from(k.delta));
    let p = &plant.robot.friction;
    let friction = [
        joint_friction(plant.friction, p, 0, plant.sign, dq[0], af[0]),
        joint_friction(plant.friction, p, 1, plant.sign, dq[1], af[1]),
    ];
    let r0 = tau[0] + h * dq[1] * dq[0] + h * (dq[0] + dq[1]) * dq[1] - friction[0];
    let r1 = tau[1] - h * dq[0] * dq[0] - friction[1];
    let det = m11 * m22 - m12 * m12;
    let ddq = [(m22 * r0 - m12 * r1) / det, (m11 * r1 - m12 * r0) / det];
    let kf = 1.0 / plant.accel_filter_tau;
    [
        x[2],
        x[3],
        ddq[0],
        ddq[1],
        (ddq[0] - x[4]) * kf,
        (ddq[1] - x[5]) * kf,
    ]
}

/// `scara_models::friction::joint_friction` over `D`.
fn joint_friction<D: Scalar>(
    model: FrictionModel,
    p: &FrictionParams,
    joint: usize,
    sign: SignFunction,
    v: D,
    a: D,
) -> D {
    let (fc, fs, fv) = (p.fc(joint), p.fs(joint), p.fv(joint));
    match model {
        FrictionModel::None => D::zero(),
        FrictionModel::CoulombViscous => sign_of(sign, v) * fc + v * fv,
        FrictionModel::Stribeck => stribeck(fc, fs, fv, p.ws, sign_of(sign, v), v),
        FrictionModel::StribeckGaussian => {
            let sv = sign_of(sign, v);
            let big_g = reversal_gauss(p.ws, p.d, p.c, v * v, a.abs(), a * sgn(v.re()));
            let fg = if big_g.re() == 0.0 {
                D::zero()
            } else {
                let (kc, ks) = amplitude_factors(p.gaussian, sv, sign_of_acceleration(sign, a));
                (ks * fs + kc * p.l * fc) * big_g
            };
            stribeck(fc, fs, fv, p.ws, sv, v) - fg
        }
    }
}

/// `SignFunction::of` over `D`.
fn sign_of<D: Scalar>(sign: SignFunction, v: D) -> D {
    match sign {
        SignFunction::Exact => D::from(sgn(v.re())),
        SignFunction::Smooth { epsilon, .. } => {
            let x = v / epsilon;
            if x.re().abs() > 19.5 {
                D::from(x.re().signum())
            } else {
                x.tanh()
            }
        }
    }
}

/// `SignFunction::of_acceleration` over `D` (the septic ramp of the smooth sign).
fn sign_of_acceleration<D: Scalar>(sign: SignFunction, a: D) -> D {
    match sign {
        SignFunction::Exact => D::from(sgn(a.re())),
        SignFunction::Smooth { accel_epsilon, .. } => {
            let x = a / accel_epsilon;
            if x.re() >= 1.0 {
                D::one()
            } else if x.re() <= -1.0 {
                -D::one()
            } else {
                let x2 = x * x;
                x * (D::from(35.0) + x2 * (D::from(-35.0) + x2 * (D::from(21.0) - x2 * 5.0))) / 16.0
            }
        }
    }
}

/// `GaussianForm::amplitude_factors` over `D`: `(k_c, k_s)`.
fn amplitude_factors<D: Scalar>(form: GaussianForm, sv: D, sa: D) -> (D, D) {
    match form {
        GaussianForm::Odd => (sv, sv * sv * sa),
        GaussianForm::Printed => (D::one(), sv * sa),
    }
}

/// (16) without its last term, over `D`.
fn stribeck<D: Scalar>(fc: f64, fs: f64, fv: f64, ws: f64, sv: D, v: D) -> D {
    let r = v / ws;
    (gauss(r * r) * (fs - fc) + fc) * sv + v * fv
}

/// `scara_models::friction::gauss` over `D`.
fn gauss<D: Scalar>(r2: D) -> D {
    if r2.re() > 40.0 {
        D::zero()
    } else {
        (-r2).exp()
    }
}

/// The Gaussian of (17) over `D`, with the branches of the `f64` code.
fn reversal_gauss<D: Scalar>(ws: f64, d: f64, c: f64, v2: D, abs_a: D, a_sgn_v: D) -> D {
    let vi = (abs_a * d + a_sgn_v * c) * ws;
    let vi2 = vi * vi;
    if vi2.re() > 0.0 {
        gauss(v2 / vi2)
    } else if vi.re() == 0.0 || v2.re() > 0.0 {
        D::zero()
    } else {
        D::one()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use scara_models::plant::State;

    /// Every configuration of the friction law the plant FMU can be set to.
    pub(crate) fn plants() -> Vec<Plant> {
        let mut plants = Vec::new();
        for friction in FrictionModel::ALL {
            for gaussian in GaussianForm::ALL {
                for sign in [SignFunction::Exact, SignFunction::default()] {
                    let mut p = Plant {
                        friction,
                        sign,
                        payload: 0.4,
                        ..Plant::default()
                    };
                    p.robot.friction.gaussian = gaussian;
                    plants.push(p);
                }
            }
        }
        plants
    }

    #[test]
    fn over_f64_it_is_the_models_right_hand_side_to_the_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for plant in plants() {
            for k in 0..2000 {
                // Velocities and accelerations across the scales of the signs, and exact
                // zeros (rest, zero acceleration), where the branches are.
                let scale = [1e-5, 1e-3, 0.05, 2.0][k % 4];
                let mut x = [0.0; 6];
                for (i, xi) in x.iter_mut().enumerate() {
                    *xi = rng.random_range(-1.0..1.0) * if i < 2 { 3.0 } else { scale };
                }
                if k % 7 == 0 {
                    x[2 + k % 2] = 0.0;
                }
                if k % 11 == 0 {
                    x[4 + k % 2] = 0.0;
                }
                let tau = [rng.random_range(-2.0..2.0), rng.random_range(-1.0..1.0)];
                let t = rng.random_range(0.0..10.0);
                let expected = plant.derivative(t, &State::from(x), &Vector2::new(tau[0], tau[1]));
                let got = derivative(&plant, t, &x, &tau);
                for i in 0..6 {
                    assert_eq!(
                        got[i].to_bits(),
                        expected[i].to_bits(),
                        "{plant:?} x = {x:?} tau = {tau:?} component {i}"
                    );
                }
            }
        }
    }
}
