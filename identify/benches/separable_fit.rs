//! The separable fit of a 20 s, 1 kHz two-joint log (about 40 000 residuals), from the
//! CSV-loaded log to the report with statistics. Target (issue 4): under 0.2 s.

use criterion::{criterion_group, criterion_main, Criterion};
use scara_identify::{fit, standard_excitation, synthesize, Dataset, FitSettings, SynthSettings};
use scara_models::RobotParams;

fn separable_fit(c: &mut Criterion) {
    let log = synthesize(
        &SynthSettings::default(),
        &standard_excitation(0),
        "bench.csv",
    )
    .expect("synthetic log");
    let settings = FitSettings::default();
    let robot = RobotParams::default();
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    group.bench_function("prepare + separable fit, 20 s at 1 kHz", |b| {
        b.iter(|| {
            let mut data =
                Dataset::prepare(std::slice::from_ref(&log), &robot, &settings).expect("valid log");
            fit(&mut data, &settings)
        })
    });
    group.finish();
}

criterion_group!(benches, separable_fit);
criterion_main!(benches);
