//! One generic chart (lines with interval bands, points with error bars, a fitted line),
//! enough for the paper's four panels. Implements [`crate::plot::Figure`].

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{DrawResult, Figure, de, text_style};

/// The colour of simulated-perception bounds (the paper's blue).
pub const BOUND: RGBColor = RGBColor(31, 94, 180);
/// The colour of real-perception points (the paper's purple).
pub const REAL: RGBColor = RGBColor(128, 50, 160);
/// The colour of fitted lines.
pub const FIT: RGBColor = RGBColor(90, 90, 90);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// A line through the points with a shaded interval band.
    Line,
    /// Markers with vertical error bars.
    Points,
    /// A dashed straight line through the points (a fit).
    Dashed,
}

/// A point with its interval (`lo..hi`, equal to `y` when there is none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pt {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end of the interval.
    pub hi: f64,
}

/// One series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Drawing style.
    pub style: Style,
    /// Colour.
    pub color: RGBColor,
    /// Points, sorted by x for lines.
    pub points: Vec<Pt>,
}

/// A chart: titles, axis ranges and series.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title over the plot.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// x range.
    pub x_range: (f64, f64),
    /// y range.
    pub y_range: (f64, f64),
    /// Series in drawing order.
    pub series: Vec<Series>,
    /// A note under the title (e.g. the fit's R^2).
    pub note: Option<String>,
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        (720, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(de)?;
        let black = RGBColor(20, 20, 20);
        let caption = match &self.note {
            Some(n) => format!("{}  ({n})", self.title),
            None => self.title.clone(),
        };
        let mut chart = ChartBuilder::on(root)
            .caption(caption, text_style(20.0, black))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(self.x_range.0..self.x_range.1, self.y_range.0..self.y_range.1)
            .map_err(de)?;
        let percent = self.y_label.contains('%');
        let y_fmt = move |v: &f64| if percent { format!("{v:.0}") } else { format!("{v:.1}") };
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_labels(11)
            .y_labels(11)
            .x_label_formatter(&|v| format!("{v:.1}"))
            .y_label_formatter(&y_fmt)
            .label_style(text_style(14.0, black))
            .axis_desc_style(text_style(16.0, black))
            .bold_line_style(RGBColor(225, 225, 225))
            .max_light_lines(1)
            .light_line_style(RGBColor(245, 245, 245))
            .draw()
            .map_err(de)?;
        for s in &self.series {
            let color = s.color;
            match s.style {
                Style::Line => {
                    if s.points.len() > 1 {
                        let mut band: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.hi)).collect();
                        band.extend(s.points.iter().rev().map(|p| (p.x, p.lo)));
                        chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.15)))).map_err(de)?;
                    }
                    chart
                        .draw_series(LineSeries::new(s.points.iter().map(|p| (p.x, p.y)), color.stroke_width(3)))
                        .map_err(de)?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
                    chart
                        .draw_series(s.points.iter().map(|p| Circle::new((p.x, p.y), 4, color.filled())))
                        .map_err(de)?;
                }
                Style::Points => {
                    chart
                        .draw_series(
                            s.points
                                .iter()
                                .map(|p| ErrorBar::new_vertical(p.x, p.lo, p.y, p.hi, color.stroke_width(2), 10)),
                        )
                        .map_err(de)?;
                    chart
                        .draw_series(s.points.iter().map(|p| TriangleMarker::new((p.x, p.y), 11, color.filled())))
                        .map_err(de)?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, color.filled()));
                }
                Style::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            s.points.iter().map(|p| (p.x, p.y)),
                            8,
                            6,
                            color.stroke_width(2),
                        ))
                        .map_err(de)?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font(text_style(14.0, black))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()
            .map_err(de)?;
        Ok(())
    }
}
