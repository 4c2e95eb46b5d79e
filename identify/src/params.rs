//! The fit's parameters in one table, [`PARAMETERS`]: name, unit, bound, where the fit
//! keeps each one and how the searches see it. Every ordering of the crate (the report's,
//! the linear part's, the nonlinear part's, the refinement's search vector, the fitted
//! file's fields, the bounded least squares' constraints) is derived from it.

use scara_models::{FittedParams, RobotParams};

use crate::regressor::NonlinearParams;

/// Number of linearly entering parameters.
pub const NL: usize = 9;
/// Number of nonlinear parameters (`ωs, d, c, l`).
pub const NN: usize = 4;
/// Number of parameters in all.
pub const NP: usize = NL + NN;

/// A parameter of the fit, in the order of reports and of the fitted file (MODEL.md names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Parameter {
    M1,
    M2,
    M4,
    Fc1,
    Fc2,
    Fs1,
    Fs2,
    Fv1,
    Fv2,
    Ws,
    D,
    C,
    L,
}

impl Parameter {
    /// Every parameter, in report order.
    pub const ALL: [Parameter; NP] = [
        Parameter::M1,
        Parameter::M2,
        Parameter::M4,
        Parameter::Fc1,
        Parameter::Fc2,
        Parameter::Fs1,
        Parameter::Fs2,
        Parameter::Fv1,
        Parameter::Fv2,
        Parameter::Ws,
        Parameter::D,
        Parameter::C,
        Parameter::L,
    ];

    /// Position in report order.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The parameter's row of [`PARAMETERS`].
    pub const fn spec(self) -> &'static ParameterSpec {
        &PARAMETERS[self as usize]
    }

    /// The parameter called `name` (MODEL.md names, as in [`PARAM_NAMES`]).
    pub fn named(name: &str) -> Option<Self> {
        PARAMETERS.iter().find(|p| p.name == name).map(|p| p.id)
    }
}

/// Which regressor column a linear parameter multiplies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Torque per kilogram of the `k`-th fitted mass (`m1, m2, m4`), both joints (N·m/kg).
    Mass(usize),
    /// Coulomb column `φc` of a joint (0 or 1); zero on the other joint.
    Coulomb(usize),
    /// Static column `φs` of a joint.
    Static(usize),
    /// Viscous column of a joint: its velocity (rad/s).
    Viscous(usize),
}

/// Where the fit keeps a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Slot {
    /// Entry `slot` of [`Estimate::linear`], multiplying regressor column `column`: solved
    /// exactly, with its bound, for given nonlinear parameters.
    Linear {
        /// Index in [`Estimate::linear`].
        slot: usize,
        /// The regressor column.
        column: Column,
    },
    /// Entry `slot` of [`NonlinearParams::to_array`]: found by the outer search.
    Nonlinear {
        /// Index in `[ωs, d, c, l]`.
        slot: usize,
        /// Initial step of the Nelder–Mead simplex in the searched variable.
        simplex_step: f64,
        /// Smallest magnitude the central differences of the statistics scale their step
        /// by (the step is `1e-4 · max(|value|, floor)`), in the parameter's unit.
        difference_floor: f64,
    },
}

/// The parameter's bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// `x ≥ 0`.
    NonNegative,
    /// `x ≥` the other parameter (`fs ≥ fc`), which is itself bounded below by 0.
    AtLeast(Parameter),
    /// `x > 0`.
    Positive,
    /// `0 ≤ x ≤ upper`: a non-negative parameter that the data can drive to absurd values
    /// along a direction they hardly see (`l` trades against `fc`), with a physical upper
    /// limit.
    AtMost(f64),
}

impl Bound {
    /// Whether `value` satisfies the bound where it concerns the parameter alone.
    pub fn admits(self, value: f64) -> bool {
        match self {
            Bound::NonNegative | Bound::AtLeast(_) => value >= 0.0,
            Bound::Positive => value > 0.0,
            Bound::AtMost(upper) => (0.0..=upper).contains(&value),
        }
    }

    /// The limits the parameter alone must keep, `(lower, upper)` (`AtLeast` adds the
    /// other parameter, [`linear_constraints`]). The lower limit of `Positive` is the
    /// open limit 0.
    pub fn limits(self) -> (f64, f64) {
        match self {
            Bound::NonNegative | Bound::AtLeast(_) | Bound::Positive => (0.0, f64::INFINITY),
            Bound::AtMost(upper) => (0.0, upper),
        }
    }
}

/// Upper limit of `l`, the share of Coulomb friction in the Gaussian amplitude. Where a
/// joint approaches rest (`sgn v ≠ sgn a`, `|v| ≪ ωs, v_i`) the friction magnitude of
/// (16)–(17) tends to `2 fs − fc l` (MODEL.md section 1.1): with `l > 2 fs/fc` friction
/// would push a decelerating joint on through its reversal instead of opposing the motion,
/// which no passive bearing or gear does. Since `fs ≥ fc`, `l ≤ 2` keeps friction
/// opposing the motion there for every admissible `fc, fs`. (The paper's value is 0.18.)
/// Without an upper limit the fit traded `l → 1e144` against `fc → 1e-146` on gentle
/// logs, whose product is all the Gaussian amplitude sees.
pub const L_UPPER: f64 = 2.0;

/// How a search sees a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transform {
    /// The value itself.
    Identity,
    /// Its natural logarithm: a positive scale parameter (`ωs`) whose plausible values
    /// span a decade.
    Log,
}

impl Transform {
    /// The searched variable for `value`.
    pub fn forward(self, value: f64) -> f64 {
        match self {
            Transform::Identity => value,
            Transform::Log => value.ln(),
        }
    }

    /// The value for the searched variable `u`.
    pub fn inverse(self, u: f64) -> f64 {
        match self {
            Transform::Identity => u,
            Transform::Log => u.exp(),
        }
    }

    /// Standard error of the value from that of the searched variable (first order:
    /// `σ(ωs) = ωs σ(ln ωs)`).
    pub fn std_error(self, value: f64, se_u: f64) -> f64 {
        match self {
            Transform::Identity => se_u,
            Transform::Log => value * se_u,
        }
    }
}

/// One row of the parameter table.
#[derive(Debug, Clone, Copy)]
pub struct ParameterSpec {
    /// Which parameter this row describes.
    pub id: Parameter,
    /// Name as in MODEL.md and in the fitted file.
    pub name: &'static str,
    /// Unit (empty for the dimensionless `d, c, l`).
    pub unit: &'static str,
    /// Where the fit keeps it.
    pub slot: Slot,
    /// Its bound.
    pub bound: Bound,
    /// How the searches see it.
    pub transform: Transform,
    /// A standing remark on how well logs can determine it, for reports.
    pub note: Option<&'static str>,
    /// Its value in a robot description.
    pub get: fn(&RobotParams) -> f64,
    /// Set it in a robot description.
    pub set: fn(&mut RobotParams, f64),
    /// Set it in a fitted-parameter file.
    pub set_fitted: fn(&mut FittedParams, f64),
}

impl ParameterSpec {
    /// Its value in `e`.
    pub fn value(&self, e: &Estimate) -> f64 {
        match self.slot {
            Slot::Linear { slot, .. } => e.linear[slot],
            Slot::Nonlinear { slot, .. } => e.nonlinear.to_array()[slot],
        }
    }
}

const fn linear(slot: usize, column: Column) -> Slot {
    Slot::Linear { slot, column }
}

const fn nonlinear(slot: usize, simplex_step: f64, difference_floor: f64) -> Slot {
    Slot::Nonlinear {
        slot,
        simplex_step,
        difference_floor,
    }
}

/// The parameter table, in report order ([`Parameter::ALL`]).
pub const PARAMETERS: [ParameterSpec; NP] = [
    ParameterSpec {
        id: Parameter::M1,
        name: "m1",
        unit: "kg",
        slot: linear(0, Column::Mass(0)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: Some("weakly identifiable: m1 enters only through a, with sensitivity c1^2"),
        get: |r| r.m1,
        set: |r, v| r.m1 = v,
        set_fitted: |f, v| f.m1 = Some(v),
    },
    ParameterSpec {
        id: Parameter::M2,
        name: "m2",
        unit: "kg",
        slot: linear(1, Column::Mass(1)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.m2,
        set: |r, v| r.m2 = v,
        set_fitted: |f, v| f.m2 = Some(v),
    },
    ParameterSpec {
        id: Parameter::M4,
        name: "m4",
        unit: "kg",
        slot: linear(2, Column::Mass(2)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.m4,
        set: |r, v| r.m4 = v,
        set_fitted: |f, v| f.m4 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Fc1,
        name: "fc1",
        unit: "N·m",
        slot: linear(3, Column::Coulomb(0)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.fc1,
        set: |r, v| r.friction.fc1 = v,
        set_fitted: |f, v| f.fc1 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Fc2,
        name: "fc2",
        unit: "N·m",
        slot: linear(6, Column::Coulomb(1)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.fc2,
        set: |r, v| r.friction.fc2 = v,
        set_fitted: |f, v| f.fc2 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Fs1,
        name: "fs1",
        unit: "N·m",
        slot: linear(4, Column::Static(0)),
        bound: Bound::AtLeast(Parameter::Fc1),
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.fs1,
        set: |r, v| r.friction.fs1 = v,
        set_fitted: |f, v| f.fs1 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Fs2,
        name: "fs2",
        unit: "N·m",
        slot: linear(7, Column::Static(1)),
        bound: Bound::AtLeast(Parameter::Fc2),
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.fs2,
        set: |r, v| r.friction.fs2 = v,
        set_fitted: |f, v| f.fs2 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Fv1,
        name: "fv1",
        unit: "N·m·s/rad",
        slot: linear(5, Column::Viscous(0)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.fv1,
        set: |r, v| r.friction.fv1 = v,
        set_fitted: |f, v| f.fv1 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Fv2,
        name: "fv2",
        unit: "N·m·s/rad",
        slot: linear(8, Column::Viscous(1)),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.fv2,
        set: |r, v| r.friction.fv2 = v,
        set_fitted: |f, v| f.fv2 = Some(v),
    },
    ParameterSpec {
        id: Parameter::Ws,
        name: "ws",
        unit: "rad/s",
        slot: nonlinear(0, 0.5, 1e-3),
        bound: Bound::Positive,
        transform: Transform::Log,
        note: None,
        get: |r| r.friction.ws,
        set: |r, v| r.friction.ws = v,
        set_fitted: |f, v| f.ws = Some(v),
    },
    ParameterSpec {
        id: Parameter::D,
        name: "d",
        unit: "",
        slot: nonlinear(1, 0.4, 0.05),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.d,
        set: |r, v| r.friction.d = v,
        set_fitted: |f, v| f.d = Some(v),
    },
    ParameterSpec {
        id: Parameter::C,
        name: "c",
        unit: "",
        slot: nonlinear(2, 0.6, 0.05),
        bound: Bound::NonNegative,
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.c,
        set: |r, v| r.friction.c = v,
        set_fitted: |f, v| f.c = Some(v),
    },
    ParameterSpec {
        id: Parameter::L,
        name: "l",
        unit: "",
        slot: nonlinear(3, 0.15, 0.05),
        bound: Bound::AtMost(L_UPPER),
        transform: Transform::Identity,
        note: None,
        get: |r| r.friction.l,
        set: |r, v| r.friction.l = v,
        set_fitted: |f, v| f.l = Some(v),
    },
];

const fn names() -> [&'static str; NP] {
    let mut out = [""; NP];
    let mut k = 0;
    while k < NP {
        out[k] = PARAMETERS[k].name;
        k += 1;
    }
    out
}

const fn units() -> [&'static str; NP] {
    let mut out = [""; NP];
    let mut k = 0;
    while k < NP {
        out[k] = PARAMETERS[k].unit;
        k += 1;
    }
    out
}

/// Parameter names in report order.
pub const PARAM_NAMES: [&str; NP] = names();

/// Units of [`PARAM_NAMES`].
pub const PARAM_UNITS: [&str; NP] = units();

/// The linear parameters' rows, in the order of [`Estimate::linear`].
pub fn linear_parameters() -> [&'static ParameterSpec; NL] {
    let mut out = [&PARAMETERS[0]; NL];
    for p in &PARAMETERS {
        if let Slot::Linear { slot, .. } = p.slot {
            out[slot] = p;
        }
    }
    out
}

/// The nonlinear parameters' rows, in the order of [`NonlinearParams::to_array`].
pub fn nonlinear_parameters() -> [&'static ParameterSpec; NN] {
    let mut out = [&PARAMETERS[0]; NN];
    for p in &PARAMETERS {
        if let Slot::Nonlinear { slot, .. } = p.slot {
            out[slot] = p;
        }
    }
    out
}

/// The linear slot of a parameter kept in the linear part.
pub fn linear_slot(p: Parameter) -> Option<usize> {
    match p.spec().slot {
        Slot::Linear { slot, .. } => Some(slot),
        Slot::Nonlinear { .. } => None,
    }
}

/// The linear slot of the parameter multiplying regressor column `column`.
pub const fn column_slot(column: Column) -> usize {
    let mut k = 0;
    while k < NP {
        if let Slot::Linear { slot, column: c } = PARAMETERS[k].slot {
            let same = match (c, column) {
                (Column::Mass(a), Column::Mass(b))
                | (Column::Coulomb(a), Column::Coulomb(b))
                | (Column::Static(a), Column::Static(b))
                | (Column::Viscous(a), Column::Viscous(b)) => a == b,
                _ => false,
            };
            if same {
                return slot;
            }
        }
        k += 1;
    }
    panic!("every column has a parameter")
}

/// Linear slots of the three fitted masses' columns, `Y_m1, Y_m2, Y_m4`.
pub const MASS_SLOTS: [usize; 3] = [
    column_slot(Column::Mass(0)),
    column_slot(Column::Mass(1)),
    column_slot(Column::Mass(2)),
];

/// Linear slots of each joint's Coulomb, static and viscous friction.
pub const FRICTION_SLOTS: [[usize; 3]; 2] = [
    [
        column_slot(Column::Coulomb(0)),
        column_slot(Column::Static(0)),
        column_slot(Column::Viscous(0)),
    ],
    [
        column_slot(Column::Coulomb(1)),
        column_slot(Column::Static(1)),
        column_slot(Column::Viscous(1)),
    ],
];

/// Linear slots of the three fitted masses' columns, `Y_m1, Y_m2, Y_m4`.
pub fn mass_slots() -> [usize; 3] {
    MASS_SLOTS
}

/// Linear slots of joint `i`'s Coulomb, static and viscous friction.
pub fn friction_slots(i: usize) -> [usize; 3] {
    FRICTION_SLOTS[i]
}

/// One linear inequality `x[upper] − x[lower] ≥ 0` (or `x[upper] ≥ 0` without `lower`) on
/// the linear part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Constraint {
    /// Slot bounded from below.
    pub upper: usize,
    /// Slot it must not fall below, if the bound is another parameter.
    pub lower: Option<usize>,
}

impl Constraint {
    /// The constraint's slack at `x`: non-negative where it holds.
    pub fn slack(&self, x: &[f64; NL]) -> f64 {
        match self.lower {
            Some(l) => x[self.upper] - x[l],
            None => x[self.upper],
        }
    }

    /// Whether it involves slot `k`.
    pub fn involves(&self, k: usize) -> bool {
        self.upper == k || self.lower == Some(k)
    }
}

/// The bounds of the linear part as constraints: first every `x ≥ 0`, then every
/// `x ≥ other`, each group in slot order.
pub fn linear_constraints() -> Vec<Constraint> {
    let rows = linear_parameters();
    let mut out: Vec<Constraint> = rows
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p.bound, Bound::NonNegative | Bound::Positive))
        .map(|(slot, _)| Constraint {
            upper: slot,
            lower: None,
        })
        .collect();
    for (slot, p) in rows.iter().enumerate() {
        if let Bound::AtLeast(other) = p.bound {
            out.push(Constraint {
                upper: slot,
                lower: linear_slot(other),
            });
        }
    }
    out
}

/// A full parameter estimate: the nine linear parameters and the four nonlinear ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The linear parameters in their slots ([`linear_parameters`]: `m1, m2, m4` (kg),
    /// `fc1, fs1, fv1, fc2, fs2, fv2` (N·m, N·m, N·m·s/rad)).
    pub linear: [f64; NL],
    /// `ωs, d, c, l`.
    pub nonlinear: NonlinearParams,
}

impl Estimate {
    /// The parameters of a robot description.
    pub fn of(robot: &RobotParams) -> Self {
        let mut v = [0.0; NP];
        for p in &PARAMETERS {
            v[p.id.index()] = (p.get)(robot);
        }
        Self::from_values(&v)
    }

    /// The values in report order ([`PARAM_NAMES`]).
    pub fn values(&self) -> [f64; NP] {
        PARAMETERS.map(|p| p.value(self))
    }

    /// The estimate with `values` in report order.
    pub fn from_values(values: &[f64; NP]) -> Self {
        let mut linear = [0.0; NL];
        let mut nonlinear = [0.0; NN];
        for (p, v) in PARAMETERS.iter().zip(values) {
            match p.slot {
                Slot::Linear { slot, .. } => linear[slot] = *v,
                Slot::Nonlinear { slot, .. } => nonlinear[slot] = *v,
            }
        }
        Self {
            linear,
            nonlinear: NonlinearParams::from_array(nonlinear),
        }
    }

    /// `robot` with these values in place of its own.
    pub fn apply(&self, robot: &RobotParams) -> RobotParams {
        let mut r = *robot;
        for (p, v) in PARAMETERS.iter().zip(self.values()) {
            (p.set)(&mut r, v);
        }
        r
    }

    /// A fitted-parameter file holding these values (no form, no statistics).
    pub fn fitted(&self) -> FittedParams {
        let mut f = FittedParams::default();
        for (p, v) in PARAMETERS.iter().zip(self.values()) {
            (p.set_fitted)(&mut f, v);
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_report_order_and_its_slots_are_permutations() {
        for (k, p) in PARAMETERS.iter().enumerate() {
            assert_eq!(p.id.index(), k);
            assert_eq!(Parameter::ALL[k], p.id);
            assert_eq!(Parameter::named(p.name), Some(p.id));
        }
        let mut linear = [false; NL];
        let mut nonlinear = [false; NN];
        for p in &PARAMETERS {
            match p.slot {
                Slot::Linear { slot, .. } => linear[slot] = true,
                Slot::Nonlinear { slot, .. } => nonlinear[slot] = true,
            }
        }
        assert!(linear.iter().chain(&nonlinear).all(|x| *x));
    }

    #[test]
    fn estimate_round_trips_through_a_robot_and_its_values() {
        let robot = RobotParams {
            m2: 0.61,
            ..RobotParams::default()
        };
        let e = Estimate::of(&robot);
        assert_eq!(e.apply(&RobotParams::default()), robot);
        let v = e.values();
        assert_eq!(v[Parameter::M2.index()], 0.61);
        assert_eq!(v[Parameter::Fs1.index()], robot.friction.fs1);
        assert_eq!(v[Parameter::Fv2.index()], robot.friction.fv2);
        assert_eq!(Estimate::from_values(&v), e);
        let f = e.fitted();
        assert_eq!(
            (f.m2, f.fs2, f.l),
            (Some(0.61), Some(robot.friction.fs2), Some(robot.friction.l))
        );
        assert_eq!(
            e.linear,
            [
                robot.m1,
                robot.m2,
                robot.m4,
                robot.friction.fc1,
                robot.friction.fs1,
                robot.friction.fv1,
                robot.friction.fc2,
                robot.friction.fs2,
                robot.friction.fv2
            ]
        );
    }

    #[test]
    fn constraints_are_the_bounds_of_the_linear_part() {
        let c = linear_constraints();
        // m1, m2, m4, fc1, fv1, fc2, fv2 ≥ 0; fs1 ≥ fc1; fs2 ≥ fc2.
        let nonneg: Vec<usize> = c
            .iter()
            .filter(|c| c.lower.is_none())
            .map(|c| c.upper)
            .collect();
        assert_eq!(nonneg, [0, 1, 2, 3, 5, 6, 8]);
        let pairs: Vec<(usize, usize)> = c
            .iter()
            .filter_map(|c| c.lower.map(|l| (c.upper, l)))
            .collect();
        assert_eq!(pairs, [(4, 3), (7, 6)]);
    }
}
