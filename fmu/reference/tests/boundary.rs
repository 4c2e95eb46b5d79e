//! The `ScaraReference` FMU through its exported C functions, in process.
#![allow(unsafe_code)]

#[path = "../../testing/harness.rs"]
mod harness;

use harness::{Fmu, ERROR, OK};
use scara_fmu::models::ReferenceFmu;
use scara_fmu::FmuModel;
use scara_models::{Reference, Sinusoid, Step};

fn vr(name: &str) -> u32 {
    ReferenceFmu::table()
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
}

fn reference(name: &str) -> Fmu {
    Fmu::new(
        api!(ScaraReference),
        name,
        &scara_fmu::description::guid(&ReferenceFmu::default()),
    )
}

const OUTPUTS: [&str; 6] = ["qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2"];

#[test]
fn sinusoid_is_sampled_at_each_communication_point() {
    let f = reference("sine");
    f.initialize(&[]);
    let outputs = OUTPUTS.map(vr);
    let sine = Sinusoid::default();
    let mut t = 0.0;
    for h in [1e-3, 0.5, 0.25, 1e-3] {
        let r = sine.sample(t);
        let expected = vec![r.q[0], r.q[1], r.dq[0], r.dq[1], r.ddq[0], r.ddq[1]];
        assert_eq!(f.get_real(&outputs).unwrap(), expected);
        assert_eq!(f.do_step(t, h), OK);
        t += h;
    }
}

#[test]
fn step_parameters_select_and_shape_the_step() {
    let f = reference("step");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.set_integer(&[vr("reference")], &[1]), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_real(&[vr("step_time")], &[0.01]), OK);
    assert_eq!(f.exit(), OK);
    let step = Step {
        start: 0.01,
        ..Step::default()
    };
    for k in 0..20 {
        let t = k as f64 * 1e-3;
        let q = f.get_real(&[vr("qd1"), vr("qd2")]).unwrap();
        assert_eq!(q, vec![step.sample(t).q[0], step.sample(t).q[1]], "t = {t}");
        assert_eq!(f.do_step(t, 1e-3), OK);
    }
}

#[test]
fn fourier_needs_a_positive_base_frequency() {
    let f = reference("fourier");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.set_integer(&[vr("reference")], &[3]), OK);
    assert_eq!(f.enter(), OK);
    // 0 is outside the declared range: refused when set.
    assert_eq!(f.set_real(&[vr("fourier_omega")], &[0.0]), ERROR);
    assert!(
        f.last_message()
            .contains("fourier_omega = 0 rad/s is outside its range"),
        "{}",
        f.last_message()
    );
    // In range, but so slow that the angle would leave its range: refused at
    // initialization.
    assert_eq!(f.set_real(&[vr("fourier_omega")], &[1e-6]), OK);
    assert_eq!(f.set_real(&[vr("fourier_a1_2")], &[0.3]), OK);
    assert_eq!(f.exit(), ERROR);
    assert!(
        f.last_message().contains("fourier_omega") && f.last_message().contains("peak angle"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_real(&[vr("fourier_omega")], &[0.5]), OK);
    assert_eq!(f.exit(), OK);
    let dq = f.get_real(&[vr("dqd1")]).unwrap()[0];
    assert!((dq - 0.3).abs() < 1e-15, "a_12 cos(0) = 0.3, got {dq}");
    assert_eq!(f.set_integer(&[vr("reference")], &[0]), ERROR);
}

// Issue 9: parameters in range or refused, outputs finite, restored states checked.

#[test]
fn a_sinusoid_of_1e200_rad_per_s_is_refused() {
    let f = reference("fast");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_real(&[vr("sine_omega1")], &[1e200]), ERROR);
    assert_eq!(
        f.last_message(),
        "fmi2SetReal: sine_omega1 = 1e200 rad/s is outside its range [0, 1000] rad/s"
    );
    // In range but too fast for its amplitude: the peak velocity would leave the range
    // a controller accepts.
    assert_eq!(
        f.set_real(&[vr("sine_omega1"), vr("sine_amplitude1")], &[1e3, 2.0]),
        OK
    );
    assert_eq!(f.exit(), ERROR);
    assert!(
        f.last_message().contains("sine_omega1") && f.last_message().contains("peak velocity"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_real(&[vr("sine_amplitude1")], &[0.5]), OK);
    assert_eq!(f.exit(), OK);
    let out = f.get_real(&OUTPUTS.map(vr)).unwrap();
    assert!(out.iter().all(|v| v.is_finite()), "{out:?}");
    assert_eq!(f.do_step(0.0, 1e8), OK);
    assert!(f
        .get_real(&OUTPUTS.map(vr))
        .unwrap()
        .iter()
        .all(|v| v.is_finite()));
}

#[test]
fn deserialized_states_are_validated_as_initialization_validates() {
    let f = reference("validated-states");
    f.initialize(&[]);
    assert_eq!(f.do_step(0.0, 0.5), OK);
    let before = f.get_real(&OUTPUTS.map(vr)).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 4] = [
        (
            |m| m["sine"]["omega"][0] = 1e200.into(),
            "sine_omega1 = 1e200",
        ),
        (|m| m["kind"] = 99.into(), "reference = 99: not an item"),
        (|m| m["time"] = 7.0.into(), "is not the instance's time"),
        (
            |m| m["fourier_a"][1][4] = 1e300.into(),
            "fourier_a2_5 = 1e300",
        ),
    ];
    for (edit, expected) in cases {
        let mut json = f.state_json();
        edit(&mut json[3]["model"]);
        assert_eq!(f.restore_json(&json), ERROR, "{expected}");
        assert!(
            f.last_message().contains(expected),
            "{expected}: {}",
            f.last_message()
        );
    }
    assert_eq!(f.get_real(&OUTPUTS.map(vr)).unwrap(), before);
}

#[test]
fn model_exchange_is_refused_with_a_message() {
    let guid = scara_fmu::description::guid(&ReferenceFmu::default());
    let me = harness::instantiate(
        api!(ScaraReference),
        "me",
        &guid,
        scara_fmu::sys::fmi2Type_fmi2ModelExchange,
    );
    assert!(me.is_none());
    assert!(harness::messages("me")
        .iter()
        .any(|(_, m)| m.contains("co-simulation only, not model exchange")));
}
