//! The study's figures, in the manner of the paper's Figs. 2–9 and 19–26, and ‖Φ‖ against ρ.

use std::path::Path;

use anyhow::Result;
use scara_models::certificate;
use scara_models::sim::Sample;
use scara_models::{ControlLaw, ControlLawKind, FrictionModel};

use super::render::compensation_label;
use super::study::{Outcome, Results, Study, COMPENSATIONS, PAYLOADS, SINE_DURATION};
use crate::output::Outputs;
use crate::plot::{self, Panel, Series};

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Draws one figure of the results into a PNG, staged in the outputs.
pub type Figure = fn(&Results, &Outputs, &Path) -> Result<()>;

/// Every figure: its file name and how to draw it.
pub const FIGURES: [(&str, Figure); 9] = [
    ("fig02_03_step_response.png", fig_step),
    ("fig04_05_sine_tracking.png", fig_sine_tracking),
    ("fig06_07_sine_error.png", fig_sine_error),
    ("fig08_09_sine_torque.png", fig_sine_torque),
    ("fig19_20_friction_compensation.png", fig_compensation),
    ("fig21_22_payload_0kg.png", |r, o, p| {
        fig_payload(r, o, p, 0)
    }),
    ("fig23_24_payload_0.5kg.png", |r, o, p| {
        fig_payload(r, o, p, 1)
    }),
    ("fig25_26_payload_1kg.png", |r, o, p| {
        fig_payload(r, o, p, 2)
    }),
    ("certificate_phi.png", fig_phi),
];

/// A per-joint quantity of a recorded sample, for plotting.
type JointValue<'a> = &'a dyn Fn(&Sample, usize) -> f64;

fn joint_panels(
    title: &str,
    y_label: &str,
    outcomes: &[(&str, &Outcome)],
    value: impl Fn(&Sample, usize) -> f64,
    reference: Option<JointValue>,
) -> Vec<Panel> {
    (0..2)
        .map(|i| {
            let mut series: Vec<Series> = outcomes
                .iter()
                .map(|(label, o)| Series::new(*label, plot::curve(&o.run, |s| value(s, i))))
                .collect();
            if let (Some(reference), Some((_, first))) = (reference, outcomes.first()) {
                series.push(Series {
                    label: "reference".into(),
                    points: plot::curve(&first.run, |s| reference(s, i)),
                    dashed: true,
                });
            }
            Panel {
                title: format!("{title}, joint {}", i + 1),
                y_label: y_label.into(),
                series,
            }
        })
        .collect()
}

fn by_controller(results: &Results, study: Study) -> Vec<(&'static str, &Outcome)> {
    ControlLawKind::ALL
        .iter()
        .map(|&k| (k.label(), results.get(study, k)))
        .collect()
}

fn fig_step(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Step);
    let panels = joint_panels(
        "Step response (Figs. 2-3)",
        "angle (deg)",
        &o,
        |s, i| s.x[i] * DEG,
        Some(&|s, i| s.input.reference.q[i] * DEG),
    );
    plot::panels(out, path, &panels)
}

fn fig_sine_tracking(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index: 0 });
    let panels = joint_panels(
        "Sinusoid tracking (Figs. 4-5)",
        "angle (deg)",
        &o,
        |s, i| s.x[i] * DEG,
        Some(&|s, i| s.input.reference.q[i] * DEG),
    );
    plot::panels(out, path, &panels)
}

fn fig_sine_error(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index: 0 });
    let panels = joint_panels(
        "Tracking error (Figs. 6-7)",
        "e (deg)",
        &o,
        |s, i| s.error()[i] * DEG,
        None,
    );
    plot::panels(out, path, &panels)
}

fn fig_sine_torque(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index: 0 });
    let panels = joint_panels(
        "Control torque (Figs. 8-9)",
        "tau (N m)",
        &o,
        |s, i| s.tau[i],
        None,
    );
    plot::panels(out, path, &panels)
}

fn fig_compensation(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let o: Vec<(&str, &Outcome)> = (0..COMPENSATIONS.len())
        .map(|k| (compensation_label(COMPENSATIONS[k]), r.compensation(k)))
        .collect();
    let panels = joint_panels(
        "NRC tracking error by friction compensation (Figs. 19-20)",
        "e (deg)",
        &o,
        |s, i| s.error()[i] * DEG,
        None,
    );
    plot::panels(out, path, &panels)
}

fn fig_payload(r: &Results, out: &Outputs, path: &Path, payload_index: usize) -> Result<()> {
    let o = by_controller(r, Study::Sine { payload_index });
    let title = format!("Tracking error, {} kg payload", PAYLOADS[payload_index]);
    let panels = joint_panels(&title, "e (deg)", &o, |s, i| s.error()[i] * DEG, None);
    plot::panels(out, path, &panels)
}

fn fig_phi(r: &Results, out: &Outputs, path: &Path) -> Result<()> {
    let mut series = Vec::new();
    for (k, &payload) in PAYLOADS.iter().enumerate() {
        let o = r.sine(k, ControlLawKind::Nrc);
        series.push(Series::new(
            format!("NRC, {payload} kg, full compensation"),
            phi_curve(o),
        ));
    }
    let none = COMPENSATIONS
        .iter()
        .position(|&c| c == FrictionModel::None)
        .expect("none is a compensation");
    series.push(Series::new(
        "NRC, 0 kg, no compensation",
        phi_curve(r.compensation(none)),
    ));
    let rho = r
        .sine(0, ControlLawKind::Nrc)
        .certificate
        .map_or(2.0, |c| c.rho);
    series.push(Series {
        label: format!("rho = {rho}"),
        points: vec![(0.0, rho), (SINE_DURATION, rho)],
        dashed: true,
    });
    plot::panels(
        out,
        path,
        &[Panel {
            title: "Lumped uncertainty |Phi| (26) along the sinusoid runs".into(),
            y_label: "|Phi| (N m)".into(),
            series,
        }],
    )
}

fn phi_curve(o: &Outcome) -> Vec<(f64, f64)> {
    let ControlLaw::Nrc(nrc) = &o.scenario.law else {
        return Vec::new();
    };
    plot::curve(&o.run, |s| {
        certificate::uncertainty(&o.scenario.plant, nrc, s).norm()
    })
}
