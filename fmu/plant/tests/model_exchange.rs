//! The `ScaraPlant` FMU as model exchange, through its exported C functions in process:
//! the state machine, the right-hand side, event indicators, and the exact directional
//! derivatives against central finite differences, with the declared dependencies.
#![allow(unsafe_code)]

#[path = "../../testing/harness.rs"]
mod harness;

use harness::{Fmu, ERROR, OK};
use nalgebra::Vector2;
use scara_fmu::models::PlantFmu;
use scara_fmu::sys::*;
use scara_fmu::{FmuModel, ModelExchange};
use scara_models::plant::State;
use scara_models::{FrictionModel, GaussianForm, SignFunctionKind};

fn vr(name: &str) -> u32 {
    PlantFmu::table()
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
}

fn me(name: &str) -> Fmu {
    harness::instantiate(
        api!(ScaraPlant),
        name,
        &scara_fmu::description::guid(&PlantFmu::default()),
        fmi2Type_fmi2ModelExchange,
    )
    .expect("the plant instantiates as model exchange")
}

const STATES: [&str; 6] = ["q1", "q2", "dq1", "dq2", "af1", "af2"];
const DERIVATIVES: [&str; 6] = [
    "der(q1)", "der(q2)", "der(dq1)", "der(dq2)", "der(af1)", "der(af2)",
];

fn derivatives(f: &Fmu) -> (fmi2Status, [f64; 6]) {
    let mut dx = [0.0; 6];
    // SAFETY: `f.c` is a live instance of the crate under test; `dx` holds 6 values.
    let s = unsafe { ScaraPlant::fmi2GetDerivatives(f.c, dx.as_mut_ptr(), 6) };
    (s, dx)
}

fn set_states(f: &Fmu, x: &[f64]) -> fmi2Status {
    // SAFETY: `f.c` is a live instance of the crate under test; `x` holds `x.len()` values.
    unsafe { ScaraPlant::fmi2SetContinuousStates(f.c, x.as_ptr(), x.len()) }
}

fn set_time(f: &Fmu, t: f64) -> fmi2Status {
    // SAFETY: `f.c` is a live instance of the crate under test.
    unsafe { ScaraPlant::fmi2SetTime(f.c, t) }
}

fn event_indicators(f: &Fmu) -> (fmi2Status, [f64; 2]) {
    let mut z = [0.0; 2];
    // SAFETY: `f.c` is a live instance of the crate under test; `z` holds 2 values.
    let s = unsafe { ScaraPlant::fmi2GetEventIndicators(f.c, z.as_mut_ptr(), 2) };
    (s, z)
}

/// Initialize and go to continuous-time mode, as fmpy does.
fn to_continuous_time(f: &Fmu) {
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: 1,
        terminateSimulation: 1,
        nominalsOfContinuousStatesChanged: 1,
        valuesOfContinuousStatesChanged: 1,
        nextEventTimeDefined: 1,
        nextEventTime: 1.0,
    };
    // SAFETY: `f.c` is a live instance of the crate under test; `info` is writable.
    let s = unsafe { ScaraPlant::fmi2NewDiscreteStates(f.c, &mut info) };
    assert_eq!(s, OK);
    assert_eq!(
        (
            info.newDiscreteStatesNeeded,
            info.terminateSimulation,
            info.nominalsOfContinuousStatesChanged,
            info.valuesOfContinuousStatesChanged,
            info.nextEventTimeDefined
        ),
        (0, 0, 0, 0, 0)
    );
    // SAFETY: `f.c` is a live instance of the crate under test.
    assert_eq!(unsafe { ScaraPlant::fmi2EnterContinuousTimeMode(f.c) }, OK);
}

#[test]
fn the_model_exchange_state_machine_and_right_hand_side() {
    let f = me("me");
    // Before initialization only the nominals may be read.
    let mut nominal = [0.0; 6];
    // SAFETY: `f.c` is a live instance of the crate under test; `nominal` holds 6 values.
    let s = unsafe { ScaraPlant::fmi2GetNominalsOfContinuousStates(f.c, nominal.as_mut_ptr(), 6) };
    assert_eq!((s, nominal), (OK, [1.0; 6]));
    assert_eq!(derivatives(&f).0, ERROR);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    // Event mode: no co-simulation step, no states set, no continuous-time call.
    assert_eq!(f.do_step(0.0, 1e-3), ERROR);
    assert!(f.messages().last().unwrap().1.contains("EventMode"));
    assert_eq!(set_states(&f, &[0.0; 6]), ERROR);
    // SAFETY: `f.c` is a live instance of the crate under test.
    assert_eq!(unsafe { ScaraPlant::fmi2EnterEventMode(f.c) }, ERROR);
    // SAFETY: as above.
    assert_eq!(unsafe { ScaraPlant::fmi2EnterContinuousTimeMode(f.c) }, OK);

    // The derivatives are the models' right-hand side, to the bit, at the time set.
    let x = [0.3, -1.1, 0.4, -0.2, 1.5, -0.7];
    let tau = [1.2, -0.4];
    assert_eq!(set_states(&f, &x), OK);
    assert_eq!(f.set_real(&[vr("tau1"), vr("tau2")], &tau), OK);
    assert_eq!(set_time(&f, 0.7), OK);
    let plant = PlantFmu::default().true_plant();
    let expected = plant.derivative(0.7, &State::from(x), &Vector2::from(tau));
    let (s, dx) = derivatives(&f);
    assert_eq!(s, OK);
    assert_eq!(dx.as_slice(), expected.as_slice());
    // The der(...) variables read the same values, and the states are the outputs.
    assert_eq!(f.get_real(&DERIVATIVES.map(vr)).unwrap(), dx.to_vec());
    assert_eq!(f.get_real(&STATES.map(vr)).unwrap(), x.to_vec());
    let mut back = [0.0; 6];
    // SAFETY: `f.c` is a live instance of the crate under test; `back` holds 6 values.
    let s = unsafe { ScaraPlant::fmi2GetContinuousStates(f.c, back.as_mut_ptr(), 6) };
    assert_eq!((s, back), (OK, x));
    // The smooth sign has no events: the indicators never cross.
    assert_eq!(event_indicators(&f), (OK, [1.0, 1.0]));

    // Misuse: a wrong count, a state that is not finite, a parameter after initialization.
    assert_eq!(set_states(&f, &x[..5]), ERROR);
    assert!(f.messages().last().unwrap().1.contains("nx is 5"));
    assert_eq!(set_states(&f, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]), ERROR);
    assert!(f.messages().last().unwrap().1.contains("q2"));
    assert_eq!(f.set_real(&[vr("payload")], &[1.0]), ERROR);
    assert_eq!(set_time(&f, f64::INFINITY), ERROR);
    assert_eq!(derivatives(&f), (OK, dx), "refused calls change nothing");

    let (mut event, mut terminate) = (1, 1);
    // SAFETY: `f.c` is a live instance of the crate under test; the flags are writable.
    let s = unsafe { ScaraPlant::fmi2CompletedIntegratorStep(f.c, 1, &mut event, &mut terminate) };
    assert_eq!((s, event, terminate), (OK, 0, 0));
    // SAFETY: `f.c` is a live instance of the crate under test.
    assert_eq!(unsafe { ScaraPlant::fmi2EnterEventMode(f.c) }, OK);
    assert_eq!(
        f.set_real(&[vr("tau1")], &[0.0]),
        OK,
        "inputs change at events"
    );
    assert_eq!(f.terminate(), OK);
    assert_eq!(
        derivatives(&f).0,
        OK,
        "derivatives can be read after terminate"
    );
}

#[test]
fn with_the_exact_sign_the_event_indicators_are_the_velocities() {
    let f = me("exact");
    let exact = SignFunctionKind::ALL
        .iter()
        .position(|k| *k == SignFunctionKind::Exact)
        .unwrap() as i32
        + 1;
    assert_eq!(f.set_integer(&[vr("sign_function")], &[exact]), OK);
    to_continuous_time(&f);
    assert_eq!(set_states(&f, &[0.0, 0.0, 0.25, -0.5, 0.0, 0.0]), OK);
    assert_eq!(event_indicators(&f), (OK, [0.25, -0.5]));
}

/// A plant FMU model in every configuration of its friction law.
fn configurations() -> Vec<PlantFmu> {
    let mut all = Vec::new();
    for friction in FrictionModel::ALL {
        for gaussian in GaussianForm::ALL {
            for sign in SignFunctionKind::ALL {
                let mut m = PlantFmu::default();
                m.plant.friction = friction;
                m.plant.robot.friction.gaussian = gaussian;
                m.sign_function = sign;
                m.plant.payload = 0.3;
                m.start(0.0);
                all.push(m);
            }
        }
    }
    all
}

/// The knowns: the six states, then the two torques.
fn knowns() -> Vec<u32> {
    STATES
        .iter()
        .chain(&["tau1", "tau2"])
        .map(|n| vr(n))
        .collect()
}

/// The right-hand side with known `j` moved by `d`.
fn moved(m: &PlantFmu, j: usize, d: f64) -> [f64; 6] {
    let mut m = m.clone();
    if j < 6 {
        m.x[j] += d;
    } else {
        m.tau[j - 6] += d;
    }
    let mut dx = [0.0; 6];
    m.derivatives(&mut dx);
    dx
}

/// A random state where the finite differences are meaningful: velocities away from the
/// exact sign's kink at 0 by far more than the difference step.
fn random_point(m: &mut PlantFmu, rng: &mut u64) {
    let mut next = || {
        *rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for i in 0..6 {
        let u = next();
        m.x[i] = match i {
            0 | 1 => 3.0 * u,
            // Velocities from 1e-3 to 2 rad/s in magnitude, both signs.
            2 | 3 => u.signum() * 10f64.powf(-3.0 + 3.3 * u.abs()),
            _ => 3.0 * next(),
        };
    }
    m.tau = [2.0 * next(), next()];
    m.time = 5.0 * (next() + 1.0);
}

/// `∂f/∂known_j` by forward mode, one column per call with a unit seed.
fn column(m: &PlantFmu, j: usize) -> [f64; 6] {
    let unknowns = DERIVATIVES.map(vr);
    let mut out = [0.0; 6];
    m.directional_derivative(&unknowns, &[knowns()[j]], &[1.0], &mut out)
        .unwrap();
    out
}

#[test]
fn directional_derivatives_match_central_differences_and_the_declared_dependencies() {
    let info = PlantFmu::MODEL_EXCHANGE.unwrap();
    let names: Vec<&str> = STATES.iter().chain(&["tau1", "tau2"]).copied().collect();
    let mut rng = 1u64;
    let mut worst = 0.0f64;
    for mut m in configurations() {
        for _ in 0..100 {
            random_point(&mut m, &mut rng);
            let jacobian: Vec<[f64; 6]> = (0..8).map(|j| column(&m, j)).collect();
            let row_max: [f64; 6] =
                std::array::from_fn(|i| jacobian.iter().map(|c| c[i].abs()).fold(0.0, f64::max));
            for j in 0..8 {
                let ad = jacobian[j];
                let base = if j < 6 { m.x[j] } else { m.tau[j - 6] };
                // Central differences with one Richardson step (error O(h⁴)).
                let h = 1e-4 * base.abs().max(1e-2);
                let quotient = |h: f64| {
                    let (up, down) = (moved(&m, j, h), moved(&m, j, -h));
                    let q: [f64; 6] = std::array::from_fn(|i| (up[i] - down[i]) / (2.0 * h));
                    let size: [f64; 6] = std::array::from_fn(|i| up[i].abs().max(down[i].abs()));
                    (q, size)
                };
                let ((coarse, size), (fine, _)) = (quotient(h), quotient(h / 2.0));
                for i in 0..6 {
                    let fd = (4.0 * fine[i] - coarse[i]) / 3.0;
                    // The absolute floor: what rounding of f leaves in the quotient, and
                    // 1e-8 of the row's largest partial (where terms of that size cancel,
                    // as in der(af) = (der(dq) - af)/accel_filter_tau).
                    let noise = 10.0 * f64::EPSILON * size[i] / h + 1e-8 * row_max[i];
                    let err = (ad[i] - fd).abs();
                    if ad[i].abs() > 1e6 * noise {
                        worst = worst.max(err / ad[i].abs());
                    }
                    assert!(
                        err <= 1e-6 * ad[i].abs() + noise,
                        "d{}/d{} = {} by AD, {} by central differences ({:?}, x = {:?}, \
                         tau = {:?})",
                        DERIVATIVES[i],
                        names[j],
                        ad[i],
                        fd,
                        (
                            m.plant.friction,
                            m.plant.robot.friction.gaussian,
                            m.sign_function
                        ),
                        m.x,
                        m.tau
                    );
                    if ad[i] != 0.0 {
                        assert!(
                            info.states[i].dependencies.contains(&names[j]),
                            "d{}/d{} = {} is not declared in ModelStructure",
                            DERIVATIVES[i],
                            names[j],
                            ad[i]
                        );
                    }
                }
            }
        }
    }
    eprintln!(
        "worst relative error against central differences (entries above 1e6 floors): {worst:.1e}"
    );
}

#[test]
fn directional_derivatives_through_the_c_interface() {
    let f = me("dd");
    to_continuous_time(&f);
    let x = [0.3, -1.1, 0.4, -0.2, 1.5, -0.7];
    assert_eq!(set_states(&f, &x), OK);
    assert_eq!(f.set_real(&[vr("tau1"), vr("tau2")], &[1.0, -0.5]), OK);
    // A seed over all knowns at once is the sum of the columns; an output that is a state
    // returns its own seed.
    let mut model = PlantFmu::default();
    model.start(0.0);
    model.x = State::from(x);
    model.tau = [1.0, -0.5];
    let knowns = knowns();
    let seed = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7, -0.8];
    let unknowns: Vec<u32> = DERIVATIVES.iter().chain(&["q1"]).map(|n| vr(n)).collect();
    let mut out = [0.0; 7];
    // SAFETY: `f.c` is a live instance of the crate under test; the arrays hold the counts
    // given.
    let s = unsafe {
        ScaraPlant::fmi2GetDirectionalDerivative(
            f.c,
            unknowns.as_ptr(),
            7,
            knowns.as_ptr(),
            8,
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_eq!(s, OK);
    for i in 0..6 {
        let sum: f64 = (0..8).map(|j| column(&model, j)[i] * seed[j]).sum();
        assert!((out[i] - sum).abs() <= 1e-12 * sum.abs().max(1.0), "{i}");
    }
    assert_eq!(out[6], seed[0]);
    // A parameter is not a known, an input is not an unknown.
    for (unknown, known) in [(vr("der(q1)"), vr("payload")), (vr("tau1"), vr("q1"))] {
        let mut v = 0.0;
        // SAFETY: as above, one element each.
        let s = unsafe {
            ScaraPlant::fmi2GetDirectionalDerivative(f.c, &unknown, 1, &known, 1, &1.0, &mut v)
        };
        assert_eq!(s, ERROR);
    }
    let messages = f.messages();
    assert!(messages[messages.len() - 2]
        .1
        .contains("payload) is not a continuous state"));
    assert!(messages[messages.len() - 1]
        .1
        .contains("tau1) is not a state derivative"));
}

#[test]
fn the_value_references_of_the_jacobian_are_the_tables() {
    let info = PlantFmu::MODEL_EXCHANGE.unwrap();
    for (k, s) in info.states.iter().enumerate() {
        assert_eq!(s.state, STATES[k]);
        assert_eq!(s.derivative, DERIVATIVES[k]);
        assert_eq!(vr(s.state), 2 + k as u32);
        assert_eq!(vr(s.derivative), 45 + k as u32);
        for d in s.dependencies {
            vr(d);
        }
    }
    assert_eq!([vr("tau1"), vr("tau2")], [0, 1]);
}
