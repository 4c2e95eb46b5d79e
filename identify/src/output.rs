//! The fitted-parameter file (`--params`) and atomic file writing.

use scara_models::FittedParams;
use toml::{Table, Value};

use crate::checks::{Checks, TwinDrive};
use crate::error::IdentifyError;
use crate::params::PARAM_NAMES;
use crate::report::FitReport;

/// The fitted parameters in the format of [`FittedParams`]: every value at the top level,
/// the statistics in a `[fit]` table that the model ignores.
pub fn fitted_params(report: &FitReport) -> FittedParams {
    let mut fit = Table::new();
    fit.insert("status".into(), Value::String(report.status.name()));
    fit.insert(
        "method".into(),
        Value::String(
            "separable least squares on parallel-filtered inverse dynamics; \
             95 % intervals from the Jacobian at the optimum (batch-means sandwich covariance), \
             widened by the fit's own error on a simulated twin of the logs where the checks \
             ran ([fit.checks]), the values corrected for that error where bias_corrected \
             (each parameter's uncorrected value beside it) and widened by the correction over \
             √3 in quadrature (the loop that wrote the log is unknown), and by drive_spread, \
             the error of a third twin driven by another loop (third_twin_drive) less the \
             twin's; a refined fit's intervals widened by the refinement's own error on its \
             own twin (own_twin_error); a parameter the logs do not determine has \
             determined = false and a reason"
                .into(),
        ),
    );
    fit.insert(
        "dc_convention".into(),
        Value::String(
            "d and c enter only through |d + c| and |d - c|; reported with c >= d".into(),
        ),
    );
    fit.insert("dc_swapped".into(), Value::Boolean(report.swapped_dc));
    if let Some(r) = &report.refinement {
        fit.insert(
            "method".into(),
            Value::String(
                "separable least squares on parallel-filtered inverse dynamics, refined by \
                 output error (closed-loop simulation against logged positions and low-passed \
                 torques); 95 % intervals from the output error's Jacobian (batch-means sandwich \
                 covariance); on synthetic logs these intervals are too narrow: they contain the truth \
                 for only 4 to 6 of 13 parameters"
                    .into(),
            ),
        );
        let mut t = Table::new();
        t.insert("status".into(), Value::String(r.status.name()));
        t.insert("iterations".into(), Value::Integer(r.iterations as i64));
        t.insert("simulations".into(), Value::Integer(r.simulations as i64));
        t.insert("assumptions".into(), Value::String(r.assumptions.clone()));
        t.insert("rms_position_start".into(), floats(&r.rms_position.0));
        t.insert("rms_position".into(), floats(&r.rms_position.1));
        t.insert("rms_tau_start".into(), floats(&r.rms_torque.0));
        t.insert("rms_tau".into(), floats(&r.rms_torque.1));
        let mut sep = Table::new();
        for (n, v) in PARAM_NAMES.iter().zip(r.separable.values()) {
            sep.insert((*n).into(), Value::Float(v));
        }
        t.insert("separable".into(), Value::Table(sep));
        fit.insert("refinement".into(), Value::Table(t));
    }
    if let Some(r) = &report.shooting {
        fit.insert(
            "method".into(),
            Value::String(
                "separable least squares on parallel-filtered inverse dynamics, refined by \
                 multiple shooting (the plant driven by the logged torques over short windows, \
                 fitted to the logged angles); 95 % intervals from a cluster-robust (jackknife) \
                 sandwich over the windows"
                    .into(),
            ),
        );
        let mut t = Table::new();
        t.insert("status".into(), Value::String(r.status.name()));
        t.insert("rounds".into(), Value::Integer(r.rounds as i64));
        t.insert("iterations".into(), Value::Integer(r.iterations as i64));
        t.insert("simulations".into(), Value::Integer(r.simulations as i64));
        t.insert("windows".into(), Value::Integer(r.windows as i64));
        t.insert(
            "down_weighted".into(),
            Value::Integer(r.down_weighted as i64),
        );
        t.insert("dropped".into(), Value::Integer(r.dropped as i64));
        t.insert("assumptions".into(), Value::String(r.assumptions.clone()));
        t.insert("rms_angle_start".into(), floats(&r.rms_angle.0));
        t.insert("rms_angle".into(), floats(&r.rms_angle.1));
        let mut sep = Table::new();
        for (n, v) in PARAM_NAMES.iter().zip(r.separable.values()) {
            sep.insert((*n).into(), Value::Float(v));
        }
        t.insert("separable".into(), Value::Table(sep));
        fit.insert("shooting".into(), Value::Table(t));
    }
    fit.insert("residuals".into(), Value::Integer(report.residuals as i64));
    fit.insert(
        "evaluations".into(),
        Value::Integer(report.evaluations as i64),
    );
    fit.insert(
        "condition_number".into(),
        Value::Float(report.condition_number),
    );
    fit.insert("rms_tau".into(), floats(&report.rms));
    if let Some(v) = report.validation_rms {
        fit.insert("validation_rms_tau".into(), floats(&v));
    }
    for p in &report.parameters {
        let mut t = Table::new();
        t.insert("std_error".into(), Value::Float(p.std_error));
        t.insert("ci95".into(), floats(&[p.ci95.0, p.ci95.1]));
        if !p.unit.is_empty() {
            t.insert("unit".into(), Value::String(p.unit.into()));
        }
        if p.at_bound {
            t.insert("at_bound".into(), Value::Boolean(true));
        }
        if let Some(note) = p.spec().note {
            t.insert("note".into(), Value::String(note.into()));
        }
        if !p.determined {
            t.insert("determined".into(), Value::Boolean(false));
            if let Some(r) = &p.reason {
                t.insert("reason".into(), Value::String(r.clone()));
            }
            if let Some(x) = &p.experiment {
                t.insert("experiment".into(), Value::String(x.clone()));
            }
        }
        if let Some(raw) = p.uncorrected {
            t.insert("uncorrected".into(), Value::Float(raw));
        }
        if p.statistical_error != p.std_error {
            t.insert(
                "statistical_std_error".into(),
                Value::Float(p.statistical_error),
            );
        }
        fit.insert(p.name.into(), Value::Table(t));
    }
    if let Some(c) = &report.checks {
        fit.insert("checks".into(), Value::Table(checks_table(c)));
    }
    if let Some(o) = &report.offset {
        let mut t = Table::new();
        t.insert("value".into(), floats(&o.value));
        t.insert("std_error".into(), floats(&o.std_error));
        let ci = o.ci95();
        t.insert("ci95_joint1".into(), floats(&[ci[0].0, ci[0].1]));
        t.insert("ci95_joint2".into(), floats(&[ci[1].0, ci[1].1]));
        t.insert("unit".into(), Value::String("N·m".into()));
        t.insert("rounds".into(), Value::Integer(o.rounds as i64));
        t.insert("converged".into(), Value::Boolean(o.converged));
        t.insert(
            "note".into(),
            Value::String(
                "logged torque less the model's; the other values are fitted to the logs with \
                 it taken off"
                    .into(),
            ),
        );
        fit.insert("torque_offset".into(), Value::Table(t));
    }
    let mut corr = Table::new();
    corr.insert(
        "names".into(),
        Value::Array(
            PARAM_NAMES
                .iter()
                .map(|n| Value::String((*n).into()))
                .collect(),
        ),
    );
    let rows = (0..report.correlation.nrows())
        .map(|r| {
            let row: Vec<f64> = (0..report.correlation.ncols())
                .map(|c| {
                    let x = report.correlation[(r, c)];
                    // TOML has nan, but a reader may not: write 0 for undefined entries.
                    if x.is_finite() {
                        (x * 1e4).round() / 1e4
                    } else {
                        0.0
                    }
                })
                .collect();
            floats(&row)
        })
        .collect();
    corr.insert("matrix".into(), Value::Array(rows));
    fit.insert("correlation".into(), Value::Table(corr));
    FittedParams {
        gaussian: Some(report.gaussian),
        fit: Some(fit),
        ..report.estimate.fitted()
    }
}

/// The `[fit.checks]` table: what the checks of [`crate::checks`] found.
fn checks_table(c: &Checks) -> Table {
    let mut t = Table::new();
    t.insert("model_error".into(), Value::Boolean(c.model_error()));
    t.insert(
        "findings".into(),
        Value::Array(
            c.findings
                .iter()
                .map(|f| Value::String(format!("{}: {}", f.kind.name(), f.message)))
                .collect(),
        ),
    );
    t.insert(
        "notes".into(),
        Value::Array(
            c.notes
                .iter()
                .map(|f| Value::String(format!("{}: {}", f.kind.name(), f.message)))
                .collect(),
        ),
    );
    t.insert("rms_tau".into(), floats(&c.rms));
    if c.residual_of_separable {
        // `rms_tau` and the residual's mean are the separable start's (`Checks::rms`).
        t.insert(
            "residual_of".into(),
            Value::String("separable start".into()),
        );
    }
    insert_mean(&mut t, "", &c.mean);
    t.insert("noise_floor_tau".into(), floats(&c.noise_floor));
    if let Some(n) = c.noise.first() {
        t.insert("torque_sigma".into(), floats(&n.torque_sigma));
        if let Some(counts) = n.counts() {
            t.insert("encoder_counts".into(), Value::Integer(counts as i64));
        }
    }
    match &c.twin {
        Some(Ok(twin)) => {
            t.insert("twin_rms_tau".into(), floats(&twin.rms));
            insert_mean(&mut t, "twin_", &twin.mean);
            t.insert("twin_drive".into(), drive_table(&twin.drive));
        }
        Some(Err(why)) => {
            t.insert("twin".into(), Value::String(why.clone()));
        }
        None => {}
    }
    if let Some(r) = c.residual_ratio() {
        t.insert("residual_over_twin".into(), floats(&r));
    }
    if let Some(r) = c.third_residual_ratio() {
        t.insert("residual_over_third_twin".into(), floats(&r));
    }
    match &c.halves {
        Some(Ok(h)) => {
            let z: Vec<f64> =
                h.z.iter()
                    .map(|z| if z.is_finite() { *z } else { 0.0 })
                    .collect();
            t.insert("halves_z".into(), floats(&z));
        }
        Some(Err(why)) => {
            t.insert("halves".into(), Value::String(why.clone()));
        }
        None => {}
    }
    if let Some(Ok(twin)) = &c.twin {
        // Of the report's own values only: a refinement's checks correct the separable
        // estimate it started from, not its values.
        match twin.correction.as_ref().filter(|_| c.widened_by_twin) {
            Some(Ok(_)) => {
                t.insert("bias_corrected".into(), Value::Boolean(true));
            }
            Some(Err(why)) => {
                t.insert("bias_correction".into(), Value::String(why.clone()));
            }
            None => {}
        }
        match &twin.drive_spread {
            Some(Ok(third)) => {
                t.insert("drive_spread".into(), floats(&third.error));
                t.insert("third_twin_rms_tau".into(), floats(&third.rms));
                t.insert("third_twin_drive".into(), drive_table(&third.drive));
            }
            Some(Err(why)) => {
                t.insert("drive_spread".into(), Value::String(why.clone()));
            }
            None => {}
        }
    }
    if let Some(d) = &c.separable_difference {
        t.insert("separable_difference".into(), floats(d));
    }
    match &c.own_twin {
        Some(Ok(own)) => {
            t.insert("own_twin_method".into(), Value::String(own.method.into()));
            t.insert("own_twin_error".into(), floats(&own.error));
            if let Some(r) = own.residual_ratio {
                t.insert("own_twin_residual_ratio".into(), Value::Float(r));
            }
        }
        Some(Err(why)) => {
            t.insert("own_twin".into(), Value::String(why.clone()));
        }
        None => {}
    }
    t.insert("interval_scale_factor".into(), Value::Float(c.scale_factor));
    t.insert(
        "intervals_widened_by_twin".into(),
        Value::Boolean(c.widened_by_twin),
    );
    t
}

/// A twin's drive: its path correction's gains relative to the paper's PID, and its
/// feedforward's cut-off relative to the position filter's.
fn drive_table(d: &TwinDrive) -> Value {
    let mut t = Table::new();
    t.insert("gain_scale".into(), Value::Float(d.gain_scale));
    t.insert(
        "feedforward_cutoff".into(),
        Value::Float(d.feedforward_cutoff),
    );
    Value::Table(t)
}

/// A residual mean per joint with its standard error, as `{prefix}residual_mean_tau` and
/// `{prefix}residual_mean_std_error` (0 where the standard error is not finite).
fn insert_mean(t: &mut Table, prefix: &str, mean: &[(f64, f64); 2]) {
    t.insert(
        format!("{prefix}residual_mean_tau"),
        floats(&mean.map(|m| m.0)),
    );
    t.insert(
        format!("{prefix}residual_mean_std_error"),
        floats(&mean.map(|m| if m.1.is_finite() { m.1 } else { 0.0 })),
    );
}

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

/// The parameters a fitted-parameter file marks as not determined (`determined = false`
/// in `[fit.<name>]`), each with its `reason` (empty where the file gives none), in the
/// order of [`PARAM_NAMES`].
pub fn undetermined(params: &FittedParams) -> Vec<(&'static str, String)> {
    let Some(fit) = &params.fit else {
        return Vec::new();
    };
    PARAM_NAMES
        .iter()
        .filter_map(|name| {
            let t = fit.get(*name)?.as_table()?;
            let determined = t.get("determined").and_then(Value::as_bool).unwrap_or(true);
            (!determined).then(|| {
                let reason = t.get("reason").and_then(Value::as_str).unwrap_or("");
                (*name, reason.to_owned())
            })
        })
        .collect()
}

/// Serialise a fitted-parameter file.
pub fn fitted_toml(params: &FittedParams) -> Result<String, IdentifyError> {
    toml::to_string(params).map_err(|e| IdentifyError::setting("fitted parameters", e.to_string()))
}
