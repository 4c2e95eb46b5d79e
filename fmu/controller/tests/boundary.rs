//! The `ScaraController` FMU through its exported C functions, in process.
#![allow(unsafe_code)]

#[path = "../../testing/harness.rs"]
mod harness;

use harness::{Fmu, ERROR, OK};
use scara_fmu::models::ControllerFmu;
use scara_fmu::FmuModel;
use scara_models::{ControlInput, ControlLaw, ControlLawKind, Controller, NominalModel};

fn vr(name: &str) -> u32 {
    ControllerFmu::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap() as u32
}

fn controller(name: &str) -> Fmu {
    Fmu::new(
        api!(ScaraController),
        name,
        &scara_fmu::description::guid(&ControllerFmu::default()),
    )
}

const INPUTS: [&str; 10] = [
    "q1", "q2", "dq1", "dq2", "qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2",
];

fn input_at(k: usize) -> [f64; 10] {
    let t = k as f64 * 1e-3;
    [
        0.1 + 0.01 * t,
        -0.05,
        0.2,
        0.1,
        0.1 * t.sin(),
        0.0,
        0.1,
        0.0,
        -0.1,
        0.05,
    ]
}

fn control_input(u: &[f64; 10]) -> ControlInput {
    ControlInput::from(*u)
}

/// Drive `f` and an in-process law side by side; the torques must be identical.
fn compare(f: &Fmu, law: &mut ControlLaw, k0: usize, steps: usize) -> Vec<f64> {
    let inputs = INPUTS.map(vr);
    let mut taus = Vec::new();
    for k in k0..k0 + steps {
        let u = input_at(k);
        assert_eq!(f.set_real(&inputs, &u), OK);
        let tau = f.get_real(&[vr("tau1"), vr("tau2")]).unwrap();
        let expected = law.torque(&control_input(&u));
        assert_eq!(tau, vec![expected[0], expected[1]], "step {k}");
        law.advance(&control_input(&u), 1e-3);
        assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
        taus.extend(tau);
    }
    taus
}

#[test]
fn every_law_matches_the_model_crate() {
    for (item, kind) in [
        (1, ControlLawKind::Pid),
        (2, ControlLawKind::Mpd),
        (3, ControlLawKind::Nrc),
    ] {
        let f = controller(&format!("law-{item}"));
        assert_eq!(f.setup(0.0, None), OK);
        assert_eq!(f.set_integer(&[vr("control_law")], &[item]), OK);
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        let mut law = ControlLaw::paper(kind, NominalModel::default());
        compare(&f, &mut law, 0, 300);
    }
}

#[test]
fn pid_integral_is_part_of_the_fmu_state_and_reset_clears_it() {
    let f = controller("pid-state");
    assert_eq!(f.set_integer(&[vr("control_law")], &[1]), OK);
    f.initialize(&[(vr("Ki1"), 50.0)]);
    let mut law = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
    if let ControlLaw::Pid(p) = &mut law {
        p.ki[0] = 50.0;
    }
    compare(&f, &mut law, 0, 100);
    let s = f.get_state();
    let bytes = f.serialize(s);
    let saved = law;
    let first = compare(&f, &mut law, 100, 100);
    assert_eq!(f.set_state(s), OK);
    let mut again = saved;
    assert_eq!(compare(&f, &mut again, 100, 100), first);
    let other = controller("pid-state-other");
    let restored = other.deserialize(&bytes).unwrap();
    assert_eq!(other.set_state(restored), OK);
    let mut third = saved;
    assert_eq!(compare(&other, &mut third, 100, 100), first);
    // Reset: PID with the defaults again once re-initialized the same way.
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_integer(&[vr("control_law")], &[1]), OK);
    f.initialize(&[(vr("Ki1"), 50.0)]);
    let mut fresh = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
    if let ControlLaw::Pid(p) = &mut fresh {
        p.ki[0] = 50.0;
    }
    compare(&f, &mut fresh, 0, 10);
    other.free_state(restored);
    f.free_state(s);
}

#[test]
fn gains_are_fixed_and_inputs_must_be_finite() {
    let f = controller("fixed");
    f.initialize(&[]);
    assert_eq!(f.set_real(&[vr("P1")], &[100.0]), ERROR);
    assert!(f.last_message().contains("P1 cannot be set"));
    assert_eq!(f.set_integer(&[vr("control_law")], &[1]), ERROR);
    assert_eq!(f.set_real(&[vr("tau1")], &[1.0]), ERROR);
    assert_eq!(f.set_real(&[vr("q1")], &[f64::NEG_INFINITY]), ERROR);
    assert!(f.last_message().contains("q1 = -inf"));
    assert_eq!(f.set_real(&[vr("q1")], &[0.3]), OK);
}

#[test]
fn bad_gains_fail_initialization() {
    let f = controller("bad-gain");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_real(&[vr("gamma")], &[-1.0]), OK);
    assert_eq!(f.exit(), ERROR);
    assert!(f.last_message().contains("gamma"), "{}", f.last_message());
}
