//! The fitted-parameter file (`--params`) and atomic file writing.

use scara_models::FittedParams;
use toml::{Table, Value};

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
             95 % intervals from the Jacobian at the optimum (batch-means sandwich covariance)"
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
        fit.insert(p.name.into(), Value::Table(t));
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

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

/// Serialise a fitted-parameter file.
pub fn fitted_toml(params: &FittedParams) -> Result<String, IdentifyError> {
    toml::to_string(params).map_err(|e| IdentifyError::setting("fitted parameters", e.to_string()))
}
