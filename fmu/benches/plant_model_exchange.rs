//! Cost of the plant's model-exchange calls, per call, on the safe core of the FMU
//! (`scara_fmu::instance::Instance`, what every exported function forwards to):
//! `fmi2SetContinuousStates` + `fmi2GetDerivatives` (one right-hand side, as a solver
//! calls it), one `fmi2GetDirectionalDerivative` (all six derivatives along one seed over
//! the eight knowns), and the full 6×8 Jacobian (eight such calls), beside the baseline
//! `scara_models::Plant::derivative` of the same state.
//!
//! `cargo bench -p scara-fmu --bench plant_model_exchange`; the summary line gives each as
//! a ratio to the baseline, measured in the same run.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use nalgebra::Vector2;
use scara_fmu::instance::{Instance, Interface};
use scara_fmu::models::PlantFmu;
use scara_fmu::FmuModel;
use scara_models::plant::State;

const X: [f64; 6] = [0.3, -1.1, 0.4, -0.2, 1.5, -0.7];
const TAU: [f64; 2] = [1.2, -0.4];

fn vr(name: &str) -> u32 {
    PlantFmu::table().value_reference(name).expect(name).0
}

fn instance() -> Instance<PlantFmu> {
    let mut i = Instance::with_interface(
        Interface::ModelExchange,
        "bench",
        PlantFmu::default(),
        None,
        false,
    );
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i.enter_continuous_time_mode().unwrap();
    i.set_real(&[vr("tau1"), vr("tau2")], &TAU).unwrap();
    i.set_time(0.7).unwrap();
    i
}

struct Calls {
    inst: Instance<PlantFmu>,
    unknowns: Vec<u32>,
    knowns: Vec<u32>,
}

impl Calls {
    fn new() -> Self {
        let names = |n: &[&str]| n.iter().map(|n| vr(n)).collect::<Vec<_>>();
        Calls {
            inst: instance(),
            unknowns: names(&[
                "der(q1)", "der(q2)", "der(dq1)", "der(dq2)", "der(af1)", "der(af2)",
            ]),
            knowns: names(&["q1", "q2", "dq1", "dq2", "af1", "af2", "tau1", "tau2"]),
        }
    }

    fn rhs(&mut self, x: &[f64; 6]) -> f64 {
        let mut dx = [0.0; 6];
        self.inst.set_continuous_states(x).unwrap();
        self.inst.get_derivatives(&mut dx).unwrap();
        dx[2]
    }

    fn direction(&mut self, seed: &[f64; 8]) -> f64 {
        let mut out = [0.0; 6];
        self.inst
            .get_directional_derivative(&self.unknowns, &self.knowns, seed, &mut out)
            .unwrap();
        out[2]
    }

    fn jacobian(&mut self) -> f64 {
        let mut out = [0.0; 6];
        let mut sum = 0.0;
        for k in 0..8 {
            self.inst
                .get_directional_derivative(
                    &self.unknowns,
                    &self.knowns[k..k + 1],
                    &[1.0],
                    &mut out,
                )
                .unwrap();
            sum += out[2];
        }
        sum
    }
}

fn baseline(x: &[f64; 6]) -> f64 {
    let plant = PlantFmu::default().true_plant();
    plant.derivative(0.7, &State::from(*x), &Vector2::from(TAU))[2]
}

const SEED: [f64; 8] = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7, -0.8];

fn bench(c: &mut Criterion) {
    let mut calls = Calls::new();
    let mut group = c.benchmark_group("plant_model_exchange");
    group.bench_function("Plant::derivative (baseline)", |b| {
        b.iter(|| baseline(black_box(&X)))
    });
    group.bench_function("fmi2SetContinuousStates + fmi2GetDerivatives", |b| {
        b.iter(|| calls.rhs(black_box(&X)))
    });
    group.bench_function("fmi2GetDirectionalDerivative (6 unknowns, 8 knowns)", |b| {
        b.iter(|| calls.direction(black_box(&SEED)))
    });
    group.bench_function("full Jacobian (8 directional derivatives)", |b| {
        b.iter(|| calls.jacobian())
    });
    group.finish();
}

/// Each call's mean time over `n` calls, interleaved in rounds so that machine load hits
/// all alike; printed with the ratio to the baseline.
fn summary() {
    let mut calls = Calls::new();
    let n = 200_000;
    let mut totals = [0.0f64; 4];
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..n {
            black_box(baseline(black_box(&X)));
        }
        totals[0] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        for _ in 0..n {
            black_box(calls.rhs(black_box(&X)));
        }
        totals[1] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        for _ in 0..n {
            black_box(calls.direction(black_box(&SEED)));
        }
        totals[2] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        for _ in 0..n / 8 {
            black_box(calls.jacobian());
        }
        totals[3] += t.elapsed().as_secs_f64() * 8.0;
    }
    let per = totals.map(|s| s / (5.0 * n as f64) * 1e9);
    println!(
        "summary (ns per call, ratio to Plant::derivative): baseline {:.0} ns; \
         set states + get derivatives {:.0} ns ({:.2}x); one directional derivative {:.0} ns \
         ({:.2}x); full 6x8 Jacobian {:.0} ns ({:.2}x)",
        per[0],
        per[1],
        per[1] / per[0],
        per[2],
        per[2] / per[0],
        per[3],
        per[3] / per[0],
    );
}

criterion_group!(benches, bench);

fn main() {
    benches();
    summary();
    Criterion::default().configure_from_args().final_summary();
}
