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

/// The largest start-value file `fmi2Instantiate` reads (bytes): the real one is about
/// 2 kB, and a bound keeps instantiation quick whatever is put there.
pub const MAX_FILE_SIZE: u64 = 1 << 20;

/// Apply the parameters of `text` (from `file`) to `model`; every key must name a
/// parameter, reals must be in the parameter's range, enumerations must be items.
pub fn apply<M: FmuModel>(model: &mut M, text: &str, file: &str) -> Result<(), FmuError> {
    let bad = |message: String| FmuError::StartValues {
        file: file.to_owned(),
        message,
    };
    if text.len() as u64 > MAX_FILE_SIZE {
        return Err(bad(format!(
            "{} bytes, more than a start-value file may have ({MAX_FILE_SIZE})",
            text.len()
        )));
    }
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
        let real = match value {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        match (&v.access, value) {
            (
                Access::Real {
                    set: Some(set),
                    range,
                    ..
                },
                toml::Value::Float(_) | toml::Value::Integer(_),
            ) => {
                let x = real.unwrap_or(f64::NAN);
                if let Some(range) = range {
                    range.check_as(v.name, x).map_err(|e| bad(e.to_string()))?;
                } else if !x.is_finite() {
                    return Err(bad(format!("{key} = {value}: not a finite value")));
                }
                set(model, x)
            }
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
            "rho = 1e200",
            "epsilon = 0.0",
            "Kp1 = -1",
        ] {
            let e = apply(&mut c, text, "s.toml").unwrap_err().to_string();
            assert!(e.starts_with("s.toml: "), "{e}");
        }
        assert_eq!(c, ControllerFmu::default());
        let mut p = PlantFmu::default();
        let e = apply(&mut p, "internal_step = 5e-324", "s.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml: internal_step = 5e-324 s is outside its range [1e-7, 1] s"
        );
        let big = "# padding\n".repeat(200_000);
        assert!(apply(&mut p, &big, "s.toml").is_err());
        assert_eq!(p, PlantFmu::default());
    }
}
