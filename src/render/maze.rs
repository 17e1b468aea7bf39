//! A maze [`Scene`] laid out in pixels, and written as SVG, RGB or a file.

use std::path::Path;

use super::picture::{picture_rgb, picture_svg, write_picture, Picture, Shape};
use super::{Format, Options, RenderError, Scene};
use super::{EDGE, FAILED_EDGE, FREE, GOAL, GRAPH_EDGE, NODE, PLAN, START, TRAJECTORY, WALL};
use crate::spec::{self, Layout};

/// Map → pixel mapping.
#[derive(Clone, Copy)]
struct Pixels {
    scale: f64,
    pad: i32,
}

impl Pixels {
    fn at(self, v: f64) -> i32 {
        // Far-off points (a hand-edited spec, a diverged trajectory) are
        // clamped well outside the picture, so pixel arithmetic cannot overflow.
        const FAR: f64 = (1 << 24) as f64;
        self.pad + (v * self.scale).round().clamp(-FAR, FAR) as i32
    }

    fn point(self, p: spec::Point) -> Option<(i32, i32)> {
        (p.x.is_finite() && p.y.is_finite()).then(|| (self.at(p.x), self.at(p.y)))
    }

    /// A length of `fraction` tiles, at least `min` pixels.
    fn len(self, fraction: f64, min: u32) -> u32 {
        ((self.scale * fraction).round() as u32).max(min)
    }
}

fn pixels(maze: &spec::Maze, options: &Options) -> Result<(Pixels, u32, u32), RenderError> {
    let (w, h) = (maze.width, maze.height);
    if w == 0 || h == 0 {
        return Err(RenderError::Empty { width: w, height: h });
    }
    let fit = f64::from(options.max_px.max(1)) / f64::from(w.max(h));
    let tile = f64::from(options.tile_px.max(1));
    let scale = if fit >= tile {
        tile
    } else if fit >= 1.0 {
        fit.floor()
    } else {
        fit
    };
    let pad = match maze.layout {
        Layout::Blocks { .. } => 0,
        Layout::Walls { .. } => wall_thickness(scale) as i32,
    };
    let px = Pixels { scale, pad };
    // At least one pixel per side, however thin the maze.
    let side = |n: u32| ((f64::from(n) * scale).round() as u32).max(1) + 2 * pad as u32;
    Ok((px, side(w), side(h)))
}

fn wall_thickness(scale: f64) -> u32 {
    ((scale / 4.0).round() as u32).max(1)
}

/// The picture's size in pixels for `maze`.
pub fn image_size(maze: &spec::Maze, options: &Options) -> Result<(u32, u32), RenderError> {
    pixels(maze, options).map(|(_, w, h)| (w, h))
}

/// A tile `(col, row)` from a point, when it lies on the map.
fn tile_of(t: &spec::Tile, maze: &spec::Maze) -> Option<(u32, u32)> {
    (t.col < maze.width && t.row < maze.height).then_some((t.col, t.row))
}

/// Lay the scene out in pixels: the shapes, back to front.
pub fn layout(scene: &Scene, options: &Options) -> Result<Picture, RenderError> {
    let maze = &scene.maze;
    let (px, width, height) = pixels(maze, options)?;
    let mut shapes = vec![Shape::Rect {
        x0: 0,
        y0: 0,
        x1: width as i32,
        y1: height as i32,
        color: FREE,
        filled: true,
    }];
    let (mx1, my1) = (px.at(f64::from(maze.width)), px.at(f64::from(maze.height)));
    shapes.push(Shape::Rect {
        x0: px.pad,
        y0: px.pad,
        x1: mx1 - 1,
        y1: my1 - 1,
        color: EDGE,
        filled: false,
    });
    // A tile's pixel box, at least one pixel wide even when tiles are smaller.
    let tile_box = |c: u32, r: u32| {
        let (x0, y0) = (px.at(f64::from(c)), px.at(f64::from(r)));
        let x1 = px.at(f64::from(c) + 1.0).max(x0 + 1);
        let y1 = px.at(f64::from(r) + 1.0).max(y0 + 1);
        (x0, y0, x1, y1)
    };
    match &maze.layout {
        Layout::Blocks { rows } => {
            for (r, row) in rows.iter().enumerate().take(maze.height as usize) {
                for (c, b) in row.bytes().enumerate().take(maze.width as usize) {
                    if b == b'#' {
                        let (x0, y0, x1, y1) = tile_box(c as u32, r as u32);
                        shapes.push(Shape::Rect {
                            x0,
                            y0,
                            x1,
                            y1,
                            color: WALL,
                            filled: true,
                        });
                    }
                }
            }
        }
        Layout::Walls { segments } => {
            let t = wall_thickness(px.scale);
            for s in segments {
                if let Some(shape) = thin_wall(px, s, t) {
                    shapes.push(shape);
                }
            }
        }
    }
    let inset = if px.scale >= 6.0 { px.len(0.1, 1) as i32 } else { 0 };
    for p in &maze.starts {
        if let Some((c, r)) = tile_of(p, maze) {
            let (x0, y0, x1, y1) = tile_box(c, r);
            shapes.push(Shape::Rect {
                x0: x0 + inset,
                y0: y0 + inset,
                x1: x1 - inset,
                y1: y1 - inset,
                color: START,
                filled: true,
            });
        }
    }
    for p in &maze.goals {
        if let Some((c, r)) = tile_of(p, maze) {
            if px.scale >= 4.0 {
                let centre = (px.at(f64::from(c) + 0.5), px.at(f64::from(r) + 0.5));
                shapes.push(Shape::Circle {
                    centre,
                    radius: px.len(0.4, 1),
                    color: GOAL,
                });
            } else {
                let (x0, y0, x1, y1) = tile_box(c, r);
                shapes.push(Shape::Rect {
                    x0,
                    y0,
                    x1,
                    y1,
                    color: GOAL,
                    filled: true,
                });
            }
        }
    }
    if !maze.objects.is_empty() || scene.agent.is_some() {
        let tile = |c: u32, r: u32| (f64::from(px.at(f64::from(c))), f64::from(px.at(f64::from(r))));
        shapes.extend(super::objects::shapes(maze, scene.agent.as_ref(), tile, px.scale));
    }
    if let Some(graph) = &scene.graph {
        let width = px.len(1.0 / 8.0, 1);
        // Kept edges first, so a failed edge is never hidden under a kept one.
        let ordered = graph
            .edges
            .iter()
            .enumerate()
            .filter(|(_, e)| !e.failed)
            .chain(graph.edges.iter().enumerate().filter(|(_, e)| e.failed));
        for (i, e) in ordered {
            let node = |n: usize| {
                graph.nodes.get(n).copied().ok_or(RenderError::BadEdge {
                    edge: i,
                    node: n,
                    nodes: graph.nodes.len(),
                })
            };
            let (a, b) = (node(e.from)?, node(e.to)?);
            if let (Some(a), Some(b)) = (px.point(a), px.point(b)) {
                shapes.push(Shape::Line {
                    points: vec![a, b],
                    color: if e.failed { FAILED_EDGE } else { GRAPH_EDGE },
                    width,
                });
            }
        }
        let plan = graph
            .plan
            .iter()
            .enumerate()
            .map(|(index, &n)| {
                graph.nodes.get(n).copied().ok_or(RenderError::BadPlan {
                    index,
                    node: n,
                    nodes: graph.nodes.len(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let plan: Vec<(i32, i32)> = plan.into_iter().filter_map(|p| px.point(p)).collect();
        if plan.len() > 1 {
            shapes.push(Shape::Line {
                points: plan,
                color: PLAN,
                width: px.len(1.0 / 4.0, 3),
            });
        }
        let radius = px.len(0.25, 2);
        for p in &graph.nodes {
            if let Some(centre) = px.point(*p) {
                shapes.push(Shape::Circle {
                    centre,
                    radius,
                    color: NODE,
                });
            }
        }
    }
    for (i, t) in scene.trajectories.iter().enumerate() {
        let color = TRAJECTORY[i % TRAJECTORY.len()];
        let points: Vec<(i32, i32)> = t.points.iter().filter_map(|p| px.point(*p)).collect();
        if let Some(&first) = points.first() {
            // large enough to find on a big maze's small tiles
            shapes.push(Shape::Circle {
                centre: first,
                radius: px.len(0.2, 4),
                color,
            });
        }
        if points.len() > 1 {
            shapes.push(Shape::Path {
                points,
                color,
                width: px.len(1.0 / 6.0, 2).min(5),
            });
        }
        if let Some((x, y)) = t.goal.and_then(|g| px.point(g)) {
            let r = px.len(0.35, 6) as i32;
            shapes.push(Shape::Polygon {
                points: vec![(x, y - r), (x + r, y), (x, y + r), (x - r, y)],
                color,
            });
        }
    }
    Ok(Picture { width, height, shapes })
}

/// A thin wall `t` pixels thick with square ends: a rectangle when it is
/// axis-aligned, a quadrilateral otherwise.
fn thin_wall(px: Pixels, s: &spec::Segment, t: u32) -> Option<Shape> {
    let (a, b) = (px.point(s.from)?, px.point(s.to)?);
    let t = t as i32;
    let (lo, hi) = (t / 2, t - t / 2);
    if a.0 == b.0 || a.1 == b.1 {
        return Some(Shape::Rect {
            x0: a.0.min(b.0) - lo,
            y0: a.1.min(b.1) - lo,
            x1: a.0.max(b.0) + hi,
            y1: a.1.max(b.1) + hi,
            color: WALL,
            filled: true,
        });
    }
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = dx.hypot(dy);
    let half = f64::from(t) / 2.0;
    // Unit direction scaled to half the thickness, and its normal.
    let (ux, uy) = (dx / len * half, dy / len * half);
    let (nx, ny) = (-uy, ux);
    let corner = |p: (i32, i32), along: f64, across: f64| {
        (
            (f64::from(p.0) + along * ux + across * nx).round() as i32,
            (f64::from(p.1) + along * uy + across * ny).round() as i32,
        )
    };
    Some(Shape::Polygon {
        points: vec![
            corner(a, -1.0, 1.0),
            corner(b, 1.0, 1.0),
            corner(b, 1.0, -1.0),
            corner(a, -1.0, -1.0),
        ],
        color: WALL,
    })
}

/// The scene as an SVG document.
pub fn svg(scene: &Scene, options: &Options) -> Result<String, RenderError> {
    picture_svg(&layout(scene, options)?)
}

/// The scene as RGB pixels, row by row from the top: `(pixels, width, height)`.
pub fn rgb(scene: &Scene, options: &Options) -> Result<(Vec<u8>, u32, u32), RenderError> {
    picture_rgb(&layout(scene, options)?)
}

/// Write the scene to `path` as PNG or SVG, by its extension.
pub fn write(scene: &Scene, options: &Options, path: &Path) -> Result<(), RenderError> {
    // an unknown extension is reported before any layout work
    Format::from_path(path).ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
    write_picture(&layout(scene, options)?, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{Edge, Graph, Trajectory};
    use crate::spec::{Maze, Point, Segment};

    fn blocks(rows: &[&str]) -> Maze {
        Maze {
            doc: None,
            width: rows[0].len() as u32,
            height: rows.len() as u32,
            layout: Layout::Blocks {
                rows: rows.iter().map(|r| r.to_string()).collect(),
            },
            starts: vec![spec::Tile { col: 1, row: 1 }],
            goals: vec![spec::Tile { col: 3, row: 1 }],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        }
    }

    #[test]
    fn one_rect_per_wall_tile_and_fixed_scale() {
        let maze = blocks(&["#####", "#...#", "#####"]);
        let picture = layout(&Scene::new(maze), &Options::default()).expect("lays out");
        assert_eq!((picture.width, picture.height), (60, 36));
        let walls = picture
            .shapes
            .iter()
            .filter(|s| matches!(s, Shape::Rect { color, .. } if *color == WALL))
            .count();
        assert_eq!(walls, 12);
    }

    #[test]
    fn big_mazes_shrink_to_the_maximum_size() {
        let rows = vec![".".repeat(1000); 10];
        let maze = Maze {
            doc: None,
            width: 1000,
            height: 10,
            layout: Layout::Blocks { rows },
            starts: vec![],
            goals: vec![],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        let options = Options::default();
        assert_eq!(image_size(&maze, &options).expect("size"), (4000, 40));
        let tiny = Options {
            tile_px: 12,
            max_px: 500,
        };
        assert_eq!(image_size(&maze, &tiny).expect("size"), (500, 5));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let mut maze = blocks(&["..."]);
        maze.width = 0;
        assert!(matches!(
            layout(&Scene::new(maze), &Options::default()),
            Err(RenderError::Empty { .. })
        ));
        let mut scene = Scene::new(blocks(&["...", "..."]));
        scene.graph = Some(Graph {
            nodes: vec![Point { x: 0.5, y: 0.5 }],
            edges: vec![Edge {
                from: 0,
                to: 3,
                failed: false,
            }],
            plan: vec![],
        });
        assert!(matches!(
            layout(&scene, &Options::default()),
            Err(RenderError::BadEdge { node: 3, .. })
        ));
        scene.graph = Some(Graph {
            nodes: vec![Point { x: 0.5, y: 0.5 }, Point { x: 1.5, y: 0.5 }],
            edges: vec![],
            plan: vec![0, 1, 2],
        });
        let err = layout(&scene, &Options::default()).expect_err("a plan step past the nodes");
        assert!(matches!(
            err,
            RenderError::BadPlan {
                index: 2,
                node: 2,
                nodes: 2
            }
        ));
        assert!(err.to_string().contains("plan step 2"), "{err}");
        // Points off the map, non-finite points and short rows are skipped.
        let mut maze = blocks(&["...", "."]);
        maze.starts.push(spec::Tile { col: 7, row: 1 });
        maze.goals.push(spec::Tile { col: 0, row: 99 });
        let mut scene = Scene::new(maze);
        scene.trajectories.push(Trajectory {
            points: vec![
                Point { x: 0.5, y: 0.5 },
                Point {
                    x: f64::INFINITY,
                    y: 0.0,
                },
                Point { x: 1e12, y: -1e12 },
            ],
            goal: Some(Point { x: 1e300, y: 0.5 }),
        });
        assert!(rgb(&scene, &Options::default()).is_ok());
    }

    #[test]
    fn overlays_are_drawn_in_their_colours() {
        let maze = Maze {
            doc: None,
            width: 4,
            height: 3,
            layout: Layout::Walls {
                segments: vec![
                    Segment {
                        from: Point { x: 2.0, y: 0.0 },
                        to: Point { x: 2.0, y: 2.0 },
                    },
                    Segment {
                        from: Point { x: 0.0, y: 3.0 },
                        to: Point { x: 1.0, y: 2.0 },
                    },
                ],
            },
            starts: vec![spec::Tile { col: 0, row: 0 }],
            goals: vec![spec::Tile { col: 3, row: 2 }],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        let mut scene = Scene::new(maze);
        scene.graph = Some(Graph {
            nodes: vec![
                Point { x: 0.5, y: 0.5 },
                Point { x: 3.5, y: 0.5 },
                Point { x: 3.5, y: 1.25 },
                Point { x: 0.5, y: 1.25 },
            ],
            edges: vec![
                Edge {
                    from: 0,
                    to: 1,
                    failed: true,
                },
                Edge {
                    from: 1,
                    to: 0,
                    failed: false,
                },
                Edge {
                    from: 3,
                    to: 2,
                    failed: false,
                },
            ],
            plan: vec![1, 2],
        });
        scene.trajectories.push(Trajectory {
            points: vec![Point { x: 0.5, y: 2.5 }, Point { x: 3.5, y: 2.5 }],
            goal: Some(Point { x: 3.5, y: 2.5 }),
        });
        let options = Options::default();
        let (pixels, w, h) = rgb(&scene, &options).expect("renders");
        let pad = 3;
        assert_eq!((w, h), (4 * 12 + 2 * pad, 3 * 12 + 2 * pad));
        let at = |x: u32, y: u32| {
            let i = 3 * (y * w + x) as usize;
            (pixels[i], pixels[i + 1], pixels[i + 2])
        };
        let map = |v: f64| (f64::from(pad) + v * 12.0) as u32;
        assert_eq!(at(map(2.0), map(1.0)), WALL, "the vertical thin wall");
        assert_eq!(at(map(0.0) + 3, map(0.0) + 3), START);
        assert_eq!(
            at(map(1.5), map(0.5)),
            FAILED_EDGE,
            "a failed edge is drawn over a kept one"
        );
        assert_eq!(at(map(0.5), map(0.5)), NODE);
        assert_eq!(at(map(1.0), map(1.25)), GRAPH_EDGE, "a finite edge");
        assert_eq!(at(map(3.5), map(0.9)), PLAN, "the plan over the edges");
        assert_eq!(at(map(3.5), map(1.25)), NODE, "nodes over the plan");
        assert_eq!(
            at(map(3.5), map(2.5)),
            TRAJECTORY[0],
            "the goal diamond on the goal disc"
        );
        assert_eq!(at(map(1.5), map(1.5)), FREE);
        let svg = svg(&scene, &options).expect("renders");
        assert!(svg.contains("<polygon"), "the diagonal wall");
        assert!(svg.contains("#E53935"), "the failed edge");
        assert!(svg.contains("#66BB6A"), "the finite edges");
        assert!(svg.contains("#2962FF"), "the plan");
    }
}
