//! The closed loop's variable table: its own outputs, inputs and `control_period`, then
//! every parameter of the plant, the controller and the reference, lifted from their own
//! tables (same name, description, range, unit, enumeration type; the accessors reach into
//! the part). A parameter name the controller shares with the plant is the plant's row,
//! and [`share_parameters`] copies its value into the controller. Nothing is restated, so
//! a parameter added to one of the three FMUs is a parameter of the closed loop too.

use std::sync::LazyLock;

use super::{state_outputs, ClosedLoopFmu, CONTROL_PERIOD, DISTURBANCE};
use crate::model::FmuModel;
use crate::models::{ControllerFmu, PlantFmu, ReferenceFmu};
use crate::variables::{
    input, output, parameter, Access, Causality, EnumerationAccess, RealAccess, RealSetter, Table,
    Unit, ValueReference, Variability, Variable,
};
use scara_models::Plant;

/// One of the three models inside the closed loop.
trait Part: FmuModel {
    fn of(m: &ClosedLoopFmu) -> &Self;
    fn of_mut(m: &mut ClosedLoopFmu) -> &mut Self;
}

impl Part for PlantFmu {
    fn of(m: &ClosedLoopFmu) -> &Self {
        &m.plant
    }
    fn of_mut(m: &mut ClosedLoopFmu) -> &mut Self {
        &mut m.plant
    }
}

impl Part for ControllerFmu {
    fn of(m: &ClosedLoopFmu) -> &Self {
        &m.controller
    }
    fn of_mut(m: &mut ClosedLoopFmu) -> &mut Self {
        &mut m.controller
    }
}

impl Part for ReferenceFmu {
    fn of(m: &ClosedLoopFmu) -> &Self {
        &m.reference
    }
    fn of_mut(m: &mut ClosedLoopFmu) -> &mut Self {
        &mut m.reference
    }
}

/// Row `I` of part `P`'s table. The lifted accessors below are only built for rows that
/// exist and have the matching type, so the fallbacks (NaN, nothing written, `false`) are
/// never reached; they keep every accessor total.
fn row<P: Part>(i: usize) -> Option<&'static Variable<P>> {
    P::table().get(ValueReference(i as u32))
}

fn get_real<P: Part, const I: usize>(m: &ClosedLoopFmu) -> f64 {
    match row::<P>(I).map(|v| &v.access) {
        Some(Access::Real(r)) => (r.get)(P::of(m)),
        _ => f64::NAN,
    }
}

fn set_real<P: Part, const I: usize>(m: &mut ClosedLoopFmu, value: f64) {
    if let Some(Access::Real(RealAccess { set: Some(s), .. })) = row::<P>(I).map(|v| &v.access) {
        (s.set)(P::of_mut(m), value);
    }
}

fn get_item<P: Part, const I: usize>(m: &ClosedLoopFmu) -> i32 {
    match row::<P>(I).map(|v| &v.access) {
        Some(Access::Enumeration(e)) => (e.get)(P::of(m)),
        _ => i32::MIN,
    }
}

fn set_item<P: Part, const I: usize>(m: &mut ClosedLoopFmu, value: i32) -> bool {
    match row::<P>(I).map(|v| &v.access) {
        Some(Access::Enumeration(e)) => (e.set)(P::of_mut(m), value),
        _ => false,
    }
}

/// The four accessors of row `I` of part `P`, as plain function pointers.
#[derive(Clone, Copy)]
struct Lifted {
    get_real: fn(&ClosedLoopFmu) -> f64,
    set_real: fn(&mut ClosedLoopFmu, f64),
    get_item: fn(&ClosedLoopFmu) -> i32,
    set_item: fn(&mut ClosedLoopFmu, i32) -> bool,
}

/// How many rows of a part's table can be lifted (a test checks that every table fits).
pub(crate) const MAX_PART_ROWS: usize = 128;

macro_rules! lifted {
    ($p:ty; $($i:literal)*) => {
        [$(Lifted {
            get_real: get_real::<$p, $i>,
            set_real: set_real::<$p, $i>,
            get_item: get_item::<$p, $i>,
            set_item: set_item::<$p, $i>,
        }),*]
    };
}

fn accessors<P: Part>() -> [Lifted; MAX_PART_ROWS] {
    lifted!(P;
        0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31
        32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60
        61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89
        90 91 92 93 94 95 96 97 98 99 100 101 102 103 104 105 106 107 108 109 110 111 112 113
        114 115 116 117 118 119 120 121 122 123 124 125 126 127)
}

/// The closed loop's own rows: outputs, inputs, `control_period`.
fn own_rows() -> Vec<Variable<ClosedLoopFmu>> {
    const PAYLOAD: scara_models::Range = Plant::RANGES.payload;
    vec![
        output("q1", Causality::Output, Unit::Rad, Variability::Continuous, "Joint 1 angle", |m| state_outputs(m).0[0]),
        output("q2", Causality::Output, Unit::Rad, Variability::Continuous, "Joint 2 angle", |m| state_outputs(m).0[1]),
        output("dq1", Causality::Output, Unit::RadPerS, Variability::Continuous, "Joint 1 velocity", |m| state_outputs(m).1[0]),
        output("dq2", Causality::Output, Unit::RadPerS, Variability::Continuous, "Joint 2 velocity", |m| state_outputs(m).1[1]),
        output("qd1", Causality::Output, Unit::Rad, Variability::Discrete, "Desired joint 1 angle at the current control instant", |m| m.out.qd[0]),
        output("qd2", Causality::Output, Unit::Rad, Variability::Discrete, "Desired joint 2 angle at the current control instant", |m| m.out.qd[1]),
        output("tau1", Causality::Output, Unit::Nm, Variability::Discrete, "Joint 1 torque the controller commands for the period that starts now (without the disturbance)", |m| m.out.tau[0]),
        output("tau2", Causality::Output, Unit::Nm, Variability::Discrete, "Joint 2 torque the controller commands for the period that starts now (without the disturbance)", |m| m.out.tau[1]),
        input(DISTURBANCE[0].name, DISTURBANCE[0], Variability::Continuous, "External disturbance torque on joint 1, added to the controller's torque and held over the step", |m| m.disturbance[0], |m, v| m.disturbance[0] = v),
        input(DISTURBANCE[1].name, DISTURBANCE[1], Variability::Continuous, "External disturbance torque on joint 2, added to the controller's torque and held over the step", |m| m.disturbance[1], |m, v| m.disturbance[1] = v),
        input(PAYLOAD.name, PAYLOAD, Variability::Discrete, "Payload added to m4, unknown to the controller (the plant FMU's parameter; here an input, held over the step)", |m| m.plant.plant.payload, |m, v| m.plant.plant.payload = v),
        parameter(CONTROL_PERIOD.name, CONTROL_PERIOD, "Control period: the controller samples the plant and the reference and holds its torque this long; internal_step must divide it, and a communication step must be a whole number of it", |m| m.control_period, |m, v| m.control_period = v),
    ]
}

/// `v` of part `P`, lifted into the closed loop with the accessors `a`; `description`
/// replaces its own.
fn lift<P: Part>(
    v: &'static Variable<P>,
    a: Lifted,
    description: &'static str,
) -> Variable<ClosedLoopFmu> {
    let access = match &v.access {
        Access::Real(r) => Access::Real(RealAccess {
            unit: r.unit,
            get: a.get_real,
            set: r.set.as_ref().map(|s| RealSetter {
                range: s.range,
                set: a.set_real,
            }),
        }),
        Access::Enumeration(e) => Access::Enumeration(EnumerationAccess {
            choice: e.choice,
            get: a.get_item,
            set: a.set_item,
        }),
    };
    Variable {
        name: v.name,
        causality: v.causality,
        variability: v.variability,
        description,
        access,
    }
}

/// Append the parameters of part `P` whose names are not yet in `rows`; a name the
/// controller shares with the plant is recorded in `shared` (plant row, controller row).
fn lift_parameters<P: Part>(
    rows: &mut Vec<Variable<ClosedLoopFmu>>,
    shared: &mut Vec<&'static str>,
) {
    let accessors = accessors::<P>();
    for (v, a) in P::table().variables().zip(accessors) {
        if v.causality != Causality::Parameter {
            continue;
        }
        if let Some(existing) = rows.iter_mut().find(|r| r.name == v.name) {
            if existing.causality == Causality::Parameter && !shared.contains(&v.name) {
                shared.push(v.name);
                // The description says that the one parameter sets both models. Built
                // once per process, for the table's whole life.
                existing.description = Box::leak(
                    format!(
                        "{} (one parameter: the true plant's and the controller's nominal model)",
                        existing.description
                    )
                    .into_boxed_str(),
                );
            }
            continue;
        }
        rows.push(lift(v, a, v.description));
    }
}

struct Built {
    rows: Vec<Variable<ClosedLoopFmu>>,
    shared: Vec<&'static str>,
    /// For each shared name: the plant's and the controller's value reference.
    pairs: Vec<(ValueReference, ValueReference)>,
}

static BUILT: LazyLock<Built> = LazyLock::new(|| {
    let mut rows = own_rows();
    let mut shared = Vec::new();
    lift_parameters::<PlantFmu>(&mut rows, &mut shared);
    lift_parameters::<ControllerFmu>(&mut rows, &mut shared);
    lift_parameters::<ReferenceFmu>(&mut rows, &mut shared);
    let pairs = shared
        .iter()
        .filter_map(|name| {
            Some((
                PlantFmu::table().value_reference(name)?,
                ControllerFmu::table().value_reference(name)?,
            ))
        })
        .collect();
    Built {
        rows,
        shared,
        pairs,
    }
});

/// The closed loop's variable table.
pub fn table() -> Table<ClosedLoopFmu> {
    Table::new(&BUILT.rows)
}

/// The parameter names the plant and the controller share: one parameter each here.
pub fn shared_parameters() -> &'static [&'static str] {
    &BUILT.shared
}

/// Each shared parameter's (plant row, controller row).
fn pairs() -> impl Iterator<
    Item = (
        &'static Variable<PlantFmu>,
        &'static Variable<ControllerFmu>,
    ),
> {
    BUILT
        .pairs
        .iter()
        .filter_map(|(p, c)| Some((PlantFmu::table().get(*p)?, ControllerFmu::table().get(*c)?)))
}

/// Copy the value of every shared parameter from the plant into the controller.
pub(super) fn share_parameters(m: &mut ClosedLoopFmu) {
    for (p, c) in pairs() {
        match (&p.access, &c.access) {
            (Access::Real(pr), Access::Real(RealAccess { set: Some(cs), .. })) => {
                (cs.set)(&mut m.controller, (pr.get)(&m.plant));
            }
            (Access::Enumeration(pe), Access::Enumeration(ce)) => {
                let applied = (ce.set)(&mut m.controller, (pe.get)(&m.plant));
                debug_assert!(applied, "the two rows have the same enumeration type");
            }
            _ => {}
        }
    }
}

/// Whether every shared parameter has the same value in the plant and the controller.
pub(super) fn shared_values_agree(m: &ClosedLoopFmu) -> bool {
    pairs().all(|(p, c)| match (&p.access, &c.access) {
        (Access::Real(pr), Access::Real(cr)) => {
            (pr.get)(&m.plant).to_bits() == (cr.get)(&m.controller).to_bits()
        }
        (Access::Enumeration(pe), Access::Enumeration(ce)) => {
            (pe.get)(&m.plant) == (ce.get)(&m.controller)
        }
        _ => false,
    })
}
