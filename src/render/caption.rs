//! A title above a laid-out picture and a legend below it: what each
//! colour and mark means, so a picture reads without the code that drew it.
//!
//! [`captioned`] widens the picture when the texts need room (the drawing
//! stays centred), puts the title in a band on top, and flows the legend's
//! keys (a small swatch of the mark, then its text) in rows under the
//! drawing, followed by notes, one line each. Text widths are measured with
//! the embedded font, so the layout is the same wherever reach runs.

use plotters::style::IntoFont;

use super::picture::{Picture, Shape};
use super::road::Anchor;
use super::{plot, RenderError, FREE};

/// What a key's swatch shows.
#[derive(Clone, Debug, PartialEq)]
pub enum Mark {
    /// A line of `width` pixels.
    Line { color: (u8, u8, u8), width: u32 },
    /// A thin dashed line.
    Dashed((u8, u8, u8)),
    /// A small filled disc.
    Dot((u8, u8, u8)),
    /// A filled square.
    Square((u8, u8, u8)),
    /// A disc with a rim of another colour.
    Disc { fill: (u8, u8, u8), rim: (u8, u8, u8) },
    /// A ring, white inside.
    Ring((u8, u8, u8)),
    /// A filled diamond.
    Diamond((u8, u8, u8)),
}

/// One legend entry: a mark and what it means.
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    pub mark: Mark,
    pub text: String,
}

impl Key {
    pub fn new(mark: Mark, text: impl Into<String>) -> Key {
        Key {
            mark,
            text: text.into(),
        }
    }
}

/// The title's and the legend's text.
pub const TEXT: (u8, u8, u8) = (0x21, 0x21, 0x21);
/// Notes under the legend.
pub const NOTE: (u8, u8, u8) = (0x54, 0x6E, 0x7A);
const TITLE_SIZE: f64 = 15.0;
const KEY_SIZE: f64 = 13.0;
const TITLE_BAND: i32 = 30;
const ROW: i32 = 20;
const SWATCH: i32 = 22;
const PAD: i32 = 10;
/// The narrowest captioned picture, so a small maze still has room for its legend.
const MIN_WIDTH: i32 = 420;

/// A text's width in pixels in the embedded font at `size`.
fn text_width(text: &str, size: f64) -> i32 {
    match (plot::FAMILY, size).into_font().box_size(text) {
        Ok((w, _)) => w as i32,
        // a generous estimate, should the font not measure
        Err(_) => (text.chars().count() as f64 * size * 0.62).ceil() as i32,
    }
}

fn moved(shape: &Shape, dx: i32, dy: i32) -> Shape {
    let pts = |p: &[(i32, i32)]| p.iter().map(|&(x, y)| (x + dx, y + dy)).collect();
    match shape.clone() {
        Shape::Rect {
            x0,
            y0,
            x1,
            y1,
            color,
            filled,
        } => Shape::Rect {
            x0: x0 + dx,
            y0: y0 + dy,
            x1: x1 + dx,
            y1: y1 + dy,
            color,
            filled,
        },
        Shape::Polygon { points, color } => Shape::Polygon {
            points: pts(&points),
            color,
        },
        Shape::Circle { centre, radius, color } => Shape::Circle {
            centre: (centre.0 + dx, centre.1 + dy),
            radius,
            color,
        },
        Shape::Line { points, color, width } => Shape::Line {
            points: pts(&points),
            color,
            width,
        },
        Shape::Path { points, color, width } => Shape::Path {
            points: pts(&points),
            color,
            width,
        },
        Shape::Dashed {
            points,
            color,
            width,
            dash,
            gap,
        } => Shape::Dashed {
            points: pts(&points),
            color,
            width,
            dash,
            gap,
        },
        Shape::Text {
            text,
            at,
            size,
            color,
            anchor,
        } => Shape::Text {
            text,
            at: (at.0 + dx, at.1 + dy),
            size,
            color,
            anchor,
        },
    }
}

/// The swatch of `mark` in the box whose left edge is `x` and whose
/// vertical middle is `y`.
fn swatch(mark: &Mark, x: i32, y: i32) -> Vec<Shape> {
    let cx = x + SWATCH / 2 - 2;
    match *mark {
        Mark::Line { color, width } => vec![Shape::Line {
            points: vec![(x, y), (x + SWATCH - 4, y)],
            color,
            width: width.clamp(1, 6),
        }],
        Mark::Dashed(color) => vec![Shape::Dashed {
            points: vec![(x, y), (x + SWATCH - 4, y)],
            color,
            width: 1,
            dash: 4,
            gap: 3,
        }],
        Mark::Dot(color) => vec![Shape::Circle {
            centre: (cx, y),
            radius: 4,
            color,
        }],
        Mark::Square(color) => vec![Shape::Rect {
            x0: cx - 5,
            y0: y - 5,
            x1: cx + 6,
            y1: y + 6,
            color,
            filled: true,
        }],
        Mark::Disc { fill, rim } => vec![
            Shape::Circle {
                centre: (cx, y),
                radius: 6,
                color: rim,
            },
            Shape::Circle {
                centre: (cx, y),
                radius: 4,
                color: fill,
            },
        ],
        Mark::Ring(color) => vec![
            Shape::Circle {
                centre: (cx, y),
                radius: 6,
                color,
            },
            Shape::Circle {
                centre: (cx, y),
                radius: 3,
                color: FREE,
            },
        ],
        Mark::Diamond(color) => vec![Shape::Polygon {
            points: vec![(cx, y - 6), (cx + 6, y), (cx, y + 6), (cx - 6, y)],
            color,
        }],
    }
}

/// `picture` with `title` on top (when given), and `keys` and then `notes`
/// under it.
pub fn captioned(
    picture: Picture,
    title: Option<&str>,
    keys: &[Key],
    notes: &[String],
) -> Result<Picture, RenderError> {
    plot::font().map_err(|_| RenderError::Draw("the embedded font could not be loaded".into()))?;
    let title_width = title.map_or(0, |t| text_width(t, TITLE_SIZE) + 2 * PAD);
    let notes_width = notes
        .iter()
        .map(|n| text_width(n, KEY_SIZE) + 2 * PAD)
        .max()
        .unwrap_or(0);
    let key_widths: Vec<i32> = keys
        .iter()
        .map(|k| SWATCH + 4 + text_width(&k.text, KEY_SIZE))
        .collect();
    let widest_key = key_widths.iter().max().map_or(0, |w| w + 2 * PAD);
    let width = (picture.width as i32)
        .max(MIN_WIDTH)
        .max(title_width.min(1600))
        .max(notes_width.min(1600))
        .max(widest_key);
    let top = if title.is_some() { TITLE_BAND } else { 0 };
    let dx = (width - picture.width as i32) / 2;
    // the keys in rows, left to right, wrapping at the picture's width
    let mut placed = Vec::with_capacity(keys.len());
    let (mut x, mut row) = (PAD, 0);
    for w in &key_widths {
        if x > PAD && x + w > width - PAD {
            x = PAD;
            row += 1;
        }
        placed.push((x, row));
        x += w + 18;
    }
    let rows = if keys.is_empty() { 0 } else { row + 1 };
    let legend_top = top + picture.height as i32 + PAD / 2;
    let notes_top = legend_top + rows * ROW;
    let height = notes_top
        + notes.len() as i32 * ROW
        + if keys.is_empty() && notes.is_empty() {
            0
        } else {
            PAD / 2
        };
    let mut shapes = vec![Shape::Rect {
        x0: 0,
        y0: 0,
        x1: width,
        y1: height,
        color: FREE,
        filled: true,
    }];
    if let Some(title) = title {
        shapes.push(Shape::Text {
            text: title.to_string(),
            at: (width / 2, 8),
            size: TITLE_SIZE,
            color: TEXT,
            anchor: Anchor::CentreTop,
        });
    }
    shapes.extend(picture.shapes.iter().map(|s| moved(s, dx, top)));
    for (key, &(x, row)) in keys.iter().zip(&placed) {
        let y = legend_top + row * ROW + ROW / 2;
        shapes.extend(swatch(&key.mark, x, y));
        shapes.push(Shape::Text {
            text: key.text.clone(),
            at: (x + SWATCH + 4, y - 8),
            size: KEY_SIZE,
            color: TEXT,
            anchor: Anchor::LeftTop,
        });
    }
    for (k, note) in notes.iter().enumerate() {
        shapes.push(Shape::Text {
            text: note.clone(),
            at: (PAD, notes_top + k as i32 * ROW + 3),
            size: KEY_SIZE,
            color: NOTE,
            anchor: Anchor::LeftTop,
        });
    }
    Ok(Picture {
        width: width as u32,
        height: height as u32,
        shapes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_caption_widens_a_small_picture_and_keeps_the_drawing_centred() {
        let picture = Picture {
            width: 60,
            height: 36,
            shapes: vec![Shape::Circle {
                centre: (30, 18),
                radius: 3,
                color: (1, 2, 3),
            }],
        };
        let keys = [
            Key::new(Mark::Dot((1, 2, 3)), "a node"),
            Key::new(
                Mark::Line {
                    color: (4, 5, 6),
                    width: 2,
                },
                "an edge",
            ),
        ];
        let notes = ["nothing else".to_string()];
        let out = captioned(picture, Some("the title"), &keys, &notes).expect("captioned");
        assert_eq!(out.width, MIN_WIDTH as u32);
        // the title band, the drawing, one row of keys and one note
        assert_eq!(out.height, (TITLE_BAND + 36 + PAD / 2 + ROW + ROW + PAD / 2) as u32);
        let dx = (MIN_WIDTH - 60) / 2;
        assert!(out.shapes.contains(&Shape::Circle {
            centre: (30 + dx, 18 + TITLE_BAND),
            radius: 3,
            color: (1, 2, 3),
        }));
        let texts: Vec<&str> = out
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Text { text, .. } => Some(text.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(texts, ["the title", "a node", "an edge", "nothing else"]);
    }

    #[test]
    fn keys_wrap_onto_rows_at_the_pictures_width() {
        let picture = Picture {
            width: 400,
            height: 10,
            shapes: vec![],
        };
        let keys: Vec<Key> = (0..12)
            .map(|k| Key::new(Mark::Square((0, 0, 0)), format!("a fairly long legend entry {k}")))
            .collect();
        let out = captioned(picture, None, &keys, &[]).expect("captioned");
        let rows = (out.height as i32 - 10 - PAD) / ROW;
        assert!(rows >= 4, "{rows} rows for 12 long keys in {} px", out.width);
        // every text starts inside the picture
        for s in &out.shapes {
            if let Shape::Text { at, .. } = s {
                assert!(at.0 >= 0 && at.0 < out.width as i32, "{at:?}");
            }
        }
    }
}
