//! One generic chart (lines with interval bands, points with error bars, a fitted line),
//! enough for the paper's four panels. Implements [`crate::plot::Figure`].
//!
//! The legend is drawn in a panel right of the plot, one entry per series, so it never hides
//! data however many series there are; a series may carry a short tag (a real arm's number)
//! that is also written beside each of its points.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{DrawResult, Figure, de, text_style};

/// The colour of simulated-perception bounds (the paper's blue).
pub const BOUND: RGBColor = RGBColor(31, 94, 180);
/// The colour of real-perception points (the paper's purple).
pub const REAL: RGBColor = RGBColor(128, 50, 160);

/// Width of the plot part of a chart, pixels.
const PLOT_W: u32 = 720;
/// Height of a chart, pixels.
const CHART_H: u32 = 520;
/// Pixels per legend character (14 px DejaVu Sans, roughly).
const CHAR_W: f64 = 7.6;
/// Longest legend line, characters; longer labels wrap at spaces onto further lines (never cut).
const LEGEND_CHARS: usize = 48;
/// Height of one legend line, pixels.
const LEGEND_LINE_H: i32 = 18;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// A line through the points with a shaded interval band.
    Line,
    /// Markers with vertical error bars.
    Points,
    /// A dashed straight line through the points (a fit).
    Dashed,
    /// Horizontal error bars: each point's `lo..hi` is an interval in x at height `y` (a
    /// predicted value's interval beside a measured one's vertical bar).
    HBar,
    /// Open circles without error bars (a secondary placement, e.g. a model card's proxy).
    Hollow,
    /// A thin solid line through the points, no markers (joins two placements of one arm).
    Link,
    /// Thin vertical bars from `lo` to `hi` with short caps, no markers (the range of a value
    /// over replicates, e.g. the worlds).
    Range,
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
    /// A short text written beside every point (and leading the legend entry), if any.
    pub tag: Option<String>,
    /// Texts written under each point, in point order (e.g. a bucket's `n`); empty for none.
    pub point_labels: Vec<String>,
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

impl Chart {
    /// The legend text of every series with a label, in drawing order (what the legend panel
    /// shows; a series with an empty label has no entry).
    pub fn legend(&self) -> Vec<String> {
        self.series.iter().filter(|s| !s.label.is_empty()).map(legend_text).collect()
    }

    fn legend_width(&self) -> u32 {
        let chars = self.legend().iter().map(|l| l.chars().count()).max().unwrap_or(0);
        (chars.min(LEGEND_CHARS) as f64 * CHAR_W + 56.0).clamp(160.0, 560.0) as u32
    }
}

fn legend_text(s: &Series) -> String {
    match &s.tag {
        Some(t) => format!("{t}  {}", s.label),
        None => s.label.clone(),
    }
}

/// `text` broken at spaces into lines of at most [`LEGEND_CHARS`] characters (a longer word
/// keeps its own line whole).
fn wrap(text: &str) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > LEGEND_CHARS {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    lines.push(line);
    lines
}

/// A y range that fits `values` (points and interval ends) with some room, snapped to a round
/// step and kept within `bounds`; at least `min_span` wide, so a flat curve is not magnified
/// into noise. Empty input gives `bounds`.
pub fn fit_range(values: impl IntoIterator<Item = f64>, bounds: (f64, f64), min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return bounds;
    }
    let pad = (0.08 * (hi - lo)).max(0.02 * min_span);
    let (mut lo, mut hi) = (lo - pad, hi + pad);
    if hi - lo < min_span {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - 0.5 * min_span, mid + 0.5 * min_span);
    }
    // Slide back inside the bounds rather than lose span at an edge (SR near 0 or 100).
    if lo < bounds.0 {
        (lo, hi) = (bounds.0, hi + (bounds.0 - lo));
    }
    if hi > bounds.1 {
        (lo, hi) = ((lo - (hi - bounds.1)).max(bounds.0), bounds.1);
    }
    // Ends snapped to a round number about a twentieth of the span: 5 for tens of points.
    let raw = (hi - lo) / 20.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let lo = ((lo / step).floor() * step).max(bounds.0);
    let hi = ((hi / step).ceil() * step).min(bounds.1);
    (lo, hi)
}

/// An axis label: no decimals for whole numbers, else as few as the value needs.
fn tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else if (10.0 * v - (10.0 * v).round()).abs() < 1e-9 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        (PLOT_W + self.legend_width(), CHART_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(de)?;
        let (plot, legend) = root.split_horizontally(PLOT_W);
        self.draw_plot(&plot)?;
        self.draw_legend(&legend)
    }
}

impl Chart {
    fn draw_plot<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let black = RGBColor(20, 20, 20);
        let caption = match &self.note {
            Some(n) => format!("{}  ({n})", self.title),
            None => self.title.clone(),
        };
        // Wide axes (a swept count, SR in percent) need no decimals; unit axes keep one.
        let wide = self.x_range.1 - self.x_range.0 > 5.0;
        let mut chart = ChartBuilder::on(root)
            .caption(caption, text_style(20.0, black))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(self.x_range.0..self.x_range.1, self.y_range.0..self.y_range.1)
            .map_err(de)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_labels(11)
            .y_labels(11)
            .x_label_formatter(&|v| if wide { format!("{v:.0}") } else { format!("{v:.1}") })
            .y_label_formatter(&|v| tick(*v))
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
                        .map_err(de)?;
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
                        .map_err(de)?;
                }
                Style::HBar => {
                    chart
                        .draw_series(
                            s.points
                                .iter()
                                .map(|p| ErrorBar::new_horizontal(p.y, p.lo, p.x, p.hi, color.stroke_width(2), 10)),
                        )
                        .map_err(de)?;
                }
                Style::Hollow => {
                    chart
                        .draw_series(s.points.iter().map(|p| Circle::new((p.x, p.y), 7, color.stroke_width(2))))
                        .map_err(de)?;
                }
                Style::Link => {
                    chart
                        .draw_series(LineSeries::new(s.points.iter().map(|p| (p.x, p.y)), color.stroke_width(1)))
                        .map_err(de)?;
                }
                Style::Range => {
                    chart
                        .draw_series(
                            s.points
                                .iter()
                                .map(|p| ErrorBar::new_vertical(p.x, p.lo, p.y, p.hi, color.stroke_width(1), 6)),
                        )
                        .map_err(de)?;
                }
                Style::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            s.points.iter().map(|p| (p.x, p.y)),
                            8,
                            6,
                            color.stroke_width(2),
                        ))
                        .map_err(de)?;
                }
            }
            if !s.point_labels.is_empty() {
                let style = text_style(12.0, color);
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .zip(&s.point_labels)
                            .map(|(p, l)| EmptyElement::at((p.x, p.y)) + Text::new(l.clone(), (8, 6), style.clone())),
                    )
                    .map_err(de)?;
            }
            if let Some(tag) = &s.tag {
                let style = text_style(14.0, color);
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .map(|p| EmptyElement::at((p.x, p.y)) + Text::new(tag.clone(), (9, -20), style.clone())),
                    )
                    .map_err(de)?;
            }
        }
        Ok(())
    }

    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let black = RGBColor(20, 20, 20);
        let (x0, mut y) = (8i32, 64i32);
        for s in self.series.iter().filter(|s| !s.label.is_empty()) {
            let c = s.color;
            match s.style {
                Style::Line => {
                    area.draw(&PathElement::new(vec![(x0, y), (x0 + 24, y)], c.stroke_width(3))).map_err(de)?;
                    area.draw(&Circle::new((x0 + 12, y), 4, c.filled())).map_err(de)?;
                }
                Style::Points => area.draw(&TriangleMarker::new((x0 + 12, y), 8, c.filled())).map_err(de)?,
                Style::HBar => {
                    area.draw(&PathElement::new(vec![(x0 + 2, y), (x0 + 22, y)], c.stroke_width(2))).map_err(de)?;
                }
                Style::Hollow => area.draw(&Circle::new((x0 + 12, y), 6, c.stroke_width(2))).map_err(de)?,
                Style::Link => {
                    area.draw(&PathElement::new(vec![(x0, y), (x0 + 24, y)], c.stroke_width(1))).map_err(de)?;
                }
                Style::Range => {
                    area.draw(&PathElement::new(vec![(x0 + 12, y - 7), (x0 + 12, y + 7)], c.stroke_width(1)))
                        .map_err(de)?;
                    for dy in [-7, 7] {
                        area.draw(&PathElement::new(vec![(x0 + 9, y + dy), (x0 + 15, y + dy)], c.stroke_width(1)))
                            .map_err(de)?;
                    }
                }
                Style::Dashed => {
                    for k in 0..2 {
                        let a = x0 + 14 * k;
                        area.draw(&PathElement::new(vec![(a, y), (a + 9, y)], c.stroke_width(2))).map_err(de)?;
                    }
                }
            }
            let lines = wrap(&legend_text(s));
            for (k, line) in lines.iter().enumerate() {
                let dy = k as i32 * LEGEND_LINE_H;
                area.draw(&Text::new(line.clone(), (x0 + 34, y - 8 + dy), text_style(14.0, black))).map_err(de)?;
            }
            y += 24 + (lines.len() as i32 - 1) * LEGEND_LINE_H;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_ranges_hold_the_values_and_stay_in_bounds() {
        let (lo, hi) = fit_range([31.5, 27.0, 38.0, 33.3], (0.0, 100.0), 10.0);
        assert!(lo <= 27.0 && hi >= 38.0 && lo >= 20.0 && hi <= 45.0, "{lo} {hi}");
        // A flat curve still gets the minimum span; bounds clip it.
        let (lo, hi) = fit_range([0.0, 1.0], (0.0, 100.0), 10.0);
        assert!(lo == 0.0 && (10.0..=15.0).contains(&hi), "{lo} {hi}");
        assert_eq!(fit_range([], (0.0, 100.0), 10.0), (0.0, 100.0));
        assert_eq!(fit_range([0.0, 100.0], (0.0, 100.0), 10.0), (0.0, 100.0));
    }
}
