//! Sensitivity figures of a sweep: a final metric against each swept value,
//! the mean over seeds with a bar of ± one population standard deviation,
//! one line per series of the other values (RGL's appendix E, Figure 12).
//!
//! Inputs are plain data, one [`Panel`] per (metric, swept parameter); a
//! value that is not a number is placed by its rank, labelled with its text.
//! Drawn with plotters in the embedded font, PNG or SVG by the extension,
//! in memory and written whole: the same panels give the same bytes.

use std::path::Path;

use plotters::chart::ChartBuilder;
use plotters::coord::Shift;
use plotters::element::{Circle, PathElement};
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, RGBColor, SVGBackend};
use plotters::style::{Color, IntoFont, TextStyle};

use super::plot::{font, stats, PlotError, FAMILY, PALETTE, PANEL};
use super::{Format, RenderError};

/// One line of a panel: `(x position, seed, value)` points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, u64, f64)>,
}

/// A final metric against one swept parameter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    pub title: String,
    /// The swept parameter (`rgl.planner.eta_node`).
    pub x_label: String,
    /// The metric.
    pub y_label: String,
    /// The tick text at each x position (the values as the tables write them).
    pub ticks: Vec<(f64, String)>,
    pub lines: Vec<Line>,
    /// The y axis; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
}

fn text(size: f64) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&RGBColor(0x21, 0x21, 0x21))
}

fn draw_error<E: std::error::Error + Send + Sync>(e: plotters::drawing::DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Render(RenderError::Draw(e.to_string()))
}

/// Write `panels` to `path` in a grid of `columns`.
pub fn figure(panels: &[Panel], columns: usize, path: &Path) -> Result<(), PlotError> {
    let format = Format::from_path(path).ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
    if panels.is_empty() {
        return Err(PlotError::NoPlots);
    }
    if let Some(p) = panels.iter().find(|p| p.lines.iter().all(|l| l.points.is_empty())) {
        return Err(PlotError::NoSeries { title: p.title.clone() });
    }
    font()?;
    let columns = columns.clamp(1, panels.len());
    let rows = panels.len().div_ceil(columns);
    let size = (PANEL.0 * columns as u32, PANEL.1 * rows as u32);
    let write_error = |reason: String| {
        PlotError::Render(RenderError::Write {
            path: path.to_path_buf(),
            reason,
        })
    };
    let bytes = match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
                paint(&root, panels, columns, rows)?;
                root.present().map_err(draw_error)?;
            }
            s.into_bytes()
        }
        Format::Png => {
            let mut pixels = vec![0u8; 3 * size.0 as usize * size.1 as usize];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
                paint(&root, panels, columns, rows)?;
                root.present().map_err(|e| write_error(e.to_string()))?;
            }
            super::picture::encode_png(&pixels, size.0, size.1).map_err(write_error)?
        }
    };
    super::picture::write_bytes(path, &bytes).map_err(PlotError::Render)
}

fn paint<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    columns: usize,
    rows: usize,
) -> Result<(), PlotError> {
    let white = RGBColor(0xFF, 0xFF, 0xFF);
    root.fill(&white).map_err(draw_error)?;
    for (cell, panel) in root.split_evenly((rows, columns)).iter().zip(panels) {
        // per line: (x, mean, std) in x order
        let reduced: Vec<Vec<(f64, f64, f64)>> = panel
            .lines
            .iter()
            .map(|l| {
                // `stats` groups by an integer step: x positions are ranked first
                let mut xs: Vec<f64> = l.points.iter().map(|p| p.0).collect();
                xs.sort_by(f64::total_cmp);
                xs.dedup();
                let ranked: Vec<(u64, u64, f64)> = l
                    .points
                    .iter()
                    .map(|&(x, seed, v)| (seed, xs.iter().position(|&u| u == x).unwrap_or(0) as u64, v))
                    .collect();
                stats(&ranked)
                    .into_iter()
                    .filter_map(|s| Some((*xs.get(s.step as usize)?, s.mean, s.std)))
                    .collect()
            })
            .collect();
        let all = || reduced.iter().flatten();
        let (x0, x1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let pad = if x1 > x0 { (x1 - x0) * 0.08 } else { 1.0 };
        let (y0, y1) = panel.y_range.unwrap_or_else(|| {
            let lo = all().map(|p| p.1 - p.2).fold(f64::INFINITY, f64::min);
            let hi = all().map(|p| p.1 + p.2).fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() && hi > lo {
                (lo - (hi - lo) * 0.05, hi + (hi - lo) * 0.05)
            } else if lo.is_finite() {
                (lo - 1.0, lo + 1.0)
            } else {
                (0.0, 1.0)
            }
        });
        let mut chart = ChartBuilder::on(cell)
            .caption(&panel.title, text(18.0))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), y0..y1)
            .map_err(draw_error)?;
        let ticks = panel.ticks.clone();
        let tick_text = move |x: &f64| {
            ticks
                .iter()
                .find(|(t, _)| (t - x).abs() < 1e-9 * t.abs().max(1.0))
                .map(|(_, s)| s.clone())
                .unwrap_or_default()
        };
        let exact = panel.ticks.len() <= 12;
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(text(13.0))
            .axis_desc_style(text(14.0));
        if exact {
            mesh.x_labels(panel.ticks.len().max(2) * 8)
                .x_label_formatter(&tick_text);
        }
        mesh.draw().map_err(draw_error)?;
        for (k, (line, points)) in panel.lines.iter().zip(&reduced).enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let colour = RGBColor(c.0, c.1, c.2);
            let path: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(path, colour.stroke_width(2))))
                .map_err(draw_error)?
                .label(line.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
            for &(x, m, s) in points {
                if s > 0.0 {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(x, m - s), (x, m + s)],
                            colour.mix(0.6).stroke_width(2),
                        )))
                        .map_err(draw_error)?;
                }
                chart
                    .draw_series(std::iter::once(Circle::new((x, m), 4, colour.filled())))
                    .map_err(draw_error)?;
            }
        }
        chart
            .configure_series_labels()
            .label_font(text(12.0))
            .background_style(white.mix(0.85))
            .border_style(RGBColor(0xBD, 0xBD, 0xBD))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}
