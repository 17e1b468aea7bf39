//! Pictures of pinball tables (`pinball`'s worlds): PNG and SVG through
//! plotters, in the maze pictures' colours.
//!
//! A table is the unit square with y down, as its configuration writes it,
//! so the picture's rows follow y directly. It is drawn [`SIDE`] pixels a
//! side (or at the scene's `scale`, pixels per table unit) inside a margin
//! of [`MARGIN`] pixels, back to front:
//!
//! - the table white, its edge a thin outline;
//! - the polygons filled dark;
//! - the target as an orange disc of its radius;
//! - each start as a green disc of the ball's radius;
//! - when the scene holds a ball, the ball as a blue disc of its radius.
//!
//! Nothing depends on time or randomness: the same scene gives the same
//! bytes.

use std::path::Path;

use super::{picture_rgb, picture_svg, write_picture, Format, Picture, RenderError, Shape};
use super::{FREE, GOAL, START, TRAJECTORY, WALL};
use crate::spec;

/// Pixels a side of the table, margins excluded.
pub const SIDE: f64 = 600.0;
/// Pixels around the table.
pub const MARGIN: i32 = 12;

/// What to draw: a table and, perhaps, the ball on it.
#[derive(Clone, Debug, PartialEq)]
pub struct TableScene {
    pub table: spec::Table,
    /// The ball's centre.
    pub ball: Option<(f64, f64)>,
    /// Pixels per table unit; `None` draws the table [`SIDE`] pixels a side.
    pub scale: Option<f64>,
}

impl TableScene {
    /// The checked table with no ball on it.
    pub fn from_spec(table: &spec::Table) -> TableScene {
        TableScene {
            table: table.clone(),
            ball: None,
            scale: None,
        }
    }
}

/// The table scene laid out in pixels.
pub fn table_layout(scene: &TableScene) -> Result<Picture, RenderError> {
    let scale = scene.scale.unwrap_or(SIDE);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(RenderError::Draw(format!(
            "{scale} pixels per table unit cannot be drawn"
        )));
    }
    let at = |x: f64, y: f64| -> (i32, i32) {
        const FAR: f64 = (1 << 24) as f64;
        let px = |v: f64| (v * scale).round().clamp(-FAR, FAR) as i32;
        (MARGIN + px(x), MARGIN + px(y))
    };
    let len = |units: f64, min: u32| ((units * scale).round().clamp(0.0, 1e6) as u32).max(min);
    let side = at(1.0, 1.0).0;
    let (width, height) = ((side + MARGIN) as u32, (side + MARGIN) as u32);
    let mut shapes = vec![Shape::Rect {
        x0: 0,
        y0: 0,
        x1: width as i32,
        y1: height as i32,
        color: FREE,
        filled: true,
    }];
    let (o, e) = (at(0.0, 0.0), at(1.0, 1.0));
    shapes.push(Shape::Line {
        points: vec![o, (e.0, o.1), e, (o.0, e.1), o],
        color: WALL,
        width: 1,
    });
    let t = &scene.table;
    for poly in &t.polygons {
        shapes.push(Shape::Polygon {
            points: poly.iter().map(|p| at(p.x, p.y)).collect(),
            color: WALL,
        });
    }
    shapes.push(Shape::Circle {
        centre: at(t.target.x, t.target.y),
        radius: len(t.target_radius, 2),
        color: GOAL,
    });
    for s in &t.starts {
        shapes.push(Shape::Circle {
            centre: at(s.x, s.y),
            radius: len(t.ball, 2),
            color: START,
        });
    }
    if let Some((x, y)) = scene.ball.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        shapes.push(Shape::Circle {
            centre: at(x, y),
            radius: len(t.ball, 2),
            color: TRAJECTORY[0],
        });
    }
    Ok(Picture { width, height, shapes })
}

/// The table scene as an SVG document.
pub fn table_svg(scene: &TableScene) -> Result<String, RenderError> {
    picture_svg(&table_layout(scene)?)
}

/// The table scene as RGB pixels, with its width and height.
pub fn table_rgb(scene: &TableScene) -> Result<(Vec<u8>, u32, u32), RenderError> {
    picture_rgb(&table_layout(scene)?)
}

/// The picture's size in pixels for `scene`.
pub fn table_size(scene: &TableScene) -> Result<(u32, u32), RenderError> {
    table_layout(scene).map(|p| (p.width, p.height))
}

/// Write the table scene to `path` as PNG or SVG, by its extension. Nothing
/// is written when the scene cannot be drawn.
pub fn write_table(scene: &TableScene, path: &Path) -> Result<(), RenderError> {
    Format::from_path(path).ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
    write_picture(&table_layout(scene)?, path)
}

/// The table as text for a terminal, `cols` characters across and `rows`
/// down inside a `+--+` frame (a terminal cell is about twice as tall as
/// wide, so `cols = 2 · rows` keeps the square): a cell is `#` where the
/// picture has a polygon pixel inside it, else `*` on the target disc; a start's
/// cell is `s`, the target's centre `G` and the ball, when the scene has
/// one, `o`. It samples the picture [`table_layout`] draws, so text and picture
/// cannot disagree.
pub fn table_text(scene: &TableScene, cols: usize, rows: usize) -> Result<String, RenderError> {
    let (cols, rows) = (cols.clamp(4, 400), rows.clamp(2, 200));
    // 4 pixels a character across, 8 down
    let scale = (4 * cols) as f64;
    let sampled = TableScene {
        scale: Some(scale),
        ball: None,
        ..scene.clone()
    };
    let (pixels, w, _) = table_rgb(&sampled)?;
    let mut grid = vec![vec![' '; cols]; rows];
    let m = MARGIN as usize;
    let side = m + (scale as usize);
    let px = |x: usize, y: usize| {
        // the table's outline is drawn in the walls' colour: not a polygon
        if x <= m || y <= m || x >= side || y >= side {
            return None;
        }
        let i = 3 * (y * w as usize + x);
        pixels.get(i..i + 3).map(|p| (p[0], p[1], p[2]))
    };
    for (r, line) in grid.iter_mut().enumerate() {
        let (y0, y1) = (
            m + (r as f64 * scale / rows as f64).ceil() as usize,
            m + ((r + 1) as f64 * scale / rows as f64).floor() as usize,
        );
        for (c, ch) in line.iter_mut().enumerate() {
            // a wall anywhere inside the cell shows (thin polygons too), then the target's disc
            let inside = || (y0..y1.max(y0 + 1)).flat_map(|y| (m + 4 * c..m + 4 * c + 4).map(move |x| (x, y)));
            *ch = if inside().any(|(x, y)| px(x, y) == Some(WALL)) {
                '#'
            } else if inside().any(|(x, y)| px(x, y) == Some(GOAL)) {
                '*'
            } else {
                ' '
            };
        }
    }
    let cell = |x: f64, y: f64| {
        let inside = x.is_finite() && y.is_finite() && (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y);
        inside.then_some(((x * cols as f64) as usize, (y * rows as f64) as usize))
    };
    let t = &scene.table;
    for p in &t.starts {
        if let Some((c, r)) = cell(p.x, p.y) {
            grid[r][c] = 's';
        }
    }
    if let Some((c, r)) = cell(t.target.x, t.target.y) {
        grid[r][c] = 'G';
    }
    if let Some((c, r)) = scene.ball.and_then(|(x, y)| cell(x, y)) {
        grid[r][c] = 'o';
    }
    let edge = format!("+{}+\n", "-".repeat(cols));
    let mut out = edge.clone();
    for line in grid {
        out.push('|');
        out.extend(line);
        out.push_str("|\n");
    }
    out.push_str(&edge);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> spec::Table {
        let p = |x: f64, y: f64| spec::Point { x, y };
        spec::Table {
            doc: None,
            ball: 0.02,
            target: p(0.9, 0.2),
            target_radius: 0.04,
            starts: vec![p(0.2, 0.9)],
            polygons: vec![vec![p(0.45, 0.45), p(0.55, 0.45), p(0.55, 0.55), p(0.45, 0.55)]],
        }
    }

    fn pixel(rgb: &[u8], w: u32, x: i32, y: i32) -> (u8, u8, u8) {
        let i = 3 * (y as usize * w as usize + x as usize);
        (rgb[i], rgb[i + 1], rgb[i + 2])
    }

    #[test]
    fn polygons_target_start_and_ball_are_where_the_table_puts_them() {
        let mut scene = TableScene::from_spec(&table());
        scene.ball = Some((0.3, 0.3));
        let (rgb, w, h) = table_rgb(&scene).expect("drawn");
        assert_eq!((w, h), (624, 624));
        let at = |x: f64, y: f64| (MARGIN + (x * SIDE) as i32, MARGIN + (y * SIDE) as i32);
        let (x, y) = at(0.5, 0.5);
        assert_eq!(pixel(&rgb, w, x, y), WALL, "inside the square");
        let (x, y) = at(0.9, 0.2);
        assert_eq!(pixel(&rgb, w, x, y), GOAL, "the target, y down");
        let (x, y) = at(0.2, 0.9);
        assert_eq!(pixel(&rgb, w, x, y), START, "the start");
        let (x, y) = at(0.3, 0.3);
        assert_eq!(pixel(&rgb, w, x, y), TRAJECTORY[0], "the ball");
        let (x, y) = at(0.7, 0.7);
        assert_eq!(pixel(&rgb, w, x, y), FREE, "free table");
        let svg = table_svg(&scene).expect("an SVG");
        assert!(
            svg.starts_with("<svg") && svg.contains("<polygon"),
            "{}",
            &svg[..200.min(svg.len())]
        );
        assert_eq!(table_svg(&scene).expect("again"), svg, "the same bytes");
    }

    #[test]
    fn the_text_table_shows_the_polygons_target_start_and_ball() {
        let mut scene = TableScene::from_spec(&table());
        scene.ball = Some((0.3, 0.3));
        let text = table_text(&scene, 40, 20).expect("drawn");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 22, "{text}");
        assert_eq!(lines[0], format!("+{}+", "-".repeat(40)));
        let at = |c: usize, r: usize| lines[r + 1].chars().nth(c + 1).expect("in the frame");
        // the square from 0.45 to 0.55, its edges' pixels included
        assert_eq!((at(18, 9), at(22, 10)), ('#', '#'), "the square\n{text}");
        assert_eq!(
            (at(17, 9), at(23, 10), at(19, 8), at(19, 11)),
            (' ', ' ', ' ', ' '),
            "around it\n{text}"
        );
        assert_eq!(at(36, 4), 'G', "the target's centre\n{text}");
        assert_eq!(at(35, 4), '*', "its disc\n{text}");
        assert_eq!(at(8, 18), 's', "the start\n{text}");
        assert_eq!(at(12, 6), 'o', "the ball\n{text}");
        assert_eq!(
            text.matches('#').count(),
            10,
            "5 x 2 cells of polygon, no outline\n{text}"
        );
        // a polygon thinner than a cell still shows
        let mut thin = table();
        thin.polygons.push(vec![
            spec::Point { x: 0.1, y: 0.31 },
            spec::Point { x: 0.3, y: 0.31 },
            spec::Point { x: 0.3, y: 0.315 },
        ]);
        let text = table_text(&TableScene::from_spec(&thin), 40, 20).expect("drawn");
        assert!(text.lines().nth(7).is_some_and(|l| l.contains("###")), "{text}");
    }
}
