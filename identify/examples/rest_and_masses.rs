//! A diagnostic of the masses on slow logs (identify/BENCHMARKS.md, "m2 on its bound"):
//! for logs of one class and seed of the evaluation matrix, the separable fit without
//! checks, with the default dwell at rest left out and with ever more of the slow samples
//! left out (`RestDwell`), printing the masses' and the friction levels' errors, in % and
//! in standard errors. Where a mass's error stays as more slow samples go, the slow samples
//! are not its cause.
//!
//! ```text
//! cargo run --release -p scara-identify --example rest_and_masses -- CLASS SEED ROBOTS
//! cargo run --release -p scara-identify --example rest_and_masses -- pid-soft-gentle 3 1,9
//! ```

use scara_identify::evaluation::classes::{generate, standard_classes, true_values};
use scara_identify::{fit, Dataset, FitSettings, IdentifyError, RestDwell, PARAM_NAMES};
use scara_models::RobotParams;

fn bad(reason: String) -> IdentifyError {
    IdentifyError::InvalidSetting {
        name: "rest_and_masses".to_owned(),
        reason,
    }
}

fn main() -> Result<(), IdentifyError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 3 {
        return Err(bad("usage: rest_and_masses CLASS SEED ROBOTS".to_owned()));
    }
    let class = standard_classes()
        .into_iter()
        .find(|c| c.name == args[0])
        .ok_or_else(|| bad(format!("no class {:?}", args[0])))?;
    let seed: u64 = args[1]
        .parse()
        .map_err(|_| bad(format!("{:?} is not a seed", args[1])))?;
    let robots = args[2]
        .split(',')
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| bad(format!("{s:?} is not a robot")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let robot = RobotParams::default();
    let shown = ["m2", "m4", "fc1", "fc2", "fs1", "fs2"];
    for r in robots {
        let exp = generate(&class, r, seed)?;
        let known = true_values(&exp.truth, &class.mismatch);
        let default = RestDwell::default();
        for (speed, duration) in [
            (default.speed, default.duration),
            (0.03, 0.02),
            (0.06, 0.01),
            (0.1, 0.005),
        ] {
            let settings = FitSettings {
                drive_period: Some(class.timing().control_period),
                checks: None,
                rest: Some(RestDwell { speed, duration }),
                ..FitSettings::default()
            };
            let mut data = Dataset::prepare(std::slice::from_ref(&exp.log), &robot, &settings)?;
            let f = fit(&mut data, &settings);
            let mut line = format!(
                "{} seed {seed} robot {r}, at rest below {speed} rad/s for {duration} s:",
                class.name
            );
            for (k, v) in known.iter().enumerate() {
                if let (Some(v), true) = (v, shown.contains(&PARAM_NAMES[k])) {
                    let p = &f.parameters[k];
                    line += &format!(
                        " {} {:+.1} % ({:+.1} SE);",
                        PARAM_NAMES[k],
                        100.0 * (p.value - v) / v,
                        (p.value - v) / p.statistical_error
                    );
                }
            }
            println!("{line}");
        }
    }
    Ok(())
}
