//! The fit's checks on logs of the evaluation matrix (issue 8, items 3 and 4): a gentle log
//! leaves the masses undetermined and says why; a log from a plant the model does not
//! describe is found out, a log from one it does is not; a torque offset is fitted; the
//! flags survive the fitted file.

use scara_identify::checks::{CheckKind, CheckSettings, FlagKind, LongLog, TwinDrive};
use scara_identify::evaluation::{generate, standard_classes, ClassSpec};
use scara_identify::{
    fitted_params, fitted_toml, identify, undetermined, ExperimentLog, FitReport, FitSettings,
    ParameterEstimate,
};
use scara_models::{FittedParams, RobotParams};

fn class(name: &str) -> ClassSpec {
    standard_classes()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no class {name}"))
}

fn fit(class_name: &str, robot: usize, settings: &FitSettings) -> FitReport {
    let e = generate(&class(class_name), robot, 1).unwrap();
    report_of(&e.log, settings)
}

/// The separable fit of `log` with `settings` and the paper's robot.
fn report_of(log: &ExperimentLog, settings: &FitSettings) -> FitReport {
    identify(
        std::slice::from_ref(log),
        None,
        &RobotParams::default(),
        settings,
        &|_, _| {},
    )
    .unwrap()
    .report
}

/// The closed-loop refinement with the class's controller and drive period, and the checks.
fn refined_as_logged(c: &ClassSpec) -> FitSettings {
    FitSettings {
        refine: Some(scara_identify::RefineSettings {
            controller: c.controller.law(),
            ..scara_identify::RefineSettings::default()
        }),
        drive_period: Some(c.timing().control_period),
        ..FitSettings::default()
    }
}

/// Whether `p`'s reason says `words`.
fn says(p: &ParameterEstimate, words: &str) -> bool {
    p.reason.as_deref().is_some_and(|r| r.contains(words))
}

/// The flag rules alone, without the twin and the halves.
fn rules_only() -> FitSettings {
    FitSettings {
        checks: Some(CheckSettings {
            twin: false,
            halves: false,
            ..CheckSettings::default()
        }),
        ..FitSettings::default()
    }
}

#[test]
fn a_gentle_log_flags_the_masses_for_too_little_excitation() {
    // Reference accelerations ≤ 0.4 rad/s²: the masses are hardly seen.
    let report = fit("mpd-gentle", 0, &rules_only());
    for name in ["m1", "m2"] {
        let p = report.parameter(name).unwrap();
        assert!(!p.determined, "{name} = {} ± {}", p.value, p.std_error);
        let reason = p.reason.as_deref().unwrap();
        assert!(
            FlagKind::of_reason(reason).contains(&FlagKind::Excitation),
            "{name}: {reason}"
        );
    }
    // The experiment for m2 is a faster excitation; m1 has none (it enters only
    // through `a`, weakly) and the suggestion says so.
    let m2 = report
        .parameter("m2")
        .unwrap()
        .experiment
        .as_deref()
        .unwrap();
    assert!(m2.contains("scara excite"), "{m2}");
    let m1 = report
        .parameter("m1")
        .unwrap()
        .experiment
        .as_deref()
        .unwrap();
    assert!(m1.contains("CAD"), "{m1}");
    // Not everything: the inertia of the end mass is determined.
    assert!(report.parameter("m4").unwrap().determined);
}

#[test]
fn model_error_is_found_on_the_printed_form_and_not_on_the_baseline() {
    let settings = FitSettings::default();
    let wrong = fit("x-printed-form", 0, &settings);
    let checks = wrong.checks.as_ref().unwrap();
    assert!(checks.model_error());
    assert!(
        checks
            .findings
            .iter()
            .any(|f| f.kind == CheckKind::Residual),
        "{:?}",
        checks.findings
    );
    assert!(checks.scale_factor > 1.0);
    // The friction law's shape takes up what the model lacks: flagged for model error;
    // the masses and Coulomb levels are not flagged for it.
    let shapes = |p: &ParameterEstimate| says(p, "shapes the friction law");
    let mut by_shape = 0;
    for name in ["fs1", "fs2", "fv1", "fv2", "ws", "d", "c", "l"] {
        let p = wrong.parameter(name).unwrap();
        let reason = p.reason.as_deref().unwrap_or("");
        assert!(
            !p.determined && FlagKind::of_reason(reason).contains(&FlagKind::ModelError),
            "{name}: {reason}"
        );
        by_shape += usize::from(shapes(p));
    }
    // Those not flagged for model error by another rule already.
    assert!(by_shape >= 2, "{by_shape}");
    // Here ωs went to nearly zero: the Stribeck peaks are not seen.
    let ws = wrong.parameter("ws").unwrap().value;
    assert!(
        ws < scara_identify::checks::flags::STRIBECK_FLOOR,
        "ωs = {ws}"
    );
    for name in ["fs1", "fs2"] {
        let reason = wrong.parameter(name).unwrap().reason.clone().unwrap();
        assert!(reason.contains("the Stribeck hump"), "{name}: {reason}");
    }
    // And with it the reversal Gaussian, whose width is ωs times d and c: the whole friction
    // law is a step at rest, its levels fitted to it; the masses are not flagged for it.
    let collapsed = |p: &ParameterEstimate| says(p, "the friction law is a step at rest");
    for name in ["fc1", "fc2", "fv1", "fv2", "ws", "d", "c", "l"] {
        let p = wrong.parameter(name).unwrap();
        assert!(!p.determined && collapsed(p), "{name}: {:?}", p.reason);
    }
    for name in ["m1", "m2", "m4"] {
        assert!(!collapsed(wrong.parameter(name).unwrap()), "{name}");
    }
    for name in ["m2", "m4", "fc1", "fc2"] {
        assert!(!shapes(wrong.parameter(name).unwrap()), "{name}");
    }

    let right = fit("baseline-synth", 0, &settings);
    let checks = right.checks.as_ref().unwrap();
    assert!(!checks.model_error(), "{:?}", checks.findings);
    assert_eq!(checks.scale_factor, 1.0);
    assert!(right.parameters.iter().all(|p| !shapes(p)));
    // Nor the Stribeck rule: the baseline's ωs is near the truth.
    assert!(right
        .parameters
        .iter()
        .all(|p| !says(p, "the Stribeck hump")));
}

#[test]
fn a_friction_level_on_its_bound_flags_the_shape_of_the_law_it_sits_in() {
    // A soft loop on a gentle path: the fit puts joint 2's Coulomb level on 0 (the truth
    // is 0.41 N·m) and the viscous level takes it up.
    let report = fit("pid-soft-gentle", 3, &rules_only());
    let fc2 = report.parameter("fc2").unwrap();
    assert!(fc2.at_bound, "fc2 = {} ± {}", fc2.value, fc2.std_error);
    let against = |p: &ParameterEstimate| says(p, "fitted against fc2 ≥ 0");
    for name in ["fs1", "fs2", "fv1", "fv2", "ws", "d", "c", "l"] {
        let p = report.parameter(name).unwrap();
        let reason = p.reason.as_deref().unwrap_or("");
        assert!(
            !p.determined && against(p) && FlagKind::of_reason(reason).contains(&FlagKind::AtBound),
            "{name}: {reason}"
        );
    }
    // The masses and joint 1's Coulomb level keep what the other rules say of them.
    for name in ["m1", "m2", "m4", "fc1", "fc2"] {
        assert!(!against(report.parameter(name).unwrap()), "{name}");
    }
    // Where no level sits on its bound, the rule is silent.
    let free = fit("baseline-synth", 0, &rules_only());
    assert!(free
        .parameters
        .iter()
        .all(|p| !says(p, "the friction law is fitted against")));
}

#[test]
fn m2_on_its_bound_flags_the_masses_that_take_it_up() {
    // Seed 3, robot 1 of pid-soft-gentle: the fit puts m2 on its bound and m4 takes it
    // up, 9 % high with an interval (twins and all) that misses the truth.
    let e = generate(&class("pid-soft-gentle"), 1, 3).unwrap();
    let truth = scara_identify::evaluation::classes::true_values(&e.truth, &e.class.mismatch);
    let report = report_of(&e.log, &FitSettings::default());
    let m2 = report.parameter("m2").unwrap();
    assert!(m2.at_bound, "m2 = {} ± {}", m2.value, m2.std_error);
    let m4 = report.parameter("m4").unwrap();
    let t = truth[scara_identify::Parameter::M4.index()].unwrap();
    assert!(
        !(m4.ci95.0 <= t && t <= m4.ci95.1),
        "{:?} holds {t}",
        m4.ci95
    );
    let against = |p: &ParameterEstimate| says(p, "m2 sits on it");
    for name in ["m1", "m4"] {
        let p = report.parameter(name).unwrap();
        let reason = p.reason.as_deref().unwrap_or("");
        assert!(
            !p.determined && against(p) && FlagKind::of_reason(reason).contains(&FlagKind::AtBound),
            "{name}: {reason}"
        );
    }
    // The friction parameters keep what the other rules say of them.
    for name in ["fc1", "fc2", "fs1", "fv1"] {
        assert!(!against(report.parameter(name).unwrap()), "{name}");
    }
    // Where m2 is free, the rule is silent.
    let free = fit("baseline-synth", 0, &rules_only());
    assert!(free.parameters.iter().all(|p| !against(p)));
}

/// The fit of robot 0 of a class, with its log `seconds` long.
fn fit_long(class_name: &str, seconds: f64, settings: &FitSettings) -> FitReport {
    let mut spec = class(class_name);
    spec.logging.duration = seconds;
    let e = generate(&spec, 0, 1).unwrap();
    report_of(&e.log, settings)
}

#[test]
fn on_a_long_log_the_checks_run_on_segments_and_still_tell_model_error() {
    // The 20 s logs counted as long above 2^14 samples: the twin written for four 5 s
    // segments, each half fitted on two (as a 1,000 s log is checked in 16 s segments).
    let settings = FitSettings {
        checks: Some(CheckSettings {
            long_log: Some(LongLog {
                above: 1 << 14,
                segment: 5_000,
            }),
            ..CheckSettings::default()
        }),
        ..FitSettings::default()
    };
    let wrong = fit_long("x-printed-form", 20.0, &settings);
    let checks = wrong.checks.as_ref().unwrap();
    let Some(Ok(twin)) = &checks.twin else {
        panic!("no twin: {:?}", checks.twin)
    };
    assert_eq!(twin.segments, Some(4));
    let Some(Ok(halves)) = &checks.halves else {
        panic!("no halves: {:?}", checks.halves)
    };
    assert_eq!(halves.segments, Some(2));
    assert!(
        checks
            .findings
            .iter()
            .any(|f| f.kind == CheckKind::Residual),
        "{:?}",
        checks.findings
    );
    assert!(checks.scale_factor > 1.0);

    let right = fit_long("baseline-synth", 20.0, &settings);
    let checks = right.checks.as_ref().unwrap();
    assert!(matches!(&checks.twin, Some(Ok(t)) if t.segments == Some(4)));
    assert!(!checks.model_error(), "{:?}", checks.findings);
    assert_eq!(checks.scale_factor, 1.0);
}

#[test]
fn the_offset_option_recovers_a_known_torque_offset() {
    let e = generate(&class("x-offset"), 0, 1).unwrap();
    let settings = FitSettings {
        offset: true,
        checks: None,
        ..FitSettings::default()
    };
    let report = report_of(&e.log, &settings);
    let o = report.offset.unwrap();
    assert!(o.converged, "{o:?}");
    eprintln!("offset {o:?}, true {:?}", e.offset);
    for i in 0..2 {
        let err = o.value[i] - e.offset[i];
        // Within four standard errors, and within a tenth of the offset itself.
        assert!(
            err.abs() <= 4.0 * o.std_error[i] && err.abs() <= 0.1 * e.offset[i].abs(),
            "joint {}: fitted {} ± {}, true {}",
            i + 1,
            o.value[i],
            o.std_error[i],
            e.offset[i]
        );
    }
    // Without the option there is no offset in the report.
    let plain = fit(
        "x-offset",
        0,
        &FitSettings {
            checks: None,
            ..FitSettings::default()
        },
    );
    assert!(plain.offset.is_none());
}

#[test]
fn the_fitted_file_keeps_determined_and_reason() {
    let report = fit("mpd-gentle", 0, &rules_only());
    let flagged: Vec<(&str, String)> = report
        .undetermined()
        .map(|p| (p.name, p.reason.clone().unwrap()))
        .collect();
    assert!(!flagged.is_empty());
    let text = fitted_toml(&fitted_params(&report)).unwrap();
    let back: FittedParams = toml::from_str(&text).unwrap();
    assert_eq!(undetermined(&back), flagged);
    // A determined parameter carries no `determined` key at all.
    let fit = back.fit.as_ref().unwrap();
    let m4 = fit["m4"].as_table().unwrap();
    assert!(m4.get("determined").is_none() && m4.get("reason").is_none());
    assert!(m4.get("ci95").is_some() && m4.get("std_error").is_some());
}

#[test]
fn the_twins_correct_the_methods_own_error_on_the_baseline() {
    // Robot 4 of the baseline: the fit alone puts fs1, fs2 8-11 % low, ωs 15 % high and
    // c 10 % low, many standard errors from the truth, and errs the same way on the log's
    // simulated twins.
    let e = generate(&class("baseline-synth"), 4, 1).unwrap();
    let truth = scara_identify::evaluation::classes::true_values(&e.truth, &e.class.mismatch);
    let report = report_of(&e.log, &FitSettings::default());
    let checks = report.checks.as_ref().unwrap();
    assert!(checks.widened_by_twin);
    for name in ["fs1", "fs2", "ws", "c"] {
        let p = report.parameter(name).unwrap();
        let t = truth[p.parameter.index()].unwrap();
        let raw = p.uncorrected.expect("corrected");
        assert!(
            (p.value - t).abs() < 0.6 * (raw - t).abs(),
            "{name}: corrected {} against the fit's {raw}, true {t}",
            p.value
        );
        assert!(
            p.ci95.0 <= t && t <= p.ci95.1,
            "{name}: {:?} misses {t}",
            p.ci95
        );
    }
    // The fitted file keeps both.
    let text = fitted_toml(&fitted_params(&report)).unwrap();
    let back: FittedParams = toml::from_str(&text).unwrap();
    let fit = back.fit.as_ref().unwrap();
    assert!(fit["fs1"].as_table().unwrap().get("uncorrected").is_some());
    assert_eq!(
        fit["checks"].as_table().unwrap().get("bias_corrected"),
        Some(&toml::Value::Boolean(true))
    );
}

#[test]
fn a_drive_faster_than_its_log_is_taken_into_account() {
    // NRC at 1 kHz logged at 500 Hz: each logged torque acted for one millisecond of its
    // two. Taken as held for the whole sample period, the torque is half a millisecond
    // late against the motion, which reads as viscous friction (fv1 +80 %).
    let e = generate(&class("nrc-fast-500"), 0, 1).unwrap();
    let truth = scara_identify::evaluation::classes::true_values(&e.truth, &e.class.mismatch);
    let fv1 = |drive_period: Option<f64>| -> f64 {
        let settings = FitSettings {
            checks: None,
            drive_period,
            ..FitSettings::default()
        };
        report_of(&e.log, &settings).parameter("fv1").unwrap().value
    };
    let t = truth[scara_identify::Parameter::Fv1.index()].unwrap();
    let held = (fv1(None) - t) / t;
    let driven = (fv1(Some(1e-3)) - t) / t;
    assert!(held > 0.3, "held over the sample period: {held:+.3}");
    assert!(
        driven.abs() < 0.05,
        "held for the drive period: {driven:+.3}"
    );
}

#[test]
fn a_twin_driven_by_a_softer_loop_widens_what_the_loop_leaves_uncertain() {
    // NRC robot 1, logged at 500 Hz: the twin driven as stiff as the paper's PID corrects
    // fs1 for an error the NRC loop did not make (the corrected fs1 is 3.6 standard errors
    // of the correction's noise above the truth). The correction's share for the unknown
    // loop, b1/√3, widens the interval over the truth; the twin driven by a softer loop errs
    // differently, and the difference widens it further.
    let e = generate(&class("nrc-fast-500"), 1, 1).unwrap();
    let truth = scara_identify::evaluation::classes::true_values(&e.truth, &e.class.mismatch);
    let run = |drive_spread| {
        let settings = FitSettings {
            drive_period: Some(1e-3),
            checks: Some(CheckSettings {
                drive_spread,
                ..CheckSettings::default()
            }),
            ..FitSettings::default()
        };
        report_of(&e.log, &settings)
    };
    let t = truth[scara_identify::Parameter::Fs1.index()].unwrap();
    let without = run(None);
    let with = run(Some(TwinDrive::SOFT));
    let (a, b) = (
        without.parameter("fs1").unwrap(),
        with.parameter("fs1").unwrap(),
    );
    // The same estimate, a wider interval; both hold the truth, and without the loop's
    // share of the correction the first would not.
    assert_eq!(a.value, b.value);
    assert!(a.ci95.0 <= t && t <= a.ci95.1, "{:?} misses {t}", a.ci95);
    assert!(b.ci95.0 <= t && t <= b.ci95.1, "{:?} misses {t}", b.ci95);
    let scale = without.checks.as_ref().unwrap().scale_factor;
    let b1 = a.uncorrected.expect("corrected") - a.value;
    let before_share = ((a.std_error / scale).powi(2) - b1 * b1 / 3.0).sqrt() * scale;
    assert!(
        (a.value - t).abs() > 1.96 * before_share,
        "fs1 {} against {t}: within {before_share} × 1.96 without the loop's share",
        a.value
    );
    let Some(Ok(twin)) = &with.checks.as_ref().unwrap().twin else {
        panic!("no twin")
    };
    let k = with
        .parameters
        .iter()
        .position(|p| p.name == "fs1")
        .unwrap();
    let spread = twin.spread(k);
    assert!(
        spread.abs() > 0.5 * a.std_error,
        "spread {spread} against {}",
        a.std_error
    );
    let expected = (a.std_error * a.std_error + spread * spread).sqrt();
    assert!((b.std_error - expected).abs() < 1e-12 * expected);
    // The fitted file names the spread.
    let text = fitted_toml(&fitted_params(&with)).unwrap();
    let back: FittedParams = toml::from_str(&text).unwrap();
    let checks = back.fit.as_ref().unwrap()["checks"].as_table().unwrap();
    assert!(checks.get("drive_spread").unwrap().as_array().is_some());
    // And both drives.
    let gain = |key: &str| checks[key]["gain_scale"].as_float();
    assert_eq!(gain("twin_drive"), Some(TwinDrive::default().gain_scale));
    assert_eq!(gain("third_twin_drive"), Some(TwinDrive::SOFT.gain_scale));
}

#[test]
fn a_residual_that_a_softer_driven_twin_leaves_too_is_not_taken_for_model_error() {
    // pid-soft-gentle robot 1: the plant is the fit's model, but the soft PID lets the arm
    // stick and slip near reversals more than the twin driven as stiff as the paper's PID
    // does, so the log's residual is above that twin's; the third twin, driven by a softer
    // loop, leaves as much. Not model error: a note, the intervals widened and the friction
    // law's shape flagged as before, for the method's error under an unknown loop.
    let e = generate(&class("pid-soft-gentle"), 1, 1).unwrap();
    let report = report_of(&e.log, &FitSettings::default());
    let checks = report.checks.as_ref().unwrap();
    let residual =
        |f: &Vec<scara_identify::checks::Finding>| f.iter().any(|f| f.kind == CheckKind::Residual);
    assert!(!residual(&checks.findings), "{:?}", checks.findings);
    assert!(residual(&checks.notes), "{:?}", checks.notes);
    assert!(checks.scale_factor > 1.0);
    let soft = checks.third_residual_ratio().unwrap();
    let stiff = checks.residual_ratio().unwrap();
    let t = CheckSettings::default().thresholds.residual_ratio;
    assert!(
        (0..2).any(|i| stiff[i] > t && soft[i] <= t),
        "{stiff:?} {soft:?}"
    );
    let loop_words = "within what it leaves on a twin driven by a softer loop";
    for name in ["fv1", "fv2", "ws", "d", "c", "l"] {
        let p = report.parameter(name).unwrap();
        assert!(!p.determined, "{name}");
        assert!(
            !says(p, "model error: the log's residual")
                && !says(p, "model error: with its interval"),
            "{name}: {:?}",
            p.reason
        );
    }
    assert!(report.parameters.iter().any(|p| says(p, loop_words)));
    // The fitted file keeps the note.
    let text = fitted_toml(&fitted_params(&report)).unwrap();
    let back: FittedParams = toml::from_str(&text).unwrap();
    let table = back.fit.as_ref().unwrap()["checks"].as_table().unwrap();
    assert!(!table["notes"].as_array().unwrap().is_empty());
    assert!(table.get("residual_over_third_twin").is_some());

    // Without the third twin, the same residual is a finding of model error.
    let without = report_of(
        &e.log,
        &FitSettings {
            checks: Some(CheckSettings {
                drive_spread: None,
                ..CheckSettings::default()
            }),
            ..FitSettings::default()
        },
    );
    let checks = without.checks.as_ref().unwrap();
    assert!(residual(&checks.findings), "{:?}", checks.findings);
    assert!(checks.notes.is_empty());
}

#[test]
fn a_torque_offset_is_found_from_the_residual_mean_and_not_once_fitted() {
    let e = generate(&class("x-offset"), 3, 1).unwrap();
    let offset_found = |report: &FitReport| {
        let checks = report.checks.as_ref().unwrap();
        checks
            .findings
            .iter()
            .filter(|f| f.kind == CheckKind::Offset)
            .count()
    };
    let plain = report_of(&e.log, &FitSettings::default());
    let checks = plain.checks.as_ref().unwrap();
    // Joint 1's mean is beyond zero and beyond the twin's; joint 2's (6.6 standard errors
    // from zero) is about 3.0 combined standard errors from the twin's, at the threshold.
    assert!(offset_found(&plain) >= 1, "{:?}", checks.findings);
    assert!(checks
        .findings
        .iter()
        .any(|f| f.kind == CheckKind::Offset && f.message.starts_with("joint 1:")));
    for i in 0..2 {
        // The mean has the offset's sign (the friction levels take up part of it).
        assert!(checks.mean[i].0 * e.offset[i] > 0.0, "{:?}", checks.mean);
    }
    assert!(checks
        .findings
        .iter()
        .any(|f| f.message.contains("--offset") && f.message.contains("from the twin's")));
    let fitted = report_of(
        &e.log,
        &FitSettings {
            offset: true,
            ..FitSettings::default()
        },
    );
    assert_eq!(offset_found(&fitted), 0);
}

#[test]
fn the_methods_own_residual_mean_is_not_taken_for_an_offset() {
    // pid-fast robot 1 (no offset): joint 2's residual mean is more than 3 standard errors
    // from zero, and the twin's fit leaves about as much, so it is the method's own.
    let e = generate(&class("pid-fast"), 1, 1).unwrap();
    let report = report_of(&e.log, &FitSettings::default());
    let checks = report.checks.as_ref().unwrap();
    let (m, se) = checks.mean[1];
    assert!((m / se).abs() > 3.0, "{:?}", checks.mean);
    let Some(Ok(twin)) = &checks.twin else {
        panic!("the twin ran")
    };
    let (mt, set) = twin.mean[1];
    assert!(((m - mt) / se.hypot(set)).abs() < 3.0, "{:?}", twin.mean);
    assert!(
        checks.findings.iter().all(|f| f.kind != CheckKind::Offset),
        "{:?}",
        checks.findings
    );
}

#[test]
fn a_refined_fit_is_widened_by_its_own_error_on_a_closed_loop_twin() {
    // baseline-synth robot 2 (PID on the logged reference): the checks' twins are fitted by
    // the separable fit and do not widen the refined intervals; the refinement's own twin,
    // the closed loop run again at the refined values, does, in quadrature.
    let e = generate(&class("baseline-synth"), 2, 1).unwrap();
    let refined = |checks: CheckSettings| FitSettings {
        refine: Some(scara_identify::RefineSettings::default()),
        checks: Some(checks),
        ..FitSettings::default()
    };
    let plain = report_of(
        &e.log,
        &refined(CheckSettings {
            twin: false,
            halves: false,
            ..CheckSettings::default()
        }),
    );
    let checked = report_of(&e.log, &refined(CheckSettings::default()));
    let found = checked.checks.as_ref().unwrap();
    assert!(found.own_twin.is_some() && plain.checks.as_ref().unwrap().own_twin.is_none());
    let own = match found.own_twin.as_ref().unwrap() {
        Ok(o) => o,
        Err(why) => panic!("no own twin: {why}"),
    };
    assert_eq!(own.method, "closed-loop refinement");
    // The refined loop reproduces this log as it reproduces its twin.
    let ratio = own.residual_ratio.expect("a closed-loop ratio");
    assert!((0.5..1.5).contains(&ratio), "ratio {ratio}");
    // Before the own twin, the difference from the corrected separable fit.
    let difference = found.separable_difference.as_ref().expect("a difference");
    let mut wider = 0;
    for (((a, b), err), d) in plain
        .parameters
        .iter()
        .zip(&checked.parameters)
        .zip(&own.error)
        .zip(difference)
    {
        assert_eq!(a.value, b.value, "{}", a.name);
        assert!(err.is_finite() && d.is_finite(), "{}: {err}, {d}", a.name);
        let expected = (a.std_error * found.scale_factor).hypot(*d).hypot(*err);
        assert!(
            (b.std_error - expected).abs() <= 1e-12 * expected,
            "{}: {} against {expected}",
            a.name,
            b.std_error
        );
        if b.std_error > 1.2 * a.std_error {
            wider += 1;
        }
    }
    assert!(wider >= 3, "{wider} intervals widened by more than 20 %");
    // The fitted file keeps the own twin's error.
    let text = fitted_toml(&fitted_params(&checked)).unwrap();
    let back: FittedParams = toml::from_str(&text).unwrap();
    let checks = back.fit.as_ref().unwrap()["checks"].as_table().unwrap();
    assert_eq!(
        checks["own_twin_method"].as_str(),
        Some("closed-loop refinement")
    );
    assert_eq!(
        checks["own_twin_error"].as_array().map(Vec::len),
        Some(own.error.len())
    );
}

#[test]
fn a_refinement_that_parts_from_the_separable_fit_is_widened_by_the_difference() {
    // pid-fast robot 7: the closed-loop refinement stops at its iteration limit with ωs,
    // d and c tens of their refinement's standard errors from the truth, on a log its
    // loop reproduces about as well as its own twin (so neither the own twin nor the
    // residual check widens them enough). The separable fit, corrected by its error on
    // the twin, parts from it there; the difference widens the refined intervals to hold
    // the truth.
    let c = class("pid-fast");
    let e = generate(&c, 7, 1).unwrap();
    let settings = refined_as_logged(&c);
    let report = report_of(&e.log, &settings);
    let found = report.checks.as_ref().unwrap();
    let difference = found.separable_difference.as_ref().expect("a difference");
    let truth = scara_identify::evaluation::true_values(&e.truth, &c.mismatch);
    for name in ["ws", "d", "c"] {
        let k = scara_identify::PARAM_NAMES
            .iter()
            .position(|n| *n == name)
            .unwrap();
        let p = report.parameter(name).unwrap();
        let t = truth[k].unwrap();
        // Far off in the refinement's own statistics, held by the widened interval.
        assert!(
            (p.value - t).abs() > 10.0 * p.statistical_error,
            "{name}: {} against {t}",
            p.value
        );
        assert!(p.std_error >= difference[k].abs(), "{name}");
        assert!(p.determined, "{name}: {:?}", p.reason);
        assert!(
            p.ci95.0 <= t && t <= p.ci95.1,
            "{name}: {:?} against {t}",
            p.ci95
        );
    }
    let text = fitted_toml(&fitted_params(&report)).unwrap();
    let back: FittedParams = toml::from_str(&text).unwrap();
    let checks = back.fit.as_ref().unwrap()["checks"].as_table().unwrap();
    assert_eq!(
        checks["separable_difference"].as_array().map(Vec::len),
        Some(difference.len())
    );
    // The refined values are not the bias-corrected ones: the second twin corrects the
    // separable start only, and the file does not say otherwise.
    assert!(matches!(found.twin, Some(Ok(ref t)) if matches!(t.correction, Some(Ok(_)))));
    assert!(!checks.contains_key("bias_corrected"));
}

/// The refined law's shape `names` on pid-soft-gentle robot 6 of `seed` is flagged for
/// the corner the refinement started in, and at least `misses` of their intervals miss the
/// truth (so that without the flags they would be promises broken).
fn assert_started_in_a_corner(seed: u64, names: &[&str], misses: usize) {
    let c = class("pid-soft-gentle");
    let e = generate(&c, 6, seed).unwrap();
    let report = report_of(&e.log, &refined_as_logged(&c));
    let truth = scara_identify::evaluation::true_values(&e.truth, &c.mismatch);
    let mut outside = 0;
    for name in names {
        let p = report.parameter(name).unwrap();
        assert!(
            !p.determined && says(p, "the refinement started in that corner"),
            "seed {seed}, {name}: {:?}",
            p.reason
        );
        let k = scara_identify::PARAM_NAMES
            .iter()
            .position(|n| n == name)
            .unwrap();
        let t = truth[k].unwrap();
        if !(p.ci95.0 <= t && t <= p.ci95.1) {
            outside += 1;
        }
    }
    assert!(
        outside >= misses,
        "seed {seed}: {outside} of {} intervals miss the truth",
        names.len()
    );
}

#[test]
fn a_refinement_started_in_a_corner_of_the_friction_law_is_flagged_with_it() {
    // pid-soft-gentle robot 6 of seed 5: the separable fit, corrected by its error on the
    // twin, has a friction level on its bound; the refinement starts there, stays just off
    // the bound and agrees with it on a law far from the truth (fv2 some 70 times it), so
    // the disagreement does not widen its intervals enough. The law's shape is flagged.
    assert_started_in_a_corner(5, &["fv2", "ws", "d", "c"], 3);
}

#[test]
fn the_corner_is_found_where_only_the_second_twin_puts_the_separable_fit_in_it() {
    // pid-soft-gentle robot 6 of seed 7: the separable fit less its error on the first
    // twin is off every bound, but the bias correction (the second twin, written nearer
    // the truth) puts the Stribeck levels on fs ≥ fc, as the separable fit's own checks
    // find. The refinement starts from the uncorrected fit and agrees with it on ωs, d
    // and c many standard errors from the truth; only the corrected estimate shows the
    // corner.
    assert_started_in_a_corner(7, &["fs1", "ws", "d", "c"], 3);
}

#[test]
fn a_refined_fit_that_does_not_reproduce_its_log_is_found_out() {
    // baseline-synth robot 5: the closed-loop refinement stops at fs2 27 standard errors off
    // the truth, leaving about four times its own twin's torque error on joint 2. The
    // refinement's residual check finds it: every interval widened by the ratio, every
    // parameter flagged. The separable fit's checks find no model error on this log of the
    // model, so it is said as a note on the refinement's loop, and the flags are for method
    // error.
    let c = class("baseline-synth");
    let e = generate(&c, 5, 1).unwrap();
    let settings = refined_as_logged(&c);
    let report = report_of(&e.log, &settings);
    let found = report.checks.as_ref().unwrap();
    let Some(Ok(own)) = &found.own_twin else {
        panic!("no own twin")
    };
    let ratio = own.residual_ratio.unwrap();
    assert!(ratio > 2.0, "ratio {ratio}");
    assert!(found.notes.iter().any(|f| f.kind == CheckKind::Residual
        && f.message.contains("own twin's output error")
        && f.message.contains("may not be the one that wrote it")));
    assert!(!found.model_error(), "{:?}", found.findings);
    assert!(report
        .parameters
        .iter()
        .all(|p| !p.determined && says(p, "does not reproduce it") && says(p, "method error")));
}

#[test]
fn a_half_is_fitted_from_the_estimate_and_agrees_with_the_other_on_a_law_it_fits() {
    // nrc-p2p-coarse robot 5: searched from its own starts, the second half of this
    // point-to-point log found a collapsed law (ωs 7e-5 rad/s, fs1 7.8 N·m against 0.48),
    // and the halves "disagreed" on fs1, fs2 and ωs by 7 to 11 standard errors: a finding
    // of model error on a log of the model. Fitted from the log's estimate, both halves
    // stay on the law the fit found, and agree.
    let report = fit("nrc-p2p-coarse", 5, &FitSettings::default());
    let checks = report.checks.as_ref().unwrap();
    let Some(Ok(halves)) = &checks.halves else {
        panic!("no halves: {:?}", checks.halves)
    };
    for name in ["fs1", "fs2", "ws"] {
        let k = scara_identify::PARAM_NAMES
            .iter()
            .position(|n| *n == name)
            .unwrap();
        assert!(halves.z[k].abs() < 3.0, "{name}: z = {}", halves.z[k]);
        let (first, second) = (halves.first[k].0, halves.second[k].0);
        assert!(
            second < 2.0 * first && first < 2.0 * second,
            "{name}: {first} against {second}"
        );
    }
    assert!(
        !checks.findings.iter().any(|f| f.kind == CheckKind::Halves),
        "{:?}",
        checks.findings
    );
}

#[test]
fn a_refinements_residual_is_checked_as_the_separable_fits_it_started_from() {
    // pid-fast robot 0 (seed 1): the closed-loop refinement's values leave more of the
    // filtered-torque residual than the separable fit, which minimises it, leaves on the
    // twin; compared with that floor they read as model error on a log of the model. The
    // residual checks take the separable start's residual instead, as the separable fit on
    // the same log would: no finding, and the same figures.
    let c = class("pid-fast");
    let e = generate(&c, 0, 1).unwrap();
    let refined = report_of(&e.log, &refined_as_logged(&c));
    let separable = report_of(
        &e.log,
        &FitSettings {
            refine: None,
            ..refined_as_logged(&c)
        },
    );
    let found = refined.checks.as_ref().unwrap();
    let alone = separable.checks.as_ref().unwrap();
    assert!(found.residual_of_separable && !alone.residual_of_separable);
    assert_eq!(found.rms, separable.rms);
    assert_eq!(found.rms, alone.rms);
    assert_eq!(found.mean, alone.mean);
    let Some(Ok(twin)) = &found.twin else {
        panic!("no twin")
    };
    // The refined values' own residual is well above the twin's floor ...
    let threshold = CheckSettings::default().thresholds.residual_ratio;
    assert!(
        (0..2).any(|i| refined.rms[i] > threshold * twin.rms[i]),
        "refined {:?} against the twin's {:?}",
        refined.rms,
        twin.rms
    );
    // ... and is not taken for model error, which neither fit finds here.
    assert!(!alone.model_error(), "{:?}", alone.findings);
    assert!(!found.model_error(), "{:?}", found.findings);
}
