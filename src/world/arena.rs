//! Static arena geometry for `lidar_nav`: the arena's border, boxes, walls
//! and cylinders as parry shapes, queried by ray casts (LiDAR beams), disc
//! sweeps (a robot's forward move) and point distances (clearance).
//!
//! Arena coordinates are metres as in the spec: x to the right, y up, the
//! arena spanning [0, width] × [0, height]; angles are counter-clockwise
//! from +x. The border is four wall segments. Every intersection is parry's;
//! nothing here is hand-written ray or shape geometry. An [`ArenaWorld`] is
//! built once and then only queried; it holds no randomness.

use nalgebra::{Isometry2, Vector2};
use parry2d_f64::query::{self, Ray, ShapeCastOptions};
use parry2d_f64::shape::{Ball, SharedShape};

use super::Point;
use crate::spec;

/// One obstacle: a parry shape at a position.
#[derive(Clone)]
struct Placed {
    at: Isometry2<f64>,
    shape: SharedShape,
}

/// An arena's obstacles, border included.
#[derive(Clone)]
pub struct ArenaWorld {
    width: f64,
    height: f64,
    obstacles: Vec<Placed>,
}

impl std::fmt::Debug for ArenaWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArenaWorld")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("obstacles", &self.obstacles.len())
            .finish()
    }
}

fn finite_point(p: &spec::Point) -> bool {
    p.x.is_finite() && p.y.is_finite()
}

impl ArenaWorld {
    /// Fails, naming the part, for a hand-edited spec the checker would
    /// refuse: a non-positive or non-finite size, an obstacle with a
    /// non-finite coordinate, a box or cylinder of no size, a wall of no
    /// length.
    pub fn new(arena: &spec::Arena) -> Result<ArenaWorld, String> {
        let (w, h) = (arena.width, arena.height);
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
            return Err(format!("an arena of {w} x {h} m"));
        }
        let segment = |a: Point, b: Point| Placed {
            at: Isometry2::identity(),
            shape: SharedShape::segment(a, b),
        };
        let corners = [
            Point::new(0.0, 0.0),
            Point::new(w, 0.0),
            Point::new(w, h),
            Point::new(0.0, h),
        ];
        let mut obstacles: Vec<Placed> = (0..4).map(|i| segment(corners[i], corners[(i + 1) % 4])).collect();
        for o in &arena.obstacles {
            obstacles.push(match o {
                spec::Obstacle::Box { centre, size } => {
                    if !(finite_point(centre) && finite_point(size) && size.x > 0.0 && size.y > 0.0) {
                        return Err(format!("the box at {centre:?} of size {size:?}"));
                    }
                    Placed {
                        at: Isometry2::translation(centre.x, centre.y),
                        shape: SharedShape::cuboid(size.x / 2.0, size.y / 2.0),
                    }
                }
                spec::Obstacle::Wall(s) => {
                    if !(finite_point(&s.from) && finite_point(&s.to)) || s.from == s.to {
                        return Err(format!("the wall {:?} -> {:?}", s.from, s.to));
                    }
                    segment(Point::new(s.from.x, s.from.y), Point::new(s.to.x, s.to.y))
                }
                spec::Obstacle::Cylinder { centre, radius } => {
                    if !(finite_point(centre) && radius.is_finite() && *radius > 0.0) {
                        return Err(format!("the cylinder at {centre:?} of radius {radius}"));
                    }
                    Placed {
                        at: Isometry2::translation(centre.x, centre.y),
                        shape: SharedShape::ball(*radius),
                    }
                }
            });
        }
        Ok(ArenaWorld {
            width: w,
            height: h,
            obstacles,
        })
    }

    pub fn width(&self) -> f64 {
        self.width
    }

    pub fn height(&self) -> f64 {
        self.height
    }

    /// The distance from `origin` along the unit vector `dir` to the
    /// nearest obstacle surface, if one lies within `max` (solid shapes: a
    /// ray starting inside a box or cylinder hits at 0).
    pub fn ray(&self, origin: Point, dir: Vector2<f64>, max: f64) -> Option<f64> {
        let ray = Ray::new(origin, dir);
        let mut best: Option<f64> = None;
        for o in &self.obstacles {
            let limit = best.unwrap_or(max);
            if let Some(t) = o.shape.cast_ray(&o.at, &ray, limit, true) {
                best = Some(best.map_or(t, |b| b.min(t)));
            }
        }
        best
    }

    /// Moving a disc of `radius` at `from` by `displacement`: the fraction
    /// of the move (in [0, 1]) after which it first touches an obstacle, or
    /// `None` if the whole move is free. A disc that already overlaps an
    /// obstacle touches at 0.
    pub fn sweep(&self, from: Point, displacement: Vector2<f64>, radius: f64) -> Option<f64> {
        let disc = Ball::new(radius);
        let at = Isometry2::translation(from.x, from.y);
        let still = Vector2::zeros();
        let options = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        };
        let mut first: Option<f64> = None;
        for o in &self.obstacles {
            let hit = match query::cast_shapes(&at, &displacement, &disc, &o.at, &still, o.shape.as_ref(), options) {
                Ok(hit) => hit.map(|h| h.time_of_impact),
                // No algorithm for the pair: treat the move as blocked at once.
                Err(_) => Some(0.0),
            };
            if let Some(t) = hit {
                first = Some(first.map_or(t, |f| f.min(t)));
            }
        }
        first
    }

    /// The distance from `p` to the nearest obstacle or border (0 inside a
    /// box or cylinder, or outside the arena).
    pub fn clearance(&self, p: Point) -> f64 {
        if !(0.0..=self.width).contains(&p.x) || !(0.0..=self.height).contains(&p.y) {
            return 0.0;
        }
        self.obstacles
            .iter()
            .map(|o| o.shape.distance_to_point(&o.at, &p, true))
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arena(obstacles: Vec<spec::Obstacle>) -> ArenaWorld {
        ArenaWorld::new(&spec::Arena {
            doc: None,
            width: 4.0,
            height: 3.0,
            obstacles,
            robot: spec::Robot::BURGER,
            lidar: spec::Lidar::LDS_01,
            goals: spec::ArenaGoals::DEFAULT,
            start: None,
        })
        .expect("a valid arena")
    }

    #[test]
    fn the_border_is_a_wall() {
        let w = arena(vec![]);
        let d = w.ray(Point::new(1.0, 1.0), Vector2::new(1.0, 0.0), 10.0);
        assert!((d.expect("hits the border") - 3.0).abs() < 1e-12);
        assert_eq!(w.ray(Point::new(1.0, 1.0), Vector2::new(-1.0, 0.0), 0.5), None);
        assert!((w.clearance(Point::new(1.0, 1.0)) - 1.0).abs() < 1e-12);
        assert_eq!(w.clearance(Point::new(-1.0, 1.0)), 0.0);
    }

    #[test]
    fn a_sweep_stops_at_a_thin_wall() {
        let w = arena(vec![spec::Obstacle::Wall(spec::Segment {
            from: spec::Point { x: 2.0, y: 0.0 },
            to: spec::Point { x: 2.0, y: 3.0 },
        })]);
        let t = w
            .sweep(Point::new(1.0, 1.5), Vector2::new(2.0, 0.0), 0.1)
            .expect("the disc meets the wall");
        // the disc's edge touches x = 2 after 0.9 m of 2 m
        assert!((t - 0.45).abs() < 1e-6, "{t}");
        assert_eq!(w.sweep(Point::new(1.0, 1.5), Vector2::new(0.5, 0.0), 0.1), None);
    }

    #[test]
    fn bad_arenas_are_refused() {
        let mut a = spec::Arena {
            doc: None,
            width: 0.0,
            height: 3.0,
            obstacles: vec![],
            robot: spec::Robot::BURGER,
            lidar: spec::Lidar::LDS_01,
            goals: spec::ArenaGoals::DEFAULT,
            start: None,
        };
        assert!(ArenaWorld::new(&a).is_err());
        a.width = 2.0;
        a.obstacles.push(spec::Obstacle::Cylinder {
            centre: spec::Point { x: 1.0, y: 1.0 },
            radius: 0.0,
        });
        assert!(ArenaWorld::new(&a).is_err());
    }
}
