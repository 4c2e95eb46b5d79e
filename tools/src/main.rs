//! `scara`: simulate the SCARA arm under the paper's controllers and reproduce its study.
#![forbid(unsafe_code)]

/// `println!` for the program's output, except that a closed pipe (`scara … | head`) ends
/// the program quietly instead of with a panic.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::say_line(format_args!($($arg)*))
    };
}

mod campaign;
mod demo;
mod envelope;
mod fit_region;
mod fmu_cmd;
mod gains;
mod identify_cmd;
mod identify_report;
mod markdown;
mod output;
mod plot;
mod reproduce;
mod scenario;
mod simulate;
mod tune;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use scara_models::one_line;

/// Simulation, reproduction and tooling for the SCARA robot of "A Novel Practical Robust
/// Control Inheriting PID for SCARA Robot".
#[derive(Debug, Parser)]
#[command(name = "scara", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The whole workflow on a built-in robot: synthesize logs, identify, build FMUs with the
    /// fitted parameters, run the closed loop through them, and write one report.
    Demo(demo::DemoArgs),
    /// Run one closed loop, print its metrics, write its trajectory and plot.
    Simulate(simulate::SimulateArgs),
    /// Run the paper's simulation study and write a report beside the paper's figures.
    Reproduce(reproduce::ReproduceArgs),
    /// Package the plant, controller and reference as FMI 2.0 FMUs, and the closed loop as an SSP.
    Fmu(fmu_cmd::FmuArgs),
    /// Fit friction and nominal masses from experiment logs.
    Identify(identify_cmd::IdentifyArgs),
    /// Write synthetic closed-loop experiment logs with known true parameters.
    Synth(identify_cmd::SynthArgs),
    /// Write a Fourier-series excitation trajectory for identification.
    Excite(identify_cmd::ExciteArgs),
    /// Choose NRC's rho, gamma, epsilon from a fit's confidence region and an operating
    /// envelope, for a target ultimate bound within torque limits.
    Tune(tune::TuneArgs),
    /// Run many closed loops on robots drawn from a fit's covariance under PID, MPD and
    /// NRC (paper's and tuned gains), or `merge` the shards of one.
    Campaign(campaign::CampaignArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    let result = match &cli.command {
        Command::Demo(args) => demo::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Fmu(args) => fmu_cmd::run(args),
        Command::Identify(args) => identify_cmd::run_identify(args),
        Command::Synth(args) => identify_cmd::run_synth(args),
        Command::Excite(args) => identify_cmd::run_excite(args),
        Command::Tune(args) => tune::run(args),
        Command::Campaign(args) => campaign::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// Help and version go out as clap writes them; a usage error is folded onto one line.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // `scara` alone: the help is the answer, but the call was still incomplete.
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            return ExitCode::from(2);
        }
        _ => {}
    }
    let text = e.render().to_string();
    let kept: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
        })
        .collect();
    let line = kept.join(" ");
    eprintln!("{}", line);
    ExitCode::from(2)
}

/// Write one line to standard output; exit with success when the reader has gone.
pub(crate) fn say_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{args}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
    }
}

/// An error and its causes on one line, each said once: a cause whose text the message
/// already holds (an error that prints its source) is not repeated.
fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = one_line(&cause.to_string());
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line += ": ";
        }
        line += &text;
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_that_prints_its_source_is_said_once() {
        let inner = scara_models::ModelError::InvalidParameter {
            name: "m2".into(),
            value: -0.5,
            reason: "a mass must be positive".into(),
        };
        let e = anyhow::Error::new(inner.in_file("robot.toml")).context("loading the robot");
        assert_eq!(
            error_line(&e),
            "loading the robot: robot.toml: m2 = -0.5: a mass must be positive"
        );
    }

    #[test]
    fn refine_chooses_its_method_automatically_unless_told() {
        let parse = |extra: &[&str]| {
            let mut argv = vec![
                "scara", "identify", "log.csv", "--out", "f.toml", "--refine",
            ];
            argv.extend_from_slice(extra);
            match Cli::try_parse_from(argv).map(|c| c.command) {
                Ok(Command::Identify(a)) => Ok(a.refine_method),
                Ok(other) => panic!("{other:?}"),
                Err(e) => Err(e.kind()),
            }
        };
        use identify_cmd::RefineMethod;
        assert_eq!(parse(&[]), Ok(RefineMethod::Auto));
        assert_eq!(
            parse(&["--refine-method", "shooting"]),
            Ok(RefineMethod::Shooting)
        );
        assert_eq!(
            parse(&["--refine-method", "closed-loop"]),
            Ok(RefineMethod::ClosedLoop)
        );
        assert!(parse(&["--refine-method", "both"]).is_err());
        let period = |extra: &[&str]| -> Result<Option<f64>, clap::error::ErrorKind> {
            let mut argv = vec!["scara", "identify", "log.csv", "--out", "f.toml"];
            argv.extend_from_slice(extra);
            match Cli::try_parse_from(argv).map(|c| c.command) {
                Ok(Command::Identify(a)) => Ok(a.drive_period),
                Ok(other) => panic!("{other:?}"),
                Err(e) => Err(e.kind()),
            }
        };
        assert_eq!(
            period(&["--refine", "--drive-period", "1e-3"]),
            Ok(Some(1e-3))
        );
        // The separable fit and its twin take it too.
        assert_eq!(period(&["--drive-period", "1e-3"]), Ok(Some(1e-3)));
        // The method means nothing without --refine.
        let alone = Cli::try_parse_from([
            "scara",
            "identify",
            "log.csv",
            "--out",
            "f.toml",
            "--refine-method",
            "shooting",
        ]);
        assert_eq!(
            alone.map(|_| ()).map_err(|e| e.kind()),
            Err(clap::error::ErrorKind::MissingRequiredArgument)
        );
    }
}
