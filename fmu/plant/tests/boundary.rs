//! The `ScaraPlant` FMU through its exported C functions, in process: the state machine,
//! misuse, logging, FMU states, reset, several instances, variable steps.
#![allow(unsafe_code)]

#[path = "../../testing/harness.rs"]
mod harness;

use harness::{Fmu, DISCARD, ERROR, OK};
use nalgebra::Vector2;
use scara_fmu::models::PlantFmu;
use scara_fmu::sys::*;
use scara_fmu::FmuModel;
use scara_models::plant::state;
use scara_models::sim::{integrate, rk4_step};
use scara_models::Plant;

fn vr(name: &str) -> u32 {
    PlantFmu::table()
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
}

fn guid() -> String {
    scara_fmu::description::guid(&PlantFmu::default())
}

fn plant(name: &str) -> Fmu {
    Fmu::new(api!(ScaraPlant), name, &guid())
}

fn outputs() -> Vec<u32> {
    ["q1", "q2", "dq1", "dq2"].map(vr).to_vec()
}

const X0: [f64; 4] = [0.1, -0.2, 0.5, -0.3];

fn started(name: &str) -> Fmu {
    let f = plant(name);
    let starts = ["q1_start", "q2_start", "dq1_start", "dq2_start"].map(vr);
    f.initialize(&starts.iter().copied().zip(X0).collect::<Vec<_>>());
    f
}

/// Torque as a function of time, so that runs are comparable step by step.
fn tau_at(t: f64) -> [f64; 2] {
    [2.0 * (3.0 * t).sin(), -1.5 * (2.0 * t).cos()]
}

fn run(f: &Fmu, t0: f64, steps: usize, h: f64) -> Vec<Vec<f64>> {
    let taus = [vr("tau1"), vr("tau2")];
    (0..steps)
        .map(|k| {
            let t = t0 + k as f64 * h;
            assert_eq!(f.set_real(&taus, &tau_at(t)), OK);
            assert_eq!(f.do_step(t, h), OK, "{:?}", f.messages().last());
            f.get_real(&outputs()).unwrap()
        })
        .collect()
}

#[test]
fn wrong_guid_and_empty_name_are_refused() {
    let api = api!(ScaraPlant);
    assert!(harness::instantiate(api, "g1", "{not-the-guid}", fmi2Type_fmi2CoSimulation).is_none());
    assert!(harness::messages("g1")
        .iter()
        .any(|(_, m)| m.contains("GUID")));
    assert!(harness::instantiate(api, "", &guid(), fmi2Type_fmi2CoSimulation).is_none());
    // The plant is model exchange as well (tests/model_exchange.rs); an unknown type is not.
    assert!(harness::instantiate(api, "g3", &guid(), fmi2Type_fmi2ModelExchange).is_some());
    assert!(harness::instantiate(api, "g4", &guid(), 7).is_none());
    assert!(harness::messages("g4")[0].1.contains("unknown fmuType 7"));
    // NULL name and NULL callbacks do not crash either.
    // SAFETY: NULL for every pointer is what this checks; the FMU refuses them without
    // reading.
    let c = unsafe {
        ScaraPlant::fmi2Instantiate(
            std::ptr::null(),
            fmi2Type_fmi2CoSimulation,
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn null_component_is_an_error_not_a_crash() {
    let vrs = [0u32];
    let mut v = [0.0];
    // SAFETY: a NULL component is what this checks (the FMU refuses it without reading);
    // `vrs` and `v` hold one element each.
    unsafe {
        assert_eq!(
            ScaraPlant::fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 0),
            ERROR
        );
        assert_eq!(
            ScaraPlant::fmi2GetReal(std::ptr::null_mut(), vrs.as_ptr(), 1, v.as_mut_ptr()),
            ERROR
        );
        ScaraPlant::fmi2FreeInstance(std::ptr::null_mut());
    }
    let f = started("null-args");
    // A NULL array with a non-zero count is refused.
    // SAFETY: `f.c` is a live instance; the NULL array is what this checks, and `v` holds
    // the two elements asked for.
    let s = unsafe { ScaraPlant::fmi2GetReal(f.c, std::ptr::null(), 2, v.as_mut_ptr()) };
    assert_eq!(s, ERROR);
    assert!(f.last_message().contains("vr is NULL"));
}

#[test]
fn calls_out_of_sequence_are_errors_with_a_message() {
    let f = plant("sequence");
    assert_eq!(f.do_step(0.0, 1e-3), ERROR);
    assert!(f
        .last_message()
        .contains("illegal call sequence: fmi2DoStep"));
    assert_eq!(f.get_real(&outputs()), Err(ERROR));
    assert_eq!(f.exit(), ERROR);
    assert_eq!(f.terminate(), ERROR);
    assert_eq!(f.setup(0.0, Some(1.0)), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.setup(0.0, None), ERROR);
    assert_eq!(f.enter(), ERROR);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.do_step(0.0, 1e-3), OK);
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.do_step(1e-3, 1e-3), ERROR);
    assert!(f.last_message().contains("state Terminated"));
    // Outputs stay readable after termination.
    assert!(f.get_real(&outputs()).is_ok());
}

#[test]
fn bad_values_and_references_are_rejected_and_change_nothing() {
    let f = started("misuse");
    let before = f.get_real(&outputs()).unwrap();
    type Call<'a> = Box<dyn Fn() -> fmi2Status + 'a>;
    let cases: Vec<(Call, &str)> = vec![
        (
            Box::new(|| f.set_real(&[vr("q1")], &[1.0])),
            "q1 cannot be set",
        ),
        (
            Box::new(|| f.set_real(&[vr("m1")], &[0.7])),
            "fixed parameter",
        ),
        (
            Box::new(|| f.set_real(&[9999], &[1.0])),
            "unknown value reference 9999",
        ),
        (
            Box::new(|| f.set_real(&[vr("tau1")], &[f64::NAN])),
            "not finite",
        ),
        (
            Box::new(|| f.set_real(&[vr("tau1"), vr("tau2")], &[1.0, f64::INFINITY])),
            "tau2 = inf",
        ),
        (
            Box::new(|| f.set_integer(&[vr("tau1")], &[1])),
            "for type Enumeration",
        ),
        (
            Box::new(|| f.get_integer(&[vr("q1")]).err().unwrap_or(OK)),
            "for type Enumeration",
        ),
        (Box::new(|| f.do_step(0.0, 0.0)), "must be positive"),
        (Box::new(|| f.do_step(0.0, -1e-3)), "must be positive"),
        (Box::new(|| f.do_step(0.0, f64::NAN)), "must be positive"),
        (
            Box::new(|| f.do_step(0.5, 1e-3)),
            "not where the last step ended",
        ),
    ];
    for (call, expected) in cases {
        assert_eq!(call(), ERROR, "{expected}");
        assert!(
            f.last_message().contains(expected),
            "{expected}: {}",
            f.last_message()
        );
    }
    // A rejected multi-value set applied none of its values.
    assert_eq!(f.get_real(&[vr("tau1")]).unwrap(), vec![0.0]);
    assert_eq!(f.get_real(&outputs()).unwrap(), before);
    // Every message went out at error level, one line each.
    assert!(f
        .messages()
        .iter()
        .all(|(l, m)| *l == log::Level::Error && !m.contains('\n')));
    // The instance still works.
    assert_eq!(f.do_step(0.0, 1e-3), OK);
}

#[test]
fn enumeration_items_are_checked() {
    let f = plant("enum");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.get_integer(&[vr("friction_model")]).unwrap(), vec![4]);
    assert_eq!(f.set_integer(&[vr("friction_model")], &[5]), ERROR);
    assert!(f.last_message().contains("not an item"));
    assert_eq!(f.set_integer(&[vr("friction_model")], &[1]), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.set_integer(&[vr("friction_model")], &[2]), ERROR);
    assert_eq!(f.get_integer(&[vr("friction_model")]).unwrap(), vec![1]);
}

#[test]
fn invalid_parameters_fail_initialization_with_the_name() {
    // A value outside its declared range is refused when it is set (issue 9: checked at
    // set time and at initialization); one in range that breaks a relation between
    // parameters fails initialization. Both messages name the parameter.
    let f = plant("invalid");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_real(&[vr("m2")], &[-1.0]), ERROR);
    assert_eq!(
        f.last_message(),
        "fmi2SetReal: m2 = -1 kg is outside its range [1e-9, 1000] kg"
    );
    assert_eq!(f.set_real(&[vr("dm2")], &[0.6]), OK);
    assert_eq!(f.exit(), ERROR);
    assert!(f.last_message().contains("dm2"), "{}", f.last_message());
    assert_eq!(f.set_real(&[vr("dm2")], &[0.05]), OK);
    assert_eq!(f.set_real(&[vr("internal_step")], &[0.0]), ERROR);
    assert!(f.last_message().contains("internal_step"));
    assert_eq!(f.exit(), OK);
}

#[test]
fn stop_time_bounds_the_steps() {
    let f = plant("stop");
    assert_eq!(f.setup(0.0, Some(2e-3)), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.do_step(0.0, 1e-3), OK);
    assert_eq!(f.do_step(1e-3, 1e-3), OK);
    assert_eq!(f.do_step(2e-3, 1e-3), ERROR);
    assert!(f.last_message().contains("past stopTime"));
    let mut t = 0.0;
    assert_eq!(
        // SAFETY: `f.c` is a live instance of the crate under test and every other pointer
        // is NULL (with a count of 0) or to a local that holds the elements given.
        unsafe { (f.api.get_real_status)(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) },
        OK
    );
    assert!((t - 2e-3).abs() < 1e-15);
}

#[test]
fn debug_logging_categories_switch_messages() {
    let f = started("logging");
    assert_eq!(f.set_debug_logging(false, &["logStatusError"]), OK);
    assert_eq!(f.do_step(1.0, 1e-3), ERROR);
    assert!(f.messages().is_empty(), "{:?}", f.messages());
    assert_eq!(
        f.set_debug_logging(true, &["logStatusError", "logCalls"]),
        OK
    );
    assert_eq!(f.do_step(1.0, 1e-3), ERROR);
    let m = f.messages();
    assert_eq!(m.len(), 2, "{m:?}");
    assert_eq!(m[0], (log::Level::Info, "fmi2DoStep".to_owned()));
    assert!(m[1].1.contains("not where the last step ended"));
    assert_eq!(f.set_debug_logging(true, &["noSuchCategory"]), ERROR);
    assert!(f.last_message().contains("noSuchCategory"));
    // All off: not even errors are logged.
    assert_eq!(f.set_debug_logging(false, &[]), OK);
    let n = f.messages().len();
    assert_eq!(f.do_step(1.0, 1e-3), ERROR);
    assert_eq!(f.messages().len(), n);
}

#[test]
fn fmu_integrates_like_the_model_crate_with_variable_steps() {
    // Steps of 1 ms (10 internal steps), 0.25 ms and 0.37 ms (not multiples of 0.1 ms).
    let f = started("variable");
    let p = Plant::default();
    let mut x = state(Vector2::new(X0[0], X0[1]), Vector2::new(X0[2], X0[3]));
    let mut t = 0.0;
    let taus = [vr("tau1"), vr("tau2")];
    for h in [1e-3, 2.5e-4, 3.7e-4, 1e-3, 5e-5] {
        let tau = tau_at(t);
        assert_eq!(f.set_real(&taus, &tau), OK);
        assert_eq!(f.do_step(t, h), OK);
        let tv = Vector2::from(tau);
        let ratio = h / 1e-4;
        x = if (ratio - ratio.round()).abs() < 1e-9 && ratio.round() >= 1.0 {
            integrate(&p, t, &x, &tv, h / ratio.round(), ratio.round() as usize)
        } else {
            let n = ratio.floor();
            let y = integrate(&p, t, &x, &tv, 1e-4, n as usize);
            rk4_step(&p, t + n * 1e-4, &y, &tv, h - n * 1e-4)
        };
        t += h;
        let y = f.get_real(&outputs()).unwrap();
        for i in 0..4 {
            assert_eq!(y[i], x[i], "step {h}: output {i}");
        }
    }
    // A step split in two lands within integration error of the single step.
    let a = started("split-a");
    let b = started("split-b");
    let ya = run(&a, 0.0, 1, 2e-3);
    assert_eq!(b.set_real(&taus, &tau_at(0.0)), OK);
    assert_eq!(b.do_step(0.0, 1e-3), OK);
    assert_eq!(b.do_step(1e-3, 1e-3), OK);
    let yb = b.get_real(&outputs()).unwrap();
    for i in 0..4 {
        assert!((ya[0][i] - yb[i]).abs() < 1e-9, "{} vs {}", ya[0][i], yb[i]);
    }
}

#[test]
fn state_rollback_and_serialization_reproduce_the_trajectory() {
    let f = started("states");
    run(&f, 0.0, 50, 1e-3);
    let s = f.get_state();
    let bytes = f.serialize(s);
    let first = run(&f, 0.05, 100, 1e-3);
    // Roll back and rerun: identical.
    assert_eq!(f.set_state(s), OK);
    assert_eq!(run(&f, 0.05, 100, 1e-3), first);
    // Overwrite the same snapshot later, then restore the serialized copy in another
    // instance: identical again.
    let mut slot = s;
    // SAFETY: `f.c` is a live instance of the crate under test and every other pointer is
    // NULL (with a count of 0) or to a local that holds the elements given.
    assert_eq!(unsafe { (f.api.get_state)(f.c, &mut slot) }, OK);
    assert_eq!(slot, s, "an existing FMU state is overwritten in place");
    let later = run(&f, 0.15, 10, 1e-3);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(run(&f, 0.15, 10, 1e-3), later);
    let other = plant("states-other");
    let restored = other.deserialize(&bytes).unwrap();
    assert_eq!(other.set_state(restored), OK);
    assert_eq!(run(&other, 0.05, 100, 1e-3), first);
    // Corrupted and foreign states are refused.
    assert_eq!(other.deserialize(&bytes[..bytes.len() / 2]), Err(ERROR));
    assert!(other.last_message().contains("fmi2DeSerializeFMUstate"));
    let mut tampered = bytes.clone();
    let guid_at = tampered.windows(5).position(|w| w == b"scara").unwrap() + 20;
    tampered[guid_at] ^= 0x01;
    assert_eq!(other.deserialize(&tampered), Err(ERROR));
    // A serialization buffer that is too small is an error, not an overflow.
    let mut small = [0u8; 4];
    assert_eq!(
        // SAFETY: `f.c` is a live instance and `s` its state; `small` holds the 4 bytes
        // given.
        unsafe { (f.api.serialize)(f.c, s, small.as_mut_ptr().cast(), 4) },
        ERROR
    );
    other.free_state(restored);
    f.free_state(s);
}

#[test]
fn reset_returns_to_instantiated_and_reruns_identically() {
    let f = started("reset");
    let first = run(&f, 0.0, 200, 1e-3);
    assert_eq!(f.reset(), OK);
    // Back in Instantiated: getting is not allowed, the start values are the FMU's.
    assert_eq!(f.get_real(&outputs()), Err(ERROR));
    let starts = ["q1_start", "q2_start", "dq1_start", "dq2_start"].map(vr);
    f.initialize(&starts.iter().copied().zip(X0).collect::<Vec<_>>());
    assert_eq!(run(&f, 0.0, 200, 1e-3), first);
}

#[test]
fn two_instances_stepped_alternately_do_not_disturb_each_other() {
    let alone = started("alone");
    let expected = run(&alone, 0.0, 100, 1e-3);
    let a = started("alt-a");
    let b = plant("alt-b");
    b.initialize(&[(vr("q1_start"), 1.0), (vr("payload"), 1.0)]);
    let taus = [vr("tau1"), vr("tau2")];
    let mut got = Vec::new();
    for k in 0..100 {
        let t = k as f64 * 1e-3;
        assert_eq!(a.set_real(&taus, &tau_at(t)), OK);
        assert_eq!(b.set_real(&taus, &[5.0, 5.0]), OK);
        assert_eq!(b.do_step(t, 1e-3), OK);
        assert_eq!(a.do_step(t, 1e-3), OK);
        got.push(a.get_real(&outputs()).unwrap());
    }
    assert_eq!(got, expected);
    assert_ne!(b.get_real(&outputs()).unwrap(), expected[99]);
}

#[test]
fn unsupported_functions_say_so() {
    let f = started("unsupported");
    // SAFETY: `f.c` is a live instance of the crate under test and every other pointer is
    // NULL (with a count of 0) or to a local that holds the elements given.
    assert_eq!(unsafe { (f.api.cancel_step)(f.c) }, ERROR);
    let mut status = OK;
    // SAFETY: `f.c` is a live instance of the crate under test and every other pointer is
    // NULL (with a count of 0) or to a local that holds the elements given.
    let s = unsafe { ScaraPlant::fmi2GetStatus(f.c, fmi2StatusKind_fmi2DoStepStatus, &mut status) };
    assert_eq!(s, DISCARD);
    // No Boolean variables: an empty request is fine, any reference is unknown.
    let mut b = [0i32];
    assert_eq!(
        // SAFETY: `f.c` is a live instance of the crate under test and every other pointer
        // is NULL (with a count of 0) or to a local that holds the elements given.
        unsafe { (f.api.get_boolean)(f.c, std::ptr::null(), 0, b.as_mut_ptr()) },
        OK
    );
    assert_eq!(
        // SAFETY: `f.c` is a live instance of the crate under test and every other pointer
        // is NULL (with a count of 0) or to a local that holds the elements given.
        unsafe { (f.api.get_boolean)(f.c, [0u32].as_ptr(), 1, b.as_mut_ptr()) },
        ERROR
    );
}

#[test]
fn version_and_platform() {
    // SAFETY: the FMU returns a static NUL-terminated string.
    let v = unsafe { std::ffi::CStr::from_ptr(ScaraPlant::fmi2GetVersion()) };
    assert_eq!(v.to_str().unwrap(), "2.0");
    // SAFETY: the FMU returns a static NUL-terminated string.
    let p = unsafe { std::ffi::CStr::from_ptr(ScaraPlant::fmi2GetTypesPlatform()) };
    assert_eq!(p.to_str().unwrap(), "default");
}

// Issue 9: every call returns in bounded time, every value is in range or refused, and
// restored states are checked as initialization checks parameters.

/// A state of `f` with `edit` applied to its JSON snapshot, deserialized and set; the
/// status and the last message.
fn restore_edited(f: &Fmu, edit: impl FnOnce(&mut serde_json::Value)) -> (fmi2Status, String) {
    let mut json = f.state_json();
    edit(&mut json[3]["model"]);
    let status = f.restore_json(&json);
    (status, f.last_message())
}

#[test]
fn a_step_needing_too_many_rk4_steps_is_refused_promptly() {
    let f = started("too-many-steps");
    for h in [1e308, 1e4, 10.0 + 1e-4] {
        let start = std::time::Instant::now();
        assert_eq!(f.do_step(0.0, h), ERROR, "h = {h}");
        assert!(start.elapsed().as_secs_f64() < 0.01, "refused at once");
        let m = f.last_message();
        assert!(
            m.starts_with("fmi2DoStep: communicationStepSize")
                && m.contains("RK4 steps of internal_step 0.0001 s")
                && m.contains("at most 100000 (a communication step of up to 10 s)")
                && !m.contains('\n'),
            "{m}"
        );
    }
    // Refusing changed nothing: the instance is still at t = 0 and steps.
    assert_eq!(f.do_step(0.0, 1e-3), OK);
    // The largest step the cap allows at the default internal_step: 10 s, 1e5 RK4 steps,
    // over which the arm comes to rest (through tiny, slow-to-compute velocities).
    let g = started("largest-step");
    let start = std::time::Instant::now();
    assert_eq!(g.do_step(0.0, 10.0), OK, "{:?}", g.messages().last());
    let took = start.elapsed().as_secs_f64();
    eprintln!("one fmi2DoStep of 1e5 RK4 steps took {took:.3} s");
    assert!(took < 1.0, "{took} s");
    assert!(g
        .get_real(&outputs())
        .unwrap()
        .iter()
        .all(|v| v.is_finite()));
}

#[test]
fn internal_step_below_its_floor_is_refused_everywhere() {
    // At set time, in initialization mode.
    let f = plant("floor");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    for tiny in [5e-324, 1e-300, 9.9e-8] {
        assert_eq!(f.set_real(&[vr("internal_step")], &[tiny]), ERROR);
        assert!(
            f.last_message().contains("internal_step"),
            "{}",
            f.last_message()
        );
    }
    assert_eq!(f.exit(), OK);
    // From the start-value file the packager ships.
    let dir = std::env::temp_dir().join(format!("scara-floor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("start_values.toml"), "internal_step = 5e-324\n").unwrap();
    let uri = format!("file://{}", dir.display());
    let refused = harness::instantiate_with_resources(
        api!(ScaraPlant),
        "floor-file",
        &guid(),
        fmi2Type_fmi2CoSimulation,
        Some(&uri),
    );
    assert!(refused.is_none());
    let m = harness::messages("floor-file");
    assert!(
        m.last()
            .unwrap()
            .1
            .contains("internal_step = 5e-324 s is outside its range"),
        "{m:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // Inside a deserialized state.
    let g = started("floor-state");
    let (status, message) = restore_edited(&g, |m| m["internal_step"] = 5e-324.into());
    assert_eq!(status, ERROR);
    assert!(message.contains("internal_step = 5e-324 s"), "{message}");
}

#[test]
fn deserialized_states_are_validated_as_initialization_validates() {
    let f = started("validated-states");
    run(&f, 0.0, 20, 1e-3);
    let before = f.get_real(&outputs()).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 6] = [
        (
            |m| m["plant"]["robot"]["m1"] = (-5.0).into(),
            "m1 = -5 kg is outside its range",
        ),
        (|m| m["plant"]["robot"]["I1"] = 1e308.into(), "I1 = 1e308"),
        (
            |m| m["sign_function"] = 99.into(),
            "sign_function = 99: not an item",
        ),
        (|m| m["plant"]["uncertainty"]["dm1"] = 0.7.into(), "dm1"),
        (|m| m["tau"][0] = 1e200.into(), "tau1 = 1e200"),
        (
            |m| m["plant"]["sign"]["epsilon"] = 0.0.into(),
            "does not match sign_function",
        ),
    ];
    for (edit, expected) in cases {
        let (status, message) = restore_edited(&f, edit);
        assert_eq!(status, ERROR, "{expected}");
        assert!(
            message.starts_with("fmi2DeSerializeFMUstate: the state is refused")
                && message.contains(expected),
            "{expected}: {message}"
        );
    }
    // An out-of-range value in initialization mode, a state past initialization whose
    // time runs past its stop time, a tag of another model: refused as well.
    let (status, _) = restore_edited(&f, |m| m["x"][0] = serde_json::Value::Null);
    assert_eq!(status, ERROR);
    let mut json = f.state_json();
    json[3]["stop_time"] = 0.001.into();
    assert_eq!(f.restore_json(&json), ERROR);
    assert!(
        f.last_message().contains("stopTime"),
        "{}",
        f.last_message()
    );
    let mut json = f.state_json();
    json[1] = "ScaraController".into();
    assert_eq!(f.restore_json(&json), ERROR);
    assert!(
        f.last_message()
            .contains("a state of \"ScaraController\" cannot be restored into ScaraPlant"),
        "{}",
        f.last_message()
    );
    // None of it touched the instance, and an unedited state round-trips.
    assert_eq!(f.get_real(&outputs()).unwrap(), before);
    let json = f.state_json();
    assert_eq!(f.restore_json(&json), OK);
    assert_eq!(f.get_real(&outputs()).unwrap(), before);
}

#[test]
fn only_the_instances_own_states_are_used_and_nothing_is_read_through_others() {
    let a = started("own-a");
    let b = started("own-b");
    let sa = a.get_state();
    // Another instance's state, a pointer that is no state at all, a freed state.
    let wild = 0x1234usize as fmi2FMUstate;
    let unaligned = (sa as usize + 3) as fmi2FMUstate;
    for s in [sa, wild, unaligned] {
        assert_eq!(b.set_state(s), ERROR);
        assert!(b.last_message().contains("is not a state of this instance"));
        assert_eq!(b.try_state_size(s).0, ERROR);
        let mut slot = s;
        assert_eq!(b.try_get_state(&mut slot), ERROR);
        assert_eq!(b.try_free_state(&mut slot), ERROR);
        assert_eq!(slot, s, "a refused free leaves the pointer");
    }
    let mut freed = a.get_state();
    assert_eq!(a.try_free_state(&mut freed.clone()), OK);
    assert_eq!(a.set_state(freed), ERROR);
    assert_eq!(a.try_free_state(&mut freed), ERROR);
    // NULL is ignored by fmi2FreeFMUstate, refused by the others.
    let mut null: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(a.try_free_state(&mut null), OK);
    assert_eq!(a.set_state(null), ERROR);
    // The own state still works.
    assert_eq!(a.set_state(sa), OK);
    a.free_state(sa);
    assert_eq!(a.do_step(0.0, 1e-3), OK);
}

#[test]
fn a_diverging_step_is_an_error_and_the_instance_waits_for_reset() {
    // A tiny arm (1e-9 kg, 1 µm) with the largest viscous friction, integrated with
    // RK4 steps far beyond its stability limit: each step multiplies the velocity by
    // about (h fv/M)⁴/24 = 1e100, and the fourth overflows.
    let f = plant("diverge");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    let names = [
        "m1",
        "m2",
        "m3",
        "m4",
        "I1",
        "I2",
        "dm1",
        "dm2",
        "dm4",
        "c1",
        "c2",
        "l1",
        "l2",
        "l3",
        "fv1",
        "fv2",
        "dq1_start",
        "internal_step",
    ];
    let values = [
        1e-9, 1e-9, 1e-9, 1e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e4, 1e4,
        1.0, 0.25,
    ];
    assert_eq!(f.set_real(&names.map(vr), &values), OK);
    assert_eq!(f.set_integer(&[vr("friction_model")], &[2]), OK);
    assert_eq!(f.exit(), OK, "{}", f.last_message());
    let before = f.get_real(&outputs()).unwrap();
    assert_eq!(f.do_step(0.0, 1.0), ERROR);
    let m = f.last_message();
    assert!(
        m.contains("no longer finite") && m.contains("Error state"),
        "{m}"
    );
    // The outputs are those before the step, finite; no further step until reset.
    assert_eq!(f.get_real(&outputs()).unwrap(), before);
    assert_eq!(f.do_step(0.0, 1e-3), ERROR);
    assert!(f.last_message().contains("state Error"));
    assert_eq!(f.reset(), OK);
    f.initialize(&[]);
    assert_eq!(f.do_step(0.0, 1e-3), OK);
}

#[test]
fn times_outside_the_time_range_are_refused() {
    let f = plant("time-range");
    assert_eq!(f.setup(1e300, None), ERROR);
    assert!(
        f.last_message().contains("startTime 1e300 s"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.setup(0.0, Some(1e300)), ERROR);
    assert_eq!(f.setup(1e9 - 1.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.do_step(1e9 - 1.0, 1.0), OK);
    assert_eq!(f.do_step(1e9, 1e-3), ERROR);
    assert!(
        f.last_message().contains("leaves the time range"),
        "{}",
        f.last_message()
    );
}
