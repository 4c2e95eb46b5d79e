//! The one table per model that drives `fmi2Get*`/`fmi2Set*`, the checks of FMU states
//! and the generated `modelDescription.xml`: name, causality, variability, type, unit,
//! range, start and description of every variable, with the accessors into the model. A
//! variable is one row; its value reference is given by [`Table`].
//!
//! The unit and range of a parameter or input come from the model crate's table of the
//! domain struct the value belongs to (`scara_models::ranges`); an enumeration's items
//! come from the domain enum ([`crate::enumerations`]).

use std::fmt;

use serde::Serialize;

pub use crate::enumerations::{Choice, Enumeration};

/// What a variable is to the outside (FMI 2.0 `causality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    /// Set before initialization, read-only afterwards (for `Fixed` variability).
    Parameter,
    /// Set by the importer between communication points.
    Input,
    /// Computed by the FMU.
    Output,
    /// Internal, readable for inspection.
    Local,
}

/// When a variable may change (FMI 2.0 `variability`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// Changes only at communication points (sampled signals).
    Discrete,
    /// Changes in continuous time.
    Continuous,
}

/// A physical unit, declared once in `UnitDefinitions` and used through a `SimpleType`
/// named after its quantity; defined in the model crate beside the ranges that use it.
pub use scara_models::ranges::Unit;
/// The allowed values of a parameter or input: its `min`, `max` and `unit`.
pub use scara_models::Range;

/// How an importer names a variable in `fmi2Get*`/`fmi2Set*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(transparent)]
pub struct ValueReference(pub u32);

impl fmt::Display for ValueReference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// The value reference of FMI 3.0's independent variable `time` (`causality="independent"`),
/// which FMI 3.0 requires in every description and FMI 2.0 has not. It lies outside every
/// table (tables are far shorter), so it never names a table row.
pub const TIME_VALUE_REFERENCE: u32 = 1_000_000;

/// The value reference of FMI 3.0's first event indicator variable (Model Exchange only);
/// indicator `k` (from 0, in the order of `fmi3GetEventIndicators`) has
/// `EVENT_INDICATOR_VALUE_REFERENCE + k`. FMI 3.0 lists event indicators in
/// `ModelStructure/EventIndicator` by the value reference of a variable (a local
/// `Float64`), where FMI 2.0 only counts them (`numberOfEventIndicators`).
pub const EVENT_INDICATOR_VALUE_REFERENCE: u32 = 1_000_001;

/// The FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VariableType {
    /// `Real`: `fmi2GetReal`/`fmi2SetReal`.
    Real,
    /// `Enumeration`: `fmi2GetInteger`/`fmi2SetInteger`.
    Enumeration,
}

impl VariableType {
    /// The element name in `modelDescription.xml`.
    pub fn name(self) -> &'static str {
        match self {
            VariableType::Real => "Real",
            VariableType::Enumeration => "Enumeration",
        }
    }
}

impl fmt::Display for VariableType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a `Real` is read from and written to the model.
pub struct RealAccess<M> {
    /// Its unit.
    pub unit: Unit,
    /// Reads the value.
    pub get: fn(&M) -> f64,
    /// How parameters and inputs are written; `None` for outputs and locals.
    pub set: Option<RealSetter<M>>,
}

/// How a parameter or input `Real` is written, and the values it may take.
pub struct RealSetter<M> {
    /// Its `min`, `max` and unit in the XML, checked by `fmi2SetReal`, at initialization and
    /// in restored states.
    pub range: Range,
    /// Writes the value (already checked against `range`).
    pub set: fn(&mut M, f64),
}

/// How an `Enumeration` is read and written, as its item value, through `fmi2GetInteger` and
/// `fmi2SetInteger`. The model holds the domain enum; `variables::enumeration!` builds
/// these accessors from the field.
pub struct EnumerationAccess<M> {
    /// Its type.
    pub choice: Choice,
    /// Reads the item value.
    pub get: fn(&M) -> i32,
    /// Writes the item of that value; `false` (and nothing written) when there is none.
    pub set: fn(&mut M, i32) -> bool,
}

/// How a variable's value is read from and written to the model.
pub enum Access<M> {
    /// A `Real`.
    Real(RealAccess<M>),
    /// An `Enumeration`.
    Enumeration(EnumerationAccess<M>),
}

/// One row of a model's variable table.
pub struct Variable<M> {
    /// Unique name.
    pub name: &'static str,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// One-line description (shown by every importer).
    pub description: &'static str,
    /// Type, unit and accessors.
    pub access: Access<M>,
}

impl<M> Variable<M> {
    /// Whether the XML gives a start value (`initial="exact"`): parameters and inputs.
    pub fn has_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }

    /// The FMI base type.
    pub fn variable_type(&self) -> VariableType {
        match self.access {
            Access::Real(_) => VariableType::Real,
            Access::Enumeration(_) => VariableType::Enumeration,
        }
    }

    /// The range of a `Real` parameter or input.
    pub fn range(&self) -> Option<&Range> {
        match &self.access {
            Access::Real(RealAccess { set: Some(s), .. }) => Some(&s.range),
            _ => None,
        }
    }

    /// The current value as text, exactly round-tripping (Rust's shortest `f64` form).
    pub fn value_text(&self, model: &M) -> String {
        match &self.access {
            Access::Real(r) => format_real((r.get)(model)),
            Access::Enumeration(e) => (e.get)(model).to_string(),
        }
    }
}

/// A model's variable table. The value reference of a variable is the position of its
/// row; this is the one place that says so.
pub struct Table<M: 'static> {
    rows: &'static [Variable<M>],
}

impl<M> Clone for Table<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Table<M> {}

impl<M> Table<M> {
    /// The table of `rows`, in value-reference order.
    pub const fn new(rows: &'static [Variable<M>]) -> Self {
        Table { rows }
    }

    /// The variable of value reference `vr`.
    #[inline]
    pub fn get(self, vr: ValueReference) -> Option<&'static Variable<M>> {
        self.rows.get(vr.0 as usize)
    }

    /// Every variable with its value reference, in value-reference order.
    pub fn iter(self) -> impl Iterator<Item = (ValueReference, &'static Variable<M>)> {
        (0..).map(ValueReference).zip(self.rows)
    }

    /// Every variable, in value-reference order.
    pub fn variables(self) -> std::slice::Iter<'static, Variable<M>> {
        self.rows.iter()
    }

    /// The value reference of the variable named `name`.
    pub fn value_reference(self, name: &str) -> Option<ValueReference> {
        self.iter().find(|(_, v)| v.name == name).map(|(vr, _)| vr)
    }

    /// The number of variables.
    pub fn len(self) -> usize {
        self.rows.len()
    }

    /// Whether there are none.
    pub fn is_empty(self) -> bool {
        self.rows.is_empty()
    }
}

/// A real as XML/TOML text that parses back to the same bits.
pub fn format_real(v: f64) -> String {
    // `{:?}` is the shortest round-trip form and always has a `.` or exponent.
    format!("{v:?}")
}

/// Build a `Real` parameter row; its unit is the range's.
pub const fn parameter<M>(
    name: &'static str,
    range: Range,
    description: &'static str,
    get: fn(&M) -> f64,
    set: fn(&mut M, f64),
) -> Variable<M> {
    Variable {
        name,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        description,
        access: Access::Real(RealAccess {
            unit: range.unit,
            get,
            set: Some(RealSetter { range, set }),
        }),
    }
}

/// Build a `Real` input row (continuous for the plant's torques, discrete for sampled
/// signals); its unit is the range's.
pub const fn input<M>(
    name: &'static str,
    range: Range,
    variability: Variability,
    description: &'static str,
    get: fn(&M) -> f64,
    set: fn(&mut M, f64),
) -> Variable<M> {
    Variable {
        name,
        causality: Causality::Input,
        variability,
        description,
        access: Access::Real(RealAccess {
            unit: range.unit,
            get,
            set: Some(RealSetter { range, set }),
        }),
    }
}

/// Build a `Real` output (or, with `Causality::Local`, a local) row.
pub const fn output<M>(
    name: &'static str,
    causality: Causality,
    unit: Unit,
    variability: Variability,
    description: &'static str,
    get: fn(&M) -> f64,
) -> Variable<M> {
    Variable {
        name,
        causality,
        variability,
        description,
        access: Access::Real(RealAccess {
            unit,
            get,
            set: None,
        }),
    }
}

/// Build an `Enumeration` parameter row of type `E`; use `variables::enumeration!`,
/// which writes the accessors. `typed` reads the field, only to name `E`.
pub const fn enumeration_parameter<M, E: Enumeration>(
    name: &'static str,
    description: &'static str,
    typed: fn(&M) -> E,
    get: fn(&M) -> i32,
    set: fn(&mut M, i32) -> bool,
) -> Variable<M> {
    let _ = typed;
    Variable {
        name,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        description,
        access: Access::Enumeration(EnumerationAccess {
            choice: E::CHOICE,
            get,
            set,
        }),
    }
}

/// An `Enumeration` parameter row for the model's field `$field` (a path such as
/// `plant.friction`), whose type is a domain enum implementing [`Enumeration`]: the
/// enumeration type, its items and the accessors all follow from the field.
///
/// ```text
/// enumeration!("friction_model", "Friction law acting on the joints", plant.friction),
/// ```
macro_rules! enumeration {
    ($name:expr, $description:expr, $($field:ident).+) => {
        $crate::variables::enumeration_parameter(
            $name,
            $description,
            |m| m.$($field).+,
            |m| $crate::variables::Enumeration::value(m.$($field).+),
            |m, v| match $crate::variables::Enumeration::from_value(v) {
                Some(item) => {
                    m.$($field).+ = item;
                    true
                }
                None => false,
            },
        )
    };
}

pub(crate) use enumeration;
