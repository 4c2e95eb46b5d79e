//! PNG figures with plotters.
//!
//! The text is drawn with DejaVu Sans compiled into the program (plotters' `ab_glyph`
//! renderer, the font from the `dejavu` crate, under the Bitstream Vera / DejaVu licence):
//! no fontconfig or freetype, and the same figures on every machine.

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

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

pub(crate) const COLORS: [RGBColor; 5] = [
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

/// The family every text of the figures asks for: plotters' default for axis labels and
/// legends too.
pub(crate) const FONT_FAMILY: &str = "sans-serif";

/// Make the embedded font the one plotters draws [`FONT_FAMILY`] with; once per process.
pub(crate) fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "the embedded font DejaVu Sans is not a valid TrueType font"
        ))
    }
}

/// Draw `panels` stacked vertically into a PNG at `path`, staged in `out`.
pub fn panels(out: &Outputs, path: &Path, panels: &[Panel]) -> Result<()> {
    register_font()?;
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
        // Even sizes in whole pixels: plotters' ab_glyph renderer places each glyph at
        // `(size/2 + top) as i32`, which shifts tall glyphs off the baseline by a pixel
        // when size/2 is fractional (a raised decimal point in "6.0").
        .caption(&panel.title, (FONT_FAMILY, 20))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Dark pixels of `text` drawn at `px` on a white 400×60 canvas.
    fn ink(text: &str, px: u32) -> usize {
        register_font().unwrap();
        let (w, h) = (400u32, 60u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.draw(&Text::new(text, (10, 10), (FONT_FAMILY, px)))
                .unwrap();
            root.present().unwrap();
        }
        buf.chunks(3).filter(|p| p[0] < 128).count()
    }

    #[test]
    fn text_is_drawn_with_the_embedded_font() {
        let (small, large) = (ink("e (deg) 6.0", 12), ink("e (deg) 6.0", 20));
        assert!(small > 50, "{small} dark pixels");
        assert!(
            large > 2 * small,
            "larger text, more ink: {large} against {small}"
        );
        assert_eq!(ink("", 20), 0);
        // Layout is measured with the same font.
        let (w, _) = FontDesc::from((FONT_FAMILY, 20.0))
            .box_size("NRC tracking error")
            .unwrap();
        assert!((120..260).contains(&w), "width {w} px");
    }
}
