//! A long log (200 s at 1 kHz): searched first on segments of it, then over every sample
//! from where that search ended (`FitSettings::coarse_samples`), it gives the fit that
//! searches every sample from every start, and sweeps in parallel chunks.

use scara_identify::{
    identify, standard_excitation, synthesize, FitSettings, FitStatus, SynthSettings, PARAM_NAMES,
};
use scara_models::RobotParams;

#[test]
fn a_long_log_searched_on_segments_first_gives_the_fit_of_every_sample() {
    let settings = SynthSettings {
        duration: 200.0,
        seed: 5,
        ..SynthSettings::default()
    };
    let log = synthesize(&settings, &standard_excitation(0), "long.csv").unwrap();
    let robot = RobotParams::default();
    let fit = |settings: &FitSettings| {
        identify(
            std::slice::from_ref(&log),
            None,
            &robot,
            settings,
            &|_, _| {},
        )
        .unwrap()
        .report
    };
    // The fit itself, without the checks that follow it (their twin is another log).
    let segments = FitSettings {
        checks: None,
        ..FitSettings::default()
    };
    assert!(segments.coarse_samples.is_some_and(|n| n < log.len()));
    let coarse = fit(&segments);
    let whole = fit(&FitSettings {
        coarse_samples: None,
        ..segments.clone()
    });
    assert_eq!(coarse.status, FitStatus::Converged);
    assert_eq!(whole.status, FitStatus::Converged);
    // The report lists the segments' multi-start runs: one per start.
    assert_eq!(coarse.runs.len(), segments.starts.len());
    assert_eq!(coarse.residuals, whole.residuals);
    for ((name, a), b) in PARAM_NAMES
        .iter()
        .zip(&coarse.parameters)
        .zip(&whole.parameters)
    {
        // Both searches stop within their tolerance of the same optimum: far closer than
        // the statistical error.
        let z = (a.value - b.value) / b.std_error;
        assert!(
            z.abs() < 0.2,
            "{name}: {} vs {} ({z:+.2} SE)",
            a.value,
            b.value
        );
        let ratio = a.std_error / b.std_error;
        assert!(
            (ratio - 1.0).abs() < 0.01,
            "{name}: SE {} vs {}",
            a.std_error,
            b.std_error
        );
    }
}
