//! The `ScaraController` FMU through its exported C functions, in process.
#![allow(unsafe_code)]

#[path = "../../testing/harness.rs"]
mod harness;

use harness::{Fmu, ERROR, OK};
use scara_fmu::models::ControllerFmu;
use scara_fmu::FmuModel;
use scara_models::{ControlInput, ControlLaw, ControlLawKind, Controller, NominalModel};

fn vr(name: &str) -> u32 {
    ControllerFmu::table()
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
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
    // Out of range: refused when set. In range but a nominal model whose inertia matrix is
    // singular: refused at initialization. Both name the parameter.
    let f = controller("bad-gain");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_real(&[vr("gamma")], &[-1.0]), ERROR);
    assert!(f.last_message().contains("gamma"), "{}", f.last_message());
    let degenerate = ["I1", "I2", "m1", "m2", "m3"].map(vr);
    assert_eq!(f.set_real(&degenerate, &[0.0, 0.0, 1e-9, 1e-9, 1e-9]), OK);
    assert_eq!(f.exit(), ERROR);
    assert!(f.last_message().contains("I1"), "{}", f.last_message());
}

// Issue 9: inputs and gains in range or refused, outputs finite, restored states checked,
// and a state of another FMU refused without being read.

use scara_fmu::sys::*;

fn started(name: &str, law: i32) -> Fmu {
    let f = controller(name);
    assert_eq!(f.set_integer(&[vr("control_law")], &[law]), OK);
    f.initialize(&[]);
    f
}

fn torque(f: &Fmu) -> Vec<f64> {
    f.get_real(&[vr("tau1"), vr("tau2")]).unwrap()
}

#[test]
fn extreme_inputs_and_gains_are_refused_by_name() {
    let f = started("extreme", 3);
    assert_eq!(f.set_real(&[vr("q1")], &[1e154]), ERROR);
    assert_eq!(
        f.last_message(),
        "fmi2SetReal: q1 = 1e154 rad is outside its range [-1e4, 1e4] rad"
    );
    assert!(torque(&f).iter().all(|t| t.is_finite()));
    let g = controller("extreme-gain");
    assert_eq!(g.setup(0.0, None), OK);
    assert_eq!(g.enter(), OK);
    assert_eq!(g.set_real(&[vr("rho")], &[1e200]), ERROR);
    assert!(g
        .last_message()
        .contains("rho = 1e200 N.m is outside its range [1e-6, 1e6] N.m"));
    assert_eq!(g.set_real(&[vr("epsilon")], &[0.0]), ERROR);
    assert!(
        g.last_message().contains("epsilon = 0 N.m.rad/s"),
        "{}",
        g.last_message()
    );
}

#[test]
fn the_largest_inputs_and_gains_give_finite_torques_under_every_law() {
    // Every gain, nominal parameter and input at the end of its range that makes the
    // torque largest: still finite.
    for law in 1..=3 {
        let f = controller(&format!("largest-{law}"));
        assert_eq!(f.set_integer(&[vr("control_law")], &[law]), OK);
        assert_eq!(f.setup(0.0, None), OK);
        assert_eq!(f.enter(), OK);
        for v in ControllerFmu::table().variables() {
            if let (Some(r), scara_fmu::variables::Causality::Parameter) = (v.range(), v.causality)
            {
                let vr = vr(v.name);
                assert_eq!(f.set_real(&[vr], &[r.max]), OK, "{}", v.name);
            }
        }
        assert_eq!(f.exit(), OK, "{}", f.last_message());
        let inputs = INPUTS.map(vr);
        for signs in [[1.0, -1.0], [-1.0, 1.0]] {
            let u: Vec<f64> = inputs
                .iter()
                .enumerate()
                .map(|(k, vr)| {
                    let r = ControllerFmu::table()
                        .get(scara_fmu::variables::ValueReference(*vr))
                        .and_then(|v| v.range())
                        .unwrap();
                    if k < 4 {
                        r.max * signs[0]
                    } else {
                        r.max * signs[1]
                    }
                })
                .collect();
            assert_eq!(f.set_real(&inputs, &u), OK);
            let tau = torque(&f);
            assert!(tau.iter().all(|t| t.is_finite()), "law {law}: {tau:?}");
        }
    }
}

#[test]
fn a_pid_step_of_1e308_is_refused_and_the_longest_step_stays_finite() {
    let f = started("pid-long", 1);
    let inputs = [vr("q1"), vr("qd1")];
    assert_eq!(f.set_real(&inputs, &[1e4, -1e4]), OK);
    assert_eq!(f.do_step(0.0, 1e308), ERROR);
    assert!(
        f.last_message()
            .contains("a step to 1e308 s leaves the time range [-1e9, 1e9] s"),
        "{}",
        f.last_message()
    );
    // The longest step the time range allows, at the largest error: the integral reaches
    // 2e13 rad s, the torque stays finite.
    assert_eq!(f.do_step(0.0, 1e9), OK);
    let tau = torque(&f);
    assert!(
        tau.iter().all(|t| t.is_finite()) && tau[0] < -1e12,
        "{tau:?}"
    );
    assert_eq!(f.do_step(1e9, 1e-3), ERROR);
}

/// The controller's state with `edit` applied to its JSON snapshot, restored.
fn restore_edited(f: &Fmu, edit: impl FnOnce(&mut serde_json::Value)) -> (fmi2Status, String) {
    let mut json = f.state_json();
    edit(&mut json[3]["model"]);
    let status = f.restore_json(&json);
    (status, f.last_message())
}

#[test]
fn deserialized_states_are_validated_as_initialization_validates() {
    let f = started("validated-states", 3);
    let before = torque(&f);
    type Edit = fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 6] = [
        (
            |m| m["epsilon"] = 0.0.into(),
            "epsilon = 0 N.m.rad/s is outside its range",
        ),
        (
            |m| m["law"]["epsilon"] = 0.0.into(),
            "does not match the controller's parameters",
        ),
        (
            |m| m["law_kind"] = 99.into(),
            "control_law = 99: not an item",
        ),
        (
            |m| m["pd"]["model"]["robot"]["m1"] = (-5.0).into(),
            "m1 = -5 kg",
        ),
        (|m| m["inputs"][0] = 1e154.into(), "q1 = 1e154 rad"),
        (|m| m["rho"] = 1e200.into(), "rho = 1e200 N.m"),
    ];
    for (edit, expected) in cases {
        let (status, message) = restore_edited(&f, edit);
        assert_eq!(status, ERROR, "{expected}");
        assert!(message.contains(expected), "{expected}: {message}");
    }
    let g = started("validated-pid", 1);
    let (status, message) = restore_edited(&g, |m| m["law"]["integral"][0] = 1e300.into());
    assert_eq!(status, ERROR);
    assert!(message.contains("integral1 = 1e300"), "{message}");
    assert_eq!(torque(&f), before);
}

/// The plant model's exported functions, called through `scara_fmu::export` (the plant's
/// cdylib cannot be linked here: its symbols have the same names).
mod plant {
    use scara_fmu::export as imp;
    use scara_fmu::models::PlantFmu;
    use scara_fmu::sys::*;
    use std::ffi::CString;

    pub struct Plant(pub fmi2Component);

    impl Plant {
        pub fn new() -> Plant {
            let name = CString::new("a-plant").unwrap();
            let guid = CString::new(scara_fmu::description::guid(&PlantFmu::default())).unwrap();
            let callbacks = super::harness::callbacks();
            // SAFETY: the strings and the callbacks outlive the call; a NULL resource
            // location is allowed.
            let c = unsafe {
                imp::instantiate::<PlantFmu>(
                    name.as_ptr(),
                    fmi2Type_fmi2CoSimulation,
                    guid.as_ptr(),
                    std::ptr::null(),
                    &callbacks,
                    0,
                    0,
                )
            };
            assert!(!c.is_null());
            // SAFETY: `self.0`/`p.0` is a live plant instance and the other pointers are to
            // locals that outlive the call (`bytes` holds `size` bytes).
            unsafe {
                assert_eq!(imp::setup_experiment::<PlantFmu>(c, 0, 0.0, 0.0, 0, 0.0), 0);
                assert_eq!(imp::enter_initialization_mode::<PlantFmu>(c), 0);
                assert_eq!(imp::exit_initialization_mode::<PlantFmu>(c), 0);
                assert_eq!(imp::do_step::<PlantFmu>(c, 0.0, 1e-3, 0), 0);
            }
            Plant(c)
        }

        pub fn state(&self) -> fmi2FMUstate {
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            // SAFETY: `self.0`/`p.0` is a live plant instance and the other pointers are to
            // locals that outlive the call (`bytes` holds `size` bytes).
            assert_eq!(unsafe { imp::get_fmu_state::<PlantFmu>(self.0, &mut s) }, 0);
            s
        }

        pub fn serialized(&self, s: fmi2FMUstate) -> Vec<u8> {
            let mut size = 0;
            // SAFETY: `self.0`/`p.0` is a live plant instance and the other pointers are to
            // locals that outlive the call (`bytes` holds `size` bytes).
            unsafe {
                assert_eq!(
                    imp::serialized_fmu_state_size::<PlantFmu>(self.0, s, &mut size),
                    0
                );
                let mut bytes = vec![0u8; size];
                assert_eq!(
                    imp::serialize_fmu_state::<PlantFmu>(
                        self.0,
                        s,
                        bytes.as_mut_ptr().cast(),
                        size
                    ),
                    0
                );
                bytes
            }
        }

        pub fn free(&self, mut s: fmi2FMUstate) {
            assert_eq!(
                // SAFETY: `self.0`/`p.0` is a live plant instance and the other pointers
                // are to locals that outlive the call (`bytes` holds `size` bytes).
                unsafe { imp::free_fmu_state::<PlantFmu>(self.0, &mut s) },
                0
            );
        }
    }

    impl Drop for Plant {
        fn drop(&mut self) {
            // SAFETY: `self.0` is a live instance, freed once, here.
            unsafe { imp::free_instance::<PlantFmu>(self.0) }
        }
    }
}

#[test]
fn the_plants_state_is_refused_by_the_controller() {
    let p = plant::Plant::new();
    let f = started("foreign", 3);
    let before = torque(&f);
    // In memory: the plant's pointer is not one of the controller's states; it is refused
    // without being read, and the controller goes on.
    let ps = p.state();
    assert_eq!(f.set_state(ps), ERROR);
    assert!(
        f.last_message().contains("is not a state of this instance"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.try_state_size(ps).0, ERROR);
    let mut slot = ps;
    assert_eq!(f.try_free_state(&mut slot), ERROR);
    assert_eq!(f.do_step(0.0, 1e-3), OK);
    // Serialized: the tag names the plant.
    let bytes = p.serialized(ps);
    assert_eq!(f.deserialize(&bytes), Err(ERROR));
    assert_eq!(
        f.last_message(),
        "fmi2DeSerializeFMUstate: a state of \"ScaraPlant\" cannot be restored into \
         ScaraController"
    );
    // The plant's state is still the plant's.
    assert_eq!(
        // SAFETY: `self.0`/`p.0` is a live plant instance and the other pointers are to
        // locals that outlive the call (`bytes` holds `size` bytes).
        unsafe { scara_fmu::export::set_fmu_state::<scara_fmu::models::PlantFmu>(p.0, ps) },
        OK
    );
    p.free(ps);
    assert_eq!(torque(&f), before);
}

#[test]
fn model_exchange_is_refused_with_a_message() {
    let guid = scara_fmu::description::guid(&ControllerFmu::default());
    let me = harness::instantiate(
        api!(ScaraController),
        "me",
        &guid,
        scara_fmu::sys::fmi2Type_fmi2ModelExchange,
    );
    assert!(me.is_none());
    assert!(harness::messages("me")
        .iter()
        .any(|(_, m)| m.contains("co-simulation only, not model exchange")));
}
