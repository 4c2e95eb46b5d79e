//! End to end on synthetic experiments: a robot that differs from the nominal one, logged
//! through a 2^17-count encoder with σ = 0.005 N·m torque noise, written to CSV, read
//! back, fitted, and checked against the truth.

use scara_identify::{
    demo_truth, fitted_params, fitted_toml, identify, standard_excitation, synthesize, Dataset,
    Estimate, ExperimentLog, FitSettings, FitStatus, LogOptions, RefineSettings, SynthSettings,
    PARAM_NAMES,
};
use scara_models::{FittedParams, RobotParams};

fn round_trip(log: &ExperimentLog, dir: &std::path::Path, name: &str) -> ExperimentLog {
    let path = dir.join(name);
    let mut buf = Vec::new();
    log.write_csv(&mut buf).unwrap();
    std::fs::write(&path, buf).unwrap();
    ExperimentLog::read(&path, &LogOptions::default()).unwrap()
}

#[test]
fn fit_recovers_the_truth_with_honest_intervals() {
    let dir = std::env::temp_dir().join(format!("scara-identify-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let truth = demo_truth();
    let noisy = SynthSettings {
        duration: 20.0,
        seed: 11,
        ..SynthSettings::default()
    };
    assert_eq!(noisy.encoder_counts, Some(1 << 17));
    assert_eq!(noisy.torque_noise, 0.005);
    let train = synthesize(&noisy, &standard_excitation(0), "train.csv").unwrap();
    let held_out = SynthSettings {
        duration: 10.0,
        seed: 12,
        ..noisy.clone()
    };
    let validation = synthesize(&held_out, &standard_excitation(1), "validate.csv").unwrap();
    let clean = synthesize(
        &SynthSettings {
            torque_noise: 0.0,
            encoder_counts: None,
            ..held_out.clone()
        },
        &standard_excitation(1),
        "clean.csv",
    )
    .unwrap();
    let train = round_trip(&train, &dir, "train.csv");
    let validation = round_trip(&validation, &dir, "validate.csv");

    let settings = FitSettings::default();
    let nominal = RobotParams::default();
    let identified =
        identify(&[train], Some(&validation), &nominal, &settings, &|_, _| {}).unwrap();
    let report = identified.report;
    assert_eq!(report.status, FitStatus::Converged, "{:?}", report.runs);
    // Every kept row, less the rows in dwells at rest, which the fit leaves out.
    let data = &identified.data;
    assert_eq!(data.residual_count(), 2 * (20_001 - 2 * 250));
    let rest: usize = data.rest_rows().iter().map(|r| r.len()).sum();
    assert_eq!(report.residuals, data.residual_count() - rest);

    let truth_values = Estimate::of(&truth).values();
    let mut inside = 0;
    let mut table = String::new();
    for (k, p) in report.parameters.iter().enumerate() {
        let t = truth_values[k];
        let rel = (p.value - t) / t;
        if ["m2", "m4", "fc1", "fc2", "fs1", "fs2"].contains(&p.name) {
            assert!(
                rel.abs() < 0.05,
                "{} = {} against truth {t} ({:+.1} %)",
                p.name,
                p.value,
                100.0 * rel
            );
        }
        let hit = p.ci95.0 <= t && t <= p.ci95.1;
        inside += usize::from(hit);
        table += &format!(
            "\n{} {:.5} ± {:.5} truth {t:.5} {}",
            p.name,
            p.value,
            p.std_error,
            if hit { "in" } else { "OUT" }
        );
    }
    // The statistical intervals cover the noise; the inverse-dynamics fit also leaves a
    // bias (stick–slip at reversals, which no filtered acceleration follows), about 3 % on
    // fs1 and fv1 on this log (8 of 13 covered without the checks). The checks widen each
    // interval by the fit's error on a simulated twin of the log (13 of 13 covered, none
    // flagged, when this was written). The masses must be covered.
    let flagged: Vec<&str> = report.undetermined().map(|p| p.name).collect();
    eprintln!(
        "truth inside the 95 % interval for {inside} of 13; not determined: {flagged:?}{table}"
    );
    assert!(
        inside >= 7,
        "truth inside the 95 % interval for only {inside} of 13:{table}"
    );
    for name in ["m1", "m2", "m4"] {
        let (p, t) = (
            report.parameter(name).unwrap(),
            truth_values[PARAM_NAMES.iter().position(|n| *n == name).unwrap()],
        );
        assert!(
            p.ci95.0 <= t && t <= p.ci95.1,
            "{name}: truth {t} outside [{}, {}]{table}",
            p.ci95.0,
            p.ci95.1
        );
    }
    // m1 is weakly identifiable and must say so: its relative error dwarfs m4's.
    let (m1, m4) = (
        report.parameter("m1").unwrap(),
        report.parameter("m4").unwrap(),
    );
    assert!(m1.relative_error() > 3.0 * m4.relative_error());
    // c ≥ d by convention.
    assert!(report.estimate.nonlinear.c >= report.estimate.nonlinear.d);
    assert!(report.condition_number > 1.0 && report.condition_number.is_finite());

    // Validation residual within 20 % of the noise-free floor: on the noise-free
    // validation log, the fitted parameters against the true ones. (On the noisy log the
    // filtered noise and quantisation add to both; that residual is checked more loosely.)
    let clean_data = Dataset::prepare(&[clean], &nominal, &settings).unwrap();
    let floor = clean_data.residual_rms(&Estimate::of(&truth));
    let fitted_clean = clean_data.residual_rms(&report.estimate);
    let noisy = report.validation_rms.unwrap();
    for i in 0..2 {
        assert!(
            fitted_clean[i] <= 1.2 * floor[i],
            "joint {}: fitted {} vs floor {} (noisy log: {})",
            i + 1,
            fitted_clean[i],
            floor[i],
            noisy[i]
        );
        assert!(
            noisy[i] <= 1.35 * floor[i],
            "joint {}: noisy validation {} vs floor {}",
            i + 1,
            noisy[i],
            floor[i]
        );
    }

    // The fitted file is what `--params` reads, and moves the nominal robot to the truth.
    let path = dir.join("fitted.toml");
    let file = fitted_params(&report);
    std::fs::write(&path, fitted_toml(&file).unwrap()).unwrap();
    let back = FittedParams::from_toml_file(&path).unwrap();
    let fit_table = back.fit.as_ref().unwrap();
    assert_eq!(fit_table["status"].as_str(), Some("converged"));
    assert!(fit_table["m1"]["std_error"].as_float().unwrap() > 0.0);
    assert_eq!(
        fit_table["correlation"]["names"].as_array().unwrap().len(),
        PARAM_NAMES.len()
    );
    let fitted_robot = nominal.with_fitted(&back).unwrap();
    assert!((fitted_robot.m4 - truth.m4).abs() < 0.05 * truth.m4);
    assert!((fitted_robot.friction.fs2 - truth.friction.fs2).abs() < 0.05 * truth.friction.fs2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn swapped_d_and_c_are_reported_under_the_convention() {
    // Noise-free and short: the search starts only where d > c.
    let settings = SynthSettings {
        duration: 8.0,
        torque_noise: 0.0,
        encoder_counts: None,
        ..SynthSettings::default()
    };
    let log = synthesize(&settings, &standard_excitation(0), "swap.csv").unwrap();
    let fit_settings = FitSettings {
        starts: vec![scara_identify::NonlinearParams {
            ws: 0.05,
            d: 2.4,
            c: 1.35,
            l: 0.25,
        }],
        robust_rounds: 0,
        ..FitSettings::default()
    };
    let report = identify(
        &[log],
        None,
        &RobotParams::default(),
        &fit_settings,
        &|_, _| {},
    )
    .unwrap()
    .report;
    let p = report.estimate.nonlinear;
    assert!(p.c >= p.d, "convention c ≥ d: {p:?}");
    assert!(
        report.swapped_dc,
        "started at d > c with nothing pulling across: swap reported"
    );
    let toml = fitted_toml(&fitted_params(&report)).unwrap();
    assert!(toml.contains("dc_swapped = true"), "{toml}");
}

#[test]
fn refinement_moves_the_friction_shape_towards_the_truth() {
    let truth = demo_truth();
    let log = synthesize(
        &SynthSettings {
            duration: 20.0,
            seed: 11,
            ..SynthSettings::default()
        },
        &standard_excitation(0),
        "refine.csv",
    )
    .unwrap();
    let settings = FitSettings {
        refine: Some(RefineSettings::default()),
        ..FitSettings::default()
    };
    let report = identify(
        std::slice::from_ref(&log),
        None,
        &RobotParams::default(),
        &settings,
        &|_, _| {},
    )
    .unwrap()
    .report;
    let refinement = report.refinement.as_ref().expect("refined");
    let t = Estimate::of(&truth).values();
    let (before, after) = (refinement.separable.values(), report.estimate.values());
    let rel = |v: f64, k: usize| ((v - t[k]) / t[k]).abs();
    let mut table = String::new();
    for k in 0..PARAM_NAMES.len() {
        table += &format!(
            "\n{} separable {:+.2} % refined {:+.2} %",
            PARAM_NAMES[k],
            100.0 * (before[k] - t[k]) / t[k],
            100.0 * (after[k] - t[k]) / t[k]
        );
    }
    // The Coulomb and static levels and the masses carry the inverse-dynamics bias; output
    // error removes most of it. (With the odd Gaussian form ωs, d, c, l do not improve on
    // this log: the refinement's model of the encoder error is not good enough there.)
    for name in ["m1", "m2", "fc1", "fs1", "fs2", "fv1"] {
        let k = PARAM_NAMES.iter().position(|n| *n == name).unwrap();
        assert!(
            rel(after[k], k) < rel(before[k], k),
            "{name} did not move towards the truth:{table}"
        );
    }
    for name in ["m2", "m4", "fc1", "fc2", "fs1", "fs2"] {
        let k = PARAM_NAMES.iter().position(|n| *n == name).unwrap();
        assert!(rel(after[k], k) < 0.02, "{name}:{table}");
    }
    // Both channels end nearer the log than they started.
    for i in 0..2 {
        assert!(refinement.rms_position.1[i] < refinement.rms_position.0[i]);
        assert!(refinement.rms_torque.1[i] < refinement.rms_torque.0[i]);
    }
    let toml = fitted_toml(&fitted_params(&report)).unwrap();
    assert!(
        toml.contains("[fit.refinement]") && toml.contains("PID Kp"),
        "{toml}"
    );
}
