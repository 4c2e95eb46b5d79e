//! The evaluation harness works: the second plant agrees with the model crate's, the
//! logs have their class's rate, resolution, noise, columns and mismatch, the metrics
//! compute as defined, and a small matrix runs end to end. (Whether the fit meets the
//! issue's targets is what the matrix reports, not what this asserts.)

use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scara_identify::evaluation::classes::{log_name, CONTROL_PERIOD};
use scara_identify::evaluation::metrics::{covers, verdict, Statistic, TARGETS};
use scara_identify::evaluation::plant::{
    plant_state, run_closed_loop, AccelerationSign, LoopTiming, VelocitySign,
};
use scara_identify::evaluation::trajectories::PointToPoint;
use scara_identify::evaluation::{
    generate, generate_with_noise, noise_floor, quantile, render, run_matrix, standard_classes,
    summarise, ClassSpec, EvaluationPlant, FitOutcome, LogOutcome, LuGre, MatrixSettings, Method,
    Mismatch, PlantFriction,
};
use scara_identify::{FitSettings, ParameterEstimate, PARAM_NAMES};
use scara_models::plant::{filtered_accelerations, velocities};
use scara_models::{
    simulate, state, ControlLaw, ControlLawKind, FrictionParams, GaussianForm, MassUncertainty,
    NominalModel, Plant, Reference, RobotParams, SignFunction, StepSettings,
};

/// A robot with every mass and friction value drawn at random (friction values 0–2 times
/// the paper's), and the paper's geometry.
fn random_robot(rng: &mut ChaCha8Rng, form: GaussianForm) -> RobotParams {
    let mut f = |v: f64| v * rng.random_range(0.3..2.0);
    let p = FrictionParams::default();
    let fc1 = f(p.fc1);
    let fc2 = f(p.fc2);
    RobotParams {
        m1: f(0.5),
        m2: f(0.5),
        m4: f(3.0),
        friction: FrictionParams {
            fc1,
            fc2,
            fs1: fc1 + f(0.08),
            fs2: fc2 + f(0.16),
            fv1: f(p.fv1),
            fv2: f(p.fv2),
            ws: f(p.ws),
            d: f(p.d),
            c: f(p.c),
            l: f(p.l),
            gaussian: form,
        },
        ..RobotParams::default()
    }
}

#[test]
fn the_second_plant_agrees_with_the_model_crate_at_random_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst: f64 = 0.0;
    for k in 0..20_000 {
        let form = GaussianForm::ALL[k % 2];
        let exact = k % 4 >= 2;
        let robot = random_robot(&mut rng, form);
        let (sign, velocity_sign, acceleration_sign) = if exact {
            (
                SignFunction::Exact,
                VelocitySign::Exact,
                AccelerationSign::Exact,
            )
        } else {
            (
                SignFunction::default(),
                VelocitySign::Tanh { epsilon: 1e-3 },
                AccelerationSign::Ramp { half_width: 0.5 },
            )
        };
        let reference = Plant {
            robot,
            sign,
            uncertainty: MassUncertainty::NONE,
            ..Plant::default()
        };
        let ours = EvaluationPlant::new(
            robot,
            PlantFriction::StribeckGaussian {
                form,
                velocity_sign,
                acceleration_sign,
            },
        );
        // Velocities and accelerations at every scale, many of them near reversals where
        // the signs and the Gaussian term act; exactly zero now and then.
        let scale = [1e-4, 3e-3, 0.05, 2.0][k % 4];
        let mut v = || {
            if rng.random_bool(0.05) {
                0.0
            } else {
                rng.random_range(-scale..scale)
            }
        };
        let (v1, v2) = (v(), v());
        let ascale = [0.05, 0.6, 5.0][k % 3];
        let (a1, a2) = (
            rng.random_range(-ascale..ascale),
            rng.random_range(-ascale..ascale),
        );
        let q = Vector2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
        let tau = Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        let x6 = scara_models::State::from([q[0], q[1], v1, v2, a1, a2]);
        let mut x8 = plant_state(q, Vector2::new(v1, v2));
        x8[4] = a1;
        x8[5] = a2;
        let expected = reference.derivative(0.0, &x6, &tau);
        let got = ours.derivative(&x8, &tau);
        for j in 0..6 {
            // Relative to the size of the terms that make up the component: the inertial
            // accelerations of the torque alone are of order |τ|/λ_min(M) ~ 10 rad/s².
            let size = expected[j].abs().max(1.0);
            let err = (got[j] - expected[j]).abs() / size;
            worst = worst.max(err);
            assert!(
                err < 1e-12,
                "component {j} at q {q:?} v ({v1}, {v2}) a ({a1}, {a2}) τ {tau:?} {form:?} \
                 exact {exact}: {} vs {}",
                got[j],
                expected[j]
            );
        }
        assert_eq!(got[6], 0.0);
        assert_eq!(got[7], 0.0);
    }
    eprintln!("largest relative difference {worst:e}");
}

#[test]
fn the_mass_matrix_from_the_jacobians_is_model_md_s() {
    // M and C of MODEL.md section 1 from a, b, δ, against the plant's Jacobian route.
    let p = RobotParams::default();
    let plant = EvaluationPlant::new(p, PlantFriction::MODEL_DEFAULT);
    let a = p.i1
        + p.i2
        + p.m1 * p.c1 * p.c1
        + p.m3 * p.l3 * p.l3
        + (p.m2 + p.m4) * p.l1 * p.l1
        + p.m2 * p.c2 * p.c2
        + p.m4 * p.l2 * p.l2;
    let b = p.l1 * (p.m2 * p.c2 + p.m4 * p.l2);
    let delta = p.i2 + p.m2 * p.c2 * p.c2 + p.m4 * p.l2 * p.l2;
    for (q1, q2, v1, v2) in [(0.3, 1.1, 0.7, -0.4), (-2.0, -0.5, 1.5, 2.5)] {
        let (m, dm) = plant.inertia(&Vector2::new(q1, q2));
        let (s2, c2): (f64, f64) = f64::sin_cos(q2);
        let expected_m =
            nalgebra::Matrix2::new(a + 2.0 * b * c2, delta + b * c2, delta + b * c2, delta);
        assert!((m - expected_m).amax() < 1e-14, "{m} vs {expected_m}");
        let h = b * s2;
        let expected_c = nalgebra::Matrix2::new(-h * v2, -h * (v1 + v2), h * v1, 0.0);
        let c = EvaluationPlant::coriolis(&dm, &Vector2::new(v1, v2));
        assert!((c - expected_c).amax() < 1e-14, "{c} vs {expected_c}");
    }
}

#[test]
fn a_closed_loop_run_matches_the_model_crate_s_simulation() {
    // The paper's PID for 3 s through several reversals: the same controller, hold and RK4
    // step, so only rounding differs. Cases: the odd form from rest on a Fourier
    // excitation, and both forms on the paper's sinusoid with the arm already moving.
    // (Not the printed form from rest: there the even term pushes a joint at rest by
    // fc·l and the loop chatters chaotically; the model crate itself turns a 1e-15 rad
    // change of the start into 4e-4 rad/s² within 40 ms, so no two implementations can
    // agree to rounding there.)
    let fourier = scara_identify::standard_excitation(0);
    let sine = scara_models::Sinusoid::default();
    let at_rest = (Vector2::zeros(), Vector2::zeros());
    let moving = (
        Vector2::new(0.1, 0.1),
        Vector2::repeat(std::f64::consts::FRAC_PI_6),
    );
    let cases: [(GaussianForm, &dyn Reference, _); 3] = [
        (GaussianForm::Odd, &fourier, at_rest),
        (GaussianForm::Odd, &sine, moving),
        (GaussianForm::Printed, &sine, moving),
    ];
    for (form, reference, (q0, dq0)) in cases {
        let robot = RobotParams {
            friction: FrictionParams {
                gaussian: form,
                ..scara_identify::demo_truth().friction
            },
            ..scara_identify::demo_truth()
        };
        let model = Plant {
            robot,
            uncertainty: MassUncertainty::NONE,
            ..Plant::default()
        };
        let mut pid = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
        let run = simulate(
            &model,
            &mut pid,
            reference,
            StepSettings::default(),
            state(q0, dq0),
            3.0,
        )
        .unwrap();
        let ours = EvaluationPlant::new(
            robot,
            PlantFriction::StribeckGaussian {
                form,
                velocity_sign: VelocitySign::Tanh { epsilon: 1e-3 },
                acceleration_sign: AccelerationSign::Ramp { half_width: 0.5 },
            },
        );
        let mut pid = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
        let samples = run_closed_loop(
            &ours,
            &mut pid,
            reference,
            None,
            LoopTiming {
                control_period: 1e-3,
                log_period: 1e-3,
                step: 1e-4,
            },
            plant_state(q0, dq0),
            3.0,
        )
        .unwrap();
        assert_eq!(samples.len(), run.samples.len());
        let mut worst: f64 = 0.0;
        for (a, b) in samples.iter().zip(&run.samples) {
            assert!((a.t - b.t).abs() < 1e-12);
            for i in 0..2 {
                worst = worst.max((a.x[i] - b.x[i]).abs());
                worst = worst.max(1e-3 * (a.x[2 + i] - velocities(&b.x)[i]).abs());
                worst = worst.max(1e-3 * (a.x[4 + i] - filtered_accelerations(&b.x)[i]).abs());
                worst = worst.max(1e-3 * (a.tau[i] - b.tau[i]).abs());
            }
        }
        assert!(worst < 1e-10, "{form:?}: largest difference {worst:e}");
    }
}

#[test]
fn lugre_slides_on_the_stribeck_curve() {
    // At a constant velocity the bristle settles and F = g(v) sgn(v) + fv v.
    let robot = scara_identify::demo_truth();
    let plant = EvaluationPlant::new(robot, PlantFriction::LuGre(LuGre::default()));
    let f = &robot.friction;
    for v in [-1.0, -0.05, 0.01, 0.04, 0.3] {
        let mut x = plant_state(Vector2::zeros(), Vector2::new(v, -0.7 * v));
        // Integrate the bristles only (velocity held): ż = v − σ0 |v| z / g, by Euler
        // steps of a tenth of the slower joint's time constant g/(σ0 |v|) (Euler has the
        // same fixed point), over 200 time constants.
        let dt = 0.1 * f.fc1.min(f.fc2) / (2000.0 * v.abs());
        for _ in 0..2000 {
            let (_, zdot) = plant.friction(&x);
            x[6] += dt * zdot[0];
            x[7] += dt * zdot[1];
        }
        let (force, zdot) = plant.friction(&x);
        assert!(
            zdot.amax() < 1e-9 * v.abs().max(1.0),
            "not settled at v {v}"
        );
        for (i, (vi, fc, fs, fv)) in [(v, f.fc1, f.fs1, f.fv1), (-0.7 * v, f.fc2, f.fs2, f.fv2)]
            .into_iter()
            .enumerate()
        {
            let stribeck = (fc + (fs - fc) * (-(vi / f.ws).powi(2)).exp()) * vi.signum() + fv * vi;
            assert!(
                (force[i] - stribeck).abs() < 1e-9,
                "joint {} at v {vi}: {} vs {stribeck}",
                i + 1,
                force[i]
            );
        }
    }
}

#[test]
fn halving_the_lugre_step_changes_the_log_by_integration_error_only() {
    let robot = scara_identify::demo_truth();
    let plant = EvaluationPlant::new(robot, PlantFriction::LuGre(LuGre::default()));
    let reference = scara_identify::standard_excitation(1);
    let run = |step: f64| {
        let mut pid = ControlLaw::paper(ControlLawKind::Pid, NominalModel::default());
        run_closed_loop(
            &plant,
            &mut pid,
            &reference,
            None,
            LoopTiming {
                control_period: 1e-3,
                log_period: 1e-3,
                step,
            },
            plant_state(Vector2::zeros(), Vector2::zeros()),
            3.0,
        )
        .unwrap()
    };
    let (coarse, fine) = (run(2.5e-5), run(1.25e-5));
    let worst = coarse
        .iter()
        .zip(&fine)
        .map(|(a, b)| (a.x[0] - b.x[0]).abs().max((a.x[1] - b.x[1]).abs()))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-7,
        "halving the step moved the angles by {worst:e} rad"
    );
}

#[test]
fn point_to_point_moves_are_smooth_and_dwell_at_rest() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = PointToPoint::random(&mut rng, [1.2, 1.5], 1.2, 6.0, 0.6, (0.4, 1.0), 30.0).unwrap();
    assert!(p.moves.len() >= 10);
    for w in p.moves.windows(2) {
        let dwell = w[1].start - w[0].end;
        assert!(
            (0.4 - 1e-12..=1.0 + 1e-12).contains(&dwell),
            "dwell {dwell}"
        );
        assert_eq!(w[0].to, w[1].from);
        let mid = p.sample(0.5 * (w[0].end + w[1].start));
        assert_eq!(mid.dq, Vector2::zeros());
        assert_eq!(mid.q, w[0].to);
    }
    let mut peak = (0.0_f64, 0.0_f64);
    for k in 0..30_000 {
        let t = k as f64 * 1e-3;
        let (a, b) = (p.sample(t), p.sample(t + 1e-6));
        // Continuous in position and velocity across every joint of segments.
        assert!(
            (a.q - b.q).amax() < 1e-5 && (a.dq - b.dq).amax() < 1e-4,
            "t {t}"
        );
        assert!(a.q[0].abs() <= 1.2 + 1e-12 && a.q[1].abs() <= 1.5 + 1e-12);
        peak = (peak.0.max(a.dq.amax()), peak.1.max(a.ddq.amax()));
        // Velocity is the derivative of the position.
        let fd = (b.q - a.q) / 1e-6;
        assert!((fd - a.dq).amax() < 1e-4 * (1.0 + a.dq.amax()), "t {t}");
    }
    assert!(peak.0 <= 1.2 + 1e-9 && peak.1 <= 6.0 + 1e-6, "{peak:?}");
}

fn class(name: &str) -> ClassSpec {
    *standard_classes()
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no class {name}"))
}

/// A shortened copy of a standard class, for quick tests.
fn short(name: &str, duration: f64) -> ClassSpec {
    let mut c = class(name);
    c.logging.duration = duration;
    c
}

#[test]
fn logs_have_their_class_s_rate_counts_noise_and_columns() {
    for name in [
        "pid-p2p-5k",
        "nrc-fast-500",
        "nrc-p2p-coarse",
        "x-delay",
        "x-offset",
    ] {
        let c = short(name, 6.0);
        let e = generate(&c, 2, 9).unwrap();
        let twin = generate_with_noise(&c, 2, 9, 0.0).unwrap();
        let log = &e.log;
        assert_eq!(log.file, log_name(&c, 2));
        assert!((1.0 / log.sample_period() - c.logging.rate).abs() < 1e-6 * c.logging.rate);
        assert_eq!(log.len(), (6.0 * c.logging.rate).round() as usize + 1);
        assert_eq!(
            log.reference.is_some(),
            c.logging.reference_columns,
            "{name}"
        );
        assert!(log.dq.is_none());
        // Angles on the encoder's grid (to the CSV's 13 significant digits).
        let step = std::f64::consts::TAU / c.logging.counts() as f64;
        for q in log.q.iter().flatten() {
            let k = q / step;
            assert!(
                (k - k.round()).abs() < 1e-6 * k.abs().max(1.0),
                "{name}: {q}"
            );
        }
        // The noise is in the torques only: the twin's angles are the same, the torques
        // differ by white noise of the class's σ.
        assert_eq!(twin.log.q, log.q);
        for i in 0..2 {
            let d: Vec<f64> = log.tau[i]
                .iter()
                .zip(&twin.log.tau[i])
                .map(|(a, b)| a - b)
                .collect();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
            let sigma = c.logging.torque_noise;
            assert!(
                (sd - sigma).abs() < 0.05 * sigma && mean.abs() < 0.05 * sigma,
                "{name} joint {}: sd {sd}, mean {mean}, σ {sigma}",
                i + 1
            );
            let lag1 = d.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (d.len() as f64 * sd * sd);
            assert!(
                lag1.abs() < 0.05,
                "{name}: noise is white, lag-1 correlation {lag1}"
            );
        }
        // Reproducible from the seed; another robot gives another log.
        assert_eq!(generate(&c, 2, 9).unwrap().log, e.log);
        assert_ne!(generate(&c, 3, 9).unwrap().log.tau, e.log.tau);
    }
}

#[test]
fn the_torque_mismatches_are_in_the_log() {
    // Delay: the torque logged with angle k is the noise-free twin's without the delay at
    // k − 1; offset: the logged torque is the applied one plus the offset.
    let delayed = short("x-delay", 4.0);
    let mut on_time = delayed;
    on_time.mismatch = Mismatch::None;
    let late = generate_with_noise(&delayed, 0, 5, 0.0).unwrap().log;
    let prompt = generate_with_noise(&on_time, 0, 5, 0.0).unwrap().log;
    assert_eq!(late.q, prompt.q);
    for i in 0..2 {
        for k in 1..late.len() {
            assert!((late.tau[i][k] - prompt.tau[i][k - 1]).abs() < 1e-12);
        }
    }
    let offset = short("x-offset", 4.0);
    let mut plain = offset;
    plain.mismatch = Mismatch::None;
    let e = generate_with_noise(&offset, 1, 5, 0.0).unwrap();
    let base = generate_with_noise(&plain, 1, 5, 0.0).unwrap().log;
    for i in 0..2 {
        let b = e.offset[i];
        assert!((0.02..=0.05).contains(&b.abs()), "offset {b}");
        for k in 0..base.len() {
            assert!((e.log.tau[i][k] - base.tau[i][k] - b).abs() < 1e-9);
        }
    }
}

#[test]
fn the_classes_differ_from_synth_and_cover_the_issue_s_ranges() {
    let classes = standard_classes();
    let clean = classes.iter().filter(|c| c.mismatch.is_none()).count();
    assert!(clean >= 7 && classes.len() - clean == 5);
    let rates: Vec<f64> = classes.iter().map(|c| c.logging.rate).collect();
    assert!(rates.contains(&500.0) && rates.contains(&5000.0));
    let bits: Vec<u32> = classes.iter().map(|c| c.logging.encoder_bits).collect();
    assert!(bits.contains(&12) && bits.contains(&20));
    let noise: Vec<f64> = classes.iter().map(|c| c.logging.torque_noise).collect();
    assert!(noise.contains(&0.001) && noise.contains(&0.05));
    assert!(classes.iter().any(|c| c.logging.reference_columns));
    assert!(classes.iter().any(|c| !c.logging.reference_columns));
    for c in &classes {
        c.validate().unwrap();
        assert!((20.0..=40.0).contains(&c.logging.duration), "{}", c.name);
        // None but the baseline is scara synth's default setup.
        if c.trajectory == scara_identify::evaluation::TrajectorySpec::SynthExcitation {
            assert_eq!(c.name, "baseline-synth");
            continue;
        }
        let synth_like = c.controller == scara_identify::evaluation::ControllerSpec::PidPaper
            && c.logging.rate == 1000.0
            && c.logging.encoder_bits == 17
            && c.logging.torque_noise == 0.005
            && c.trajectory == scara_identify::evaluation::TrajectorySpec::GentleFourier;
        assert!(!synth_like, "{}", c.name);
    }
    assert_eq!(CONTROL_PERIOD, 1e-3);
}

#[test]
fn the_trajectories_have_their_class_s_speed() {
    // Gentle: peak reference velocity 0.25 rad/s; fast: the true motion reaches 10 rad/s².
    let gentle = generate(&short("mpd-gentle", 20.0), 0, 4).unwrap();
    let fast = generate(&short("pid-fast", 20.0), 0, 4).unwrap();
    let peaks = scara_identify::evaluation::trajectories::reference_peaks(&gentle.reference, 20.0);
    assert!(
        peaks[1].amax() <= 0.3 && peaks[1].amin() >= 0.2,
        "{peaks:?}"
    );
    let fast_peaks =
        scara_identify::evaluation::trajectories::reference_peaks(&fast.reference, 20.0);
    assert!(fast_peaks[2].amin() >= 10.0, "{fast_peaks:?}");
    assert!(
        fast.peaks.acceleration.iter().all(|a| *a >= 10.0),
        "{:?}",
        fast.peaks
    );
}

#[test]
fn bad_settings_are_errors_not_panics() {
    let mut c = class("pid-fast");
    c.logging.rate = 3000.0; // 1e-4 s does not divide 1/3000 s
    assert!(generate(&c, 0, 1)
        .unwrap_err()
        .to_string()
        .contains("pid-fast"));
    c.logging.rate = 1000.0;
    c.logging.torque_noise = -1.0;
    assert!(generate(&c, 0, 1).is_err());
    assert!(generate_with_noise(&class("pid-fast"), 0, 1, f64::NAN).is_err());
    for settings in [
        MatrixSettings {
            robots: 0,
            ..MatrixSettings::default()
        },
        MatrixSettings {
            classes: vec![],
            ..MatrixSettings::default()
        },
        MatrixSettings {
            classes: vec![class("pid-fast"), class("pid-fast")],
            ..MatrixSettings::default()
        },
    ] {
        assert!(run_matrix(&settings, &|_| {}).is_err());
    }
    assert!(noise_floor(0.01, 10.0, &FitSettings::default()).is_err());
}

fn estimate(name: &'static str, value: f64, half_width: f64) -> ParameterEstimate {
    let parameter = scara_identify::params::Parameter::ALL
        .into_iter()
        .find(|p| p.spec().name == name)
        .expect("a parameter's name");
    ParameterEstimate {
        ci95: (value - half_width, value + half_width),
        ..ParameterEstimate::new(parameter, value, half_width / 1.96, false)
    }
}

#[test]
fn metrics_compute_as_defined_on_a_hand_made_case() {
    assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), 2.0);
    // Ten values 1..10: position 0.9 × 9 = 8.1 → 9 + 0.1 × (10 − 9).
    let ten: Vec<f64> = (1..=10).map(f64::from).collect();
    assert!((quantile(&ten, 0.9) - 9.1).abs() < 1e-12);
    assert!(quantile(&[], 0.5).is_nan());

    // Four logs; every truth 1.0. Log k estimates 1 + e_k with e = +1 %, −2 %, +2.9 %,
    // −12 %, intervals ±3 %: logs 0, 1 and 2 cover, log 3 does not. Log 4 has no fit.
    let errors = [0.01, -0.02, 0.029, -0.12];
    let mut logs: Vec<LogOutcome> = errors
        .iter()
        .enumerate()
        .map(|(k, e)| LogOutcome {
            robot: k,
            file: format!("r{k}.csv"),
            truth: [Some(1.0); 13],
            fit: Ok(FitOutcome {
                status: if k == 3 {
                    "max-iterations"
                } else {
                    "converged"
                }
                .to_owned(),
                seconds: k as f64,
                parameters: PARAM_NAMES
                    .iter()
                    .map(|n| ParameterEstimate {
                        at_bound: k == 1 && *n == "fv1",
                        ..estimate(n, 1.0 + e, 0.03)
                    })
                    .collect(),
                rms: [0.02, 0.04],
                rms_at_truth: Some([0.01, 0.01]),
                floor: 0.01,
                refine_iterations: None,
                model_error: Some(if k == 3 {
                    vec!["residual".to_owned()]
                } else {
                    Vec::new()
                }),
                twin: None,
                halves_z: None,
            }),
        })
        .collect();
    // One log whose class has no truth for l.
    logs[2].truth[12] = None;
    logs.push(LogOutcome {
        robot: 4,
        file: "r4.csv".to_owned(),
        truth: [Some(1.0); 13],
        fit: Err("log not written: no reversal".to_owned()),
    });
    let s = summarise(&logs);
    assert_eq!(s.logs, 5);
    assert_eq!(s.failures.len(), 1);
    assert_eq!(s.statuses["converged"], 3);
    assert_eq!(s.statuses["max-iterations"], 1);
    let m2 = s.parameter("m2").unwrap();
    // |e| sorted 1, 2, 2.9, 12 %: median 2.45 %, p90 at position 2.7 → 2.9 + 0.7 × 9.1 %.
    assert_eq!(m2.logs, 4);
    assert!((m2.median - 0.0245).abs() < 1e-12 && (m2.p90 - 0.0927).abs() < 1e-12);
    assert_eq!((m2.covered, m2.unflagged), (3, 4));
    let l = s.parameter("l").unwrap();
    assert_eq!((l.logs, l.covered, l.unflagged), (3, 2, 3));
    assert_eq!(s.parameter("fv1").unwrap().at_bound, 1);
    // 12 parameters × 3 of 4 covered, plus l 2 of 3.
    assert_eq!(s.coverage, (12 * 3 + 2, 12 * 4 + 3));
    assert!(s.flags.is_empty());
    assert_eq!(s.flagged, (0, 12 * 4 + 3));
    // Log 3 (of the four fitted) had model error found.
    assert_eq!(s.model_error, (1, 4));
    assert_eq!(s.model_error_kinds["residual"], 1);
    assert_eq!(s.seconds, (1.5, 3.0));
    assert_eq!(s.residual_over_floor, [2.0, 4.0]);
    assert_eq!(s.truth_over_floor, [1.0, 1.0]);
    // Targets: the medians (2.45 %) hold, the p90 (9.27 %) misses 8 % on all six,
    // coverage 38/51 = 75 % misses.
    let by = |stat: Statistic, limit: f64| {
        s.targets
            .iter()
            .find(|t| t.target.statistic == stat && t.target.limit == limit)
            .unwrap()
    };
    assert_eq!(by(Statistic::Median, 0.03).holds, Some(true));
    let p90 = by(Statistic::P90, 0.08);
    assert_eq!(p90.holds, Some(false));
    assert_eq!(p90.misses.len(), 6);
    assert_eq!(by(Statistic::Median, 0.10).holds, Some(true));
    let cov = by(Statistic::Coverage, 0.9);
    assert_eq!(cov.holds, Some(false));
    assert!((cov.misses[0].1 - 38.0 / 51.0).abs() < 1e-12);
    assert!(covers(&estimate("m2", 1.0, 0.1), 1.1) && !covers(&estimate("m2", 1.0, 0.1), 1.11));
    // Nothing measured: the target neither holds nor fails.
    let empty = summarise(&[]);
    assert!(empty.targets.iter().all(|t| t.holds.is_none()));
    assert_eq!(verdict(&empty, &TARGETS[0]).holds, None);
}

#[test]
fn the_noise_floor_is_the_rms_of_filtered_white_noise() {
    // Against a direct measurement: white noise of σ through the same chain.
    let settings = FitSettings::default();
    let rate = 1000.0;
    let sigma = 0.02;
    let floor = noise_floor(sigma, rate, &settings).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let normal = rand_distr::Normal::new(0.0, sigma).unwrap();
    let noise: Vec<f64> = (0..200_000)
        .map(|_| rand_distr::Distribution::sample(&normal, &mut rng))
        .collect();
    let held: Vec<f64> = (0..noise.len())
        .map(|k| 0.5 * (noise[k.saturating_sub(1)] + noise[k]))
        .collect();
    let f = scara_identify::filter::LowPass::butterworth(
        settings.filter_order,
        settings.torque_cutoff,
        rate,
    )
    .unwrap();
    let y = f.filtfilt(&held);
    let inner = &y[5000..y.len() - 5000];
    let rms = (inner.iter().map(|v| v * v).sum::<f64>() / inner.len() as f64).sqrt();
    assert!(
        (rms / floor - 1.0).abs() < 0.03,
        "measured {rms}, floor {floor}"
    );
}

#[test]
fn a_small_matrix_runs_end_to_end_and_renders() {
    // Two classes, two robots, short logs; one refinable class.
    let settings = MatrixSettings {
        classes: vec![short("pid-fast", 10.0), short("x-exact-sign", 10.0)],
        robots: 2,
        seed: 3,
        refine: true,
        refine_settings: scara_identify::RefineSettings {
            iterations: 2,
            threads: 1,
            ..Default::default()
        },
        shooting: Some(scara_identify::ShootingSettings {
            rounds: 1,
            iterations: 2,
            ..Default::default()
        }),
        ..MatrixSettings::default()
    };
    let result = run_matrix(&settings, &|_| {}).unwrap();
    // pid-fast separable, refined and shooting; x-exact-sign separable and shooting (MPD:
    // not refinable in closed loop).
    let rows: Vec<(&str, Method)> = result
        .runs
        .iter()
        .map(|r| (r.class.name, r.method))
        .collect();
    assert_eq!(
        rows,
        [
            ("pid-fast", Method::Separable),
            ("pid-fast", Method::Refined),
            ("pid-fast", Method::Shooting),
            ("x-exact-sign", Method::Separable),
            ("x-exact-sign", Method::Shooting)
        ]
    );
    for run in &result.runs {
        assert_eq!(run.logs.len(), 2);
        for log in &run.logs {
            let fit = log.fit.as_ref().unwrap();
            assert_eq!(fit.parameters.len(), 13);
            assert!(fit.floor > 0.0 && fit.rms.iter().all(|r| r.is_finite()));
        }
        // Every pair is counted once, flagged or in the coverage.
        let s = &run.summary;
        assert_eq!(s.flagged.1, 2 * 13);
        assert_eq!(s.coverage_all.1, 2 * 13);
        assert_eq!(s.coverage.1 + s.flagged.0, 2 * 13);
        // Every method runs the checks, as `scara identify` does (the refinements with
        // their own twin).
        assert_eq!(s.model_error.1, 2);
    }
    // The same settings give the same numbers on one thread.
    let again = run_matrix(
        &MatrixSettings {
            threads: 1,
            ..settings.clone()
        },
        &|_| {},
    )
    .unwrap();
    for (a, b) in result.runs.iter().zip(&again.runs) {
        for (x, y) in a.logs.iter().zip(&b.logs) {
            let (x, y) = (x.fit.as_ref().unwrap(), y.fit.as_ref().unwrap());
            assert_eq!(x.parameters, y.parameters);
        }
    }
    let md = render::markdown(&result, "cmd");
    assert!(md.contains("#### Without mismatch") && md.contains("#### Mismatch classes"));
    assert!(md.contains("| pid-fast | refined |") && md.contains("| x-exact-sign | separable |"));
    assert!(md.contains("| x-exact-sign | shooting |"));
    let csv = render::csv(&result);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 5 * 2 * 13);
    // Reasons contain commas: read the fields as CSV, not by splitting lines.
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let columns = reader.headers().unwrap().len();
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 5 * 2 * 13);
    assert!(records.iter().all(|r| r.len() == columns));
    // The separable fit's rows carry the checks' twin error and drive spread, the
    // refinements' their own twin's error and no spread; every row a statistical error no
    // larger than the widened one.
    let head = reader.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let (method, twin, spread) = (col("method"), col("twin_error"), col("drive_spread"));
    let (se, stat) = (col("std_error"), col("statistical_error"));
    let halves = col("halves_z");
    for r in &records {
        let number = |c: usize| r[c].parse::<f64>().unwrap();
        assert!(number(stat) <= number(se) * (1.0 + 1e-12), "{r:?}");
        // Every fit's checks ran the halves: each row has its z-score.
        assert!(number(halves).is_finite(), "{r:?}");
        if &r[method] == "separable" {
            assert!(
                number(twin).is_finite() && number(spread).is_finite(),
                "{r:?}"
            );
        } else {
            assert!(number(twin).is_finite() && r[spread].is_empty(), "{r:?}");
        }
    }
    let _ = CONTROL_PERIOD;
}

#[test]
fn the_lugre_class_has_no_true_d_c_l() {
    let c = short("x-lugre", 4.0);
    let e = generate(&c, 0, 1).unwrap();
    let truth = scara_identify::evaluation::true_values(&e.truth, &c.mismatch);
    assert!(truth[..10].iter().all(Option::is_some));
    assert!(truth[10..].iter().all(Option::is_none));
    assert!(matches!(c.mismatch, Mismatch::LuGre(_)));
}
