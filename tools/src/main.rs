//! `scara`: simulate the SCARA arm under the paper's controllers and reproduce its study.

mod demo;
mod fmu_cmd;
mod identify_cmd;
mod output;
mod plot;
mod reproduce;
mod scenario;
mod simulate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&format!("{e:#}")));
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

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
