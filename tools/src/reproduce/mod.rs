//! `scara reproduce`: the paper's simulation study (section IV.A) and, beside its hardware
//! tables (2–5), the same quantities from this simulation, with figures in the manner of
//! Figs. 2–9 and the stability certificate.
//!
//! The study runs its cases ([`study`]), computes every table and verdict from them
//! ([`findings`], with the claims' tests in [`claims`] and the paper's figures in
//! [`paper`]), and only then writes: the figures ([`figures`]) and the Markdown report
//! ([`render`]).

mod claims;
mod figures;
mod findings;
mod paper;
mod render;
mod study;

use std::path::PathBuf;

use anyhow::{Context, Result};
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::output::Outputs;
use crate::scenario::load_robot;
use figures::FIGURES;
use findings::Findings;
use study::{cases, execute, form_check, other_form, Results};

/// Options of `scara reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Directory for report.md and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Robot description (TOML); default: the paper's Table 1.
    #[arg(long, value_name = "FILE")]
    robot: Option<PathBuf>,
    /// Fitted parameters (TOML) replacing the robot's.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
}

/// Run `scara reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    let robot = load_robot(args.robot.as_deref(), args.params.as_deref(), None)?;
    let cases = cases(robot);
    let figures = FIGURES.len() as u64;
    let bar = ProgressBar::new(cases.len() as u64 + figures + 1).with_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message("simulating");
    let outcomes = cases
        .into_par_iter()
        .progress_with(bar.clone())
        .map(execute)
        .collect::<Result<Vec<_>>>()?;
    let [a, b] = [robot.friction.gaussian, other_form(robot.friction.gaussian)]
        .map(|form| form_check(robot, form));
    let results = Results {
        outcomes,
        forms: [a?, b?],
    };
    let findings = Findings::new(&results);

    // The folder is made once the runs have succeeded; the report and every figure are
    // then written together or not at all.
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create directory", args.out.display()))?;
    let outputs = Outputs::new();
    bar.set_message("plotting");
    FIGURES
        .par_iter()
        .map(|(name, draw)| {
            let r = draw(&results, &outputs, &args.out.join(name));
            bar.inc(1);
            r
        })
        .collect::<Result<Vec<_>>>()?;

    bar.set_message("report");
    let names = FIGURES.map(|(name, _)| name);
    let report = render::report(&findings, &names);
    outputs.stage_bytes(&args.out.join("report.md"), report.as_bytes())?;
    outputs.commit()?;
    bar.inc(1);
    bar.finish_and_clear();
    say!(
        "wrote {} ({} runs, {} figures)",
        args.out.join("report.md").display(),
        results.outcomes.len(),
        figures
    );
    Ok(())
}
