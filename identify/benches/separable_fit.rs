//! The separable fit of a 20 s, 1 kHz two-joint log (about 40 000 residuals), from the
//! synthetic log to the report with statistics, with the outer search by
//! Levenberg–Marquardt (the default) and by Nelder–Mead (the earlier method, for the
//! ratio in the same run), and the output-error refinement. Targets (issue 4): under
//! 0.2 s and under 5 s.

use criterion::{criterion_group, criterion_main, Criterion};
use scara_identify::{
    fit, refine, standard_excitation, synthesize, Dataset, FitSettings, RefineSettings,
    SynthSettings,
};
use scara_models::RobotParams;

fn separable_fit(c: &mut Criterion) {
    let log = synthesize(
        &SynthSettings::default(),
        &standard_excitation(0),
        "bench.csv",
    )
    .expect("synthetic log");
    let robot = RobotParams::default();
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    for (name, settings) in [
        ("Levenberg-Marquardt", FitSettings::default()),
        ("Nelder-Mead", FitSettings::default().with_nelder_mead()),
    ] {
        group.bench_function(
            format!("prepare + separable fit ({name}), 20 s at 1 kHz"),
            |b| {
                b.iter(|| {
                    let mut data = Dataset::prepare(std::slice::from_ref(&log), &robot, &settings)
                        .expect("valid log");
                    fit(&mut data, &settings)
                })
            },
        );
    }
    // The output-error refinement from the separable estimate. Target: under 5 s.
    let settings = FitSettings::default();
    let mut data =
        Dataset::prepare(std::slice::from_ref(&log), &robot, &settings).expect("valid log");
    let start = fit(&mut data, &settings);
    group.bench_function(
        "output-error refinement (PID closed loop), 20 s at 1 kHz",
        |b| {
            b.iter(|| {
                refine(
                    std::slice::from_ref(&log),
                    &robot,
                    &start,
                    &RefineSettings::default(),
                    &|_, _| {},
                )
                .expect("refinement runs")
            })
        },
    );
    group.finish();
}

criterion_group!(benches, separable_fit);
criterion_main!(benches);
