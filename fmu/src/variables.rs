//! The one table per model that drives `fmi2Get*`/`fmi2Set*` and the generated
//! `modelDescription.xml`: value reference, name, causality, variability, type, unit,
//! range, start and description of every variable, with the accessors into the model.
//! The unit and range of a parameter or input come from the model crate's table of the
//! domain struct the value belongs to (`scara_models::ranges`).

use serde::Serialize;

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

/// An enumeration type (`TypeDefinitions/SimpleType/Enumeration`): its items are numbered
/// from 1 in the order given.
#[derive(Debug)]
pub struct Choice {
    /// The `SimpleType` name.
    pub type_name: &'static str,
    /// What is being chosen.
    pub description: &'static str,
    /// `(name, description)` of each item; item `k` (0-based) has value `k + 1`.
    pub items: &'static [(&'static str, &'static str)],
}

impl Choice {
    /// Whether `value` names an item.
    pub fn contains(&self, value: i32) -> bool {
        value >= 1 && (value as usize) <= self.items.len()
    }
}

/// How a variable's value is read from and written to the model.
pub enum Access<M> {
    /// A `Real`.
    Real {
        /// Its unit.
        unit: Unit,
        /// The values it may take: every parameter and input has one (`min`/`max` in the
        /// XML, checked by `fmi2SetReal`, at initialization and in restored states);
        /// outputs and locals have none.
        range: Option<Range>,
        /// Reads the value.
        get: fn(&M) -> f64,
        /// Writes it; `None` for outputs and locals.
        set: Option<fn(&mut M, f64)>,
    },
    /// An `Enumeration`, read and written through `fmi2GetInteger`/`fmi2SetInteger`.
    Enumeration {
        /// Its type.
        choice: &'static Choice,
        /// Reads the item value.
        get: fn(&M) -> i32,
        /// Writes it (the value is checked against the type first).
        set: fn(&mut M, i32),
    },
}

/// One row of a model's variable table. The value reference is the row's position.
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

    /// The FMI base type name.
    pub fn type_name(&self) -> &'static str {
        match self.access {
            Access::Real { .. } => "Real",
            Access::Enumeration { .. } => "Enumeration",
        }
    }

    /// The range of a `Real` parameter or input.
    pub fn range(&self) -> Option<&Range> {
        match &self.access {
            Access::Real { range, .. } => range.as_ref(),
            Access::Enumeration { .. } => None,
        }
    }

    /// The current value as text, exactly round-tripping (Rust's shortest `f64` form).
    pub fn value_text(&self, model: &M) -> String {
        match &self.access {
            Access::Real { get, .. } => format_real(get(model)),
            Access::Enumeration { get, .. } => get(model).to_string(),
        }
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
        access: Access::Real {
            unit: range.unit,
            range: Some(range),
            get,
            set: Some(set),
        },
    }
}

/// Build an `Enumeration` parameter row.
pub const fn choice<M>(
    name: &'static str,
    choice: &'static Choice,
    description: &'static str,
    get: fn(&M) -> i32,
    set: fn(&mut M, i32),
) -> Variable<M> {
    Variable {
        name,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        description,
        access: Access::Enumeration { choice, get, set },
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
        access: Access::Real {
            unit: range.unit,
            range: Some(range),
            get,
            set: Some(set),
        },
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
        access: Access::Real {
            unit,
            range: None,
            get,
            set: None,
        },
    }
}

/// The choice of friction law (plant) or friction compensation (controller).
pub static FRICTION_MODEL: Choice = Choice {
    type_name: "FrictionModel",
    description: "Friction law",
    items: &[
        ("none", "No friction"),
        ("cv", "Coulomb-viscous: fc sgn(v) + fv v"),
        ("stribeck", "Stribeck without the Gaussian reversal term"),
        (
            "full",
            "Modified Stribeck with the Gaussian reversal term, (16)-(17)",
        ),
    ],
};

/// The sign function used by the friction law.
pub static SIGN_FUNCTION: Choice = Choice {
    type_name: "SignFunction",
    description: "How sgn(v) of a joint velocity is evaluated",
    items: &[
        ("exact", "sgn(v) with sgn(0) = 0"),
        (
            "smooth",
            "tanh(v/sign_epsilon); sgn(a) in the Gaussian amplitude ramped over |a| < sign_accel_epsilon",
        ),
    ],
};

/// The form of the Gaussian reversal term of the full friction law; item `k` is
/// `scara_models::GaussianForm::ALL[k − 1]`.
pub static GAUSSIAN_FORM: Choice = Choice {
    type_name: "GaussianForm",
    description: "Form of the Gaussian reversal term (17)",
    items: &[
        (
            "odd",
            "sgn(v) s exp(-(v/v_i)^2): the same friction in both directions",
        ),
        (
            "printed",
            "s exp(-(v/v_i)^2) as printed in (17): not direction-symmetric",
        ),
    ],
};

/// The control law of the controller FMU.
pub static CONTROL_LAW: Choice = Choice {
    type_name: "ControlLaw",
    description: "Control law",
    items: &[
        ("PID", "PID: tau = -(Kp e + Ki int(e) + Kd de)"),
        ("MPD", "Model-based PD: (28) without its robust term"),
        ("NRC", "The paper's robust controller, (28)-(30)"),
    ],
};

/// The reference signal of the reference FMU.
pub static REFERENCE_KIND: Choice = Choice {
    type_name: "ReferenceKind",
    description: "Reference signal",
    items: &[
        (
            "step",
            "Step (52) from step_initial to step_target at step_time",
        ),
        (
            "sinusoid",
            "Sinusoid (53): offset + amplitude sin(omega t + phase)",
        ),
        ("fourier", "Finite Fourier series (excitation trajectory)"),
    ],
};

/// Every enumeration type, in declaration order.
pub static CHOICES: [&Choice; 5] = [
    &FRICTION_MODEL,
    &GAUSSIAN_FORM,
    &SIGN_FUNCTION,
    &CONTROL_LAW,
    &REFERENCE_KIND,
];
