//! The separable fit of a 20 s, 1 kHz two-joint log (about 40 000 residuals), from the
//! synthetic log to the report with statistics, with the outer search by
//! Levenberg–Marquardt (the default) and by Nelder–Mead (the earlier method, for the
//! ratio in the same run), the output-error refinement in closed loop and by multiple
//! shooting. Targets (issue 4, issue 8 item 5): under 0.2 s, under 5 s, under 5 s.

use criterion::{criterion_group, criterion_main, Criterion};
use scara_identify::{
    fit, refine, refine_by_shooting, standard_excitation, synthesize, Dataset, FitSettings,
    RefineSettings, ShootingSettings, SynthSettings,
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
    // The settings before the encoder error, the step tolerance and 16 iterations, for
    // the ratio in the same run.
    let previous = RefineSettings {
        measurement_error_cutoff: None,
        iterations: 12,
        step_tolerance: 0.0,
        ..RefineSettings::default()
    };
    for (name, refine_settings) in [
        ("", RefineSettings::default()),
        (", previous settings", previous),
    ] {
        group.bench_function(
            format!("output-error refinement (PID closed loop{name}), 20 s at 1 kHz"),
            |b| {
                b.iter(|| {
                    refine(
                        std::slice::from_ref(&log),
                        &robot,
                        &start,
                        &refine_settings,
                        &|_, _| {},
                    )
                    .expect("refinement runs")
                })
            },
        );
    }
    // Multiple shooting from the same separable estimate: no controller, no reference.
    group.bench_function("multiple-shooting refinement, 20 s at 1 kHz", |b| {
        b.iter(|| {
            refine_by_shooting(
                std::slice::from_ref(&log),
                &robot,
                &start,
                &ShootingSettings::default(),
                &settings,
                &|_, _| {},
            )
            .expect("refinement runs")
        })
    });
    group.finish();
}

criterion_group!(benches, separable_fit);
criterion_main!(benches);
