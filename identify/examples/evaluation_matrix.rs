//! The evaluation matrix of issue 8, item 1:
//!
//! ```text
//! cargo run --release -p scara-identify --example evaluation_matrix -- --robots 10 --out DIR
//! ```
//!
//! writes `DIR/matrix.md` (the tables, also printed) and `DIR/matrix.csv` (one row per
//! log and parameter). Options: `--robots N` (true robots per class, default 10),
//! `--classes a,b,...` (default: all; `--list` shows them), `--seed S` (default 1),
//! `--threads N` (logs fitted at once, default 2), `--no-refine` (leave out the closed-loop
//! refinement), `--no-shooting` (leave out multiple shooting), `--window S` (the shooting
//! windows' length, s; default 0.25), `--offset` (fit a torque offset per joint,
//! `FitSettings::offset`), `--twin-gain-scale G` and `--twin-feedforward F` (how the
//! checks' twins drive their plant, `checks::TwinDrive`; defaults 1 and 1),
//! `--twin-drive soft` (the twins driven by `TwinDrive::SOFT`, the third twin by the
//! default, as `scara identify --twin-drive soft`), `--no-drive-spread` (leave out the
//! third twin, `CheckSettings::drive_spread`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use scara_identify::checks::TwinDrive;
use scara_identify::evaluation::{render, run_matrix, standard_classes, MatrixSettings};
use scara_identify::{IdentifyError, ShootingSettings};

fn bad(name: &str, reason: impl Into<String>) -> IdentifyError {
    IdentifyError::InvalidSetting {
        name: name.to_owned(),
        reason: reason.into(),
    }
}

fn parse<T: std::str::FromStr>(name: &str, value: Option<String>) -> Result<T, IdentifyError> {
    let v = value.ok_or_else(|| bad(name, "needs a value"))?;
    v.parse()
        .map_err(|_| bad(name, format!("{v:?} is not a valid value")))
}

fn main() -> Result<(), IdentifyError> {
    let mut settings = MatrixSettings::default();
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--robots" => settings.robots = parse("--robots", args.next())?,
            "--seed" => settings.seed = parse("--seed", args.next())?,
            "--threads" => settings.threads = parse("--threads", args.next())?,
            "--out" => out = Some(parse("--out", args.next())?),
            "--no-refine" => settings.refine = false,
            "--offset" => settings.fit.offset = true,
            "--twin-gain-scale" | "--twin-feedforward" => {
                let v: f64 = parse(&arg, args.next())?;
                let Some(c) = settings.fit.checks.as_mut() else {
                    return Err(bad(&arg, "the fit runs no checks"));
                };
                if arg == "--twin-gain-scale" {
                    c.drive.gain_scale = v;
                } else {
                    c.drive.feedforward_cutoff = v;
                }
                c.drive.validate()?;
            }
            "--twin-drive" => {
                let v: String = parse(&arg, args.next())?;
                let Some(c) = settings.fit.checks.as_mut() else {
                    return Err(bad(&arg, "the fit runs no checks"));
                };
                // As `scara identify --twin-drive`: the third twin the other way.
                let (drive, third) = match v.as_str() {
                    "stiff" => (TwinDrive::default(), TwinDrive::SOFT),
                    "soft" => (TwinDrive::SOFT, TwinDrive::default()),
                    _ => return Err(bad(&arg, format!("{v:?} is neither stiff nor soft"))),
                };
                c.drive = drive;
                c.drive_spread = c.drive_spread.map(|_| third);
            }
            "--no-drive-spread" => {
                if let Some(c) = settings.fit.checks.as_mut() {
                    c.drive_spread = None;
                }
            }
            "--no-shooting" => settings.shooting = None,
            "--window" => {
                let w: f64 = parse("--window", args.next())?;
                if let Some(s) = settings.shooting.as_mut() {
                    s.window = w;
                }
            }
            "--classes" => {
                let list: String = parse("--classes", args.next())?;
                let all = standard_classes();
                settings.classes = list
                    .split(',')
                    .map(str::trim)
                    .filter(|s| !s.is_empty())
                    .map(|name| {
                        all.iter().find(|c| c.name == name).copied().ok_or_else(|| {
                            bad("--classes", format!("no class {name:?} (see --list)"))
                        })
                    })
                    .collect::<Result<_, _>>()?;
            }
            "--list" => {
                for c in standard_classes() {
                    println!(
                        "{:16} {}, {}, {} Hz, 2^{} counts, σ {} N·m, qd {}, {} s, mismatch: {}",
                        c.name,
                        c.controller.label(),
                        c.trajectory.label(),
                        c.logging.rate,
                        c.logging.encoder_bits,
                        c.logging.torque_noise,
                        c.logging.reference_columns,
                        c.logging.duration,
                        c.mismatch.label()
                    );
                }
                return Ok(());
            }
            other => {
                return Err(bad(
                    other,
                    "unknown option (--robots, --classes, --seed, --threads, --out, --no-refine, --no-shooting, --window, --offset, --twin-gain-scale, --twin-feedforward, --twin-drive, --no-drive-spread, --list)",
                ))
            }
        }
    }
    let jobs = settings.classes.len() * settings.robots;
    let done = AtomicUsize::new(0);
    let result = run_matrix(&settings, &|name| {
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!("[{k}/{jobs}] {name}");
    })?;
    let mut command = format!(
        "cargo run --release -p scara-identify --example evaluation_matrix -- --robots {} --seed {}",
        settings.robots, settings.seed
    );
    if settings.classes != standard_classes() {
        let names: Vec<&str> = settings.classes.iter().map(|c| c.name).collect();
        command += &format!(" --classes {}", names.join(","));
    }
    if !settings.refine {
        command += " --no-refine";
    }
    if settings.shooting.is_none() {
        command += " --no-shooting";
    } else if let Some(s) = &settings.shooting {
        if s.window != ShootingSettings::default().window {
            command += &format!(" --window {}", s.window);
        }
    }
    if settings.fit.offset {
        command += " --offset";
    }
    if let Some(c) = &settings.fit.checks {
        let d = TwinDrive::default();
        if c.drive == TwinDrive::SOFT && c.drive_spread.is_none_or(|s| s == d) {
            command += " --twin-drive soft";
        } else if c.drive.gain_scale != d.gain_scale {
            command += &format!(" --twin-gain-scale {}", c.drive.gain_scale);
        }
        if c.drive != TwinDrive::SOFT && c.drive.feedforward_cutoff != d.feedforward_cutoff {
            command += &format!(" --twin-feedforward {}", c.drive.feedforward_cutoff);
        }
        if c.drive_spread.is_none() {
            command += " --no-drive-spread";
        }
    }
    if let Some(dir) = &out {
        command += &format!(" --out {}", dir.display());
    }
    let table = render::markdown(&result, &command);
    println!("{table}");
    if let Some(dir) = out {
        std::fs::create_dir_all(&dir).map_err(|e| IdentifyError::Io {
            file: dir.display().to_string(),
            message: e.to_string(),
        })?;
        for (name, text) in [("matrix.md", table), ("matrix.csv", render::csv(&result))] {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| IdentifyError::Io {
                file: path.display().to_string(),
                message: e.to_string(),
            })?;
        }
        eprintln!("wrote {}/matrix.md and matrix.csv", dir.display());
    }
    Ok(())
}
