//! Robot parameters (paper Table 1 and the friction values of section IV.A), loaded from
//! TOML and validated, and the fitted-parameter file that identification writes.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{one_line, ModelError};
use crate::friction::GaussianForm;
use crate::ranges::{Range, Unit};

/// Geometry, masses and friction of the arm: everything the plant needs.
///
/// Field names follow `MODEL.md`; the friction parameters sit in a `[friction]` table. A
/// TOML file may leave any field out; it then takes the paper's value. Unknown keys are
/// rejected so that a misspelt name cannot pass unnoticed.
///
/// ```
/// use scara_models::RobotParams;
/// let robot = RobotParams::from_toml_str("m4 = 3.5\n[friction]\nfc1 = 0.3\n", "robot.toml")?;
/// assert_eq!((robot.m4, robot.friction.fc1, robot.l1), (3.5, 0.3, 0.351));
/// # Ok::<(), scara_models::ModelError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotParams {
    /// Mass of link 1 (kg), centre of mass at `c1` from O.
    pub m1: f64,
    /// Mass of link 2 (kg), centre of mass at `c2` from A.
    pub m2: f64,
    /// Mass of the joint-2 motor (kg), at `l3` from O.
    pub m3: f64,
    /// Mass of the end components, end motor included (kg), at `l2` from A.
    pub m4: f64,
    /// Inertia of link 1 about its centre of mass (kg·m²).
    #[serde(rename = "I1")]
    pub i1: f64,
    /// Inertia of link 2 about its centre of mass (kg·m²).
    #[serde(rename = "I2")]
    pub i2: f64,
    /// Distance O to the centre of mass of link 1 (m).
    pub c1: f64,
    /// Distance A to the centre of mass of link 2 (m).
    pub c2: f64,
    /// Length of link 1, O to A (m).
    pub l1: f64,
    /// Length of link 2, A to the end components (m).
    pub l2: f64,
    /// Distance O to the joint-2 motor (m).
    pub l3: f64,
    /// Friction parameters of both joints (`[friction]` table).
    pub friction: FrictionParams,
}

/// Parameters of the modified Stribeck friction model (16)–(17), per joint where indexed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionParams {
    /// Coulomb friction of joint 1 (N·m).
    pub fc1: f64,
    /// Coulomb friction of joint 2 (N·m).
    pub fc2: f64,
    /// Static friction of joint 1 (N·m).
    pub fs1: f64,
    /// Static friction of joint 2 (N·m).
    pub fs2: f64,
    /// Viscous friction of joint 1 (N·m·s/rad).
    pub fv1: f64,
    /// Viscous friction of joint 2 (N·m·s/rad).
    pub fv2: f64,
    /// Stribeck velocity (rad/s).
    pub ws: f64,
    /// Gaussian-width coefficient of the acceleration sign (dimensionless).
    pub d: f64,
    /// Gaussian-width coefficient of the velocity sign (dimensionless).
    pub c: f64,
    /// Share of Coulomb friction in the Gaussian amplitude (dimensionless).
    pub l: f64,
    /// Form of the Gaussian reversal term: `"odd"` (the default, direction-symmetric) or
    /// `"printed"` ((17) as printed); see [`GaussianForm`].
    pub gaussian: GaussianForm,
}

impl Default for FrictionParams {
    /// The paper's simulation values (section IV.A, (54)–(55)).
    fn default() -> Self {
        Self {
            fc1: 0.32,
            fc2: 0.44,
            fs1: 0.4,
            fs2: 0.6,
            fv1: 0.04,
            fv2: 0.03,
            ws: 0.04,
            d: 1.16,
            c: 2.08,
            l: 0.18,
            gaussian: GaussianForm::Odd,
        }
    }
}

impl FrictionParams {
    /// Coulomb friction of joint `i` (0 or 1), N·m.
    pub fn fc(&self, i: usize) -> f64 {
        [self.fc1, self.fc2][i]
    }
    /// Static friction of joint `i` (0 or 1), N·m.
    pub fn fs(&self, i: usize) -> f64 {
        [self.fs1, self.fs2][i]
    }
    /// Viscous friction of joint `i` (0 or 1), N·m·s/rad.
    pub fn fv(&self, i: usize) -> f64 {
        [self.fv1, self.fv2][i]
    }

    /// Check every field against [`FrictionParams::RANGES`]; the error names the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for (range, value) in [
            (r.fc1, self.fc1),
            (r.fc2, self.fc2),
            (r.fs1, self.fs1),
            (r.fs2, self.fs2),
            (r.fv1, self.fv1),
            (r.fv2, self.fv2),
            (r.d, self.d),
            (r.c, self.c),
            (r.l, self.l),
            (r.ws, self.ws),
        ] {
            range.check(value)?;
        }
        Ok(())
    }

    /// The range of every field. Friction torques up to 10 kN·m; the Stribeck velocity
    /// from 1e-6 rad/s (the identification's search reaches 6e-6) to 1000 rad/s; `d`, `c`
    /// (s²/rad, the paper's 1.16 and 2.08) up to 1e4; `l` (dimensionless, the paper's
    /// 0.18) up to 100.
    pub const RANGES: FrictionRanges = FrictionRanges {
        fc1: Range::new("fc1", 0.0, 1e4, Unit::Nm),
        fc2: Range::new("fc2", 0.0, 1e4, Unit::Nm),
        fs1: Range::new("fs1", 0.0, 1e4, Unit::Nm),
        fs2: Range::new("fs2", 0.0, 1e4, Unit::Nm),
        fv1: Range::new("fv1", 0.0, 1e4, Unit::NmSPerRad),
        fv2: Range::new("fv2", 0.0, 1e4, Unit::NmSPerRad),
        ws: Range::new("ws", 1e-6, 1e3, Unit::RadPerS),
        d: Range::new("d", 0.0, 1e4, Unit::S2PerRad),
        c: Range::new("c", 0.0, 1e4, Unit::S2PerRad),
        l: Range::new("l", 0.0, 100.0, Unit::One),
    };
}

/// The range of each field of [`FrictionParams`] ([`FrictionParams::RANGES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct FrictionRanges {
    pub fc1: Range,
    pub fc2: Range,
    pub fs1: Range,
    pub fs2: Range,
    pub fv1: Range,
    pub fv2: Range,
    pub ws: Range,
    pub d: Range,
    pub c: Range,
    pub l: Range,
}

/// The range of each field of [`RobotParams`] ([`RobotParams::RANGES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct RobotRanges {
    pub m1: Range,
    pub m2: Range,
    pub m3: Range,
    pub m4: Range,
    pub i1: Range,
    pub i2: Range,
    pub c1: Range,
    pub c2: Range,
    pub l1: Range,
    pub l2: Range,
    pub l3: Range,
    pub friction: FrictionRanges,
}

impl Default for RobotParams {
    /// The paper's Table 1 with the friction values of section IV.A.
    fn default() -> Self {
        Self {
            m1: 0.5,
            m2: 0.5,
            m3: 2.5,
            m4: 3.0,
            i1: 0.32,
            i2: 0.06,
            c1: 0.132,
            c2: 0.22,
            l1: 0.351,
            l2: 0.337,
            l3: 0.142,
            friction: FrictionParams::default(),
        }
    }
}

impl RobotParams {
    /// The range of every field: masses from 1 µg to 1 t, inertias up to 1000 kg·m²,
    /// lengths from 1 µm to 10 m (the largest SCARA arms reach about 1.2 m).
    pub const RANGES: RobotRanges = RobotRanges {
        m1: Range::new("m1", 1e-9, 1e3, Unit::Kg),
        m2: Range::new("m2", 1e-9, 1e3, Unit::Kg),
        m3: Range::new("m3", 1e-9, 1e3, Unit::Kg),
        m4: Range::new("m4", 1e-9, 1e3, Unit::Kg),
        i1: Range::new("I1", 0.0, 1e3, Unit::KgM2),
        i2: Range::new("I2", 0.0, 1e3, Unit::KgM2),
        c1: Range::new("c1", 1e-6, 10.0, Unit::M),
        c2: Range::new("c2", 1e-6, 10.0, Unit::M),
        l1: Range::new("l1", 1e-6, 10.0, Unit::M),
        l2: Range::new("l2", 1e-6, 10.0, Unit::M),
        l3: Range::new("l3", 1e-6, 10.0, Unit::M),
        friction: FrictionParams::RANGES,
    };

    /// Check every field against [`RobotParams::RANGES`], and that the inertia matrix is
    /// positive definite; the error names the offending field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let r = &Self::RANGES;
        for (range, value) in [
            (r.m1, self.m1),
            (r.m2, self.m2),
            (r.m3, self.m3),
            (r.m4, self.m4),
            (r.i1, self.i1),
            (r.i2, self.i2),
            (r.c1, self.c1),
            (r.c2, self.c2),
            (r.l1, self.l1),
            (r.l2, self.l2),
            (r.l3, self.l3),
        ] {
            range.check(value)?;
        }
        self.friction.validate()?;
        // M(q) is positive definite for every θ2 iff M22 > 0 and det M > 0 at the worst
        // angle; det M = aδ − δ² − b² cos²θ2, smallest at cos²θ2 = 1.
        let (a, b, delta) = crate::dynamics::inertia_constants(self, self.m1, self.m2, self.m4);
        let det_min = a * delta - delta * delta - b * b;
        if delta <= 0.0 || det_min <= 1e-9 * a * delta {
            return Err(ModelError::InvalidParameter {
                name: "I1".to_owned(),
                value: self.i1,
                reason: format!(
                    "the inertia matrix is not positive definite for every θ2 \
                     (min det M = {det_min:.3e}); check I1, I2 and the masses"
                ),
            });
        }
        Ok(())
    }

    /// Parse and validate a robot description from TOML text; `origin` names the source
    /// in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ModelError> {
        let params: Self = toml::from_str(text).map_err(|e| ModelError::Toml {
            file: origin.to_owned(),
            message: one_line(e.message()),
            line: line_of(text, e.span()),
        })?;
        params.validate().map_err(|e| e.in_file(origin))?;
        Ok(params)
    }

    /// Read and validate a robot description from a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ModelError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// This robot with the fitted values of `fitted` put in place of its own.
    pub fn with_fitted(&self, fitted: &FittedParams) -> Result<Self, ModelError> {
        let mut p = *self;
        let f = &mut p.friction;
        for (slot, value) in [
            (&mut p.m1, fitted.m1),
            (&mut p.m2, fitted.m2),
            (&mut p.m4, fitted.m4),
            (&mut f.fc1, fitted.fc1),
            (&mut f.fc2, fitted.fc2),
            (&mut f.fs1, fitted.fs1),
            (&mut f.fs2, fitted.fs2),
            (&mut f.fv1, fitted.fv1),
            (&mut f.fv2, fitted.fv2),
            (&mut f.ws, fitted.ws),
            (&mut f.d, fitted.d),
            (&mut f.c, fitted.c),
            (&mut f.l, fitted.l),
        ] {
            if let Some(v) = value {
                *slot = v;
            }
        }
        if let Some(form) = fitted.gaussian {
            f.gaussian = form;
        }
        p.validate()?;
        Ok(p)
    }
}

/// The fitted-parameter file (`--params`): the identifiable parameters of `MODEL.md`
/// section 5, each optional, at the top level of a TOML file. A value given replaces the
/// robot's; one left out keeps it. Identification may add a `[fit]` table (standard
/// errors, intervals, status): it is kept for the reader and ignored here.
///
/// ```
/// use scara_models::FittedParams;
/// let fitted = FittedParams::from_toml_str("m4 = 3.2\nfc1 = 0.30\n", "fitted.toml").unwrap();
/// assert_eq!(fitted.m4, Some(3.2));
/// assert_eq!(fitted.m1, None);
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FittedParams {
    /// Mass of link 1 (kg).
    pub m1: Option<f64>,
    /// Mass of link 2 (kg).
    pub m2: Option<f64>,
    /// Mass of the end components (kg).
    pub m4: Option<f64>,
    /// Coulomb friction, joint 1 (N·m).
    pub fc1: Option<f64>,
    /// Coulomb friction, joint 2 (N·m).
    pub fc2: Option<f64>,
    /// Static friction, joint 1 (N·m).
    pub fs1: Option<f64>,
    /// Static friction, joint 2 (N·m).
    pub fs2: Option<f64>,
    /// Viscous friction, joint 1 (N·m·s/rad).
    pub fv1: Option<f64>,
    /// Viscous friction, joint 2 (N·m·s/rad).
    pub fv2: Option<f64>,
    /// Stribeck velocity (rad/s).
    pub ws: Option<f64>,
    /// Gaussian-width coefficient of the acceleration sign.
    pub d: Option<f64>,
    /// Gaussian-width coefficient of the velocity sign.
    pub c: Option<f64>,
    /// Share of Coulomb friction in the Gaussian amplitude.
    pub l: Option<f64>,
    /// Form of the Gaussian reversal term the values were fitted with (`"odd"` or
    /// `"printed"`); it replaces the robot's, so the model runs with the form fitted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gaussian: Option<GaussianForm>,
    /// Statistics of the fit, written by identification; not read by the model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fit: Option<toml::Table>,
}

impl FittedParams {
    /// Parse a fitted-parameter file from TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ModelError> {
        toml::from_str(text).map_err(|e| ModelError::Toml {
            file: origin.to_owned(),
            message: one_line(e.message()),
            line: line_of(text, e.span()),
        })
    }

    /// Read a fitted-parameter file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ModelError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
}

fn read(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|e| ModelError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

fn line_of(text: &str, span: Option<std::ops::Range<usize>>) -> Option<usize> {
    span.map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_values_and_valid() {
        let p = RobotParams::default();
        p.validate().unwrap();
        assert_eq!(p.m4, 3.0);
        assert_eq!(p.friction.fs2, 0.6);
    }

    #[test]
    fn partial_file_keeps_defaults() {
        let p = RobotParams::from_toml_str("m4 = 3.5\n[friction]\nfc1 = 0.2\n", "r.toml").unwrap();
        assert_eq!(p.m4, 3.5);
        assert_eq!(p.friction.fc1, 0.2);
        assert_eq!(p.l1, 0.351);
    }

    #[test]
    fn negative_mass_names_the_field_and_file() {
        let e = RobotParams::from_toml_str("m2 = -1.0\n", "robot.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("m2") && msg.contains("robot.toml"), "{msg}");
    }

    #[test]
    fn unknown_key_is_rejected_with_its_line() {
        let e = RobotParams::from_toml_str("m1 = 0.5\nmass4 = 3.0\n", "robot.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("mass4") && msg.contains("line 2"), "{msg}");
    }

    #[test]
    fn indefinite_inertia_is_rejected() {
        // A negative-free but degenerate arm: no inertia and point masses on one line make
        // det M = 0 at θ2 = 0.
        let text = "I1 = 0.0\nI2 = 0.0\nm1 = 1e-9\nm3 = 1e-9\nm2 = 1e-9\n";
        let e = RobotParams::from_toml_str(text, "robot.toml").unwrap_err();
        assert!(e.to_string().contains("positive definite"), "{e}");
    }

    #[test]
    fn fitted_values_replace_the_robot_values() {
        let f = FittedParams::from_toml_str(
            "m2 = 0.6\nws = 0.05\n[fit]\nstatus = \"converged\"\n",
            "f.toml",
        )
        .unwrap();
        let p = RobotParams::default().with_fitted(&f).unwrap();
        assert_eq!(p.m2, 0.6);
        assert_eq!(p.friction.ws, 0.05);
        assert_eq!(p.m4, 3.0);
        assert_eq!(p.friction.gaussian, GaussianForm::Odd);
    }

    #[test]
    fn gaussian_form_is_read_by_name_from_both_files() {
        let p =
            RobotParams::from_toml_str("[friction]\ngaussian = \"printed\"\n", "r.toml").unwrap();
        assert_eq!(p.friction.gaussian, GaussianForm::Printed);
        let e = RobotParams::from_toml_str("[friction]\ngaussian = \"even\"\n", "r.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("even") && e.contains("line 2"), "{e}");
        let f = FittedParams::from_toml_str("gaussian = \"odd\"\n", "f.toml").unwrap();
        let q = p.with_fitted(&f).unwrap();
        assert_eq!(q.friction.gaussian, GaussianForm::Odd);
    }
}
