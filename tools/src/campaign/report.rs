//! `report.md` of a campaign: the distributions, the certificate's record, and where the
//! tuned NRC differs from MPD and where it does not.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use super::runs::{Row, CONTROLLERS};
use super::{figures, Settings};
use crate::markdown::Table;
use crate::output::Outputs;

/// Relative RMSE difference below which two controllers are called the same.
const SAME: f64 = 0.01;

/// The `q`-quantile (0 to 1) of sorted values, by linear interpolation.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    let next = sorted[(i + 1).min(sorted.len() - 1)];
    sorted[i] + f * (next - sorted[i])
}

fn sorted(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

fn g(x: f64) -> String {
    if !x.is_finite() {
        return "–".into();
    }
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.3e}")
    } else {
        format!("{x:.4}")
    }
}

fn pct(k: usize, n: usize) -> String {
    if n == 0 {
        return "–".into();
    }
    format!("{:.1} % ({k} of {n})", 100.0 * k as f64 / n as f64)
}

fn of<'a>(rows: &'a [Row], name: &str) -> Vec<&'a Row> {
    rows.iter().filter(|r| r.controller == name).collect()
}

/// Where `a` differs from `b` run by run (RMSE of both joints): better, the same within
/// [`SAME`], worse; and the median ratio.
fn compare(rows: &[Row], a: &str, b: &str) -> Option<(usize, usize, usize, usize, f64)> {
    let (ra, rb) = (of(rows, a), of(rows, b));
    if ra.is_empty() || rb.is_empty() {
        return None;
    }
    let mut ratios = Vec::new();
    let (mut better, mut same, mut worse) = (0, 0, 0);
    for (x, y) in ra.iter().zip(&rb) {
        debug_assert_eq!(x.run, y.run);
        match (x.rmse_norm(), y.rmse_norm()) {
            (Some(p), Some(q)) if q > 0.0 => {
                let r = p / q;
                ratios.push(r);
                if r < 1.0 - SAME {
                    better += 1;
                } else if r > 1.0 + SAME {
                    worse += 1;
                } else {
                    same += 1;
                }
            }
            // One diverged and the other did not.
            (None, Some(_)) => worse += 1,
            (Some(_), None) => better += 1,
            _ => same += 1,
        }
    }
    let n = ra.len().min(rb.len());
    let ratios = sorted(ratios.into_iter());
    Some((better, same, worse, n, quantile(&ratios, 0.5)))
}

/// Stage `report.md`, `cdf_rmse.png` and `hist_phi.png` in `dir`.
pub fn write(out: &Outputs, dir: &Path, s: &Settings, rows: &[Row]) -> Result<()> {
    let present: Vec<&str> = CONTROLLERS
        .iter()
        .copied()
        .filter(|c| rows.iter().any(|r| r.controller == *c))
        .collect();
    let mut md = String::new();
    let runs = rows.iter().map(|r| r.run).max().map_or(0, |m| m + 1);
    let _ = writeln!(md, "# Campaign: {} robots drawn from {}\n", runs, s.params);
    let _ = writeln!(
        md,
        "Each run draws a robot from the fit's covariance (the 13 identified parameters, \
         normal), a payload, a reference amplitude and speed from the envelope, and runs \
         it under {} for {} s (seed {}; run i uses a generator keyed by (seed, i) only, so \
         the result does not depend on threads or shards). Envelope: `{}`. Metrics over \
         the last half of each run.\n",
        present.join(", "),
        s.duration,
        s.seed,
        s.envelope
    );
    let [pr, pg, pe] = s.paper_gains;
    let _ = writeln!(md, "- nrc-paper: rho = {pr}, gamma = {pg}, epsilon = {pe}");
    if let (Some([tr, tg, te]), Some(f)) = (s.tuned_gains, &s.gains) {
        let _ = writeln!(
            md,
            "- nrc-tuned: rho = {}, gamma = {}, epsilon = {} (from {f})",
            g(tr),
            g(tg),
            g(te)
        );
    }
    md.push('\n');

    let _ = writeln!(md, "## Tracking (degrees) and torque (N·m)\n");
    let mut t = Table::new([
        "controller",
        "diverged",
        "RMSE1 p5 / p50 / p95 / max",
        "RMSE2 p5 / p50 / p95 / max",
        "MAXE1 p50 / p95 / max",
        "MAXE2 p50 / p95 / max",
        "peak |tau1| p95 / max",
        "peak |tau2| p95 / max",
    ]);
    for c in &present {
        let r = of(rows, c);
        let col = |f: &dyn Fn(&Row) -> Option<f64>| sorted(r.iter().filter_map(|x| f(x)));
        let four = |v: &[f64]| {
            [0.05, 0.5, 0.95, 1.0]
                .map(|q| g(quantile(v, q)))
                .join(" / ")
        };
        let three = |v: &[f64]| [0.5, 0.95, 1.0].map(|q| g(quantile(v, q))).join(" / ");
        let two = |v: &[f64]| [0.95, 1.0].map(|q| g(quantile(v, q))).join(" / ");
        let diverged = r.iter().filter(|x| x.status != "ok").count();
        t.row([
            c.to_string(),
            pct(diverged, r.len()),
            four(&col(&|x| x.rmse.map(|v| v[0]))),
            four(&col(&|x| x.rmse.map(|v| v[1]))),
            three(&col(&|x| x.maxe.map(|v| v[0]))),
            three(&col(&|x| x.maxe.map(|v| v[1]))),
            two(&col(&|x| x.tau_peak.map(|v| v[0]))),
            two(&col(&|x| x.tau_peak.map(|v| v[1]))),
        ]);
    }
    md.push_str(&t.render());
    md.push_str("\n![CDF of the RMSE](cdf_rmse.png)\n\n");

    let _ = writeln!(md, "## The certificate\n");
    let _ = writeln!(
        md,
        "rho bounded ‖Φ‖ (26): ‖Φ‖ ≤ ρ at every sample of the run. The bound held: the \
         largest ‖ê‖ over the last half was inside the certificate's ultimate bound \
         √(κ/λ)√(λ̄/λ̲) for that robot's mass range. The proof gives the bound only where \
         ρ bounds ‖Φ‖.\n"
    );
    let mut t = Table::new([
        "controller",
        "ρ bounded ‖Φ‖",
        "bound held",
        "both",
        "‖Φ‖max / ρ p50 / p95 / max",
        "ultimate bound (median)",
        "final ‖ê‖ p50 / max",
    ]);
    for c in present.iter().filter(|c| c.starts_with("nrc")) {
        let r = of(rows, c);
        let n = r.len();
        let rho_ok = r.iter().filter(|x| x.rho_held == Some(true)).count();
        let bound_ok = r.iter().filter(|x| x.bound_held == Some(true)).count();
        let both = r
            .iter()
            .filter(|x| x.rho_held == Some(true) && x.bound_held == Some(true))
            .count();
        let ratio = sorted(r.iter().filter_map(|x| Some(x.phi_max? / x.rho?)));
        let ub = sorted(r.iter().filter_map(|x| x.ultimate_bound));
        let fe = sorted(r.iter().filter_map(|x| x.error_final));
        t.row([
            c.to_string(),
            pct(rho_ok, n),
            pct(bound_ok, n),
            pct(both, n),
            [0.5, 0.95, 1.0].map(|q| g(quantile(&ratio, q))).join(" / "),
            g(quantile(&ub, 0.5)),
            format!("{} / {}", g(quantile(&fe, 0.5)), g(quantile(&fe, 1.0))),
        ]);
    }
    md.push_str(&t.render());
    md.push_str("\n![Histogram of ‖Φ‖max/ρ](hist_phi.png)\n\n");

    let _ = writeln!(md, "## NRC against MPD\n");
    let _ = writeln!(
        md,
        "Run by run, the RMSE of both joints (√(RMSE1² + RMSE2²)) of NRC over MPD's on the \
         same robot and reference; \"the same\" is within {} %.\n",
        SAME * 100.0
    );
    let mut t = Table::new([
        "controller",
        "better than MPD",
        "the same",
        "worse",
        "median ratio",
    ]);
    let mut verdicts = Vec::new();
    for c in present.iter().filter(|c| c.starts_with("nrc")) {
        if let Some((b, same, w, n, med)) = compare(rows, c, "mpd") {
            t.row([c.to_string(), pct(b, n), pct(same, n), pct(w, n), g(med)]);
            let verdict = if same * 2 > n {
                format!(
                    "{c} does not differ from MPD in most runs ({} within {} %; median ratio {})",
                    pct(same, n),
                    SAME * 100.0,
                    g(med)
                )
            } else if b > w {
                format!(
                    "{c} tracks better than MPD in {} (median RMSE ratio {}), worse in {}",
                    pct(b, n),
                    g(med),
                    pct(w, n)
                )
            } else {
                format!(
                    "{c} tracks worse than MPD in {} (median RMSE ratio {}), better in {}",
                    pct(w, n),
                    g(med),
                    pct(b, n)
                )
            };
            verdicts.push(verdict);
        }
    }
    md.push_str(&t.render());
    md.push('\n');
    for v in verdicts {
        let _ = writeln!(md, "- {v}.");
    }
    out.stage_bytes(&dir.join("report.md"), md.as_bytes())?;

    let groups: Vec<(String, Vec<f64>)> = present
        .iter()
        .map(|c| {
            (
                c.to_string(),
                of(rows, c).iter().filter_map(|r| r.rmse_norm()).collect(),
            )
        })
        .collect();
    figures::cdf(
        out,
        &dir.join("cdf_rmse.png"),
        "RMSE of both joints over the last half, per run",
        "sqrt(RMSE1^2 + RMSE2^2) (deg)",
        &groups,
    )?;
    let ratios: Vec<(String, Vec<f64>)> = present
        .iter()
        .filter(|c| c.starts_with("nrc"))
        .map(|c| {
            (
                c.to_string(),
                of(rows, c)
                    .iter()
                    .filter_map(|r| Some(r.phi_max? / r.rho?))
                    .collect(),
            )
        })
        .collect();
    let top = ratios
        .iter()
        .flat_map(|g| g.1.iter().copied())
        .filter(|x| x.is_finite())
        .fold(1.0f64, f64::max);
    figures::histogram(
        out,
        &dir.join("hist_phi.png"),
        "Largest |Phi| along each run over rho (rho bounds |Phi| left of the line)",
        "|Phi|max / rho",
        &ratios,
        (0.0, top * 1.05),
        30,
        Some(1.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&v, 0.125), 1.5);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
