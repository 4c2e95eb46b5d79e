//! The matrix as Markdown and CSV. Everything shown is computed in [`super::metrics`] and
//! [`super::run`]; this only formats it.

use std::fmt::Write as _;

use super::classes::{ClassSpec, TrajectorySpec};
use super::metrics::{covers, flag_of, relative_error, ParameterSummary, TargetVerdict, TARGETS};
use super::run::{ClassRun, MatrixResult};
use crate::params::PARAM_NAMES;

fn percent(x: f64) -> String {
    if x.is_nan() {
        "—".to_owned()
    } else if x >= 100.0 {
        // Runaway estimates (an unbounded l, say) would print hundreds of digits.
        format!("{:.0e}", 100.0 * x)
    } else if x >= 10.0 {
        format!("{:.0}", 100.0 * x)
    } else if x >= 0.1 {
        format!("{:.1}", 100.0 * x)
    } else {
        format!("{:.2}", 100.0 * x)
    }
}

fn ratio(x: f64) -> String {
    if x.is_nan() {
        "—".to_owned()
    } else {
        format!("{x:.2}")
    }
}

fn verdict_cell(v: &TargetVerdict) -> String {
    match v.holds {
        None => "—".to_owned(),
        Some(true) => "✓".to_owned(),
        Some(false) => {
            let misses: Vec<String> = v
                .misses
                .iter()
                .map(|(n, x)| format!("{n} {}", percent(*x)))
                .collect();
            format!("✗ {}", misses.join(", "))
        }
    }
}

fn describe(c: &ClassSpec) -> String {
    let l = &c.logging;
    let rate = if l.rate >= 1000.0 {
        format!("{} kHz", l.rate / 1000.0)
    } else {
        format!("{} Hz", l.rate)
    };
    let trajectory = match c.trajectory {
        TrajectorySpec::GentleFourier => "gentle Fourier (0.05–0.1 Hz, 0.25 rad/s)",
        TrajectorySpec::FastFourier => "fast Fourier (0.25–0.3 Hz, 12 rad/s²)",
        TrajectorySpec::PointToPoint => "point-to-point, dwells 0.4–1 s",
        TrajectorySpec::SynthExcitation => "scara synth's 0.1 Hz excitation",
    };
    format!(
        "| {} | {} | {trajectory} | {rate} | 2^{} | {} | {} | {} s | {} |",
        c.name,
        c.controller.label(),
        l.encoder_bits,
        l.torque_noise,
        if l.reference_columns { "yes" } else { "no" },
        l.duration,
        c.mismatch.label()
    )
}

fn class_table(out: &mut String, runs: &[&ClassRun]) {
    let _ = writeln!(
        out,
        "| class | method | fits (status) | fit time median / max (s) | coverage | residual / σ-floor (j1, j2) | at truth / σ-floor (j1, j2) | {} |",
        TARGETS.map(|t| t.label).join(" | ")
    );
    let _ = writeln!(
        out,
        "|---|---|---|---|---|---|---|{}",
        "---|".repeat(TARGETS.len())
    );
    for run in runs {
        let s = &run.summary;
        let mut statuses: Vec<String> = s
            .statuses
            .iter()
            .map(|(name, n)| format!("{n} {name}"))
            .collect();
        if !s.failures.is_empty() {
            statuses.push(format!("{} failed", s.failures.len()));
        }
        let (c, n) = s.coverage;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.2} / {:.2} | {c}/{n} = {} % | {}, {} | {}, {} | {} |",
            run.class.name,
            run.method.name(),
            statuses.join(", "),
            s.seconds.0,
            s.seconds.1,
            percent(s.coverage_fraction()),
            ratio(s.residual_over_floor[0]),
            ratio(s.residual_over_floor[1]),
            ratio(s.truth_over_floor[0]),
            ratio(s.truth_over_floor[1]),
            s.targets
                .iter()
                .map(verdict_cell)
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
}

fn accuracy_table(out: &mut String, runs: &[&ClassRun]) {
    parameter_table(out, runs, |p| {
        (p.logs > 0).then(|| format!("{} / {}", percent(p.median), percent(p.p90)))
    });
}

fn coverage_table(out: &mut String, runs: &[&ClassRun]) {
    parameter_table(out, runs, |p| {
        (p.unflagged > 0).then(|| format!("{}/{}", p.covered, p.unflagged))
    });
}

/// A row per class and method, a column per parameter: `cell` of each parameter's
/// summary, "—" where it has none.
fn parameter_table(
    out: &mut String,
    runs: &[&ClassRun],
    cell: impl Fn(&ParameterSummary) -> Option<String>,
) {
    let _ = writeln!(out, "| class | method | {} |", PARAM_NAMES.join(" | "));
    let _ = writeln!(out, "|---|---|{}", "---|".repeat(PARAM_NAMES.len()));
    for run in runs {
        let cells: Vec<String> = run
            .summary
            .parameters
            .iter()
            .map(|p| cell(p).unwrap_or_else(|| "—".to_owned()))
            .collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} |",
            run.class.name,
            run.method.name(),
            cells.join(" | ")
        );
    }
}

fn flag_table(out: &mut String, runs: &[&ClassRun]) {
    let _ = writeln!(
        out,
        "| class | method | flagged (reason: pairs) | at a bound (parameter: logs) | refine iterations (median) | residual RMS median j1, j2 (N·m) | σ-floor (N·m) | peak \\|θ̇d\\|, \\|θ̈d\\| reference j1; j2 | peak \\|θ̇\\|, \\|θ̈\\| true motion j1; j2 |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    for run in runs {
        let s = &run.summary;
        let flags = if s.flags.is_empty() {
            "none".to_owned()
        } else {
            s.flags
                .iter()
                .map(|(r, n)| format!("{r}: {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let bounds: Vec<String> = s
            .parameters
            .iter()
            .filter(|p| p.at_bound > 0)
            .map(|p| format!("{}: {}", p.name, p.at_bound))
            .collect();
        let iterations: Vec<f64> = run
            .logs
            .iter()
            .filter_map(|l| l.fit.as_ref().ok()?.refine_iterations.map(|i| i as f64))
            .collect();
        let p = &run.peaks;
        let _ = writeln!(
            out,
            "| {} | {} | {flags} | {} | {} | {:.4}, {:.4} | {:.5} | {:.2}, {:.1}; {:.2}, {:.1} | {:.2}, {:.1}; {:.2}, {:.1} |",
            run.class.name,
            run.method.name(),
            if bounds.is_empty() {
                "none".to_owned()
            } else {
                bounds.join(", ")
            },
            if iterations.is_empty() {
                "—".to_owned()
            } else {
                format!("{:.0}", super::metrics::quantile(&iterations, 0.5))
            },
            s.residual[0],
            s.residual[1],
            s.floor,
            p.reference_velocity[0],
            p.reference_acceleration[0],
            p.reference_velocity[1],
            p.reference_acceleration[1],
            p.velocity[0],
            p.acceleration[0],
            p.velocity[1],
            p.acceleration[1],
        );
    }
}

fn fraction(n: (usize, usize)) -> String {
    if n.1 == 0 {
        "—".to_owned()
    } else {
        format!("{}/{} = {:.1} %", n.0, n.1, 100.0 * n.0 as f64 / n.1 as f64)
    }
}

fn counts(map: &std::collections::BTreeMap<String, usize>) -> String {
    if map.is_empty() {
        "none".to_owned()
    } else {
        map.iter()
            .map(|(r, n)| format!("{r}: {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn checks_table(out: &mut String, runs: &[&ClassRun]) {
    let _ = writeln!(
        out,
        "| class | method | coverage, unflagged pairs | coverage, all pairs | flagged pairs | flags by reason (pairs) | model error found (logs) | by finding (logs) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for run in runs {
        let s = &run.summary;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            run.class.name,
            run.method.name(),
            fraction(s.coverage),
            fraction(s.coverage_all),
            fraction(s.flagged),
            counts(&s.flags),
            if s.model_error.1 == 0 {
                "not checked".to_owned()
            } else {
                fraction(s.model_error)
            },
            counts(&s.model_error_kinds),
        );
    }
}

/// The matrix as Markdown: the classes, then for the classes without mismatch and for
/// the mismatch classes separately the summary with the targets, the accuracy per
/// parameter, and flags, residuals and motion.
pub fn markdown(result: &MatrixResult, command: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Evaluation matrix: {} true robots per class, seed {}, {:.0} s wall time.\n",
        result.robots, result.seed, result.seconds
    );
    if !command.is_empty() {
        let _ = writeln!(out, "```\n{command}\n```\n");
    }
    let _ = writeln!(out, "#### Classes\n");
    let _ = writeln!(
        out,
        "| class | controller | trajectory | log rate | counts/rev | σ_τ (N·m) | qd1, qd2 | length | mismatch |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    let mut seen: Vec<&str> = Vec::new();
    for run in &result.runs {
        if !seen.contains(&run.class.name) {
            seen.push(run.class.name);
            let _ = writeln!(out, "{}", describe(&run.class));
        }
    }
    let _ = writeln!(
        out,
        "\nControllers run at 1 kHz with a zero-order hold in every class. Robots: the paper's \
         masses m1, m2, m4 and friction values times factors uniform in [0.7, 1.3] (fs ≥ 1.1 fc), \
         the same robots in every class. The fit is `identify` with `FitSettings::default()` \
         (one thread per log), the refinement `refine` with `RefineSettings::default()` and the \
         experiment's PID gains, on the classes where it can run (PID and `qd1, qd2` logged); \
         `shooting` is `refine_by_shooting` with `ShootingSettings::default()` and the class's \
         1 kHz drive period, on every class (its windows in the matrix's thread pool).\n"
    );
    let groups: [(&str, bool); 2] = [
        ("Without mismatch (the issue's targets apply)", true),
        ("Mismatch classes (targets shown for reference only)", false),
    ];
    for (title, clean) in groups {
        let runs: Vec<&ClassRun> = result
            .runs
            .iter()
            .filter(|r| r.class.mismatch.is_none() == clean)
            .collect();
        if runs.is_empty() {
            continue;
        }
        let _ = writeln!(out, "#### {title}\n");
        class_table(&mut out, &runs);
        let _ = writeln!(
            out,
            "\n|relative error| per parameter, median / 90th percentile over the class's logs (%):\n"
        );
        accuracy_table(&mut out, &runs);
        let _ = writeln!(
            out,
            "\nLogs whose 95 % interval contains the truth, of the unflagged estimates:\n"
        );
        coverage_table(&mut out, &runs);
        let _ = writeln!(out);
        flag_table(&mut out, &runs);
        let _ = writeln!(out, "\nThe fit's checks ([`scara_identify::checks`]):\n");
        checks_table(&mut out, &runs);
        let _ = writeln!(out);
    }
    let failures: Vec<String> = result
        .runs
        .iter()
        .flat_map(|r| {
            r.summary
                .failures
                .iter()
                .map(move |f| format!("- {} ({}): {f}", r.class.name, r.method.name()))
        })
        .collect();
    if !failures.is_empty() {
        let _ = writeln!(out, "#### Logs without a fit\n\n{}\n", failures.join("\n"));
    }
    let _ = writeln!(
        out,
        "Definitions: coverage counts (log, parameter) pairs whose 95 % interval contains the \
         truth, over parameters that are not flagged and have a true value (LuGre has no d, c, l). \
         σ-floor: the RMS that the class's white torque noise leaves after the fit's torque \
         preprocessing (half-sample hold average, 8 Hz zero-phase filter); quantisation is not in \
         it. \"At truth\": the same log's filtered-torque residual at the true parameters. \
         Percentiles interpolate linearly between order statistics. Fit times are wall times \
         with two logs fitted at once on the machine that ran the matrix."
    );
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// One row per (class, method, log, parameter): truth, estimate, standard error,
/// interval, whether it covers the truth, relative error, bound and flag, and the log's
/// status, fit time, residuals, σ-floor and findings of model error; then the statistical
/// standard error (before the checks widened it), the value before the twins' correction,
/// the error of the twin that widened the interval (the checks' twin for the separable
/// fit, the refinement's own twin for a refinement) and the third twin's drive spread
/// (empty for a refinement, and where no twin ran). Logs without a fit give one row with
/// the reason in `status`.
pub fn csv(result: &MatrixResult) -> String {
    let mut out = String::from(
        "class,method,robot,file,parameter,truth,estimate,std_error,ci95_low,ci95_high,covers,\
         relative_error,at_bound,flagged,reason,status,fit_seconds,rms1,rms2,rms_truth1,\
         rms_truth2,sigma_floor,model_error,statistical_error,uncorrected,twin_error,\
         drive_spread,halves_z\n",
    );
    let num = |x: f64| format!("{x:.9e}");
    for run in &result.runs {
        for log in &run.logs {
            let head = format!(
                "{},{},{},{}",
                run.class.name,
                run.method.name(),
                log.robot,
                csv_field(&log.file)
            );
            let fit = match &log.fit {
                Ok(f) => f,
                Err(why) => {
                    let _ = writeln!(out, "{head},,,,,,,,,,,,{},,,,,,,,,,,,", csv_field(why));
                    continue;
                }
            };
            let (t1, t2) = match fit.rms_at_truth {
                Some(r) => (num(r[0]), num(r[1])),
                None => (String::new(), String::new()),
            };
            // The checks' findings by kind, `;`-separated; empty where they did not run.
            let model_error = fit.model_error.as_ref().map_or(String::new(), |k| {
                if k.is_empty() {
                    "none".to_owned()
                } else {
                    k.join(";")
                }
            });
            for (k, p) in fit.parameters.iter().enumerate() {
                let flag = flag_of(p);
                let (truth, inside, rel) = match log.truth[k] {
                    Some(t) => (
                        num(t),
                        covers(p, t).to_string(),
                        num(relative_error(p.value, t)),
                    ),
                    None => (String::new(), String::new(), String::new()),
                };
                let uncorrected = p.uncorrected.map_or(String::new(), num);
                let (twin_error, spread) = match fit.twin.as_ref().and_then(|t| t.get(k)) {
                    Some((e, s)) => (num(*e), s.map_or(String::new(), num)),
                    None => (String::new(), String::new()),
                };
                let halves = fit
                    .halves_z
                    .as_ref()
                    .and_then(|z| z.get(k))
                    .map_or(String::new(), |z| num(*z));
                let _ = writeln!(
                    out,
                    "{head},{},{truth},{},{},{},{},{inside},{rel},{},{},{},{},{:.4},{},{},{t1},{t2},{},{model_error},{},{},{},{},{halves}",
                    p.name,
                    num(p.value),
                    num(p.std_error),
                    num(p.ci95.0),
                    num(p.ci95.1),
                    p.at_bound,
                    flag.is_some(),
                    csv_field(flag.as_deref().unwrap_or("")),
                    csv_field(&fit.status),
                    fit.seconds,
                    num(fit.rms[0]),
                    num(fit.rms[1]),
                    num(fit.floor),
                    num(p.statistical_error),
                    uncorrected,
                    twin_error,
                    spread,
                );
            }
        }
    }
    out
}
