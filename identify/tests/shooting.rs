//! End-to-end checks of the multiple-shooting refinement on logs of the evaluation
//! matrix's independent plant: it runs where the closed-loop refinement cannot (no
//! reference columns, a controller other than PID), it recovers the robot, and its
//! intervals mean what they say.

use scara_identify::evaluation::{generate, standard_classes, true_values, ClassSpec};
use scara_identify::{
    identify, refine, refine_by_shooting, FitSettings, RefineSettings, ShootingSettings,
    PARAM_NAMES,
};
use scara_models::RobotParams;

/// `nrc-fast-500` logged at the drive's 1 kHz, `duration` seconds: the NRC controller,
/// fast Fourier excitation, 2^14 counts per revolution, 0.02 N·m torque noise, no
/// reference columns.
fn nrc_fast_1k(duration: f64) -> ClassSpec {
    let mut c = standard_classes()
        .into_iter()
        .find(|c| c.name == "nrc-fast-500")
        .expect("a standard class");
    c.logging.rate = 1000.0;
    c.logging.duration = duration;
    c
}

/// The separable fit and its shooting refinement of one log of `class`; the truth
/// alongside.
fn shoot(
    class: &ClassSpec,
    robot: usize,
    seed: u64,
) -> (
    scara_identify::FitReport,
    scara_identify::FitReport,
    [f64; 13],
) {
    let e = generate(class, robot, seed).unwrap();
    assert!(e.log.reference.is_none());
    let truth = true_values(&e.truth, &class.mismatch).map(|t| t.expect("no mismatch"));
    // The start as `scara identify --refine` has it: the separable fit before the checks
    // (which run after the refinement, on its result).
    let fit = FitSettings {
        checks: None,
        ..FitSettings::default()
    };
    let logs = std::slice::from_ref(&e.log);
    let robot_params = RobotParams::default();
    let separable = identify(logs, None, &robot_params, &fit, &|_, _| {})
        .unwrap()
        .report;
    let settings = ShootingSettings {
        control_period: Some(class.timing().control_period),
        ..ShootingSettings::default()
    };
    let shot =
        refine_by_shooting(logs, &robot_params, &separable, &settings, &fit, &|_, _| {}).unwrap();
    (separable, shot, truth)
}

fn relative_errors(report: &scara_identify::FitReport, truth: &[f64; 13]) -> [f64; 13] {
    let v = report.estimate.values();
    std::array::from_fn(|k| ((v[k] - truth[k]) / truth[k]).abs())
}

#[test]
fn shooting_recovers_an_nrc_robot_that_the_closed_loop_cannot_refine() {
    let class = nrc_fast_1k(10.0);
    let e = generate(&class, 1, 1).unwrap();
    // The closed loop needs the reference columns; this log has none.
    let closed = refine(
        std::slice::from_ref(&e.log),
        &RobotParams::default(),
        &identify(
            std::slice::from_ref(&e.log),
            None,
            &RobotParams::default(),
            &FitSettings::default(),
            &|_, _| {},
        )
        .unwrap()
        .report,
        &RefineSettings::default(),
        &|_, _| {},
    );
    assert!(closed.is_err());

    let (separable, shot, truth) = shoot(&class, 1, 1);
    let (before, after) = (
        relative_errors(&separable, &truth),
        relative_errors(&shot, &truth),
    );
    for k in 0..13 {
        eprintln!(
            "{:4} separable {:6.2} %  shooting {:6.2} %  se {:6.2} %",
            PARAM_NAMES[k],
            100.0 * before[k],
            100.0 * after[k],
            100.0 * shot.parameters[k].std_error / truth[k]
        );
    }
    let info = shot.shooting.as_ref().unwrap();
    assert_eq!(info.status, shot.status);
    assert!(info.windows >= 26 && info.rounds >= 1);
    assert!(shot.estimate.values().iter().all(|v| v.is_finite()));
    // Bounds for this log (robot 1, seed 1), about twice what the run showed (m4 0.6 %,
    // fc 0.8 %, fs 3.6 %, m2 5.1 %, ωs, d, c 3.1 %): the masses and the Coulomb and static
    // levels are recovered from the torques and angles alone. On robots 2–4 of the same
    // class fs reaches 8.5–9.9 % and ωs, d, c go astray on robot 3 (see the next test).
    let bound = |names: &[&str], limit: f64| {
        for n in names {
            let k = PARAM_NAMES.iter().position(|p| p == n).unwrap();
            assert!(
                after[k] <= limit,
                "{n}: {:.2} % > {:.0} %",
                100.0 * after[k],
                100.0 * limit
            );
        }
    };
    bound(&["m4"], 0.02);
    bound(&["fc1", "fc2", "fs1", "fs2"], 0.06);
    bound(&["m2", "ws", "d", "c"], 0.10);
    // Every estimate within three of its standard errors of the truth.
    for (k, p) in shot.parameters.iter().enumerate() {
        assert!(p.std_error.is_finite() && p.std_error > 0.0);
        let z = (p.value - truth[k]) / p.std_error;
        assert!(z.abs() <= 3.0, "{}: z = {z:.2}", PARAM_NAMES[k]);
    }
}

/// The intervals on three more robots of the same class (about a minute in release).
#[test]
fn shooting_intervals_contain_the_truth_on_other_robots() {
    let class = nrc_fast_1k(10.0);
    let (mut inside, mut pairs) = (0, 0);
    for robot in [2, 3, 4] {
        let (_, shot, truth) = shoot(&class, robot, 1);
        let mut line = format!("robot {robot} ({}):", shot.status.name());
        for (k, p) in shot.parameters.iter().enumerate() {
            let z = (p.value - truth[k]) / p.std_error;
            line += &format!(" {} {:+.2}", PARAM_NAMES[k], z);
            pairs += 1;
            if z.abs() <= 1.96 {
                inside += 1;
            }
        }
        eprintln!("{line}");
        let e = relative_errors(&shot, &truth);
        eprintln!("  errors %: {:?}", e.map(|x| (1000.0 * x).round() / 10.0));
    }
    eprintln!("coverage {inside}/{pairs}");
    // Measured: 31 of 39 (robot 3's ωs, d, c run along the ridge where only ωs·(d + c)
    // is fixed, ωs with z = −82). A 95 % interval would miss about 2 of 39; this fails if
    // more than 9 miss.
    assert!(
        inside >= 30,
        "{inside} of {pairs} intervals contain the truth"
    );
}

#[test]
fn shooting_with_its_checks_is_widened_by_its_own_twin() {
    // As `scara identify --refine` runs it on a log without reference columns: the checks
    // after the shooting fit, and one more twin of the log fitted by shooting, whose error
    // widens each interval in quadrature.
    let class = nrc_fast_1k(10.0);
    let e = generate(&class, 2, 1).unwrap();
    let settings = FitSettings {
        shooting: Some(ShootingSettings {
            control_period: Some(class.timing().control_period),
            ..ShootingSettings::default()
        }),
        ..FitSettings::default()
    };
    let report = identify(
        std::slice::from_ref(&e.log),
        None,
        &RobotParams::default(),
        &settings,
        &|_, _| {},
    )
    .unwrap()
    .report;
    assert!(report.shooting.is_some());
    let checks = report.checks.as_ref().expect("checked");
    let own = match checks.own_twin.as_ref().expect("an own twin") {
        Ok(o) => o,
        Err(why) => panic!("no own twin: {why}"),
    };
    assert_eq!(own.method, "multiple shooting");
    for (p, err) in report.parameters.iter().zip(&own.error) {
        assert!(err.is_finite(), "{}: {err}", p.name);
        // Never narrower than the twin's error.
        assert!(p.std_error >= err.abs() * (1.0 - 1e-12), "{}", p.name);
    }
    assert!(own.error.iter().any(|e| *e != 0.0));
}
