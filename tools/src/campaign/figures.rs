//! The campaign's figures: a CDF and a histogram, drawn with plotters as `plot.rs` does.

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

use crate::output::Outputs;
use crate::plot::{register_font, COLORS, FONT_FAMILY};

/// Empirical CDFs of `groups` (label, values), on a log x axis where every value is
/// positive.
pub fn cdf(
    out: &Outputs,
    path: &Path,
    title: &str,
    x_label: &str,
    groups: &[(String, Vec<f64>)],
) -> Result<()> {
    register_font()?;
    let all: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.1.iter().copied())
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo * 0.9, hi * 1.1)
    } else {
        (1e-3, 1.0)
    };
    out.stage(path, |temp| {
        let err = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", path.display());
        let root = BitMapBackend::new(temp, (1000, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT_FAMILY, 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("fraction of runs")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for (k, (label, values)) in groups.iter().enumerate() {
            let mut v: Vec<f64> = values
                .iter()
                .copied()
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            v.sort_by(f64::total_cmp);
            let n = values.len().max(1) as f64;
            let color = COLORS[k % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    v.iter().enumerate().map(|(i, x)| (*x, (i + 1) as f64 / n)),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
        Ok(())
    })
}

/// Histograms of `groups` over `bins` equal bins of `[lo, hi]`, side by side in each bin,
/// with a vertical line at `mark` (e.g. ρ's ratio 1).
#[allow(clippy::too_many_arguments)]
pub fn histogram(
    out: &Outputs,
    path: &Path,
    title: &str,
    x_label: &str,
    groups: &[(String, Vec<f64>)],
    range: (f64, f64),
    bins: usize,
    mark: Option<f64>,
) -> Result<()> {
    register_font()?;
    let (lo, hi) = range;
    let width = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = groups
        .iter()
        .map(|(_, v)| {
            let mut c = vec![0usize; bins];
            for x in v.iter().filter(|x| x.is_finite()) {
                let b = (((x - lo) / width).floor().max(0.0) as usize).min(bins - 1);
                c[b] += 1;
            }
            c
        })
        .collect();
    let top = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    out.stage(path, |temp| {
        let err = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", path.display());
        let root = BitMapBackend::new(temp, (1000, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT_FAMILY, 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("runs")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        let g = groups.len().max(1) as f64;
        for (k, ((label, _), c)) in groups.iter().zip(&counts).enumerate() {
            let color = COLORS[k % COLORS.len()];
            chart
                .draw_series(c.iter().enumerate().map(|(b, n)| {
                    let x0 = lo + b as f64 * width + k as f64 * width / g;
                    Rectangle::new([(x0, 0.0), (x0 + width / g, *n as f64)], color.filled())
                }))
                .map_err(|e| err(&e))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 15, y + 5)], color.filled())
                });
        }
        if let Some(m) = mark {
            chart
                .draw_series(LineSeries::new([(m, 0.0), (m, top)], BLACK.stroke_width(1)))
                .map_err(|e| err(&e))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
        Ok(())
    })
}
