//! The objects of a maze world drawn on their tiles (issue 18): MiniGrid's
//! shapes in MiniGrid's colours (`Colour::rgb`), and the agent of a grid
//! world's state with what it carries.
//!
//! - a key: a ring with a shaft and two teeth, in its colour;
//! - a door: locked, a tile of its colour with a dark panel and a keyhole;
//!   closed, a tile of its colour framed twice in black with a handle;
//!   open, only its colour's frame along the tile's right edge;
//! - a ball: a disc of its colour;
//! - a box: a brown crate, green once it stands on a target;
//! - a target: a pink ring;
//! - a depot: its tile tinted (R red, G green, Y yellow, B blue, others
//!   grey) with the depot's name;
//! - the passenger: a teal disc at its depot, its destination a teal ring;
//! - lava: an orange-red tile with dark waves;
//! - the agent: a red triangle pointing where it faces (egocentric), a red
//!   disc under compass motion; what it carries is drawn small in its
//!   tile's top-left quarter, a riding passenger as a teal dot top right.

use super::caption::{Key, Mark};
use super::road::Anchor;
use super::Shape;
use crate::spec::{Colour, DoorState, GridAgent, Maze, ObjectKind, Tile};

pub const BOX: (u8, u8, u8) = (0x8D, 0x5B, 0x2B);
/// A box on a target.
pub const BOX_PLACED: (u8, u8, u8) = (0x2E, 0x9D, 0x46);
pub const TARGET: (u8, u8, u8) = (0xD8, 0x1B, 0x60);
pub const LAVA: (u8, u8, u8) = (0xE6, 0x4A, 0x19);
pub const PASSENGER: (u8, u8, u8) = (0x00, 0x83, 0x8F);
pub const AGENT: (u8, u8, u8) = (0xE5, 0x39, 0x35);
/// The dark parts of doors and lava waves.
const DARK: (u8, u8, u8) = (0x10, 0x10, 0x10);

/// MiniGrid's colour of `c`.
pub fn colour(c: Colour) -> (u8, u8, u8) {
    let [r, g, b] = c.rgb();
    (r, g, b)
}

fn scaled(c: (u8, u8, u8), f: f64) -> (u8, u8, u8) {
    let s = |v: u8| (f64::from(v) * f).round() as u8;
    (s(c.0), s(c.1), s(c.2))
}

/// `c` mixed with white, `f` of the way.
fn tint(c: (u8, u8, u8), f: f64) -> (u8, u8, u8) {
    let s = |v: u8| (f64::from(v) + (255.0 - f64::from(v)) * f).round() as u8;
    (s(c.0), s(c.1), s(c.2))
}

/// A depot's colour: Taxi's letters by name, others grey.
pub fn depot_colour(name: &str) -> (u8, u8, u8) {
    match name {
        "R" => colour(Colour::Red),
        "G" => colour(Colour::Green),
        "Y" => colour(Colour::Yellow),
        "B" => colour(Colour::Blue),
        _ => colour(Colour::Grey),
    }
}

/// A square of `s` pixels at `(x0, y0)`: points in tile fractions to pixels.
#[derive(Clone, Copy)]
struct Frame {
    x0: f64,
    y0: f64,
    s: f64,
}

impl Frame {
    fn p(self, fx: f64, fy: f64) -> (i32, i32) {
        (
            (self.x0 + fx * self.s).round() as i32,
            (self.y0 + fy * self.s).round() as i32,
        )
    }

    fn rect(self, fx0: f64, fy0: f64, fx1: f64, fy1: f64, color: (u8, u8, u8)) -> Shape {
        let (x0, y0) = self.p(fx0, fy0);
        let (x1, y1) = self.p(fx1, fy1);
        Shape::Rect {
            x0,
            y0,
            x1: x1.max(x0 + 1),
            y1: y1.max(y0 + 1),
            color,
            filled: true,
        }
    }

    fn disc(self, fx: f64, fy: f64, fr: f64, color: (u8, u8, u8)) -> Shape {
        Shape::Circle {
            centre: self.p(fx, fy),
            radius: ((fr * self.s).round() as u32).max(1),
            color,
        }
    }

    /// A circle's outline, `fw` of a tile wide.
    fn ring(self, fx: f64, fy: f64, fr: f64, fw: f64, color: (u8, u8, u8)) -> Shape {
        let points = (0..=24)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 24.0;
                self.p(fx + fr * a.cos(), fy + fr * a.sin())
            })
            .collect();
        Shape::Line {
            points,
            color,
            width: ((fw * self.s).round() as u32).max(1),
        }
    }
}

/// The shapes of one object on the tile at `(x0, y0)`, `s` pixels a side;
/// `placed`: a box standing on a target.
fn object(kind: &ObjectKind, f: Frame, placed: bool) -> Vec<Shape> {
    match kind {
        ObjectKind::Key { colour: c } => {
            let c = colour(*c);
            vec![
                f.rect(0.50, 0.31, 0.63, 0.88, c),
                f.rect(0.38, 0.59, 0.50, 0.66, c),
                f.rect(0.38, 0.81, 0.50, 0.88, c),
                f.ring(0.56, 0.28, 0.14, 0.09, c),
            ]
        }
        ObjectKind::Ball { colour: c } => vec![f.disc(0.5, 0.5, 0.31, colour(*c))],
        ObjectKind::Door { colour: c, state } => {
            let c = colour(*c);
            match state {
                DoorState::Locked => vec![
                    f.rect(0.0, 0.0, 1.0, 1.0, c),
                    f.rect(0.06, 0.06, 0.94, 0.94, scaled(c, 0.45)),
                    f.rect(0.52, 0.44, 0.75, 0.56, c),
                ],
                DoorState::Closed => vec![
                    f.rect(0.0, 0.0, 1.0, 1.0, c),
                    f.rect(0.04, 0.04, 0.96, 0.96, DARK),
                    f.rect(0.08, 0.08, 0.92, 0.92, c),
                    f.rect(0.12, 0.12, 0.88, 0.88, DARK),
                    f.disc(0.75, 0.5, 0.08, c),
                ],
                DoorState::Open => vec![f.rect(0.88, 0.0, 1.0, 1.0, c), f.rect(0.92, 0.04, 0.96, 0.96, DARK)],
            }
        }
        ObjectKind::Box => {
            let fill = if placed { BOX_PLACED } else { BOX };
            let edge = scaled(fill, 0.55);
            vec![
                f.rect(0.12, 0.12, 0.88, 0.88, edge),
                f.rect(0.2, 0.2, 0.8, 0.8, fill),
                Shape::Line {
                    points: vec![f.p(0.2, 0.2), f.p(0.8, 0.8)],
                    color: edge,
                    width: ((0.06 * f.s).round() as u32).max(1),
                },
                Shape::Line {
                    points: vec![f.p(0.8, 0.2), f.p(0.2, 0.8)],
                    color: edge,
                    width: ((0.06 * f.s).round() as u32).max(1),
                },
            ]
        }
        ObjectKind::Target => vec![f.ring(0.5, 0.5, 0.3, 0.1, TARGET)],
        ObjectKind::Depot { name } => {
            let mut v = vec![f.rect(0.0, 0.0, 1.0, 1.0, tint(depot_colour(name), 0.6))];
            if f.s >= 8.0 {
                v.push(Shape::Text {
                    text: name.chars().take(2).collect(),
                    at: f.p(0.06, 0.02),
                    size: (0.45 * f.s).max(7.0),
                    color: DARK,
                    anchor: Anchor::LeftTop,
                });
            }
            v
        }
        ObjectKind::Lava => {
            let mut v = vec![f.rect(0.0, 0.0, 1.0, 1.0, LAVA)];
            for y in [0.3, 0.5, 0.7] {
                let points = (0..=5)
                    .map(|k| {
                        let x = 0.1 + 0.16 * f64::from(k);
                        f.p(x, y + if k % 2 == 0 { -0.05 } else { 0.05 })
                    })
                    .collect();
                v.push(Shape::Line {
                    points,
                    color: DARK,
                    width: ((0.04 * f.s).round() as u32).max(1),
                });
            }
            v
        }
    }
}

/// The tile of `t` when it is on the map.
fn on_map(t: &Tile, maze: &Maze) -> bool {
    t.col < maze.width && t.row < maze.height
}

/// The shapes of `maze`'s objects and, when given, of the agent, with
/// `tile(col, row)` a tile's top-left pixel and `s` pixels a tile. Floor
/// marks (depots, targets) go first, so a box or the passenger stands on them.
pub(super) fn shapes(
    maze: &Maze,
    agent: Option<&GridAgent>,
    tile: impl Fn(u32, u32) -> (f64, f64),
    s: f64,
) -> Vec<Shape> {
    let frame = |t: &Tile| {
        let (x0, y0) = tile(t.col, t.row);
        Frame { x0, y0, s }
    };
    let mut out = Vec::new();
    let targets: Vec<Tile> = maze
        .objects
        .iter()
        .filter(|o| o.kind == ObjectKind::Target)
        .map(|o| o.at)
        .collect();
    for floor in [true, false] {
        for o in maze
            .objects
            .iter()
            .filter(|o| o.kind.is_floor_mark() == floor && on_map(&o.at, maze))
        {
            out.extend(object(&o.kind, frame(&o.at), targets.contains(&o.at)));
        }
    }
    if let Some(p) = &maze.passenger {
        let at = |name: &str| {
            maze.objects
                .iter()
                .find(|o| matches!(&o.kind, ObjectKind::Depot { name: n } if n == name))
                .map(|o| o.at)
        };
        if let Some(t) = at(&p.to) {
            out.push(frame(&t).ring(0.55, 0.55, 0.3, 0.1, PASSENGER));
        }
        if let Some(t) = at(&p.from) {
            out.push(frame(&t).disc(0.55, 0.55, 0.22, PASSENGER));
        }
    }
    if let Some(a) = agent.filter(|a| on_map(&a.at, maze)) {
        let f = frame(&a.at);
        if let Some(to) = &a.riding_to {
            if let Some(o) = maze
                .objects
                .iter()
                .find(|o| matches!(&o.kind, ObjectKind::Depot { name } if name == to))
            {
                out.push(frame(&o.at).ring(0.55, 0.55, 0.3, 0.1, PASSENGER));
            }
        }
        match a.dir {
            Some(d) => {
                // MiniGrid's triangle, pointing east, turned to face `d`
                let turn = |(x, y): (f64, f64)| {
                    let (dx, dy) = (x - 0.5, y - 0.5);
                    match d % 4 {
                        0 => (0.5 + dx, 0.5 + dy),
                        1 => (0.5 - dy, 0.5 + dx),
                        2 => (0.5 - dx, 0.5 - dy),
                        _ => (0.5 + dy, 0.5 - dx),
                    }
                };
                let points = [(0.12, 0.19), (0.87, 0.5), (0.12, 0.81)]
                    .into_iter()
                    .map(|p| {
                        let (x, y) = turn(p);
                        f.p(x, y)
                    })
                    .collect();
                out.push(Shape::Polygon { points, color: AGENT });
            }
            None => out.push(f.disc(0.5, 0.5, 0.2, AGENT)),
        }
        if let Some(k) = &a.carrying {
            let small = Frame {
                x0: f.x0,
                y0: f.y0,
                s: f.s * 0.5,
            };
            out.push(small.rect(0.0, 0.0, 1.0, 1.0, super::FREE));
            out.extend(object(k, small, false));
        }
        if a.riding_to.is_some() {
            out.push(f.disc(0.78, 0.22, 0.16, PASSENGER));
        }
    }
    out
}

/// Legend keys for the objects `maze` holds and the agent, each kind once,
/// in a fixed order.
pub fn keys(maze: &Maze, agent: Option<&GridAgent>) -> Vec<Key> {
    let mut keys: Vec<Key> = Vec::new();
    let mut add = |mark: Mark, text: String| {
        if !keys.iter().any(|k| k.text == text) {
            keys.push(Key::new(mark, text));
        }
    };
    let targets: Vec<Tile> = maze
        .objects
        .iter()
        .filter(|o| o.kind == ObjectKind::Target)
        .map(|o| o.at)
        .collect();
    let mut kinds: Vec<&ObjectKind> = maze.objects.iter().map(|o| &o.kind).collect();
    if let Some(k) = agent.and_then(|a| a.carrying.as_ref()) {
        kinds.push(k);
    }
    let rank = |k: &ObjectKind| match k {
        ObjectKind::Key { .. } => 0,
        ObjectKind::Door { .. } => 1,
        ObjectKind::Ball { .. } => 2,
        ObjectKind::Box => 3,
        ObjectKind::Target => 4,
        ObjectKind::Depot { .. } => 5,
        ObjectKind::Lava => 6,
    };
    kinds.sort_by_key(|k| rank(k));
    for k in kinds {
        match k {
            ObjectKind::Key { colour: c } => add(Mark::Square(colour(*c)), format!("{} key", c.name())),
            ObjectKind::Ball { colour: c } => add(Mark::Dot(colour(*c)), format!("{} ball", c.name())),
            ObjectKind::Door { colour: c, state } => {
                let mark = match state {
                    DoorState::Locked => Mark::Disc {
                        fill: scaled(colour(*c), 0.45),
                        rim: colour(*c),
                    },
                    DoorState::Closed => Mark::Disc {
                        fill: DARK,
                        rim: colour(*c),
                    },
                    DoorState::Open => Mark::Ring(colour(*c)),
                };
                add(mark, format!("{} {} door", state.name(), c.name()));
            }
            ObjectKind::Box => {
                let placed = maze
                    .objects
                    .iter()
                    .any(|o| o.kind == ObjectKind::Box && targets.contains(&o.at));
                let loose = maze
                    .objects
                    .iter()
                    .any(|o| o.kind == ObjectKind::Box && !targets.contains(&o.at));
                if loose {
                    add(Mark::Square(BOX), "box".into());
                }
                if placed {
                    add(Mark::Square(BOX_PLACED), "box on a target".into());
                }
            }
            ObjectKind::Target => add(Mark::Ring(TARGET), "target".into()),
            ObjectKind::Depot { .. } => add(Mark::Square(tint(colour(Colour::Grey), 0.6)), "depot (its name)".into()),
            ObjectKind::Lava => add(Mark::Square(LAVA), "lava".into()),
        }
    }
    if maze.passenger.is_some() || agent.is_some_and(|a| a.riding_to.is_some()) {
        add(Mark::Dot(PASSENGER), "passenger".into());
        add(Mark::Ring(PASSENGER), "its destination".into());
    }
    if let Some(a) = agent {
        let text = match a.dir {
            Some(_) => "agent, facing the way it points",
            None => "agent",
        };
        add(Mark::Diamond(AGENT), text.into());
    }
    keys
}

/// A maze with objects, or a grid world's state, laid out with a title, a
/// legend of what is on it and `notes` below ([`super::captioned`]).
pub fn picture(
    scene: &super::Scene,
    title: Option<&str>,
    notes: &[String],
    options: &super::Options,
) -> Result<super::Picture, super::RenderError> {
    let drawing = super::layout(scene, options)?;
    let mut legend = keys(&scene.maze, scene.agent.as_ref());
    if !scene.maze.goals.is_empty() {
        legend.push(Key::new(Mark::Dot(super::GOAL), "goal"));
    }
    if scene.agent.is_none() && !scene.maze.starts.is_empty() {
        legend.push(Key::new(Mark::Square(super::START), "start"));
    }
    super::captioned(drawing, title, &legend, notes)
}

/// A grid world's state as an SVG document, titled, with its legend and the
/// state's summary lines as notes.
pub fn state_svg(
    state: &crate::spec::GridState,
    title: &str,
    options: &super::Options,
) -> Result<String, super::RenderError> {
    let scene = super::Scene::of_state(state);
    super::picture_svg(&picture(&scene, Some(title), &state.summary(), options)?)
}

/// A grid world's state as RGB pixels: `(pixels, width, height)`.
pub fn state_rgb(
    state: &crate::spec::GridState,
    title: &str,
    options: &super::Options,
) -> Result<(Vec<u8>, u32, u32), super::RenderError> {
    let scene = super::Scene::of_state(state);
    super::picture_rgb(&picture(&scene, Some(title), &state.summary(), options)?)
}

/// Write a grid world's state to `path`, PNG or SVG by the extension; its
/// size in pixels.
pub fn write_state(
    state: &crate::spec::GridState,
    title: &str,
    options: &super::Options,
    path: &std::path::Path,
) -> Result<(u32, u32), super::RenderError> {
    super::Format::from_path(path).ok_or_else(|| super::RenderError::UnknownFormat(path.to_path_buf()))?;
    let scene = super::Scene::of_state(state);
    let p = picture(&scene, Some(title), &state.summary(), options)?;
    super::write_picture(&p, path)?;
    Ok((p.width, p.height))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{rgb, Options, Scene};
    use crate::spec::{Layout, Object, Passenger};

    fn at(col: u32, row: u32) -> Tile {
        Tile { col, row }
    }

    /// Each state draws distinctly: the three door states, a box on and off
    /// a target, the passenger and its destination, and what the agent carries.
    #[test]
    fn object_states_draw_in_distinct_colours() {
        let o = |kind: ObjectKind, col: u32| Object { kind, at: at(col, 0) };
        let door = |state| ObjectKind::Door {
            colour: Colour::Red,
            state,
        };
        let maze = Maze {
            doc: None,
            width: 9,
            height: 1,
            layout: Layout::Blocks {
                rows: vec![".........".into()],
            },
            starts: Vec::new(),
            goals: Vec::new(),
            generator: None,
            objects: vec![
                o(door(DoorState::Locked), 0),
                o(door(DoorState::Closed), 1),
                o(door(DoorState::Open), 2),
                o(ObjectKind::Box, 3),
                o(ObjectKind::Box, 4),
                o(ObjectKind::Target, 4),
                o(ObjectKind::Depot { name: "R".into() }, 5),
                o(ObjectKind::Depot { name: "B".into() }, 6),
                o(ObjectKind::Lava, 7),
            ],
            passenger: Some(Passenger {
                from: "R".into(),
                to: "B".into(),
            }),
        };
        let mut scene = Scene::new(maze);
        scene.agent = Some(GridAgent {
            at: at(8, 0),
            dir: Some(1),
            carrying: Some(ObjectKind::Ball { colour: Colour::Blue }),
            riding_to: None,
        });
        let options = Options {
            tile_px: 40,
            max_px: 4096,
        };
        let (pixels, w, _) = rgb(&scene, &options).expect("draws");
        let px = |col: u32, fx: f64, fy: f64| {
            let (x, y) = (col * 40 + (fx * 40.0) as u32, (fy * 40.0) as u32);
            let i = 3 * (y * w + x) as usize;
            (pixels[i], pixels[i + 1], pixels[i + 2])
        };
        let red = (255, 0, 0);
        assert_eq!((px(0, 0.02, 0.5), px(0, 0.3, 0.3)), (red, (115, 0, 0)), "locked");
        assert_eq!((px(1, 0.02, 0.5), px(1, 0.3, 0.3)), (red, DARK), "closed");
        assert_eq!((px(2, 0.3, 0.3), px(2, 0.9, 0.5)), (crate::render::FREE, red), "open");
        assert_eq!(px(3, 0.3, 0.5), BOX, "a box");
        assert_eq!(px(4, 0.3, 0.5), BOX_PLACED, "a box on a target");
        assert_eq!(px(5, 0.55, 0.55), PASSENGER, "the passenger at depot R");
        assert_eq!(px(5, 0.9, 0.9), tint(colour(Colour::Red), 0.6), "depot R's tint");
        assert_eq!(
            px(6, 0.55, 0.55),
            tint(colour(Colour::Blue), 0.6),
            "inside the destination ring"
        );
        assert_eq!(px(6, 0.85, 0.55), PASSENGER, "the destination ring");
        assert_eq!(px(7, 0.05, 0.05), LAVA, "lava");
        // pointing south: wide at the top, narrow at the bottom
        assert_eq!(px(8, 0.75, 0.2), AGENT, "the agent's base");
        assert_eq!(px(8, 0.5, 0.8), AGENT, "its tip");
        assert_eq!(px(8, 0.75, 0.8), crate::render::FREE, "beside its tip");
        assert_eq!(px(8, 0.25, 0.25), (0, 0, 255), "the blue ball it carries");
        let keys: Vec<String> = keys(&scene.maze, scene.agent.as_ref())
            .into_iter()
            .map(|k| k.text)
            .collect();
        assert_eq!(
            keys,
            [
                "locked red door",
                "closed red door",
                "open red door",
                "blue ball",
                "box",
                "box on a target",
                "target",
                "depot (its name)",
                "lava",
                "passenger",
                "its destination",
                "agent, facing the way it points"
            ]
        );
    }
}
