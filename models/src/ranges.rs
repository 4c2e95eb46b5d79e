//! The allowed range of every parameter and signal, with its unit.
//!
//! Each domain struct has one table of [`Range`]s, an associated constant named `RANGES`
//! next to the struct ([`RobotParams::RANGES`](crate::RobotParams::RANGES),
//! [`Plant::RANGES`](crate::Plant::RANGES), [`Pid::RANGES`](crate::Pid::RANGES), …). Its
//! `validate` reads that table, and so do the FMUs: their `modelDescription.xml` declares
//! each variable's `min`, `max` and `unit` from it and `fmi2SetReal` refuses a value
//! outside. The bounds are wide enough for any real SCARA arm and narrow enough that every
//! computation of the models stays finite (the corner tests of `control`, `friction` and
//! `reference` evaluate the laws at the ends of the ranges).
//!
//! The signals that pass between plant, controller and reference have ranges of their own
//! here ([`ANGLE`], [`VELOCITY`], [`ACCELERATION`], [`TORQUE`], [`TIME`]); a struct's table
//! reuses them under the field's name ([`Range::named`]).
//!
//! ```
//! use scara_models::RobotParams;
//! let m2 = RobotParams::RANGES.m2;
//! assert!(m2.contains(0.5) && !m2.contains(1e200));
//! assert_eq!(
//!     m2.check(1e200).unwrap_err().to_string(),
//!     "m2 = 1e200 kg is outside its range [1e-9, 1000] kg"
//! );
//! ```

use crate::error::ModelError;

/// A physical unit: SI base-unit exponents and the name FMI 2.0 writes for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// rad.
    Rad,
    /// rad/s.
    RadPerS,
    /// rad/s².
    RadPerS2,
    /// rad/s³: the rate of a filtered acceleration (the plant's `der(af1)`).
    RadPerS3,
    /// N·m.
    Nm,
    /// N·m/rad (proportional gains).
    NmPerRad,
    /// N·m/(rad·s) (integral gains).
    NmPerRadS,
    /// N·m·s/rad (derivative gains, viscous friction).
    NmSPerRad,
    /// 1/s.
    PerS,
    /// kg.
    Kg,
    /// kg·m².
    KgM2,
    /// m.
    M,
    /// s.
    S,
    /// s²/rad: the Gaussian-width coefficients `d`, `c` of (17), since
    /// `v_i = a ωs (d sgn(a) + c sgn(v))` is a velocity.
    S2PerRad,
    /// s/(N·m·rad): NRC's γ, since `γ ρ² σ` in (28)–(30) is a torque with ρ in N·m.
    SPerNmRad,
    /// N·m·rad/s: NRC's ε, the unit of `η = γ ρ² ‖σ‖²` and of `1/(4γ)` in (45).
    NmRadPerS,
    /// rad·s: the integral of an angle error.
    RadS,
    /// Dimensionless (`l` of (17)).
    One,
}

/// Base-unit exponents `(kg, m, s, rad)` of FMI 2.0 `BaseUnit`.
pub type Exponents = (i32, i32, i32, i32);

impl Unit {
    /// Every unit, in the order they are declared.
    pub const ALL: [Unit; 18] = [
        Unit::Rad,
        Unit::RadPerS,
        Unit::RadPerS2,
        Unit::RadPerS3,
        Unit::Nm,
        Unit::NmPerRad,
        Unit::NmPerRadS,
        Unit::NmSPerRad,
        Unit::PerS,
        Unit::Kg,
        Unit::KgM2,
        Unit::M,
        Unit::S,
        Unit::S2PerRad,
        Unit::SPerNmRad,
        Unit::NmRadPerS,
        Unit::RadS,
        Unit::One,
    ];

    /// The unit's name as FMI writes it; `"1"` for a dimensionless quantity.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Rad => "rad",
            Unit::RadPerS => "rad/s",
            Unit::RadPerS2 => "rad/s2",
            Unit::RadPerS3 => "rad/s3",
            Unit::Nm => "N.m",
            Unit::NmPerRad => "N.m/rad",
            Unit::NmPerRadS => "N.m/(rad.s)",
            Unit::NmSPerRad => "N.m.s/rad",
            Unit::PerS => "1/s",
            Unit::Kg => "kg",
            Unit::KgM2 => "kg.m2",
            Unit::M => "m",
            Unit::S => "s",
            Unit::S2PerRad => "s2/rad",
            Unit::SPerNmRad => "s/(N.m.rad)",
            Unit::NmRadPerS => "N.m.rad/s",
            Unit::RadS => "rad.s",
            Unit::One => "1",
        }
    }

    /// The quantity, used as the FMI `SimpleType` name (`declaredType`).
    pub fn quantity(self) -> &'static str {
        match self {
            Unit::Rad => "Angle",
            Unit::RadPerS => "AngularVelocity",
            Unit::RadPerS2 => "AngularAcceleration",
            Unit::RadPerS3 => "AngularJerk",
            Unit::Nm => "Torque",
            Unit::NmPerRad => "RotationalStiffness",
            Unit::NmPerRadS => "IntegralGain",
            Unit::NmSPerRad => "RotationalDamping",
            Unit::PerS => "Rate",
            Unit::Kg => "Mass",
            Unit::KgM2 => "MomentOfInertia",
            Unit::M => "Length",
            Unit::S => "Time",
            Unit::S2PerRad => "ReversalWidthCoefficient",
            Unit::SPerNmRad => "RobustGain",
            Unit::NmRadPerS => "RobustMargin",
            Unit::RadS => "AngleIntegral",
            Unit::One => "Dimensionless",
        }
    }

    /// SI base-unit exponents `(kg, m, s, rad)`.
    pub fn exponents(self) -> Exponents {
        match self {
            Unit::Rad => (0, 0, 0, 1),
            Unit::RadPerS => (0, 0, -1, 1),
            Unit::RadPerS2 => (0, 0, -2, 1),
            Unit::RadPerS3 => (0, 0, -3, 1),
            Unit::Nm => (1, 2, -2, 0),
            Unit::NmPerRad => (1, 2, -2, -1),
            Unit::NmPerRadS => (1, 2, -3, -1),
            Unit::NmSPerRad => (1, 2, -1, -1),
            Unit::PerS => (0, 0, -1, 0),
            Unit::Kg => (1, 0, 0, 0),
            Unit::KgM2 => (1, 2, 0, 0),
            Unit::M => (0, 1, 0, 0),
            Unit::S => (0, 0, 1, 0),
            Unit::S2PerRad => (0, 0, 2, -1),
            Unit::SPerNmRad => (-1, -2, 3, -1),
            Unit::NmRadPerS => (1, 2, -3, 1),
            Unit::RadS => (0, 0, 1, 1),
            Unit::One => (0, 0, 0, 0),
        }
    }

    /// `" kg"`, or nothing for a dimensionless quantity: what follows a number in a message.
    pub(crate) fn suffix(self) -> String {
        match self {
            Unit::One => String::new(),
            u => format!(" {}", u.name()),
        }
    }
}

/// The closed interval `[min, max]` a parameter or signal may take, its unit, and the name
/// under which messages report it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Name of the parameter (as in `MODEL.md`, the files and the FMU variables).
    pub name: &'static str,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Unit of the value and of the bounds.
    pub unit: Unit,
}

impl Range {
    /// `[min, max]` in `unit`, reported as `name`.
    pub const fn new(name: &'static str, min: f64, max: f64, unit: Unit) -> Self {
        Self {
            name,
            min,
            max,
            unit,
        }
    }

    /// The same bounds under another name.
    pub const fn named(self, name: &'static str) -> Self {
        Self { name, ..self }
    }

    /// Whether `value` is in `[min, max]` (never for NaN).
    #[inline]
    pub fn contains(&self, value: f64) -> bool {
        value >= self.min && value <= self.max
    }

    /// `Ok` if `value` is in range; otherwise an error naming the parameter, the value and
    /// the range.
    #[inline]
    pub fn check(&self, value: f64) -> Result<(), ModelError> {
        self.check_as(self.name, value)
    }

    /// [`Range::check`] reporting the value as `name` (an element of a list, a renamed
    /// variable).
    #[inline]
    pub fn check_as(&self, name: &str, value: f64) -> Result<(), ModelError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(ModelError::OutOfRange {
                name: name.to_owned(),
                value,
                min: self.min,
                max: self.max,
                unit: self.unit,
            })
        }
    }

    /// `[min, max] unit` for messages and documentation.
    pub fn describe(&self) -> String {
        format!(
            "[{}, {}]{}",
            short(self.min),
            short(self.max),
            self.unit.suffix()
        )
    }
}

/// A number in short form for messages: `0.351`, `1000`, `1e4`, `1e200`, `5e-324`, `NaN`,
/// `inf`;
/// never the hundreds of digits that `{}` prints for `1e-300`. Parses back to the same
/// value.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e4).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `{value} {unit}` for messages.
pub(crate) fn with_unit(value: f64, unit: Unit) -> String {
    format!("{}{}", short(value), unit.suffix())
}

/// Joint angles (rad): about 1600 turns either way, for joints that turn without end stops
/// and count turns.
pub const ANGLE: Range = Range::new("angle", -1e4, 1e4, Unit::Rad);

/// Joint angular velocities (rad/s): ±1000 rad/s is 9550 rpm at the joint, above any SCARA
/// joint (a few rad/s) and at the top of its motors' speeds.
pub const VELOCITY: Range = Range::new("velocity", -1e3, 1e3, Unit::RadPerS);

/// Joint angular accelerations (rad/s²): a SCARA joint reaches a few hundred.
pub const ACCELERATION: Range = Range::new("acceleration", -1e6, 1e6, Unit::RadPerS2);

/// Joint torques (N·m): a SCARA joint delivers tens to hundreds.
pub const TORQUE: Range = Range::new("torque", -1e6, 1e6, Unit::Nm);

/// Simulation time (s): ±31 years. Bounding time bounds what accumulates over it (PID's
/// integral) and keeps `sin(ω t)` meaningful.
pub const TIME: Range = Range::new("time", -1e9, 1e9, Unit::S);

/// Every table of ranges, by the struct (or signal) it belongs to, in a fixed order.
pub fn tables() -> Vec<(&'static str, Vec<Range>)> {
    use crate::control::{ControlInput, ModelBasedPd, Pid, RobustController};
    use crate::friction::SignFunction;
    use crate::params::{FrictionParams, RobotParams};
    use crate::plant::{MassUncertainty, Plant};
    use crate::reference::{FourierSeries, Sinusoid, Step};
    use crate::sim::StepSettings;
    let r = RobotParams::RANGES;
    let f = FrictionParams::RANGES;
    let (p, u, sg) = (Plant::RANGES, MassUncertainty::RANGES, SignFunction::RANGES);
    let (pid, pd, nrc) = (Pid::RANGES, ModelBasedPd::RANGES, RobustController::RANGES);
    let (i, st, sn, fo) = (
        ControlInput::RANGES,
        Step::RANGES,
        Sinusoid::RANGES,
        FourierSeries::RANGES,
    );
    let ss = StepSettings::RANGES;
    let pairs = |a: [Range; 2]| a.to_vec();
    vec![
        ("signals", vec![ANGLE, VELOCITY, ACCELERATION, TORQUE, TIME]),
        (
            "RobotParams",
            vec![
                r.m1, r.m2, r.m3, r.m4, r.i1, r.i2, r.c1, r.c2, r.l1, r.l2, r.l3,
            ],
        ),
        (
            "FrictionParams",
            vec![
                f.fc1, f.fc2, f.fs1, f.fs2, f.fv1, f.fv2, f.ws, f.d, f.c, f.l,
            ],
        ),
        (
            "Plant",
            [vec![p.payload, p.accel_filter_tau], pairs(p.tau)].concat(),
        ),
        ("MassUncertainty", vec![u.dm1, u.dm2, u.dm4, u.omega]),
        ("SignFunction", vec![sg.epsilon, sg.accel_epsilon]),
        ("StepSettings", vec![ss.control_period, ss.substep]),
        (
            "Pid",
            [
                pairs(pid.kp),
                pairs(pid.ki),
                pairs(pid.kd),
                pairs(pid.integral),
            ]
            .concat(),
        ),
        (
            "ModelBasedPd",
            [pairs(pd.s), pairs(pd.p), pairs(pd.d)].concat(),
        ),
        ("RobustController", vec![nrc.rho, nrc.gamma, nrc.epsilon]),
        (
            "ControlInput",
            [
                pairs(i.q),
                pairs(i.dq),
                pairs(i.qd),
                pairs(i.dqd),
                pairs(i.ddqd),
            ]
            .concat(),
        ),
        (
            "Step",
            [pairs(st.initial), pairs(st.target), vec![st.start]].concat(),
        ),
        (
            "Sinusoid",
            [
                pairs(sn.amplitude),
                pairs(sn.omega),
                pairs(sn.phase),
                pairs(sn.offset),
            ]
            .concat(),
        ),
        (
            "FourierSeries",
            [vec![fo.base_omega], pairs(fo.offset), vec![fo.coefficient]].concat(),
        ),
    ]
}

/// [`tables`] as a Markdown table, consecutive ranges of one struct with the same bounds
/// and unit on one row.
pub fn markdown() -> String {
    let mut out =
        String::from("| table | parameters | min | max | unit |\n|---|---|---|---|---|\n");
    for (table, ranges) in tables() {
        let mut rows: Vec<(Vec<&str>, Range)> = Vec::new();
        for r in ranges {
            match rows.last_mut() {
                Some((names, last))
                    if (last.min, last.max, last.unit) == (r.min, r.max, r.unit) =>
                {
                    names.push(r.name)
                }
                _ => rows.push((vec![r.name], r)),
            }
        }
        for (names, r) in rows {
            let names: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
            out += &format!(
                "| {table} | {} | {} | {} | {} |\n",
                names.join(", "),
                short(r.min),
                short(r.max),
                r.unit.name()
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readme_shows_these_ranges() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
            .expect("README.md");
        let (begin, end) = (
            "<!-- ranges: generated by scara_models::ranges::markdown -->\n",
            "<!-- end of ranges -->",
        );
        let start = readme
            .find(begin)
            .expect("the README marks its table of ranges")
            + begin.len();
        let stop = start + readme[start..].find(end).expect("and its end");
        assert_eq!(
            readme[start..stop],
            markdown(),
            "update the README's table of ranges"
        );
    }

    #[test]
    fn every_range_is_ordered_and_finite() {
        for (table, ranges) in tables() {
            for r in ranges {
                assert!(
                    r.min.is_finite() && r.max.is_finite() && r.min < r.max,
                    "{table}.{}",
                    r.name
                );
            }
        }
    }

    #[test]
    fn short_numbers_parse_back_and_stay_short() {
        for v in [
            0.0,
            -0.0,
            0.351,
            1000.0,
            -0.5,
            1e200,
            1e-300,
            5e-324,
            f64::MAX,
            123456.0,
            1e-4,
            9.99e-5,
        ] {
            let s = short(v);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(short(1e-300), "1e-300");
        assert_eq!(short(1000.0), "1000");
        assert_eq!(short(f64::NAN), "NaN");
        assert_eq!(short(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn ranges_are_closed_and_refuse_nan() {
        let r = Range::new("x", -1.0, 2.0, Unit::One);
        assert!(r.contains(-1.0) && r.contains(2.0) && !r.contains(2.0000001));
        assert!(!r.contains(f64::NAN));
        assert_eq!(
            r.check(f64::NAN).unwrap_err().to_string(),
            "x = NaN is outside its range [-1, 2]"
        );
        assert_eq!(
            ANGLE.named("q1").check(1e154).unwrap_err().to_string(),
            "q1 = 1e154 rad is outside its range [-1e4, 1e4] rad"
        );
    }

    #[test]
    fn units_have_distinct_names_and_quantities() {
        let mut names: Vec<_> = Unit::ALL.iter().map(|u| u.name()).collect();
        let mut quantities: Vec<_> = Unit::ALL.iter().map(|u| u.quantity()).collect();
        names.sort_unstable();
        names.dedup();
        quantities.sort_unstable();
        quantities.dedup();
        assert_eq!(names.len(), Unit::ALL.len());
        assert_eq!(quantities.len(), Unit::ALL.len());
    }
}
