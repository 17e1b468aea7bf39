//! A laid-out picture — pixel shapes, back to front — painted on a plotters
//! backend: SVG, RGB pixels or a file by its extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::{DashedPathElement, Text};
use plotters::prelude::{
    BitMapBackend, Circle, DrawingArea, DrawingBackend, IntoDrawingArea, PathElement, Polygon, RGBColor, Rectangle,
    SVGBackend, ShapeStyle,
};
use plotters::style::{IntoFont, TextStyle};

use super::{plot, road, Format, RenderError};

/// One pixel shape. Rectangles are half-open: `x0..x1` × `y0..y1`.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Rect {
        x0: i32,
        y0: i32,
        x1: i32,
        y1: i32,
        color: (u8, u8, u8),
        filled: bool,
    },
    Polygon {
        points: Vec<(i32, i32)>,
        color: (u8, u8, u8),
    },
    Circle {
        centre: (i32, i32),
        radius: u32,
        color: (u8, u8, u8),
    },
    Line {
        points: Vec<(i32, i32)>,
        color: (u8, u8, u8),
        width: u32,
    },
    /// A polyline that may cross and retrace itself (a trajectory): SVG
    /// draws it as one polyline; pixels draw it segment by segment with a
    /// disc at each joint, since a thick polyline filled as one outline
    /// leaves gaps where it overlaps itself.
    Path {
        points: Vec<(i32, i32)>,
        color: (u8, u8, u8),
        width: u32,
    },
    Dashed {
        points: Vec<(i32, i32)>,
        color: (u8, u8, u8),
        width: u32,
        dash: u32,
        gap: u32,
    },
    /// Text in the embedded font (road pictures).
    Text {
        text: String,
        at: (i32, i32),
        size: f64,
        color: (u8, u8, u8),
        anchor: road::Anchor,
    },
}

/// A scene laid out in pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub shapes: Vec<Shape>,
}

/// A plotters style from an RGB triple (shared with the road pictures).
pub(crate) fn style(color: (u8, u8, u8), filled: bool, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: RGBColor(color.0, color.1, color.2).into(),
        filled,
        stroke_width: width,
    }
}

/// `points` without repeats of the point before (a step that did not move).
fn distinct(points: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(points.len());
    for &p in points {
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    out
}

/// Paint `picture`; `pixels` for a bitmap backend (see [`Shape::Path`]).
fn paint<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    picture: &Picture,
    pixels: bool,
) -> Result<(), RenderError> {
    let fail = |e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>| RenderError::Draw(e.to_string());
    for shape in &picture.shapes {
        match shape {
            Shape::Rect {
                x0,
                y0,
                x1,
                y1,
                color,
                filled,
            } => area
                .draw(&Rectangle::new([(*x0, *y0), (*x1, *y1)], style(*color, *filled, 1)))
                .map_err(fail)?,
            Shape::Polygon { points, color } => area
                .draw(&Polygon::new(points.clone(), style(*color, true, 0)))
                .map_err(fail)?,
            Shape::Circle { centre, radius, color } => area
                .draw(&Circle::new(*centre, *radius, style(*color, true, 0)))
                .map_err(fail)?,
            Shape::Line { points, color, width } => area
                .draw(&PathElement::new(points.clone(), style(*color, false, *width)))
                .map_err(fail)?,
            Shape::Path { points, color, width } => {
                let points = distinct(points);
                if !pixels || points.len() < 3 {
                    area.draw(&PathElement::new(points, style(*color, false, *width)))
                        .map_err(fail)?;
                    continue;
                }
                for pair in points.windows(2) {
                    area.draw(&PathElement::new(pair.to_vec(), style(*color, false, *width)))
                        .map_err(fail)?;
                }
                if *width >= 3 {
                    for &joint in &points[1..points.len() - 1] {
                        area.draw(&Circle::new(joint, width / 2, style(*color, true, 0)))
                            .map_err(fail)?;
                    }
                }
            }
            Shape::Dashed {
                points,
                color,
                width,
                dash,
                gap,
            } => area
                .draw(&DashedPathElement::new(
                    points.iter().copied(),
                    *dash,
                    *gap,
                    style(*color, false, *width),
                ))
                .map_err(fail)?,
            Shape::Text {
                text,
                at,
                size,
                color,
                anchor,
            } => {
                let color = RGBColor(color.0, color.1, color.2);
                let font = TextStyle::from((plot::FAMILY, *size).into_font())
                    .color(&color)
                    .pos(anchor.pos());
                area.draw(&Text::new(text.clone(), *at, font)).map_err(fail)?
            }
        }
    }
    Ok(())
}

/// Register the embedded font if `picture` has text.
fn fonts_for(picture: &Picture) -> Result<(), RenderError> {
    if picture.shapes.iter().any(|s| matches!(s, Shape::Text { .. })) {
        plot::font().map_err(|_| RenderError::Draw("the embedded font could not be loaded".into()))?;
    }
    Ok(())
}

/// A laid-out picture as an SVG document.
pub(crate) fn picture_svg(picture: &Picture) -> Result<String, RenderError> {
    fonts_for(picture)?;
    let mut text = String::new();
    {
        let area = SVGBackend::with_string(&mut text, (picture.width, picture.height)).into_drawing_area();
        paint(&area, picture, false)?;
        area.present().map_err(|e| RenderError::Draw(e.to_string()))?;
    }
    Ok(text)
}

/// A laid-out picture as RGB pixels, row by row from the top.
pub(crate) fn picture_rgb(picture: &Picture) -> Result<(Vec<u8>, u32, u32), RenderError> {
    fonts_for(picture)?;
    let (w, h) = (picture.width, picture.height);
    let mut pixels = vec![0u8; 3 * w as usize * h as usize];
    {
        let area = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
        paint(&area, picture, true)?;
        area.present().map_err(|e| RenderError::Draw(e.to_string()))?;
    }
    Ok((pixels, w, h))
}

/// RGB pixels as PNG bytes, with the encoder (and settings) plotters
/// saves files with.
pub(crate) fn encode_png(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    use image::ImageEncoder as _;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(pixels, width, height, image::ColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Write a picture's bytes to `path` whole or not at all.
pub(crate) fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    crate::durable::write_atomic(path, bytes).map_err(|e| RenderError::Write {
        path: path.to_path_buf(),
        reason: e.error.to_string(),
    })
}

/// Write a laid-out picture to `path` as PNG or SVG, by its extension,
/// drawn in memory and written atomically.
pub(crate) fn write_picture(picture: &Picture, path: &Path) -> Result<(), RenderError> {
    let format = Format::from_path(path).ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
    let bytes = match format {
        Format::Svg => picture_svg(picture)?.into_bytes(),
        Format::Png => {
            let (pixels, w, h) = picture_rgb(picture)?;
            encode_png(&pixels, w, h).map_err(|reason| RenderError::Write {
                path: path.to_path_buf(),
                reason,
            })?
        }
    };
    write_bytes(path, &bytes)
}
