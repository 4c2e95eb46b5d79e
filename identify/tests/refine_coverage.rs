//! The output-error refinement's 95 % intervals on synthetic logs (2^17 counts/rev,
//! σ = 0.005 N·m): the search ends converged and the truth lies inside the intervals for
//! at least 10 of 13 parameters, on more than one noise seed.

use scara_identify::{
    demo_truth, identify, standard_excitation, synthesize, Estimate, FitSettings, FitStatus,
    RefineSettings, SynthSettings, PARAM_NAMES,
};
use scara_models::RobotParams;

fn refined_coverage(seed: u64) {
    let log = synthesize(
        &SynthSettings {
            seed,
            ..SynthSettings::default()
        },
        &standard_excitation(0),
        "coverage.csv",
    )
    .unwrap();
    let settings = FitSettings {
        refine: Some(RefineSettings::default()),
        ..FitSettings::default()
    };
    let (report, _, _) = identify(
        std::slice::from_ref(&log),
        None,
        &RobotParams::default(),
        &settings,
        &|_, _| {},
    )
    .unwrap();
    let refinement = report.refinement.as_ref().expect("refined");
    let truth = Estimate::of(&demo_truth()).values();
    let mut inside = 0;
    let mut table = String::new();
    for (k, p) in report.parameters.iter().enumerate() {
        let hit = p.ci95.0 <= truth[k] && truth[k] <= p.ci95.1;
        inside += usize::from(hit);
        table += &format!(
            "\n{} {:+.3} % ± {:.3} % {}",
            PARAM_NAMES[k],
            100.0 * (p.value - truth[k]) / truth[k],
            100.0 * p.std_error / truth[k],
            if hit { "in" } else { "OUT" }
        );
    }
    assert_eq!(
        refinement.status,
        FitStatus::Converged,
        "seed {seed}: {} iterations{table}",
        refinement.iterations
    );
    assert_eq!(report.status, FitStatus::Converged);
    assert!(
        inside >= 10,
        "seed {seed}: truth inside the refined 95 % interval for only {inside} of 13:{table}"
    );
    // The Coulomb and Stribeck levels and the friction shape are covered.
    for name in ["fc1", "fc2", "fs1", "ws", "c", "l"] {
        let k = PARAM_NAMES.iter().position(|n| *n == name).unwrap();
        let p = &report.parameters[k];
        assert!(
            p.ci95.0 <= truth[k] && truth[k] <= p.ci95.1,
            "seed {seed}: {name} not covered{table}"
        );
    }
}

#[test]
fn refined_intervals_cover_the_truth_on_seed_11() {
    refined_coverage(11);
}

// Seed 3 also converges here, but its last step is 0.198 standard errors against the
// 0.2 tolerance: too close to assert on machines whose libm may round differently.

#[test]
fn refined_intervals_cover_the_truth_on_seed_5() {
    refined_coverage(5);
}
