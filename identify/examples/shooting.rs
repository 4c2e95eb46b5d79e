//! Multiple shooting on one log of the evaluation matrix: the separable fit, then
//! `refine_by_shooting` from it, and per parameter the truth, both estimates' relative
//! errors, the refined standard error and the estimate's distance from the truth in
//! standard errors.
//!
//! ```text
//! cargo run --release -p scara-identify --example shooting -- CLASS [ROBOT] [WINDOW_S] [--clean]
//! cargo run --release -p scara-identify --example shooting -- nrc-fast-500 3 0.25
//! ```
//!
//! `--clean` fits the noise-free twin of the log (same motion, no torque noise). The
//! drive period is the classes' 1 kHz. `--list` names the classes.

use std::time::Instant;

use scara_identify::evaluation::{generate_with_noise, standard_classes, true_values};
use scara_identify::{
    identify, refine_by_shooting, FitSettings, IdentifyError, ShootingSettings, PARAM_NAMES,
};
use scara_models::RobotParams;

fn main() -> Result<(), IdentifyError> {
    let mut positional = Vec::new();
    let mut clean = false;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--clean" => clean = true,
            "--list" => {
                for c in standard_classes() {
                    println!("{}", c.name);
                }
                return Ok(());
            }
            _ => positional.push(a),
        }
    }
    let bad = |name: &str, reason: String| IdentifyError::InvalidSetting {
        name: name.to_owned(),
        reason,
    };
    let name = positional
        .first()
        .cloned()
        .unwrap_or_else(|| "baseline-synth".to_owned());
    let class = standard_classes()
        .into_iter()
        .find(|c| c.name == name)
        .ok_or_else(|| bad("class", format!("no class {name} (--list names them)")))?;
    let robot: usize = match positional.get(1) {
        Some(s) => s.parse().map_err(|e| bad("robot", format!("{s}: {e}")))?,
        None => 0,
    };
    let window: f64 = match positional.get(2) {
        Some(s) => s.parse().map_err(|e| bad("window", format!("{s}: {e}")))?,
        None => ShootingSettings::default().window,
    };
    let noise = if clean {
        0.0
    } else {
        class.logging.torque_noise
    };
    let e = generate_with_noise(&class, robot, 1, noise)?;
    let truth = true_values(&e.truth, &class.mismatch);
    let fit = FitSettings::default();
    let robot_params = RobotParams::default();
    let logs = std::slice::from_ref(&e.log);
    let t0 = Instant::now();
    let separable = identify(logs, None, &robot_params, &fit, &|_, _| {})?.report;
    let t_separable = t0.elapsed().as_secs_f64();
    let settings = ShootingSettings {
        window,
        control_period: Some(class.timing().control_period),
        ..ShootingSettings::default()
    };
    let t1 = Instant::now();
    let shot = refine_by_shooting(logs, &robot_params, &separable, &settings, &fit, &|_, _| {})?;
    let t_shooting = t1.elapsed().as_secs_f64();
    let s = shot.shooting.as_ref().expect("a shooting report");
    println!(
        "{name} robot {robot}{}: separable {t_separable:.2} s, shooting {t_shooting:.2} s \
         ({}, {} rounds, {} iterations, {} simulations); {} windows of {window} s, {} \
         down-weighted, {} left out; angle RMS {:.2e}, {:.2e} -> {:.2e}, {:.2e} rad",
        if clean { " (noise-free twin)" } else { "" },
        s.status.name(),
        s.rounds,
        s.iterations,
        s.simulations,
        s.windows,
        s.down_weighted,
        s.dropped,
        s.rms_angle.0[0],
        s.rms_angle.0[1],
        s.rms_angle.1[0],
        s.rms_angle.1[1],
    );
    println!(
        "{:5} {:>10} {:>10} {:>10} {:>8} {:>7}",
        "", "truth", "separable", "shooting", "se", "z"
    );
    let before = separable.estimate.values();
    let mut inside = (0, 0);
    for (k, p) in shot.parameters.iter().enumerate() {
        let Some(t) = truth[k] else {
            println!("{:5} {:>10} (no true value)", PARAM_NAMES[k], "—");
            continue;
        };
        let z = (p.value - t) / p.std_error;
        inside.1 += 1;
        if z.abs() <= 1.96 {
            inside.0 += 1;
        }
        let pct = |v: f64| 100.0 * (v - t) / t;
        println!(
            "{:5} {t:>10.5} {:>+9.2}% {:>+9.2}% {:>7.2}% {z:>+7.2}",
            PARAM_NAMES[k],
            pct(before[k]),
            pct(p.value),
            100.0 * p.std_error / t.abs()
        );
    }
    println!(
        "95 % intervals containing the truth: {} of {}",
        inside.0, inside.1
    );
    Ok(())
}
