//! What `scara identify` says of a fit: the terminal summary and the Markdown report,
//! rendered from the library's `FitReport` (the fit, its statistics and its checks are
//! computed there; nothing here computes a result).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use scara_identify::{Estimate, FitReport, FitStatus, ParameterEstimate, PARAM_NAMES};

use crate::markdown::Table;

pub(crate) fn summary(report: &FitReport) -> String {
    let mut s = format!(
        "status {}; {} residuals; regressor condition number {:.1}; RMS residual {:.4} / {:.4} N·m",
        report.status.name(),
        report.residuals,
        report.condition_number,
        report.rms[0],
        report.rms[1]
    );
    if let Some(v) = report.validation_rms {
        let _ = write!(s, "; validation {:.4} / {:.4} N·m", v[0], v[1]);
    }
    for p in &report.parameters {
        let _ = write!(
            s,
            "\n  {:4} = {:10.5} ± {:.5} {}",
            p.name, p.value, p.std_error, p.unit
        );
        if !p.determined {
            let _ = write!(s, "   NOT DETERMINED");
        }
    }
    if let Some(o) = &report.offset {
        let _ = write!(
            s,
            "\n  torque offset = {:.5} ± {:.5} / {:.5} ± {:.5} N·m (joint 1 / joint 2; {} fits{})",
            o.value[0],
            o.std_error[0],
            o.value[1],
            o.std_error[1],
            o.rounds,
            if o.converged { "" } else { ", not converged" }
        );
    }
    s += &checks_summary(report);
    s
}

/// The terminal's account of the checks, one line each: every undetermined parameter by
/// name with its reason and the experiment that would determine it, every finding of model
/// error, or that none was found.
pub(crate) fn checks_summary(report: &FitReport) -> String {
    let mut s = String::new();
    let Some(c) = &report.checks else {
        return s;
    };
    for p in report.undetermined() {
        let _ = write!(
            s,
            "\nnot determined: {}: {}",
            p.name,
            p.reason.as_deref().unwrap_or("no reason recorded")
        );
        if let Some(x) = &p.experiment {
            let _ = write!(s, "; to determine it: {x}");
        }
    }
    for f in &c.findings {
        let _ = write!(s, "\nmodel error ({}): {}", f.kind.name(), f.message);
    }
    for f in &c.notes {
        let _ = write!(
            s,
            "\nnot taken for model error ({}): {}",
            f.kind.name(),
            f.message
        );
    }
    if c.scale_factor > 1.0 {
        let _ = write!(
            s,
            "\n{}: every interval is widened by {:.2} for it",
            if c.model_error() {
                "model error"
            } else {
                "residual above the twin's"
            },
            c.scale_factor
        );
    }
    if !c.model_error() {
        let _ = write!(
            s,
            "\nno model error found ({}residual {} the fit's on the log's simulated twin{}; \
             the halves agree)",
            c.residual_owner(),
            match c.residual_ratio() {
                Some(r) => format!("{:.2} / {:.2} times", r[0], r[1]),
                None => "not compared with".to_owned(),
            },
            match c.third_residual_ratio() {
                Some(r) => format!(
                    ", {:.2} / {:.2} times on the twin driven by {}",
                    r[0],
                    r[1],
                    c.third_loop_words().unwrap_or("another loop")
                ),
                None => String::new(),
            }
        );
    }
    if let Some(Err(why)) = &c.twin {
        let _ = write!(s, "\nno twin: {why}");
    }
    if let Some(Err(why)) = &c.halves {
        let _ = write!(s, "\nno halves: {why}");
    }
    s
}

pub(crate) fn report_markdown(
    report: &FitReport,
    logs: &[PathBuf],
    validate: Option<&Path>,
    plots: usize,
) -> String {
    let mut s = String::from("# Identification report\n\n");
    let _ = writeln!(
        s,
        "Logs fitted: {}.",
        logs.iter()
            .map(|p| format!("`{}`", p.display()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(v) = validate {
        let _ = writeln!(s, "Held-out log: `{}`.", v.display());
    }
    let _ = writeln!(
        s,
        "\nStatus: **{}**. {} residuals, {} cost evaluations. Condition number of the \
         column-scaled regressor: {:.1}.\n",
        report.status.name(),
        report.residuals,
        report.evaluations,
        report.condition_number
    );
    let mut table = Table::new([
        "parameter",
        "value",
        "std. error",
        "95 % interval",
        "unit",
        "note",
    ]);
    for p in &report.parameters {
        table.row([
            p.name.to_string(),
            format!("{:.5}", p.value),
            format!("{:.5}", p.std_error),
            format!("[{:.5}, {:.5}]", p.ci95.0, p.ci95.1),
            p.unit.to_string(),
            notes(p).join("; "),
        ]);
    }
    s += &table.render();
    let _ = writeln!(
        s,
        "\nRMS of the filtered torque residual: joint 1 {:.5} N·m, joint 2 {:.5} N·m.",
        report.rms[0], report.rms[1]
    );
    if let Some(v) = report.validation_rms {
        let _ = writeln!(
            s,
            "On the held-out log: joint 1 {:.5} N·m, joint 2 {:.5} N·m.",
            v[0], v[1]
        );
    }
    if let Some(o) = &report.offset {
        let ci = o.ci95();
        let _ = writeln!(
            s,
            "\nTorque offset (logged torque less the model's; the parameters above are fitted to \
             the torques with it taken off): joint 1 {:.5} ± {:.5} N·m (95 %: [{:.5}, {:.5}]), \
             joint 2 {:.5} ± {:.5} N·m (95 %: [{:.5}, {:.5}]); {} fits{}. Its standard error \
             leaves out its correlation with the other parameters.",
            o.value[0],
            o.std_error[0],
            ci[0].0,
            ci[0].1,
            o.value[1],
            o.std_error[1],
            ci[1].0,
            ci[1].1,
            o.rounds,
            if o.converged { "" } else { ", not converged" }
        );
    }
    s += &checks_markdown(report);
    s += "\n## How to read this\n\n";
    s += "- The masses are identifiable because the CAD geometry and inertias (I1, I2, m3, c1, \
          c2, l1, l2, l3) are taken as known; without them only the base parameters a, b, δ \
          would be.\n";
    let _ = writeln!(
        s,
        "- d and c enter only through |d + c| and |d − c|: swapping them gives the same \
         torques. They are reported with c ≥ d; this fit {}.",
        if report.swapped_dc {
            "ended with d > c and swapped them"
        } else {
            "needed no swap"
        }
    );
    let difference = report
        .checks
        .as_ref()
        .and_then(|c| c.separable_difference.as_deref());
    match &report.refinement {
        None if report.shooting.is_some() => {
            let r = report.shooting.as_ref().expect("checked");
            let _ = writeln!(
                s,
                "- Refined by multiple shooting ({}, {} rounds, {} iterations, {} windows of {} s, \
                 {} down-weighted, {} left out). Assumed: {}. Angle RMS, start → end: \
                 {:.2e} / {:.2e} → {:.2e} / {:.2e} rad. Standard errors: a cluster-robust \
                 (jackknife) sandwich over the windows.",
                r.status.name(),
                r.rounds,
                r.iterations,
                r.windows,
                r.window,
                r.down_weighted,
                r.dropped,
                r.assumptions,
                r.rms_angle.0[0],
                r.rms_angle.0[1],
                r.rms_angle.1[0],
                r.rms_angle.1[1]
            );
            s += "\n";
            s += &separable_table(&r.separable, difference);
        }
        None => {
            s += "- Standard errors come from the Jacobian at the optimum with a batch-means sandwich \
                  covariance (residuals are correlated after filtering). They cover noise, not the \
                  model error of the inverse-dynamics fit, which can bias ωs, d, c, l by a few per \
                  cent (up to 15 % on l): `--refine` removes most of it.\n";
        }
        Some(r) => {
            let _ = writeln!(
                s,
                "- Refined by output error ({}, {} iterations, {} closed-loop simulations). \
                 Assumed: {}. Output-error RMS, start → end: positions {:.2e} / {:.2e} → \
                 {:.2e} / {:.2e} rad, filtered torques {:.4} / {:.4} → {:.4} / {:.4} N·m.",
                r.status.name(),
                r.iterations,
                r.simulations,
                r.assumptions,
                r.rms_position.0[0],
                r.rms_position.0[1],
                r.rms_position.1[0],
                r.rms_position.1[1],
                r.rms_torque.0[0],
                r.rms_torque.0[1],
                r.rms_torque.1[0],
                r.rms_torque.1[1]
            );
            s += "- The refined standard errors come from the output error's Jacobian with an \
                  overlapping-batch-means sandwich covariance (2 s windows: output errors under \
                  a closed loop stay correlated for seconds). The simulated controller sees the \
                  encoder error taken from the log (logged angle minus its 150 Hz low-pass).";
            if difference.is_some() {
                s += " The checks widen them by the refinement's error on its own twin and by \
                      its difference from the separable fit (below).\n";
            } else {
                s += " Without the checks these intervals are too narrow: on `scara synth` logs \
                      the truth lies inside only 6 or 7 of the 13 (seeds 11, 3, 5), with ωs, d, \
                      c, l biased by 2–3 % (the part of the encoder error a low-pass cannot \
                      separate from the motion is not simulated). Treat them as a lower bound \
                      on the uncertainty.\n";
            }
            if r.status != FitStatus::Converged {
                s += "- The search stopped at its iteration limit: the closed loop's output is \
                      rough in the parameters near velocity reversals, and the last steps were \
                      still larger than 0.2 standard errors. The values are usable; rerun from \
                      them for a converged fit.\n";
            }
            s += "\n";
            s += &separable_table(&r.separable, difference);
        }
    }
    s += "\n## Correlation matrix\n\n";
    let mut table = Table::new(std::iter::once("").chain(PARAM_NAMES));
    for (r, n) in PARAM_NAMES.iter().enumerate() {
        let cells = (0..PARAM_NAMES.len()).map(|c| format!("{:.2}", report.correlation[(r, c)]));
        table.row(std::iter::once(n.to_string()).chain(cells));
    }
    s += &table.render();
    s += "\n## Plots\n\n";
    for k in 1..=plots {
        let _ = writeln!(s, "![fit {k}](fit-{k}.png)\n");
    }
    if report.validation_rms.is_some() {
        s += "![validation](validation.png)\n";
    }
    s
}

/// The report's section on the checks: undetermined parameters with their experiments,
/// model error, the twin, the halves, the noise floor.
fn checks_markdown(report: &FitReport) -> String {
    let mut s = String::new();
    let Some(c) = &report.checks else {
        return s;
    };
    s += "\n## Checks\n\n";
    let undetermined: Vec<_> = report.undetermined().collect();
    if undetermined.is_empty() {
        s += "Every parameter is determined by the logs.\n";
    } else {
        s += "Not determined by the logs (their intervals are not to be trusted):\n\n";
        for p in undetermined {
            let _ = writeln!(
                s,
                "- **{}**: {}",
                p.name,
                p.reason.as_deref().unwrap_or("?")
            );
            if let Some(x) = &p.experiment {
                let _ = writeln!(s, "  To determine it: {x}.");
            }
        }
    }
    if c.model_error() {
        s += "\n**Model error**: the model does not fit these logs as it fits their simulated twin.\n\n";
        for f in &c.findings {
            let _ = writeln!(s, "- {}: {}", f.kind.name(), f.message);
        }
        if c.scale_factor > 1.0 {
            let _ = writeln!(
                s,
                "\nEvery interval is widened by {:.2} for it (the residual's ratio to the twin's).",
                c.scale_factor
            );
        }
    } else {
        s += "\nNo model error found.\n";
    }
    if !c.notes.is_empty() {
        // Each note says why it is not taken for model error.
        s += "\nNot taken for model error:\n\n";
        for f in &c.notes {
            let _ = writeln!(s, "- {}: {}", f.kind.name(), f.message);
        }
        if c.scale_factor > 1.0 && !c.model_error() {
            let _ = writeln!(
                s,
                "\nEvery interval is still widened by {:.2} for it (the residual's ratio to the \
                 twin's), and the friction law's shape flagged.",
                c.scale_factor
            );
        }
    }
    s += "\n| check | joint 1 | joint 2 |\n|---|---|---|\n";
    let _ = writeln!(
        s,
        "| {}residual RMS (N·m) | {:.5} | {:.5} |",
        c.residual_owner(),
        c.rms[0],
        c.rms[1]
    );
    if let Some(Ok(t)) = &c.twin {
        let _ = writeln!(
            s,
            "| residual on the simulated twin (N·m) | {:.5} | {:.5} |",
            t.rms[0], t.rms[1]
        );
        if let (Some(third), Some(words)) = (t.third(), t.third_loop_words()) {
            let _ = writeln!(
                s,
                "| residual on the twin driven by {} (N·m) | {:.5} | {:.5} |",
                words, third.rms[0], third.rms[1]
            );
        }
    }
    let _ = writeln!(
        s,
        "| residual mean ± standard error (N·m) | {:+.5} ± {:.5} | {:+.5} ± {:.5} |",
        c.mean[0].0, c.mean[0].1, c.mean[1].0, c.mean[1].1
    );
    if let Some(Ok(t)) = &c.twin {
        let _ = writeln!(
            s,
            "| the same on the twin (N·m) | {:+.5} ± {:.5} | {:+.5} ± {:.5} |",
            t.mean[0].0, t.mean[0].1, t.mean[1].0, t.mean[1].1
        );
    }
    let _ = writeln!(
        s,
        "| floor of the log's noise alone (N·m) | {:.5} | {:.5} |",
        c.noise_floor[0], c.noise_floor[1]
    );
    if let Some(n) = c.noise.first() {
        let _ = writeln!(
            s,
            "| torque noise from the log (N·m) | {:.5} | {:.5} |",
            n.torque_sigma[0], n.torque_sigma[1]
        );
        let step = |x: Option<f64>| x.map_or("none found".to_owned(), |v| format!("{v:.3e}"));
        let _ = writeln!(
            s,
            "| encoder step from the log (rad) | {} | {} |",
            step(n.encoder_step[0]),
            step(n.encoder_step[1])
        );
    }
    for (name, i) in [("at rest", 0), ("near reversals", 1)] {
        let share = |r: &scara_identify::RegimeShares| if i == 0 { r.rest } else { r.reversal };
        let _ = writeln!(
            s,
            "| residual energy {name} / samples there | {:.0} % / {:.0} % | {:.0} % / {:.0} % |",
            100.0 * share(&c.regimes[0]).0,
            100.0 * share(&c.regimes[0]).1,
            100.0 * share(&c.regimes[1]).0,
            100.0 * share(&c.regimes[1]).1
        );
        if let Some(Ok(t)) = &c.twin {
            let _ = writeln!(
                s,
                "| the same on the twin | {:.0} % / {:.0} % | {:.0} % / {:.0} % |",
                100.0 * share(&t.regimes[0]).0,
                100.0 * share(&t.regimes[0]).1,
                100.0 * share(&t.regimes[1]).0,
                100.0 * share(&t.regimes[1]).1
            );
        }
    }
    if let Some(Err(why)) = &c.twin {
        let _ = writeln!(s, "\nNo twin: {why}.");
    }
    match &c.halves {
        Some(Ok(h)) => {
            s += "\nThe halves of the logs fitted separately (z: their difference over its \
                  standard error, the method's error on the twin counted for each half):\n\n\
                  | parameter | first half | second half | z |\n|---|---|---|---|\n";
            for (k, p) in report.parameters.iter().enumerate() {
                if let (Some(a), Some(b), Some(z)) = (h.first.get(k), h.second.get(k), h.z.get(k)) {
                    let _ = writeln!(s, "| {} | {:.5} | {:.5} | {:+.2} |", p.name, a.0, b.0, z);
                }
            }
        }
        Some(Err(why)) => {
            let _ = writeln!(s, "\nNo halves: {why}.");
        }
        None => {}
    }
    if c.widened_by_twin {
        s += "\nEach interval is widened by the fit's own error on the twin, added in \
              quadrature to its standard error (the twin was written with the fitted values, so \
              the fit's error there is known).\n";
        if let Some(Ok(t)) = &c.twin {
            if matches!(t.correction, Some(Ok(_))) {
                s += "Where the values are corrected for that error (a second twin, written \
                      nearer the truth, gives the correction), the interval carries the \
                      correction's own uncertainty instead: the second twin's noise, the change \
                      between the two twins' errors, and the correction over √3, since the \
                      correction is right for a loop as stiff as the twins' and too large for a \
                      loop that compensates friction, and the log does not say which wrote it.\n";
            }
            match &t.drive_spread {
                Some(Ok(_)) => {
                    let _ = writeln!(
                        s,
                        "A third twin, driven by {} than the first, measured how much that \
                         error depends on the loop that wrote the log (unknown to the fit); the \
                         difference is added in quadrature as well.",
                        t.third_loop_words().unwrap_or("another loop")
                    );
                }
                Some(Err(why)) => {
                    let _ = writeln!(s, "No third twin: {why}.");
                }
                None => {}
            }
        }
    }
    match &c.own_twin {
        Some(Ok(own)) => {
            let _ = writeln!(
                s,
                "\nThe twins above are fitted by the separable fit, so they do not widen the \
                 refined intervals. One more twin, written at the refined values as the {} \
                 assumes the experiment ran, was fitted by the separable fit and the {}; its \
                 error there (status {}) is added to each refined interval in quadrature.",
                own.method, own.method, own.status
            );
        }
        Some(Err(why)) => {
            let _ = writeln!(
                s,
                "\nThe refined intervals are not widened by a twin of their own: {why}."
            );
        }
        None => {}
    }
    if c.separable_difference.is_some() {
        s += "\nThe refinement started from the separable fit, whose own error on the twin \
              above (written at the refined values) corrects it; the two methods err \
              differently, and the log does not say which is nearer the truth, so the refined \
              values' difference from the corrected separable fit (the table under \
              \"How to read this\") is added to each refined interval in quadrature too. \
              Where that corrected fit, or the one a second twin written nearer the truth \
              gives, has a friction level (or m2) on its bound, the refinement started in a \
              corner and the law's shape (or m1, m4) is flagged.\n";
    }
    s
}

/// What the report notes of one parameter: the table's note, a bound, a poor determination
/// (relative standard error above 10 %) and the checks' flag with its reason.
fn notes(p: &ParameterEstimate) -> Vec<String> {
    let mut note: Vec<String> = p.spec().note.map(str::to_owned).into_iter().collect();
    if p.at_bound {
        note.push("at a bound; interval ignores it".into());
    }
    if p.relative_error() > 0.1 {
        note.push("poorly determined (> 10 %)".into());
    }
    if let Some(raw) = p.uncorrected {
        note.push(format!(
            "corrected for the fit's error on simulated twins (fit: {raw:.5})"
        ));
    }
    if let Some(r) = &p.reason {
        note.push(format!("**not determined**: {r}"));
    }
    note
}

/// The separable estimate a refinement started from, as a table; with the refined values'
/// difference from it, corrected by its error on the twin, where the checks gave one.
fn separable_table(e: &Estimate, difference: Option<&[f64]>) -> String {
    let mut header = vec!["parameter", "separable fit"];
    if difference.is_some() {
        header.push("refined less the separable fit corrected by its error on the twin");
    }
    let mut table = Table::new(header);
    for (k, (n, v)) in PARAM_NAMES.iter().zip(e.values()).enumerate() {
        let mut row = vec![n.to_string(), format!("{v:.5}")];
        row.extend(difference.map(|d| d.get(k).map_or(String::new(), |x| format!("{x:+.5}"))));
        table.row(row);
    }
    table.render()
}

#[cfg(test)]
mod tests {
    use super::*;
    use scara_identify::Parameter;

    #[test]
    fn a_parameter_is_noted_for_its_bound_its_spread_and_its_flag() {
        let mut p = ParameterEstimate::new(Parameter::ALL[1], 0.5, 0.01, false);
        assert!(notes(&p)
            .iter()
            .all(|n| !n.contains("poorly") && !n.contains("bound")));
        p = ParameterEstimate::new(Parameter::ALL[1], 0.5, 0.2, true);
        let n = notes(&p);
        assert!(n.iter().any(|n| n.contains("at a bound")), "{n:?}");
        assert!(n.iter().any(|n| n.contains("poorly determined")), "{n:?}");
        p.uncorrected = Some(0.51);
        assert!(notes(&p).iter().any(|n| n.contains("(fit: 0.51000)")));
        p.reason = Some("too little excitation".into());
        assert!(notes(&p)
            .iter()
            .any(|n| n == "**not determined**: too little excitation"));
    }
}
