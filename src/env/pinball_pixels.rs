//! `pinball`'s `pixels(width, height)` observations and goals: an RGB image
//! of the table in [0, 1], `width × height × 3`, rows from the top (the
//! table's y points down, as the image's rows do), in the colours of
//! `reach render`'s table pictures.
//!
//! A pixel shows what lies under its centre `((col + ½) / width, (row + ½) /
//! height)`: a polygon ([`POLYGON`]), else the table's target disc
//! ([`TARGET`]), else the free table ([`FREE`]). That static picture is
//! rasterised once, when the env is built; each observation copies it and
//! draws the ball over it ([`BALL`]): every pixel whose centre lies within
//! the ball's radius of the ball's centre, and always the pixel holding the
//! centre, so a ball smaller than a pixel still shows. The ball's colour is
//! used by nothing else, so [`Raster::decode`] can find the ball in any
//! image again: the mean of the centres of its pixels.

use parry2d_f64::utils::point_in_poly2d;

use crate::world::PinballWorld;

/// The free table, white.
pub const FREE: [f64; 3] = [1.0, 1.0, 1.0];
/// The polygons: `reach render`'s wall colour (#263238).
pub const POLYGON: [f64; 3] = [0x26 as f64 / 255.0, 0x32 as f64 / 255.0, 0x38 as f64 / 255.0];
/// The table's target disc: `reach render`'s goal colour (#F57C00).
pub const TARGET: [f64; 3] = [0xF5 as f64 / 255.0, 0x7C as f64 / 255.0, 0.0];
/// The ball: `reach render`'s ball colour (#1E88E5).
pub const BALL: [f64; 3] = [0x1E as f64 / 255.0, 0x88 as f64 / 255.0, 0xE5 as f64 / 255.0];

/// The distance between two images below which they show the ball on the
/// same pixels: one pixel that differs (the ball against the free table,
/// the target or a polygon) is at least 0.76 away.
pub const SAME_IMAGE: f64 = 0.5;

/// A table rasterised once, for drawing the ball on.
#[derive(Clone, Debug)]
pub struct Raster {
    pub width: usize,
    pub height: usize,
    radius: f64,
    /// The table without the ball, `width × height × 3`.
    table: Vec<f64>,
}

impl Raster {
    /// The table of `world` with its target disc at `target` of radius
    /// `target_radius`, `width × height` pixels.
    pub fn new(world: &PinballWorld, target: [f64; 2], target_radius: f64, width: usize, height: usize) -> Raster {
        let polygons: Vec<Vec<nalgebra::Point2<f64>>> = world
            .polygons()
            .map(|poly| poly.iter().map(|q| nalgebra::Point2::new(q[0], q[1])).collect())
            .collect();
        let mut table = Vec::with_capacity(width * height * 3);
        for row in 0..height {
            let y = (row as f64 + 0.5) / height as f64;
            for col in 0..width {
                let x = (col as f64 + 0.5) / width as f64;
                let q = nalgebra::Point2::new(x, y);
                let rgb = if polygons.iter().any(|poly| point_in_poly2d(&q, poly)) {
                    POLYGON
                } else if (x - target[0]).hypot(y - target[1]) <= target_radius {
                    TARGET
                } else {
                    FREE
                };
                table.extend_from_slice(&rgb);
            }
        }
        Raster {
            width,
            height,
            radius: world.radius,
            table,
        }
    }

    /// Entries of an image: `width × height × 3`.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// Whether the image has no pixels (never: sizes are at least 8).
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The table with the ball at `ball` into `out` (of [`Raster::len`]).
    pub fn draw(&self, ball: [f64; 2], out: &mut [f64]) {
        out.copy_from_slice(&self.table);
        let (w, h) = (self.width as f64, self.height as f64);
        if !(ball[0].is_finite() && ball[1].is_finite()) {
            return;
        }
        let r = self.radius;
        // the pixel range the ball's box covers, clamped to the image
        let span = |lo: f64, hi: f64, n: f64, cells: usize| {
            let a = (lo * n).floor().max(0.0).min(n) as usize;
            let b = ((hi * n).floor() + 1.0).max(0.0).min(n) as usize;
            (a, b.max(a).min(cells))
        };
        let (c0, c1) = span(ball[0] - r, ball[0] + r, w, self.width);
        let (r0, r1) = span(ball[1] - r, ball[1] + r, h, self.height);
        for row in r0..r1 {
            let y = (row as f64 + 0.5) / h;
            for col in c0..c1 {
                let x = (col as f64 + 0.5) / w;
                if (x - ball[0]).hypot(y - ball[1]) <= r {
                    self.paint(col, row, out);
                }
            }
        }
        // the pixel holding the centre, however small the ball
        if (0.0..1.0).contains(&ball[0]) && (0.0..1.0).contains(&ball[1]) {
            let col = ((ball[0] * w) as usize).min(self.width - 1);
            let row = ((ball[1] * h) as usize).min(self.height - 1);
            self.paint(col, row, out);
        }
    }

    fn paint(&self, col: usize, row: usize, out: &mut [f64]) {
        let o = (row * self.width + col) * 3;
        out[o..o + 3].copy_from_slice(&BALL);
    }

    /// The ball's centre in an image of this size: the mean of the centres
    /// of the pixels of exactly the ball's colour, to within a pixel of
    /// where it was drawn; `None` when `image` is not of this size or shows
    /// no ball.
    pub fn decode(&self, image: &[f64]) -> Option<[f64; 2]> {
        if image.len() != self.table.len() {
            return None;
        }
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
        for (i, px) in image.chunks_exact(3).enumerate() {
            if px == BALL {
                let (row, col) = (i / self.width, i % self.width);
                sx += (col as f64 + 0.5) / self.width as f64;
                sy += (row as f64 + 0.5) / self.height as f64;
                n += 1;
            }
        }
        (n > 0).then(|| [sx / n as f64, sy / n as f64])
    }
}
