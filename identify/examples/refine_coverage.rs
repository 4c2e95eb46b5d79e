//! How well the refinement's 95 % intervals cover the truth on synthetic logs:
//! `cargo run --release -p scara-identify --example refine_coverage -- 11 3 5`.

use scara_identify::{
    demo_truth, identify, standard_excitation, synthesize, Estimate, FitSettings, RefineSettings,
    SynthSettings, PARAM_NAMES,
};
use scara_models::RobotParams;

fn main() {
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("seeds are integers"))
        .collect();
    let truth = Estimate::of(&demo_truth()).values();
    for seed in if seeds.is_empty() { vec![11] } else { seeds } {
        let log = synthesize(
            &SynthSettings {
                seed,
                ..SynthSettings::default()
            },
            &standard_excitation(0),
            "coverage.csv",
        )
        .expect("synthetic log");
        let settings = FitSettings {
            refine: Some(RefineSettings::default()),
            ..FitSettings::default()
        };
        let start = std::time::Instant::now();
        let report = identify(
            std::slice::from_ref(&log),
            None,
            &RobotParams::default(),
            &settings,
            &|_, _| {},
        )
        .expect("fit")
        .report;
        let r = report.refinement.as_ref().expect("refined");
        let mut inside = 0;
        println!(
            "seed {seed}: {} after {} iterations, {} simulations, {:.2} s",
            r.status.name(),
            r.iterations,
            r.simulations,
            start.elapsed().as_secs_f64()
        );
        for (k, p) in report.parameters.iter().enumerate() {
            let t = truth[k];
            let hit = p.ci95.0 <= t && t <= p.ci95.1;
            inside += usize::from(hit);
            println!(
                "  {:4} {:+7.3} % ± {:6.3} %  z = {:+6.2} {}",
                PARAM_NAMES[k],
                100.0 * (p.value - t) / t,
                100.0 * p.std_error / t,
                (p.value - t) / p.std_error,
                if hit { "in" } else { "OUT" }
            );
        }
        println!("  inside: {inside} of 13");
    }
}
