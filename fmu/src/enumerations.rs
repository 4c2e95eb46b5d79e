//! The FMI enumeration types, derived from the model crate's own enums: a domain enum's
//! `ALL` gives the items in order (item `k`, from 0, has the FMI value `k + 1`) and its
//! `name()` (`label()` for the control law, whose items are upper-case as the paper writes
//! them) gives their names. Only the one-line descriptions shown by importers are written
//! here, by an exhaustive match, so a new variant cannot be left out.

use scara_models::{ControlLawKind, FrictionModel, GaussianForm, ReferenceKind, SignFunctionKind};
use serde::{Deserialize, Deserializer, Serializer};

use crate::error::FmuModelError;
use crate::model::FmuModel;
use crate::variables::Access;

/// A domain enum that is an FMI `Enumeration` type, read and written as its item value
/// through `fmi2GetInteger`/`fmi2SetInteger`.
pub trait Enumeration: Copy + PartialEq + 'static {
    /// The `SimpleType` name.
    const TYPE_NAME: &'static str;
    /// What is being chosen.
    const DESCRIPTION: &'static str;
    /// Every item, in the order of their values.
    const ALL: &'static [Self];
    /// The type as the variable table and `modelDescription.xml` see it.
    const CHOICE: Choice = Choice::of::<Self>();

    /// The item's name.
    fn item_name(self) -> &'static str;
    /// The item's one-line description.
    fn item_description(self) -> &'static str;

    /// The item value: its position in [`Enumeration::ALL`], from 1.
    fn value(self) -> i32 {
        let k = Self::ALL
            .iter()
            .position(|e| *e == self)
            .expect("ALL lists every item (checked by a unit test)");
        k as i32 + 1
    }

    /// The item of value `value`, if there is one.
    fn from_value(value: i32) -> Option<Self> {
        let k = usize::try_from(value.checked_sub(1)?).ok()?;
        Self::ALL.get(k).copied()
    }
}

/// An enumeration type with its element type erased, as a row of a variable table holds it.
#[derive(Debug, Clone, Copy)]
pub struct Choice {
    /// The `SimpleType` name.
    pub type_name: &'static str,
    /// What is being chosen.
    pub description: &'static str,
    len: usize,
    item: fn(usize) -> (&'static str, &'static str),
}

/// One item of a [`Choice`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Item {
    /// Its value (from 1).
    pub value: i32,
    /// Its name.
    pub name: &'static str,
    /// Its description.
    pub description: &'static str,
}

fn item_of<E: Enumeration>(k: usize) -> (&'static str, &'static str) {
    let e = E::ALL[k];
    (e.item_name(), e.item_description())
}

impl Choice {
    /// The type of `E`.
    pub const fn of<E: Enumeration>() -> Self {
        Choice {
            type_name: E::TYPE_NAME,
            description: E::DESCRIPTION,
            len: E::ALL.len(),
            item: item_of::<E>,
        }
    }

    /// Whether `value` names an item.
    pub fn contains(&self, value: i32) -> bool {
        value >= 1 && (value as usize) <= self.len
    }

    /// The items, in order.
    pub fn items(&self) -> impl Iterator<Item = Item> + '_ {
        (0..self.len).map(|k| {
            let (name, description) = (self.item)(k);
            Item {
                value: k as i32 + 1,
                name,
                description,
            }
        })
    }
}

/// The enumeration types in the order `TypeDefinitions` lists them (only so that the
/// generated XML keeps its order; a type missing here is listed after these).
pub const DECLARATION_ORDER: [Choice; 5] = [
    FrictionModel::CHOICE,
    GaussianForm::CHOICE,
    SignFunctionKind::CHOICE,
    ControlLawKind::CHOICE,
    ReferenceKind::CHOICE,
];

impl Enumeration for FrictionModel {
    const TYPE_NAME: &'static str = "FrictionModel";
    const DESCRIPTION: &'static str = "Friction law";
    const ALL: &'static [Self] = &FrictionModel::ALL;

    fn item_name(self) -> &'static str {
        self.name()
    }

    fn item_description(self) -> &'static str {
        match self {
            FrictionModel::None => "No friction",
            FrictionModel::CoulombViscous => "Coulomb-viscous: fc sgn(v) + fv v",
            FrictionModel::Stribeck => "Stribeck without the Gaussian reversal term",
            FrictionModel::StribeckGaussian => {
                "Modified Stribeck with the Gaussian reversal term, (16)-(17)"
            }
        }
    }
}

impl Enumeration for GaussianForm {
    const TYPE_NAME: &'static str = "GaussianForm";
    const DESCRIPTION: &'static str = "Form of the Gaussian reversal term (17)";
    const ALL: &'static [Self] = &GaussianForm::ALL;

    fn item_name(self) -> &'static str {
        self.name()
    }

    fn item_description(self) -> &'static str {
        match self {
            GaussianForm::Odd => "sgn(v) s exp(-(v/v_i)^2): the same friction in both directions",
            GaussianForm::Printed => {
                "s exp(-(v/v_i)^2) as printed in (17): not direction-symmetric"
            }
        }
    }
}

impl Enumeration for SignFunctionKind {
    const TYPE_NAME: &'static str = "SignFunction";
    const DESCRIPTION: &'static str = "How sgn(v) of a joint velocity is evaluated";
    const ALL: &'static [Self] = &SignFunctionKind::ALL;

    fn item_name(self) -> &'static str {
        self.name()
    }

    fn item_description(self) -> &'static str {
        match self {
            SignFunctionKind::Exact => "sgn(v) with sgn(0) = 0",
            SignFunctionKind::Smooth => {
                "tanh(v/sign_epsilon); sgn(a) in the Gaussian amplitude ramped over |a| < sign_accel_epsilon"
            }
        }
    }
}

impl Enumeration for ControlLawKind {
    const TYPE_NAME: &'static str = "ControlLaw";
    const DESCRIPTION: &'static str = "Control law";
    const ALL: &'static [Self] = &ControlLawKind::ALL;

    fn item_name(self) -> &'static str {
        self.label()
    }

    fn item_description(self) -> &'static str {
        match self {
            ControlLawKind::Pid => "PID: tau = -(Kp e + Ki int(e) + Kd de)",
            ControlLawKind::Mpd => "Model-based PD: (28) without its robust term",
            ControlLawKind::Nrc => "The paper's robust controller, (28)-(30)",
        }
    }
}

impl Enumeration for ReferenceKind {
    const TYPE_NAME: &'static str = "ReferenceKind";
    const DESCRIPTION: &'static str = "Reference signal";
    const ALL: &'static [Self] = &ReferenceKind::ALL;

    fn item_name(self) -> &'static str {
        self.name()
    }

    fn item_description(self) -> &'static str {
        match self {
            ReferenceKind::Step => "Step (52) from step_initial to step_target at step_time",
            ReferenceKind::Sinusoid => "Sinusoid (53): offset + amplitude sin(omega t + phase)",
            ReferenceKind::Fourier => "Finite Fourier series (excitation trajectory)",
        }
    }
}

/// Serde of an enumeration field of a model, for FMU states: the item value, as
/// `fmi2GetInteger` reads it. A value that is no item is refused naming the model's
/// variable of that type, as `fmi2SetInteger` would: `control_law = 99: not an item of its
/// enumeration ControlLaw`.
///
/// Use: `#[serde(serialize_with = "item_value::serialize", deserialize_with =
/// "item_value::deserialize::<TheModel, _, _>")]`.
pub mod item_value {
    use super::*;

    /// Write the item value.
    pub fn serialize<E: Enumeration, S: Serializer>(e: &E, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_i32(e.value())
    }

    /// Read an item value of a variable of model `M`.
    pub fn deserialize<'de, M: FmuModel, E: Enumeration, D: Deserializer<'de>>(
        d: D,
    ) -> Result<E, D::Error> {
        let value = i32::deserialize(d)?;
        E::from_value(value).ok_or_else(|| {
            serde::de::Error::custom(FmuModelError::NotAnItem {
                name: variable_of::<M, E>(),
                value,
                type_name: E::TYPE_NAME,
            })
        })
    }

    /// The name of `M`'s variable of type `E` (each model has at most one per type).
    fn variable_of<M: FmuModel, E: Enumeration>() -> &'static str {
        M::table()
            .variables()
            .find(|v| matches!(&v.access, Access::Enumeration(e) if e.choice.type_name == E::TYPE_NAME))
            .map_or(E::TYPE_NAME, |v| v.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trips<E: Enumeration + std::fmt::Debug>() {
        for (k, e) in E::ALL.iter().enumerate() {
            assert_eq!(e.value(), k as i32 + 1);
            assert_eq!(E::from_value(e.value()), Some(*e));
        }
        for bad in [0, -1, E::ALL.len() as i32 + 1, i32::MIN, i32::MAX] {
            assert_eq!(E::from_value(bad), None, "{bad}");
            assert!(!E::CHOICE.contains(bad));
        }
        let names: Vec<_> = E::CHOICE.items().map(|i| i.name).collect();
        let expected: Vec<_> = E::ALL.iter().map(|e| e.item_name()).collect();
        assert_eq!(names, expected);
    }

    #[test]
    fn items_are_the_domain_enums_in_order() {
        round_trips::<FrictionModel>();
        round_trips::<GaussianForm>();
        round_trips::<SignFunctionKind>();
        round_trips::<ControlLawKind>();
        round_trips::<ReferenceKind>();
        let names = |c: Choice| c.items().map(|i| i.name).collect::<Vec<_>>();
        assert_eq!(
            names(FrictionModel::CHOICE),
            ["none", "cv", "stribeck", "full"]
        );
        assert_eq!(names(ControlLawKind::CHOICE), ["PID", "MPD", "NRC"]);
    }
}
