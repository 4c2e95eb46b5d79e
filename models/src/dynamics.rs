//! Rigid-body dynamics of the planar two-joint arm: `M(q)`, `C(q, q̇)` in Christoffel form
//! (MODEL.md section 1, with the paper's errata in (6) and (10)–(12) corrected).

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::params::RobotParams;

/// The three mass-dependent constants that `M` and `C` are built from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InertiaConstants {
    /// `a = I1 + I2 + m1 c1² + m3 l3² + (m2 + m4) l1² + m2 c2² + m4 l2²` (kg·m²).
    pub a: f64,
    /// `b = l1 (m2 c2 + m4 l2)` (kg·m²).
    pub b: f64,
    /// `δ = I2 + m2 c2² + m4 l2²` (kg·m²).
    pub delta: f64,
}

/// `(a, b, δ)` for the robot's geometry with the given masses (kg).
pub fn inertia_constants(p: &RobotParams, m1: f64, m2: f64, m4: f64) -> (f64, f64, f64) {
    let a = p.i1
        + p.i2
        + m1 * p.c1 * p.c1
        + p.m3 * p.l3 * p.l3
        + (m2 + m4) * p.l1 * p.l1
        + m2 * p.c2 * p.c2
        + m4 * p.l2 * p.l2;
    let b = p.l1 * (m2 * p.c2 + m4 * p.l2);
    let delta = p.i2 + m2 * p.c2 * p.c2 + m4 * p.l2 * p.l2;
    (a, b, delta)
}

impl InertiaConstants {
    /// The constants for the robot's geometry with masses `m1, m2, m4` (kg).
    pub fn new(p: &RobotParams, m1: f64, m2: f64, m4: f64) -> Self {
        let (a, b, delta) = inertia_constants(p, m1, m2, m4);
        Self { a, b, delta }
    }

    /// The constants with the robot's own masses.
    pub fn nominal(p: &RobotParams) -> Self {
        Self::new(p, p.m1, p.m2, p.m4)
    }

    /// Inertia matrix `M(q)`, (5)–(8) corrected; it depends on `θ2` only.
    pub fn inertia_matrix(&self, theta2: f64) -> Matrix2<f64> {
        let bc = self.b * theta2.cos();
        let m12 = self.delta + bc;
        Matrix2::new(self.a + 2.0 * bc, m12, m12, self.delta)
    }

    /// Coriolis and centrifugal matrix `C(q, q̇)` in Christoffel form, (9)–(13) corrected.
    pub fn coriolis_matrix(&self, theta2: f64, dq: &Vector2<f64>) -> Matrix2<f64> {
        let h = self.b * theta2.sin();
        Matrix2::new(-h * dq[1], -h * (dq[0] + dq[1]), h * dq[0], 0.0)
    }

    /// `Ṁ` along the motion at fixed masses: `∂M/∂θ2 · θ̇2`.
    pub fn inertia_rate(&self, theta2: f64, dtheta2: f64) -> Matrix2<f64> {
        let s = -self.b * theta2.sin() * dtheta2;
        Matrix2::new(2.0 * s, s, s, 0.0)
    }

    /// Smallest and largest eigenvalue of `M` over all `θ2` (Assumption 1, (14)).
    pub fn eigenvalue_bounds(&self) -> (f64, f64) {
        // λ(θ2) are the roots of λ² − tr λ + det; tr = a + δ + 2b cosθ2 and
        // det = aδ − δ² − b² cos²θ2. Scan cosθ2 over [−1, 1] finely: both extremes are
        // smooth in cosθ2, so a dense scan is accurate to far below what the bound needs.
        let mut low = f64::INFINITY;
        let mut high = 0.0_f64;
        let n = 2000;
        for k in 0..=n {
            let c = -1.0 + 2.0 * k as f64 / n as f64;
            let tr = self.a + self.delta + 2.0 * self.b * c;
            let det = self.a * self.delta - self.delta * self.delta - self.b * self.b * c * c;
            let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
            low = low.min(0.5 * tr - disc);
            high = high.max(0.5 * tr + disc);
        }
        (low, high)
    }
}

/// Kinetic energy `½ q̇ᵀ M q̇` (J).
pub fn kinetic_energy(k: &InertiaConstants, q: &Vector2<f64>, dq: &Vector2<f64>) -> f64 {
    0.5 * dq.dot(&(k.inertia_matrix(q[1]) * dq))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{golden_rows, rel_close};

    #[test]
    fn matches_golden_values() {
        let k = InertiaConstants::nominal(&RobotParams::default());
        let rows = golden_rows("dynamics.csv");
        assert!(rows.len() >= 20);
        for r in rows {
            let dq = Vector2::new(r["dq1"], r["dq2"]);
            let m = k.inertia_matrix(r["q2"]);
            let c = k.coriolis_matrix(r["q2"], &dq);
            for (got, name) in [
                (m[(0, 0)], "M11"),
                (m[(0, 1)], "M12"),
                (m[(1, 0)], "M12"),
                (m[(1, 1)], "M22"),
                (c[(0, 0)], "C11"),
                (c[(0, 1)], "C12"),
                (c[(1, 0)], "C21"),
                (c[(1, 1)], "C22"),
            ] {
                assert!(
                    rel_close(got, r[name], 1e-12),
                    "{name}: {got} vs {}",
                    r[name]
                );
            }
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew_symmetric() {
        let k = InertiaConstants::nominal(&RobotParams::default());
        let mut rng = crate::test_support::Lcg(7);
        for _ in 0..1000 {
            let q2 = rng.uniform(-4.0, 4.0);
            let dq = Vector2::new(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
            let n = k.inertia_rate(q2, dq[1]) - 2.0 * k.coriolis_matrix(q2, &dq);
            let sym = n + n.transpose();
            assert!(sym.norm() < 1e-12 * (1.0 + n.norm()), "N + Nᵀ = {sym}");
        }
    }

    #[test]
    fn inertia_is_symmetric_positive_definite() {
        let k = InertiaConstants::nominal(&RobotParams::default());
        let (low, high) = k.eigenvalue_bounds();
        let mut rng = crate::test_support::Lcg(11);
        for _ in 0..1000 {
            let m = k.inertia_matrix(rng.uniform(-10.0, 10.0));
            assert_eq!(m, m.transpose());
            let eig = m.symmetric_eigenvalues();
            assert!(eig.min() > 0.0);
            assert!(eig.min() >= low - 1e-9 && eig.max() <= high + 1e-9);
        }
    }
}
