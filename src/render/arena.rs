//! Pictures of robot arenas (`lidar_nav`'s worlds): PNG and SVG through
//! plotters, in the maze pictures' colours.
//!
//! An arena is in metres with y up; the picture puts y = 0 at the bottom.
//! It is fitted to [`LONG_SIDE`] pixels on its long side (or drawn at the
//! scene's `scale`, pixels per metre), inside a margin of [`MARGIN`] pixels. Drawn back to front:
//!
//! - the floor white, the walled border a dark outline;
//! - boxes and cylinders filled dark, wall segments dark lines; a moving
//!   cylinder purple at its start, its loop or orbit a thin light line;
//! - a fixed start as a green square, a fixed goal as an orange disc (a
//!   uniform rule has no single point to draw);
//! - trajectories as coloured polylines (one colour each, cycling), with a
//!   dot at their first point and a diamond at their goal, as over mazes;
//! - when the scene holds LiDAR rays, a thin light red line from the robot
//!   to where each beam ends, under the trajectories;
//! - when the scene holds a robot pose, the robot as a blue disc of its
//!   radius with a white line from its centre along its heading.
//!
//! Nothing depends on time or randomness: the same scene gives the same
//! bytes.

use std::path::Path;

use super::{picture_rgb, picture_svg, write_picture, Format, Picture, RenderError, Shape};
use super::{FREE, GOAL, START, TRAJECTORY, WALL};
use crate::spec;

/// Pixels on the picture's long side, margins excluded.
pub const LONG_SIDE: f64 = 800.0;
/// Pixels around the arena.
pub const MARGIN: i32 = 12;
/// A moving cylinder (at its start, or where it is in an episode's frame).
pub const MOVING: (u8, u8, u8) = (0x8E, 0x24, 0xAA);
/// A moving cylinder's loop or orbit.
pub const MOVING_PATH: (u8, u8, u8) = (0xCE, 0x93, 0xD8);
/// LiDAR rays.
pub const RAY: (u8, u8, u8) = (0xEF, 0x9A, 0x9A);

/// One step's LiDAR beams: from the robot's centre to where each ends (a
/// hit, or the range's end), in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Rays {
    pub from: (f64, f64),
    pub ends: Vec<(f64, f64)>,
}

impl Rays {
    /// The noiseless beams of a robot at (x, y) facing `theta` in `world`:
    /// `beams` beams, beam i at θ + i·2π/beams, each to its first obstacle
    /// (parry's ray cast) or `range` metres. Moving cylinders are not in
    /// `world`'s static obstacles, so no beam stops at one.
    pub fn cast(world: &crate::world::ArenaWorld, (x, y, theta): (f64, f64, f64), beams: u32, range: f64) -> Rays {
        let from = crate::world::Point::new(x, y);
        let ends = (0..beams)
            .map(|i| {
                let a = theta + f64::from(i) * std::f64::consts::TAU / f64::from(beams.max(1));
                let dir = crate::world::Vector::new(a.cos(), a.sin());
                let r = world.ray(from, dir, range).unwrap_or(range).min(range);
                (x + r * dir.x, y + r * dir.y)
            })
            .collect();
        Rays { from: (x, y), ends }
    }
}

/// What to draw: an arena and, perhaps, the robot in it.
#[derive(Clone, Debug, PartialEq)]
pub struct ArenaScene {
    pub arena: spec::Arena,
    /// The robot's pose `(x, y, θ)` in metres and radians, and its radius.
    pub robot: Option<((f64, f64, f64), f64)>,
    /// Paths taken, in metres (y up), drawn under the robot in list order.
    pub trajectories: Vec<super::Trajectory>,
    /// Pixels per metre; `None` fits the arena to [`LONG_SIDE`].
    pub scale: Option<f64>,
    /// One step's LiDAR beams, drawn under the trajectories.
    pub rays: Option<Rays>,
}

impl ArenaScene {
    /// The checked arena with no robot in it.
    pub fn from_spec(arena: &spec::Arena) -> ArenaScene {
        ArenaScene {
            arena: arena.clone(),
            robot: None,
            trajectories: Vec::new(),
            scale: None,
            rays: None,
        }
    }
}

/// Metres → pixels, y flipped so that y = 0 is the bottom edge.
#[derive(Clone, Copy)]
struct Frame {
    scale: f64,
    height: f64,
}

impl Frame {
    fn at(self, x: f64, y: f64) -> (i32, i32) {
        // clamped far outside the picture, so no pixel arithmetic overflows
        const FAR: f64 = (1 << 24) as f64;
        let px = |v: f64| (v * self.scale).round().clamp(-FAR, FAR) as i32;
        (MARGIN + px(x), MARGIN + px(self.height - y))
    }

    fn len(self, metres: f64, min: u32) -> u32 {
        ((metres * self.scale).round().clamp(0.0, 1e6) as u32).max(min)
    }
}

/// The arena scene laid out in pixels, for a caption ([`super::captioned`]) or painting.
pub fn arena_layout(scene: &ArenaScene) -> Result<Picture, RenderError> {
    let a = &scene.arena;
    let (w, h) = (a.width, a.height);
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
        return Err(RenderError::Draw(format!(
            "an arena of {w} x {h} m has nothing to draw"
        )));
    }
    let scale = scene.scale.unwrap_or(LONG_SIDE / w.max(h));
    if !(scale.is_finite() && scale > 0.0) {
        return Err(RenderError::Draw(format!("{scale} pixels per metre cannot be drawn")));
    }
    let f = Frame { scale, height: h };
    let (x1, y0) = f.at(w, h);
    let (x0, y1) = f.at(0.0, 0.0);
    let width = (x1 + MARGIN) as u32;
    let height = (y1 + MARGIN) as u32;
    let line_width = f.len(0.03, 2);
    let mut shapes = vec![Shape::Rect {
        x0: 0,
        y0: 0,
        x1: width as i32,
        y1: height as i32,
        color: FREE,
        filled: true,
    }];
    let outline = |corners: [(i32, i32); 4]| Shape::Line {
        points: vec![corners[0], corners[1], corners[2], corners[3], corners[0]],
        color: WALL,
        width: line_width,
    };
    shapes.push(outline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]));
    for o in &a.obstacles {
        match o {
            spec::Obstacle::Box { centre, size } => {
                let (l, t) = f.at(centre.x - size.x / 2.0, centre.y + size.y / 2.0);
                let (r, b) = f.at(centre.x + size.x / 2.0, centre.y - size.y / 2.0);
                shapes.push(Shape::Rect {
                    x0: l,
                    y0: t,
                    x1: r,
                    y1: b,
                    color: WALL,
                    filled: true,
                });
            }
            spec::Obstacle::Wall(s) => shapes.push(Shape::Line {
                points: vec![f.at(s.from.x, s.from.y), f.at(s.to.x, s.to.y)],
                color: WALL,
                width: line_width,
            }),
            spec::Obstacle::Cylinder { centre, radius } => shapes.push(Shape::Circle {
                centre: f.at(centre.x, centre.y),
                radius: f.len(*radius, 1),
                color: WALL,
            }),
            // a moving cylinder at its start, its loop or orbit drawn thin
            spec::Obstacle::Moving { centre, radius, motion } => {
                match motion {
                    spec::Motion::Path { points, .. } => {
                        let mut line: Vec<(i32, i32)> = std::iter::once(centre)
                            .chain(points.iter())
                            .chain(std::iter::once(centre))
                            .map(|p| f.at(p.x, p.y))
                            .collect();
                        line.dedup();
                        shapes.push(Shape::Line {
                            points: line,
                            color: MOVING_PATH,
                            width: 1,
                        });
                    }
                    spec::Motion::Orbit { centre: c, .. } => {
                        let r = (centre.x - c.x).hypot(centre.y - c.y);
                        let line = (0..=72)
                            .map(|k| {
                                let a = f64::from(k) * std::f64::consts::TAU / 72.0;
                                f.at(c.x + r * a.cos(), c.y + r * a.sin())
                            })
                            .collect();
                        shapes.push(Shape::Line {
                            points: line,
                            color: MOVING_PATH,
                            width: 1,
                        });
                    }
                }
                shapes.push(Shape::Circle {
                    centre: f.at(centre.x, centre.y),
                    radius: f.len(*radius, 1),
                    color: MOVING,
                });
            }
        }
    }
    let mark = f.len(0.08, 4) as i32;
    if let Some(s) = a.start {
        let (cx, cy) = f.at(s.x, s.y);
        shapes.push(Shape::Rect {
            x0: cx - mark,
            y0: cy - mark,
            x1: cx + mark,
            y1: cy + mark,
            color: START,
            filled: true,
        });
    }
    if let spec::ArenaGoals::Fixed(at) = &a.goals {
        shapes.push(Shape::Circle {
            centre: f.at(at.x, at.y),
            radius: mark as u32,
            color: GOAL,
        });
    }
    if let Some(rays) = &scene.rays {
        let from = f.at(rays.from.0, rays.from.1);
        for &(x, y) in rays.ends.iter().filter(|(x, y)| x.is_finite() && y.is_finite()) {
            shapes.push(Shape::Line {
                points: vec![from, f.at(x, y)],
                color: RAY,
                width: 1,
            });
        }
    }
    for (i, t) in scene.trajectories.iter().enumerate() {
        let color = TRAJECTORY[i % TRAJECTORY.len()];
        let finite = |p: &spec::Point| p.x.is_finite() && p.y.is_finite();
        let points: Vec<(i32, i32)> = t.points.iter().filter(|p| finite(p)).map(|p| f.at(p.x, p.y)).collect();
        if let Some(&first) = points.first() {
            shapes.push(Shape::Circle {
                centre: first,
                radius: f.len(0.04, 3),
                color,
            });
        }
        if points.len() > 1 {
            shapes.push(Shape::Path {
                points,
                color,
                width: f.len(0.02, 2).min(5),
            });
        }
        if let Some(g) = t.goal.filter(finite) {
            let (x, y) = f.at(g.x, g.y);
            let r = f.len(0.07, 5) as i32;
            shapes.push(Shape::Polygon {
                points: vec![(x, y - r), (x + r, y), (x, y + r), (x - r, y)],
                color,
            });
        }
    }
    if let Some(((x, y, theta), radius)) = scene.robot {
        let centre = f.at(x, y);
        shapes.push(Shape::Circle {
            centre,
            radius: f.len(radius, 3),
            color: TRAJECTORY[0],
        });
        shapes.push(Shape::Line {
            points: vec![centre, f.at(x + radius * theta.cos(), y + radius * theta.sin())],
            color: FREE,
            width: line_width,
        });
    }
    Ok(Picture { width, height, shapes })
}

/// The arena scene as an SVG document.
pub fn arena_svg(scene: &ArenaScene) -> Result<String, RenderError> {
    picture_svg(&arena_layout(scene)?)
}

/// The arena scene as RGB pixels, row by row from the top:
/// `(pixels, width, height)`.
pub fn arena_rgb(scene: &ArenaScene) -> Result<(Vec<u8>, u32, u32), RenderError> {
    picture_rgb(&arena_layout(scene)?)
}

/// The picture's size in pixels for `scene`.
pub fn arena_size(scene: &ArenaScene) -> Result<(u32, u32), RenderError> {
    arena_layout(scene).map(|p| (p.width, p.height))
}

/// Write the arena scene to `path` as PNG or SVG, by its extension. Nothing
/// is written when the scene cannot be drawn.
pub fn write_arena(scene: &ArenaScene, path: &Path) -> Result<(), RenderError> {
    Format::from_path(path).ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
    write_picture(&arena_layout(scene)?, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arena() -> spec::Arena {
        let p = |x: f64, y: f64| spec::Point { x, y };
        spec::Arena {
            doc: None,
            width: 4.0,
            height: 2.0,
            obstacles: vec![
                spec::Obstacle::Box {
                    centre: p(1.0, 0.5),
                    size: p(0.4, 0.4),
                },
                spec::Obstacle::Cylinder {
                    centre: p(3.0, 1.5),
                    radius: 0.2,
                },
                spec::Obstacle::Wall(spec::Segment {
                    from: p(2.0, 0.0),
                    to: p(2.0, 1.0),
                }),
            ],
            robot: spec::Robot::BURGER,
            lidar: spec::Lidar::LDS_01,
            goals: spec::ArenaGoals::DEFAULT,
            start: Some(p(0.3, 1.7)),
        }
    }

    /// The colour at arena point (x, y).
    fn colour(rgb: &(Vec<u8>, u32, u32), x: f64, y: f64) -> (u8, u8, u8) {
        let (pixels, w, _) = rgb;
        let scale = LONG_SIDE / 4.0;
        let px = (MARGIN as f64 + x * scale).round() as usize;
        let py = (MARGIN as f64 + (2.0 - y) * scale).round() as usize;
        let k = 3 * (py * *w as usize + px);
        (pixels[k], pixels[k + 1], pixels[k + 2])
    }

    #[test]
    fn obstacles_are_where_the_arena_puts_them_with_y_up() {
        let rgb = arena_rgb(&ArenaScene::from_spec(&arena())).expect("drawn");
        assert_eq!((rgb.1, rgb.2), (800 + 24, 400 + 24));
        assert_eq!(colour(&rgb, 1.0, 0.5), WALL, "the box, low on the left");
        assert_eq!(colour(&rgb, 3.0, 1.5), WALL, "the cylinder, high on the right");
        assert_eq!(colour(&rgb, 2.0, 0.5), WALL, "the wall");
        assert_eq!(colour(&rgb, 1.0, 1.5), FREE, "above the box is free");
        assert_eq!(colour(&rgb, 3.0, 0.5), FREE, "below the cylinder is free");
        assert_eq!(colour(&rgb, 0.3, 1.7), START, "the start, high on the left");
    }

    #[test]
    fn the_robot_is_drawn_at_its_pose_and_the_same_scene_gives_the_same_bytes() {
        let mut scene = ArenaScene::from_spec(&arena());
        scene.robot = Some(((3.0, 0.5, 0.0), 0.105));
        let rgb = arena_rgb(&scene).expect("drawn");
        assert_eq!(colour(&rgb, 2.95, 0.45), TRAJECTORY[0]);
        assert_eq!(arena_svg(&scene).expect("svg"), arena_svg(&scene).expect("svg"));
        assert_eq!(rgb, arena_rgb(&scene).expect("drawn"));
    }

    /// A beam straight ahead from (0.3, 1.0) in the 4 m x 2 m arena meets the box's left face
    /// at x = 0.8: the ray's pixels are lit up to there, not past it; the beam behind ends at
    /// the border; the beam up passes nothing and lights the floor above the robot.
    #[test]
    fn lidar_rays_are_drawn_to_where_the_beams_end() {
        let a = arena();
        let world = crate::world::ArenaWorld::new(&a).expect("an arena");
        let mut scene = ArenaScene::from_spec(&a);
        let rays = Rays::cast(&world, (0.3, 0.5, 0.0), 4, 3.5);
        assert!(
            (rays.ends[0].0 - 0.8).abs() < 1e-9 && (rays.ends[0].1 - 0.5).abs() < 1e-9,
            "{:?}",
            rays.ends
        );
        assert!((rays.ends[2].0).abs() < 1e-9, "behind: the border at x = 0");
        assert!((rays.ends[1].1 - 2.0).abs() < 1e-9, "up: the border at y = 2");
        scene.rays = Some(rays);
        let rgb = arena_rgb(&scene).expect("drawn");
        assert_eq!(colour(&rgb, 0.6, 0.5), RAY, "on the ray ahead");
        assert_eq!(colour(&rgb, 0.3, 1.5), RAY, "on the ray up");
        assert_eq!(colour(&rgb, 0.6, 1.0), FREE, "between the rays");
        assert_eq!(colour(&rgb, 1.0, 0.5), WALL, "the box, not a ray");
        let plain = arena_rgb(&ArenaScene::from_spec(&a)).expect("drawn");
        assert_eq!(colour(&plain, 0.6, 0.5), FREE, "no rays, no red");
    }

    #[test]
    fn an_arena_of_no_size_is_an_error_not_a_panic() {
        let mut a = arena();
        a.width = 0.0;
        assert!(arena_rgb(&ArenaScene::from_spec(&a)).is_err());
        a.width = f64::NAN;
        assert!(arena_rgb(&ArenaScene::from_spec(&a)).is_err());
    }
}
