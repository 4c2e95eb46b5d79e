//! PNG figures with plotters.

use std::ops::Range;
use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use scara_models::Trajectory;

use crate::output::Outputs;

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// One curve of a figure.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points `(t, y)`.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (for references).
    pub dashed: bool,
}

impl Series {
    /// A solid curve.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            dashed: false,
        }
    }
}

/// A panel: title, axis label and curves.
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// Y axis label.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
}

const COLORS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

fn range_of(series: &[Series], pick: impl Fn(&(f64, f64)) -> f64) -> Range<f64> {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.points.iter().map(&pick))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad)..(hi + pad)
}

/// Draw `panels` stacked vertically into a PNG at `path`, staged in `out`.
pub fn panels(out: &Outputs, path: &Path, panels: &[Panel]) -> Result<()> {
    out.stage(path, |temp| {
        let height = 360 * panels.len() as u32;
        let root = BitMapBackend::new(temp, (1100, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        let areas = root.split_evenly((panels.len(), 1));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(area, panel).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        }
        root.present()
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        Ok(())
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let x = range_of(&panel.series, |p| p.0);
    let y = range_of(&panel.series, |p| p.1);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(panel.y_label.as_str())
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (k, s) in panel.series.iter().enumerate() {
        let color = if s.dashed {
            BLACK
        } else {
            COLORS[k % COLORS.len()]
        };
        let style = color.stroke_width(if s.dashed { 1 } else { 2 });
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))?
        };
        drawn.label(s.label.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
        });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Points of a per-sample quantity of a run.
pub fn curve(run: &Trajectory, f: impl Fn(&scara_models::sim::Sample) -> f64) -> Vec<(f64, f64)> {
    run.samples.iter().map(|s| (s.t, f(s))).collect()
}

/// Tracking error (degrees) and torque (N·m) of both joints.
pub fn error_and_torque(out: &Outputs, path: &Path, title: &str, run: &Trajectory) -> Result<()> {
    let errors = Panel {
        title: format!("{title}: tracking error"),
        y_label: "e (deg)".into(),
        series: (0..2)
            .map(|i| Series::new(format!("e{}", i + 1), curve(run, |s| s.error()[i] * DEG)))
            .collect(),
    };
    let torques = Panel {
        title: format!("{title}: joint torque"),
        y_label: "tau (N m)".into(),
        series: (0..2)
            .map(|i| Series::new(format!("tau{}", i + 1), curve(run, |s| s.tau[i])))
            .collect(),
    };
    panels(out, path, &[errors, torques])
}
