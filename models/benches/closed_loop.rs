//! The 10 s sinusoid closed loop with NRC and the full friction model, 1 ms control period
//! and 0.1 ms RK4 substeps: the speed target is ≤ 20 ms (500× real time); and the
//! CSV of that run written out, to compare with the loop.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector2;
use scara_models::{
    simulate, state, ControlLaw, ControlLawKind, NominalModel, Plant, Sinusoid, StepSettings,
};

fn closed_loop(c: &mut Criterion) {
    let plant = Plant::default();
    let reference = Sinusoid::default();
    let x0 = state(
        Vector2::new(0.1, 0.1),
        Vector2::repeat(std::f64::consts::FRAC_PI_6),
    );
    let run = |kind: ControlLawKind| {
        let mut law = ControlLaw::paper(kind, NominalModel::default());
        simulate(
            &plant,
            &mut law,
            &reference,
            StepSettings::default(),
            x0,
            10.0,
        )
        .unwrap()
    };
    let mut group = c.benchmark_group("closed_loop_10s_sine");
    group.sample_size(30);
    for kind in [ControlLawKind::Nrc, ControlLawKind::Pid] {
        group.bench_function(kind.name(), |b| b.iter(|| run(kind)));
    }
    group.finish();

    // Writing the 10 s run's CSV (10 001 rows) against simulating it: the output should cost
    // a small fraction of the loop (issue 10's target: at most about 20 % of a run).
    let trajectory = run(ControlLawKind::Nrc);
    let mut group = c.benchmark_group("trajectory_csv_10s");
    group.sample_size(30);
    group.bench_function("write_csv", |b| {
        b.iter(|| trajectory.write_csv(std::io::sink()).unwrap())
    });
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
