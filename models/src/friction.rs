//! Joint friction: none, Coulomb–viscous, Stribeck, and the modified Stribeck model with the
//! Gaussian reversal term (16)–(17), with `l` as in (17) (the paper's (55) drops it).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::params::FrictionParams;

/// Which friction law acts (in the plant) or is compensated (in a controller).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionModel {
    /// No friction.
    None,
    /// `fc sgn(v) + fv v`.
    CoulombViscous,
    /// `[fc + (fs − fc) exp(−(v/ωs)²)] sgn(v) + fv v`, without the Gaussian term.
    Stribeck,
    /// The modified Stribeck model with the Gaussian reversal term, (16)–(17).
    #[default]
    StribeckGaussian,
}

impl FrictionModel {
    /// Every model, in the order of the paper's Table 3 with Stribeck inserted.
    pub const ALL: [FrictionModel; 4] = [
        FrictionModel::None,
        FrictionModel::CoulombViscous,
        FrictionModel::Stribeck,
        FrictionModel::StribeckGaussian,
    ];

    /// Short name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            FrictionModel::None => "none",
            FrictionModel::CoulombViscous => "cv",
            FrictionModel::Stribeck => "stribeck",
            FrictionModel::StribeckGaussian => "full",
        }
    }

    /// Parse a short name (`none`, `cv`, `stribeck`, `full`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// How `sgn(v)` of a joint velocity is evaluated.
///
/// The exact sign is discontinuous at `v = 0`; a fixed-step integrator crossing it chatters
/// and converges only to first order. The plant therefore defaults to a smooth sign,
/// `tanh(v/ε)` with `ε = 1e-3` rad/s: 40 times below the Stribeck velocity, so the
/// Stribeck curve and the Gaussian reversal term are resolved, and stiff enough
/// (`fc/ε ≈ 440` N·m·s/rad) to hold the arm nearly still under a torque below `fs`. The
/// exact form stays available for evaluation and for small-step integration.
///
/// Only the velocity's sign is smoothed. The acceleration's sign (in `s` and `v_i`) and the
/// velocity's sign inside the Gaussian width `v_i` stay exact: `v_i` enters squared, and
/// the term is continuous there (`exp(0) = 1` on both sides).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum SignFunction {
    /// `sgn(v)` with `sgn(0) = 0`.
    Exact,
    /// `tanh(v/ε)`.
    Smooth {
        /// Velocity scale ε of the transition (rad/s).
        epsilon: f64,
    },
}

impl Default for SignFunction {
    fn default() -> Self {
        SignFunction::Smooth { epsilon: 1e-3 }
    }
}

/// `sgn(x)` with `sgn(0) = 0` (and for NaN).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl SignFunction {
    /// The sign of velocity `v` (rad/s) under this policy.
    #[inline]
    pub fn of(self, v: f64) -> f64 {
        match self {
            SignFunction::Exact => sgn(v),
            SignFunction::Smooth { epsilon } => {
                let x = v / epsilon;
                // tanh(x) rounds to ±1 in double precision beyond |x| ≈ 19.06.
                if x.abs() > 19.5 {
                    x.signum()
                } else {
                    x.tanh()
                }
            }
        }
    }
}

/// A joint's friction torque (N·m) for velocity `v` (rad/s) and acceleration `a` (rad/s²).
///
/// `joint` is 0 or 1. The Gaussian term (17) is 0 where `a = 0` or `v_i = 0`.
#[inline]
pub fn joint_friction(
    model: FrictionModel,
    p: &FrictionParams,
    joint: usize,
    sign: SignFunction,
    v: f64,
    a: f64,
) -> f64 {
    let (fc, fs, fv) = (p.fc(joint), p.fs(joint), p.fv(joint));
    match model {
        FrictionModel::None => 0.0,
        FrictionModel::CoulombViscous => fc * sign.of(v) + fv * v,
        FrictionModel::Stribeck => stribeck(fc, fs, fv, p.ws, sign.of(v), v),
        FrictionModel::StribeckGaussian => {
            let sv = sign.of(v);
            stribeck(fc, fs, fv, p.ws, sv, v) - gaussian(p, fc, fs, sv, v, a)
        }
    }
}

/// (16) without its last term.
#[inline]
fn stribeck(fc: f64, fs: f64, fv: f64, ws: f64, sv: f64, v: f64) -> f64 {
    let r = v / ws;
    (fc + (fs - fc) * gauss(r * r)) * sv + fv * v
}

/// `exp(−r²)` given `r²`, skipping the call where it is below 1e-17 (r² > 40): far under
/// the last digit of any friction torque it multiplies.
#[inline]
pub fn gauss(r2: f64) -> f64 {
    if r2 > 40.0 {
        0.0
    } else {
        (-r2).exp()
    }
}

/// The Gaussian reversal term `fg` of (17); `sv` is the (possibly smoothed) sign of `v`.
#[inline]
fn gaussian(p: &FrictionParams, fc: f64, fs: f64, sv: f64, v: f64, a: f64) -> f64 {
    let vi = a * p.ws * (p.d * sgn(a) + p.c * sgn(v));
    if a == 0.0 || vi == 0.0 {
        return 0.0;
    }
    // sgn(v/a) = sgn(v) sgn(a)
    let s = sv * sgn(a) * fs + fc * p.l;
    let r = v / vi;
    s * gauss(r * r)
}

/// Friction torques of both joints (N·m).
#[inline]
pub fn friction_torque(
    model: FrictionModel,
    p: &FrictionParams,
    sign: SignFunction,
    v: &Vector2<f64>,
    a: &Vector2<f64>,
) -> Vector2<f64> {
    Vector2::new(
        joint_friction(model, p, 0, sign, v[0], a[0]),
        joint_friction(model, p, 1, sign, v[1], a[1]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{golden_rows, rel_close};

    #[test]
    fn full_model_matches_golden_values() {
        let p = FrictionParams::default();
        let rows = golden_rows("friction.csv");
        assert!(rows.len() >= 20);
        for r in rows {
            let v = Vector2::new(r["v1"], r["v2"]);
            let a = Vector2::new(r["a1"], r["a2"]);
            let f = friction_torque(
                FrictionModel::StribeckGaussian,
                &p,
                SignFunction::Exact,
                &v,
                &a,
            );
            assert!(
                rel_close(f[0], r["F1"], 1e-12),
                "F1 {} vs {}",
                f[0],
                r["F1"]
            );
            assert!(
                rel_close(f[1], r["F2"], 1e-12),
                "F2 {} vs {}",
                f[1],
                r["F2"]
            );
        }
    }

    #[test]
    fn simpler_models_are_limits_of_the_full_one() {
        let p = FrictionParams::default();
        let e = SignFunction::Exact;
        // Far from zero velocity the Stribeck hump and the Gaussian term have died out.
        let v = 2.0;
        let full = joint_friction(FrictionModel::StribeckGaussian, &p, 1, e, v, 0.3);
        let strib = joint_friction(FrictionModel::Stribeck, &p, 1, e, v, 0.3);
        let cv = joint_friction(FrictionModel::CoulombViscous, &p, 1, e, v, 0.3);
        assert!((full - cv).abs() < 1e-12 && (strib - cv).abs() < 1e-12);
        assert!((cv - (0.44 + 0.03 * 2.0)).abs() < 1e-15);
        // At breakaway the Stribeck model gives fs.
        let at_rest = joint_friction(FrictionModel::Stribeck, &p, 0, e, 1e-9, 0.0);
        assert!((at_rest - 0.4).abs() < 1e-6);
        assert_eq!(joint_friction(FrictionModel::None, &p, 0, e, 1.0, 1.0), 0.0);
    }

    #[test]
    fn smooth_sign_approaches_exact_away_from_zero() {
        let s = SignFunction::Smooth { epsilon: 1e-3 };
        assert!((s.of(0.02) - 1.0).abs() < 1e-15);
        assert!((s.of(-0.02) + 1.0).abs() < 1e-15);
        assert_eq!(s.of(0.0), 0.0);
        assert!(s.of(1e-4) > 0.0 && s.of(1e-4) < 0.2);
    }

    #[test]
    fn names_round_trip() {
        for m in FrictionModel::ALL {
            assert_eq!(FrictionModel::from_name(m.name()), Some(m));
        }
        assert_eq!(FrictionModel::from_name("coulomb"), None);
    }
}
