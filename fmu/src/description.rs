//! `modelDescription.xml`, generated from the model's variable table, and the GUID that
//! ties it to the binary.
//!
//! The XML is written through serde (quick-xml) from the structs below rather than through
//! the `fmi-schema` crate: `fmi-schema` 0.8 writes an empty `<Derivatives/>` element, which
//! fails the FMI 2.0 XSD that `fmpy.validation` checks, and its FMI 2.0 `Real` and
//! `Enumeration` elements have no `unit`, item list or `start` for enumerations. The
//! structs follow the FMI 2.0 schema's element order.

use serde::Serialize;

use crate::enumerations::{Choice, DECLARATION_ORDER};
use crate::instance::LOG_CATEGORIES;
use crate::model::FmuModel;
use crate::variables::{format_real, Access, Causality, RealAccess, Table, Unit, ValueReference};

/// The FMU's version string, written into the description and its GUID.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// FNV-1a over `bytes`, from `basis`.
fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    bytes.iter().fold(basis, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Everything of a model description that an importer relies on, as text: identifier,
/// version, and every variable with its type, unit, range, causality and start value.
fn fingerprint<M: FmuModel>(model: &M) -> String {
    let mut text = format!("{}\n{}\n", M::MODEL_IDENTIFIER, VERSION);
    for (vr, v) in M::table().iter() {
        let unit = match (&v.access, v.range()) {
            (Access::Real(real), Some(r)) => format!(
                "{}[{},{}]",
                real.unit.name(),
                format_real(r.min),
                format_real(r.max)
            ),
            (Access::Real(real), None) => real.unit.name().to_owned(),
            (Access::Enumeration(e), _) => e
                .choice
                .items()
                .map(|item| item.name)
                .collect::<Vec<_>>()
                .join(","),
        };
        let start = if v.has_start() {
            v.value_text(model)
        } else {
            String::new()
        };
        text += &format!(
            "{vr}|{}|{:?}|{:?}|{}|{unit}|{start}|{}\n",
            v.name,
            v.causality,
            v.variability,
            v.variable_type(),
            v.description
        );
    }
    text
}

/// The GUID of `model`'s description: a 128-bit hash of [`fingerprint`], so it changes
/// whenever a variable, unit, range or start value does, and the same build of the same
/// description always gets the same one.
pub fn guid<M: FmuModel>(model: &M) -> String {
    let text = fingerprint(model);
    let a = fnv1a(text.as_bytes(), 0xcbf2_9ce4_8422_2325);
    let b = fnv1a(text.as_bytes(), 0x6c62_272e_07bb_0142);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@license")]
    license: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(
        rename = "@numberOfEventIndicators",
        skip_serializing_if = "Option::is_none"
    )]
    event_indicators: Option<usize>,
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    model_exchange: Option<ModelExchange>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefinitions,
    #[serde(rename = "TypeDefinitions")]
    types: TypeDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    structure: ModelStructure,
}

/// The `ModelExchange` element: the same binary as co-simulation, the same identifier.
#[derive(Serialize)]
struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_management: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_management: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitDef>,
}

#[derive(Serialize)]
struct UnitDef {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base: BaseUnit,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
}

#[derive(Serialize)]
struct TypeDefinitions {
    #[serde(rename = "SimpleType")]
    types: Vec<SimpleType>,
}

#[derive(Serialize)]
struct SimpleType {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description", skip_serializing_if = "Option::is_none")]
    description: Option<&'static str>,
    #[serde(rename = "$value")]
    element: TypeElement,
}

#[derive(Serialize)]
enum TypeElement {
    Real {
        #[serde(rename = "@quantity")]
        quantity: &'static str,
        #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
        unit: Option<&'static str>,
    },
    Enumeration {
        #[serde(rename = "Item")]
        items: Vec<Item>,
    },
}

#[derive(Serialize)]
struct Item {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@value")]
    value: i32,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    value_reference: ValueReference,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@causality")]
    causality: Causality,
    #[serde(rename = "@variability")]
    variability: crate::variables::Variability,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    element: VariableElement,
}

#[derive(Serialize)]
enum VariableElement {
    Real {
        #[serde(rename = "@declaredType")]
        declared_type: &'static str,
        #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
        unit: Option<&'static str>,
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<String>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<String>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<String>,
        /// For a state derivative: the index of its state in `ModelVariables`.
        #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
        derivative: Option<usize>,
    },
    Enumeration {
        #[serde(rename = "@declaredType")]
        declared_type: &'static str,
        #[serde(rename = "@start")]
        start: String,
    },
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Unknowns,
    #[serde(rename = "Derivatives", skip_serializing_if = "Option::is_none")]
    derivatives: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Unknowns,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    /// The variable's position in `ModelVariables`, from 1.
    #[serde(rename = "@index")]
    index: usize,
    /// `Some("")` says "depends on no input"; `None` leaves the attribute out, which FMI
    /// reads as "may depend on every known".
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

fn units_used<M>(table: Table<M>) -> Vec<Unit> {
    Unit::ALL
        .into_iter()
        .filter(|u| {
            table
                .variables()
                .any(|v| matches!(&v.access, Access::Real(RealAccess { unit, .. }) if unit == u))
        })
        .collect()
}

/// The enumeration types of `table`, in [`DECLARATION_ORDER`].
fn choices_used<M>(table: Table<M>) -> Vec<Choice> {
    let mut used: Vec<Choice> = Vec::new();
    for v in table.variables() {
        if let Access::Enumeration(e) = &v.access {
            if !used.iter().any(|c| c.type_name == e.choice.type_name) {
                used.push(e.choice);
            }
        }
    }
    used.sort_by_key(|c| {
        DECLARATION_ORDER
            .iter()
            .position(|d| d.type_name == c.type_name)
            .unwrap_or(DECLARATION_ORDER.len())
    });
    used
}

/// The `modelDescription.xml` of `model` (its current values are the start values).
///
/// ```
/// use scara_fmu::description::{guid, model_description};
/// use scara_fmu::models::PlantFmu;
///
/// let plant = PlantFmu::default();
/// let xml = model_description(&plant, 10.0);
/// assert!(xml.contains(&format!("guid=\"{}\"", guid(&plant))));
/// assert!(xml.contains("<ScalarVariable name=\"tau1\" valueReference=\"0\""));
/// assert!(xml.contains("<Unit name=\"N.m\">"));
/// ```
pub fn model_description<M: FmuModel>(model: &M, stop_time: f64) -> String {
    let table = M::table();
    let units = units_used(table);
    let unit_defs = units
        .iter()
        .map(|u| {
            // A dimensionless unit is `<BaseUnit/>`: every exponent 0 (FMI 2.0 2.2.2).
            let (kg, m, s, rad) = u.exponents();
            let nz = |e: i32| (e != 0).then_some(e);
            UnitDef {
                name: u.name(),
                base: BaseUnit {
                    kg: nz(kg),
                    m: nz(m),
                    s: nz(s),
                    rad: nz(rad),
                },
            }
        })
        .collect();
    let mut types: Vec<SimpleType> = units
        .iter()
        .map(|u| SimpleType {
            name: u.quantity(),
            description: None,
            element: TypeElement::Real {
                quantity: u.quantity(),
                unit: Some(u.name()),
            },
        })
        .collect();
    types.extend(choices_used(table).into_iter().map(|c| {
        SimpleType {
            name: c.type_name,
            description: Some(c.description),
            element: TypeElement::Enumeration {
                items: c
                    .items()
                    .map(|item| Item {
                        name: item.name,
                        value: item.value,
                        description: item.description,
                    })
                    .collect(),
            },
        }
    }));
    // `ModelVariables` lists the table in value-reference order; `ModelStructure` refers
    // to a variable by its position `i + 1` in that list.
    let inputs: Vec<String> = table
        .variables()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    // A variable's index in `ModelVariables` (its value reference + 1), by name; the
    // model's Model Exchange description names only variables of its table (a unit test).
    let index_of = |name: &str| {
        table
            .value_reference(name)
            .map_or(0, |vr| vr.0 as usize + 1)
    };
    let me_states = M::MODEL_EXCHANGE.map_or(&[][..], |me| me.states);
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    let scalar_variables = table
        .iter()
        .enumerate()
        .map(|(i, (vr, v))| {
            if v.causality == Causality::Output {
                outputs.push(Unknown {
                    index: i + 1,
                    dependencies: Some(if M::DIRECT_FEEDTHROUGH {
                        inputs.join(" ")
                    } else {
                        String::new()
                    }),
                });
            }
            // Outputs, and the continuous states and their derivatives (all `calculated`),
            // are the initial unknowns (FMI 2.0 section 2.2.8).
            let me_variable = me_states
                .iter()
                .any(|s| s.state == v.name || s.derivative == v.name);
            if v.causality == Causality::Output || me_variable {
                initial_unknowns.push(Unknown {
                    index: i + 1,
                    dependencies: None,
                });
            }
            let initial = match v.causality {
                Causality::Parameter => Some("exact"),
                Causality::Input => None,
                Causality::Output | Causality::Local => Some("calculated"),
            };
            let start = v.has_start().then(|| v.value_text(model));
            let element = match &v.access {
                Access::Real(real) => VariableElement::Real {
                    declared_type: real.unit.quantity(),
                    unit: Some(real.unit.name()),
                    min: v.range().map(|r| format_real(r.min)),
                    max: v.range().map(|r| format_real(r.max)),
                    start,
                    derivative: me_states
                        .iter()
                        .find(|s| s.derivative == v.name)
                        .map(|s| index_of(s.state)),
                },
                Access::Enumeration(e) => VariableElement::Enumeration {
                    declared_type: e.choice.type_name,
                    start: start.unwrap_or_else(|| v.value_text(model)),
                },
            };
            ScalarVariable {
                name: v.name,
                value_reference: vr,
                description: v.description,
                causality: v.causality,
                variability: v.variability,
                initial,
                element,
            }
        })
        .collect();
    let md = ModelDescription {
        fmi_version: "2.0",
        model_name: M::MODEL_IDENTIFIER,
        guid: guid(model),
        description: M::DESCRIPTION,
        version: VERSION,
        license: "MIT OR Apache-2.0",
        generation_tool: format!("scara-fmu {VERSION}"),
        naming: "flat",
        event_indicators: M::MODEL_EXCHANGE.map(|me| me.event_indicators),
        model_exchange: M::MODEL_EXCHANGE.map(|_| ModelExchange {
            model_identifier: M::MODEL_IDENTIFIER,
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
            once_per_process: false,
            no_memory_management: true,
            get_set_state: true,
            serialize_state: true,
            directional_derivative: M::PROVIDES_DIRECTIONAL_DERIVATIVE,
        }),
        co_simulation: CoSimulation {
            model_identifier: M::MODEL_IDENTIFIER,
            needs_execution_tool: false,
            variable_step: M::VARIABLE_COMMUNICATION_STEP,
            interpolate_inputs: false,
            max_output_derivative_order: 0,
            asynchronous: false,
            once_per_process: false,
            no_memory_management: true,
            get_set_state: true,
            serialize_state: true,
            directional_derivative: M::PROVIDES_DIRECTIONAL_DERIVATIVE,
        },
        units: UnitDefinitions { units: unit_defs },
        types: TypeDefinitions { types },
        log_categories: LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|&(name, description, _)| Category { name, description })
                .collect(),
        },
        default_experiment: DefaultExperiment {
            start_time: format_real(0.0),
            stop_time: format_real(stop_time),
            step_size: format_real(M::DEFAULT_STEP),
        },
        variables: ModelVariables {
            variables: scalar_variables,
        },
        structure: ModelStructure {
            outputs: Unknowns { unknowns: outputs },
            derivatives: M::MODEL_EXCHANGE.map(|me| Unknowns {
                unknowns: me
                    .states
                    .iter()
                    .map(|s| Unknown {
                        index: index_of(s.derivative),
                        // In increasing order, as FMI 2.0 requires.
                        dependencies: Some({
                            let mut known: Vec<usize> =
                                s.dependencies.iter().map(|d| index_of(d)).collect();
                            known.sort_unstable();
                            known
                                .iter()
                                .map(usize::to_string)
                                .collect::<Vec<_>>()
                                .join(" ")
                        }),
                    })
                    .collect(),
            }),
            initial_unknowns: Unknowns {
                unknowns: initial_unknowns,
            },
        },
    };
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut xml);
    ser.indent(' ', 2);
    md.serialize(ser)
        .expect("the description structs always serialize");
    xml.push('\n');
    xml
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{ControllerFmu, PlantFmu, ReferenceFmu};

    fn table_is_sound<M: FmuModel>() {
        let vars: Vec<_> = M::table().variables().collect();
        let mut names: Vec<_> = vars.iter().map(|v| v.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(
            names.len(),
            vars.len(),
            "{}: names are unique",
            M::MODEL_IDENTIFIER
        );
        for v in &vars {
            assert!(!v.description.is_empty(), "{} has a description", v.name);
        }
        // One variable per enumeration type (so a state's item value names its variable).
        let mut types: Vec<_> = vars
            .iter()
            .filter_map(|v| match &v.access {
                Access::Enumeration(e) => Some(e.choice.type_name),
                Access::Real(_) => None,
            })
            .collect();
        let n = types.len();
        types.sort_unstable();
        types.dedup();
        assert_eq!(
            types.len(),
            n,
            "{}: one variable per enumeration type",
            M::MODEL_IDENTIFIER
        );
        for (vr, v) in M::table().iter() {
            assert_eq!(M::table().value_reference(v.name), Some(vr));
            assert!(std::ptr::eq(M::table().get(vr).unwrap(), v));
        }
        let xml = model_description(&M::with_defaults(), 10.0);
        assert_eq!(xml.matches("<ScalarVariable ").count(), vars.len());
        assert!(xml.contains(&format!("guid=\"{}\"", guid(&M::with_defaults()))));
        assert!(xml.contains(&format!("modelIdentifier=\"{}\"", M::MODEL_IDENTIFIER)));
    }

    /// Every parameter and input has the range of the model crate's table under its own
    /// name, and the XML declares it with its unit.
    fn ranges_come_from_the_model_crate<M: FmuModel>() {
        let xml = model_description(&M::with_defaults(), 10.0);
        for v in M::table().variables() {
            let settable = matches!(v.causality, Causality::Parameter | Causality::Input);
            match (&v.access, v.range()) {
                (Access::Real(RealAccess { unit, .. }), Some(r)) => {
                    assert!(settable, "{}", v.name);
                    assert!(
                        r.name == v.name
                            || (r.name == "fourier_coefficient" && v.name.starts_with("fourier_")),
                        "{} reads the range of {}",
                        v.name,
                        r.name
                    );
                    assert_eq!(*unit, r.unit, "{}", v.name);
                    let declared = format!(
                        "unit=\"{}\" min=\"{}\" max=\"{}\"",
                        unit.name(),
                        format_real(r.min),
                        format_real(r.max)
                    );
                    let element = xml
                        .split("<ScalarVariable ")
                        .find(|e| e.starts_with(&format!("name=\"{}\"", v.name)))
                        .unwrap();
                    assert!(element.contains(&declared), "{element}");
                }
                (Access::Real(_), None) => assert!(!settable, "{} has a range", v.name),
                (Access::Enumeration(_), _) => {}
            }
        }
    }

    #[test]
    fn every_parameter_and_input_declares_its_range_and_unit() {
        ranges_come_from_the_model_crate::<PlantFmu>();
        ranges_come_from_the_model_crate::<ControllerFmu>();
        ranges_come_from_the_model_crate::<ReferenceFmu>();
        ranges_come_from_the_model_crate::<crate::models::ClosedLoopFmu>();
        // The coefficients of (17) and the NRC gains have units now; l is dimensionless.
        let plant = model_description(&PlantFmu::default(), 10.0);
        assert!(plant.contains("<Unit name=\"s2/rad\">\n      <BaseUnit s=\"2\" rad=\"-1\"/>"));
        assert!(
            plant.contains("<Unit name=\"1\">\n      <BaseUnit/>"),
            "{plant}"
        );
        let controller = model_description(&ControllerFmu::default(), 10.0);
        for unit in ["N.m", "s/(N.m.rad)", "N.m.rad/s"] {
            assert!(
                controller.contains(&format!("<Unit name=\"{unit}\">")),
                "{unit}"
            );
        }
    }

    #[test]
    fn every_table_has_unique_named_described_variables() {
        table_is_sound::<PlantFmu>();
        table_is_sound::<ControllerFmu>();
        table_is_sound::<ReferenceFmu>();
    }

    #[test]
    fn enumerations_follow_the_domain_enums() {
        use crate::variables::Enumeration;
        let names = |c: Choice| c.items().map(|i| i.name).collect::<Vec<_>>();
        let forms: Vec<_> = scara_models::GaussianForm::ALL.map(|f| f.name()).to_vec();
        assert_eq!(names(scara_models::GaussianForm::CHOICE), forms);
        let models: Vec<_> = scara_models::FrictionModel::ALL.map(|m| m.name()).to_vec();
        assert_eq!(names(scara_models::FrictionModel::CHOICE), models);
        // Both FMUs default to the odd form, and say so in their descriptions.
        for xml in [
            model_description(&PlantFmu::default(), 10.0),
            model_description(&ControllerFmu::default(), 10.0),
        ] {
            assert!(xml.contains("<Enumeration declaredType=\"GaussianForm\" start=\"1\"/>"));
        }
    }

    #[test]
    fn guid_follows_start_values_and_models() {
        let a = guid(&PlantFmu::default());
        assert_eq!(a, guid(&PlantFmu::default()));
        let p = PlantFmu {
            internal_step: 5e-5,
            ..PlantFmu::default()
        };
        assert_ne!(a, guid(&p));
        assert_ne!(a, guid(&ControllerFmu::default()));
        assert_eq!(a.len(), 38);
    }

    #[test]
    fn plant_outputs_do_not_feed_through_and_controller_outputs_do() {
        let plant = model_description(&PlantFmu::default(), 10.0);
        assert!(plant.contains("<Unknown index=\"3\" dependencies=\"\"/>"));
        let controller = model_description(&ControllerFmu::default(), 10.0);
        assert!(
            controller.contains("<Unknown index=\"11\" dependencies=\"1 2 3 4 5 6 7 8 9 10\"/>")
        );
        assert!(controller.contains("<Enumeration declaredType=\"ControlLaw\" start=\"3\"/>"));
    }
}
