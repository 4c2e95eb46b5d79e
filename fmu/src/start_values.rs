//! The start values an FMU ships in `resources/start_values.toml`.
//!
//! Importers are not obliged to set start values from `modelDescription.xml`, so an FMU
//! whose parameters differ from the compiled-in defaults (`scara fmu --params`) must carry
//! them itself: the packager writes every parameter's start value into this file, and
//! `fmi2Instantiate` applies it before computing the GUID it checks. The XML and the file
//! are written from the same model value, so they cannot disagree.

use crate::error::FmuError;
use crate::model::FmuModel;
use crate::variables::{Access, Causality};

/// The file's name inside `resources/`.
pub const FILE_NAME: &str = "start_values.toml";

/// Every parameter of `model` as TOML (`name = value`), reals in round-trip form.
pub fn to_toml<M: FmuModel>(model: &M) -> String {
    let mut text = format!(
        "# Start values of the {} parameters, applied at fmi2Instantiate.\n",
        M::MODEL_IDENTIFIER
    );
    for v in M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        text += &format!("{} = {}\n", v.name, v.value_text(model));
    }
    text
}

/// Apply the parameters of `text` (from `file`) to `model`; every key must name a
/// parameter, reals must be finite, enumerations must be items.
pub fn apply<M: FmuModel>(model: &mut M, text: &str, file: &str) -> Result<(), FmuError> {
    let bad = |message: String| FmuError::StartValues {
        file: file.to_owned(),
        message,
    };
    let table: toml::Table = toml::from_str(text).map_err(|e| bad(one_line(&e.to_string())))?;
    for (key, value) in &table {
        let v = M::variables()
            .iter()
            .find(|v| v.name == key && v.causality == Causality::Parameter)
            .ok_or_else(|| {
                bad(format!(
                    "{key} is not a parameter of {}",
                    M::MODEL_IDENTIFIER
                ))
            })?;
        match (&v.access, value) {
            (Access::Real { set: Some(set), .. }, toml::Value::Float(x)) if x.is_finite() => {
                set(model, *x)
            }
            (Access::Real { set: Some(set), .. }, toml::Value::Integer(i)) => set(model, *i as f64),
            (Access::Enumeration { choice, set, .. }, toml::Value::Integer(i))
                if i32::try_from(*i).is_ok_and(|i| choice.contains(i)) =>
            {
                set(model, *i as i32)
            }
            _ => {
                return Err(bad(format!(
                    "{key} = {value}: not a valid {} value",
                    v.type_name()
                )))
            }
        }
    }
    Ok(())
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{ControllerFmu, PlantFmu};

    #[test]
    fn written_values_read_back_exactly() {
        let mut plant = PlantFmu::default();
        plant.plant.robot.m4 = 3.0 + 1e-13;
        plant.plant.friction = scara_models::FrictionModel::Stribeck;
        let text = to_toml(&plant);
        let mut back = PlantFmu::default();
        apply(&mut back, &text, "t.toml").unwrap();
        assert_eq!(back, plant);
        assert_eq!(
            crate::description::guid(&back),
            crate::description::guid(&plant)
        );
        assert_ne!(
            crate::description::guid(&back),
            crate::description::guid(&PlantFmu::default())
        );
    }

    #[test]
    fn unknown_names_outputs_and_bad_items_are_rejected() {
        let mut c = ControllerFmu::default();
        for text in [
            "Kp9 = 1.0",
            "tau1 = 1.0",
            "control_law = 7",
            "Kp1 = nan",
            "Kp1 = \"x\"",
        ] {
            let e = apply(&mut c, text, "s.toml").unwrap_err().to_string();
            assert!(e.starts_with("s.toml: "), "{e}");
        }
        assert_eq!(c, ControllerFmu::default());
    }
}
