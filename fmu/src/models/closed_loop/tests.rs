use nalgebra::Vector2;
use scara_models::plant::state;
use scara_models::{simulate, ControlLaw, ControlLawKind, NominalModel, Sinusoid};

use super::*;
use crate::description::model_description;
use crate::instance::Instance;
use crate::variables::{Access, Causality, ValueReference};

fn vr(name: &str) -> u32 {
    table()
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
}

fn started() -> Instance<ClosedLoopFmu> {
    let mut i = Instance::new("loop", ClosedLoopFmu::default(), None, false);
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

const OUTPUTS: [&str; 8] = ["q1", "q2", "dq1", "dq2", "qd1", "qd2", "tau1", "tau2"];

fn outputs(i: &mut Instance<ClosedLoopFmu>) -> Vec<f64> {
    let vrs = OUTPUTS.map(vr);
    let mut v = vec![0.0; vrs.len()];
    i.get_real(&vrs, &mut v).unwrap();
    v
}

#[test]
fn stepping_at_1_ms_reproduces_the_simulator_exactly() {
    // `scara simulate --controller nrc --reference sine` with its defaults.
    let r = Sinusoid::default();
    let x0 = state(Vector2::new(0.1, 0.1), Vector2::repeat(FRAC_PI_6));
    let mut law = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default());
    let run = simulate(
        &Plant::default(),
        &mut law,
        &r,
        StepSettings::default(),
        x0,
        2.0,
    )
    .unwrap();
    let mut i = started();
    let mut worst: f64 = 0.0;
    for (k, s) in run.samples.iter().enumerate() {
        if k > 0 {
            i.do_step(i.time(), 1e-3).unwrap();
        }
        let y = outputs(&mut i);
        let want = [
            s.x[0],
            s.x[1],
            s.x[2],
            s.x[3],
            s.input.reference.q[0],
            s.input.reference.q[1],
            s.tau[0],
            s.tau[1],
        ];
        for (a, b) in y.iter().zip(want) {
            worst = worst.max((a - b).abs());
        }
    }
    // Same step, same arithmetic: bit for bit in practice; the bound is 1e-9.
    assert!(worst <= 1e-9, "largest difference {worst:e}");
    assert_eq!(worst, 0.0, "the FMU and the simulator differ by {worst:e}");
}

#[test]
fn every_parameter_of_the_three_fmus_is_a_parameter_here() {
    fn check<P: FmuModel>(model: &P, expected_inputs: &[&str]) {
        assert!(P::table().len() <= table::MAX_PART_ROWS);
        let closed = ClosedLoopFmu::default();
        for v in P::table().variables() {
            if v.causality != Causality::Parameter {
                continue;
            }
            let here = table()
                .get(ValueReference(vr(v.name)))
                .unwrap_or_else(|| panic!("{} is missing", v.name));
            let wanted = if expected_inputs.contains(&v.name) {
                Causality::Input
            } else {
                Causality::Parameter
            };
            assert_eq!(here.causality, wanted, "{}", v.name);
            assert_eq!(here.variable_type(), v.variable_type(), "{}", v.name);
            assert_eq!(here.range(), v.range(), "{}", v.name);
            match (&here.access, &v.access) {
                (Access::Real(a), Access::Real(b)) => assert_eq!(a.unit, b.unit),
                (Access::Enumeration(a), Access::Enumeration(b)) => {
                    assert_eq!(a.choice.type_name, b.choice.type_name)
                }
                _ => panic!("{}: type differs", v.name),
            }
            assert!(
                here.description.starts_with(v.description)
                    || P::MODEL_IDENTIFIER == "ScaraController"
            );
            // The start values are the FMUs' own, but for the start state, which is the
            // simulator's for the sinusoid.
            if !v.name.ends_with("_start") {
                assert_eq!(here.value_text(&closed), v.value_text(model), "{}", v.name);
            }
        }
    }
    check(&PlantFmu::default(), &["payload"]);
    check(&ControllerFmu::default(), &[]);
    check(&ReferenceFmu::default(), &[]);
    let mut shared = shared_parameters().to_vec();
    shared.sort_unstable();
    let mut expected = vec![
        "m1",
        "m2",
        "m3",
        "m4",
        "I1",
        "I2",
        "c1",
        "c2",
        "l1",
        "l2",
        "l3",
        "fc1",
        "fc2",
        "fs1",
        "fs2",
        "fv1",
        "fv2",
        "ws",
        "d",
        "c",
        "l",
        "gaussian",
        "sign_function",
        "sign_epsilon",
        "sign_accel_epsilon",
    ];
    expected.sort_unstable();
    assert_eq!(shared, expected);
    // Unique names, each described, each its own value reference. (Two parameters share
    // the enumeration type FrictionModel, friction_model and compensation: a state names
    // them through the parts' own tables, where each type has one variable.)
    let names: std::collections::BTreeSet<_> = table().variables().map(|v| v.name).collect();
    assert_eq!(names.len(), table().len());
    for (vr, v) in table().iter() {
        assert!(!v.description.is_empty(), "{}", v.name);
        assert_eq!(table().value_reference(v.name), Some(vr));
    }
    let xml = model_description(&ClosedLoopFmu::default(), 10.0);
    assert!(xml.contains("canHandleVariableCommunicationStepSize=\"false\""));
    assert!(xml.contains("modelIdentifier=\"ScaraClosedLoop\""));
}

#[test]
fn a_shared_parameter_sets_plant_and_nominal_model_and_a_state_must_agree() {
    let mut i = Instance::new("loop", ClosedLoopFmu::default(), None, false);
    i.set_real(&[vr("m4")], &[2.5]).unwrap();
    i.set_integer(&[vr("gaussian")], &[2]).unwrap();
    assert_eq!(i.model().plant.plant.robot.m4, 2.5);
    assert_eq!(i.model().controller.pd.model.robot.m4, 2.5);
    assert_eq!(
        i.model().plant.plant.robot.friction.gaussian,
        i.model().controller.pd.model.robot.friction.gaussian
    );
    let mut m = i.model().clone();
    assert!(m.check_state(0.0).is_ok());
    m.controller.pd.model.robot.m4 = 2.0;
    m.controller.start(0.0);
    let e = m.check_state(0.0).unwrap_err().to_string();
    assert!(e.contains("nominal robot"), "{e}");
}

#[test]
fn steps_are_whole_control_periods_and_bounded() {
    let mut i = started();
    let e = i.do_step(0.0, 1.5e-3).unwrap_err().to_string();
    assert!(e.contains("control_period"), "{e}");
    assert_eq!(i.time(), 0.0, "a refused step changes nothing");
    let e = i.do_step(0.0, 20.0).unwrap_err().to_string();
    assert!(e.contains("RK4 steps"), "{e}");
    // Two periods in one step are two steps of one period.
    let mut j = started();
    i.do_step(0.0, 2e-3).unwrap();
    j.do_step(0.0, 1e-3).unwrap();
    j.do_step(1e-3, 1e-3).unwrap();
    assert_eq!(outputs(&mut i), outputs(&mut j));
    // An internal step that does not divide the period is refused at initialization.
    let mut k = Instance::new("loop", ClosedLoopFmu::default(), None, false);
    k.set_real(&[vr("internal_step")], &[3e-4]).unwrap();
    k.enter_initialization_mode().unwrap();
    let e = k.exit_initialization_mode().unwrap_err().to_string();
    assert!(e.contains("internal_step"), "{e}");
}

#[test]
fn the_disturbance_and_the_payload_act_on_the_plant() {
    let run = |dist: f64, payload: f64| {
        let mut i = started();
        i.set_real(&[vr("tau_dist1"), vr("payload")], &[dist, payload])
            .unwrap();
        for k in 0..500 {
            i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        outputs(&mut i)
    };
    let base = run(0.0, 0.0);
    let pushed = run(5.0, 0.0);
    let loaded = run(0.0, 2.0);
    // The controller fights a push on joint 1: it moves the arm, and the torque reacts.
    assert!(
        (pushed[0] - base[0]).abs() > 1e-4,
        "{} {}",
        pushed[0],
        base[0]
    );
    assert!(
        (pushed[6] - base[6]).abs() > 0.5,
        "{} {}",
        pushed[6],
        base[6]
    );
    assert!((loaded[0] - base[0]).abs() > 1e-6);
}
