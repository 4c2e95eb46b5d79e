//! The torque model written as regressors: linear in the masses `m1, m2, m4` and, for
//! given `ωs, d, c, l`, linear in each joint's `fc, fs, fv` (MODEL.md section 5).

use nalgebra::Vector2;
use scara_models::friction::FrictionSample;
use scara_models::{GaussianForm, InertiaConstants, RobotParams, SignFunction};

/// The rigid-body torque `M(q) q̈ + C(q, q̇) q̇` as `τ0 + Σ_j m_j Y_j`: `τ0` from the CAD
/// inertias and the motor mass (`I1, I2, m3`), `Y_j` the torque per kilogram of `m1`,
/// `m2`, `m4`.
///
/// `M` and `C` are linear in the inertia constants `a, b, δ`, which are affine in the
/// masses; the increments per kilogram are taken from [`InertiaConstants::new`] itself,
/// so the regressor cannot drift from the model crate's equations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassRegressor {
    base: InertiaConstants,
    per_kg: [InertiaConstants; 3],
}

impl MassRegressor {
    /// The regressor for the robot's geometry and CAD inertias (its masses are ignored).
    pub fn new(robot: &RobotParams) -> Self {
        let base = InertiaConstants::new(robot, 0.0, 0.0, 0.0);
        let unit = |m1, m2, m4| {
            let k = InertiaConstants::new(robot, m1, m2, m4);
            InertiaConstants {
                a: k.a - base.a,
                b: k.b - base.b,
                delta: k.delta - base.delta,
            }
        };
        Self {
            base,
            per_kg: [
                unit(1.0, 0.0, 0.0),
                unit(0.0, 1.0, 0.0),
                unit(0.0, 0.0, 1.0),
            ],
        }
    }

    /// `(τ0, [Y_m1, Y_m2, Y_m4])` at angle `q2`, velocities `dq`, accelerations `ddq`.
    #[inline]
    pub fn eval(
        &self,
        q2: f64,
        dq: &Vector2<f64>,
        ddq: &Vector2<f64>,
    ) -> (Vector2<f64>, [Vector2<f64>; 3]) {
        let (s, c) = q2.sin_cos();
        // Torque per unit of a, b, δ ((5)–(13) corrected).
        let phi_a = Vector2::new(ddq[0], 0.0);
        let phi_b = Vector2::new(
            2.0 * c * ddq[0] + c * ddq[1] - s * dq[1] * dq[0] - s * (dq[0] + dq[1]) * dq[1],
            c * ddq[0] + s * dq[0] * dq[0],
        );
        let phi_d = Vector2::new(ddq[1], ddq[0] + ddq[1]);
        let torque = |k: &InertiaConstants| phi_a * k.a + phi_b * k.b + phi_d * k.delta;
        (
            torque(&self.base),
            [
                torque(&self.per_kg[0]),
                torque(&self.per_kg[1]),
                torque(&self.per_kg[2]),
            ],
        )
    }
}

/// The nonlinear friction parameters, shared by both joints: the outer search's unknowns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonlinearParams {
    /// Stribeck velocity ωs (rad/s).
    pub ws: f64,
    /// Gaussian-width coefficient of the acceleration sign.
    pub d: f64,
    /// Gaussian-width coefficient of the velocity sign.
    pub c: f64,
    /// Share of Coulomb friction in the Gaussian amplitude.
    pub l: f64,
}

impl NonlinearParams {
    /// The values of a robot file.
    pub fn of(robot: &RobotParams) -> Self {
        let f = &robot.friction;
        Self {
            ws: f.ws,
            d: f.d,
            c: f.c,
            l: f.l,
        }
    }

    /// As an array `[ωs, d, c, l]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.ws, self.d, self.c, self.l]
    }

    /// From an array `[ωs, d, c, l]`.
    pub fn from_array(v: [f64; 4]) -> Self {
        Self {
            ws: v[0],
            d: v[1],
            c: v[2],
            l: v[3],
        }
    }

    /// The same torques with the convention `c ≥ d` (MODEL.md: `d` and `c` enter only
    /// through `|d + c|` and `|d − c|`). Returns the canonical values and whether a swap
    /// was needed.
    pub fn canonical(self) -> (Self, bool) {
        if self.d > self.c {
            (
                Self {
                    d: self.c,
                    c: self.d,
                    ..self
                },
                true,
            )
        } else {
            (self, false)
        }
    }
}

/// A joint's friction regressor: `F = fc·φc + fs·φs + fv·v` for the modified Stribeck
/// model (16)–(17) in `form` with the given nonlinear parameters; returns `(φc, φs)`
/// (the model crate's [`FrictionSample`], which also holds the expansion).
#[inline]
pub fn friction_columns(
    p: &NonlinearParams,
    form: GaussianForm,
    sign: SignFunction,
    v: f64,
    a: f64,
) -> (f64, f64) {
    FrictionSample::new(form, sign, v, a).columns(p.ws, p.d, p.c, p.l, 1.0 / (p.ws * p.ws))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Lcg(u64);
    impl Lcg {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    #[test]
    fn mass_regressor_reproduces_m_and_c() {
        let robot = RobotParams {
            m1: 0.7,
            m2: 0.45,
            m4: 3.3,
            ..RobotParams::default()
        };
        let reg = MassRegressor::new(&robot);
        let k = InertiaConstants::nominal(&robot);
        let mut rng = Lcg(3);
        for _ in 0..200 {
            let q2 = rng.uniform(-3.0, 3.0);
            let dq = Vector2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
            let ddq = Vector2::new(rng.uniform(-9.0, 9.0), rng.uniform(-9.0, 9.0));
            let expected = k.inertia_matrix(q2) * ddq + k.coriolis_matrix(q2, &dq) * dq;
            let (t0, y) = reg.eval(q2, &dq, &ddq);
            let got = t0 + y[0] * robot.m1 + y[1] * robot.m2 + y[2] * robot.m4;
            assert!(
                (got - expected).norm() < 1e-12 * (1.0 + expected.norm()),
                "{got} vs {expected}"
            );
        }
    }

    #[test]
    fn swapping_d_and_c_changes_no_torque() {
        let p = NonlinearParams {
            ws: 0.04,
            d: 2.5,
            c: 0.9,
            l: 0.2,
        };
        let (q, swapped) = p.canonical();
        assert!(swapped && q.d == 0.9 && q.c == 2.5);
        let mut rng = Lcg(9);
        for _ in 0..500 {
            let (v, a) = (rng.uniform(-0.3, 0.3), rng.uniform(-4.0, 4.0));
            for form in GaussianForm::ALL {
                let x = friction_columns(&p, form, SignFunction::Exact, v, a);
                let y = friction_columns(&q, form, SignFunction::Exact, v, a);
                assert!((x.0 - y.0).abs() < 1e-15 && (x.1 - y.1).abs() < 1e-15);
            }
        }
        assert!(!q.canonical().1);
    }
}
