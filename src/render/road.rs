//! Pictures of road networks: PNG and SVG through plotters.
//!
//! What is drawn is a [`RoadScene`]: nodes at positions in **road
//! coordinates** (x to the right, y down, any unit), directed edges, the
//! lights' current colours, the remaining targets, the start, the agent with
//! the route it took, and a planned visiting order of the targets. It is
//! plain data: [`RoadScene::from_spec`] fills it from a checked
//! [`spec::Road`] at t = 0, and the runtime can fill in the moving parts.
//!
//! The drawing is fitted to a canvas [`LONG_SIDE`] pixels on its long side
//! (or drawn at the scene's `scale`, pixels per road unit), with margins for the marks and labels around the outer nodes. As for
//! mazes, the scene is first laid out as a list of pixel marks, then painted
//! on the backend the file extension chooses; nothing depends on time,
//! randomness or hash order, so the same scene gives the same bytes.
//!
//! - The background is white. Roads are grey lines; a one-way road has a
//!   small darker arrowhead at its middle, pointing along it. An edge present
//!   both ways is one two-way road; self-loops are not drawn.
//! - Nodes are small dark discs; a light is a ring around its node, red or
//!   green by its state now, drawn over the roads that meet there. The start is a green square under its node.
//! - Targets are yellow discs with an orange rim (the road paper draws them
//!   yellow); each target of the planned order carries its number(s), 1, 2, 3…
//! - The route is a blue polyline, the planned order a thin dashed purple
//!   chain start (or agent) → order\[0\] → order\[1\] …, and the agent a blue disc on top.
//! - Node names, when `labels` is set, are small grey text next to the nodes
//!   (left out when the nodes are too close together for text to fit).
//!
//! Sizes of the marks follow the node spacing (the shortest road), between a
//! floor that keeps them visible and a ceiling that keeps them small.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::{picture_rgb, picture_svg, write_picture, Format, Picture, RenderError, Shape};
use crate::spec;

/// What to draw: a road network and its state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoadScene {
    /// Node positions in road coordinates (x right, y down).
    pub positions: Vec<(f64, f64)>,
    /// Node names, drawn small next to the nodes when `labels` is set: one
    /// per node, or none.
    pub names: Vec<String>,
    /// Directed edges by node index; a pair present both ways is one two-way
    /// road.
    pub edges: Vec<(usize, usize)>,
    /// Per node: `None` no light, `Some(true)` red now, `Some(false)` green
    /// now. One per node, or none (no lights at all).
    pub lights: Vec<Option<bool>>,
    /// The targets still to visit.
    pub targets: Vec<usize>,
    pub start: Option<usize>,
    /// Where the agent is now.
    pub agent: Option<usize>,
    /// The nodes the agent visited, in order: a polyline.
    pub route: Vec<usize>,
    /// The planned visiting order of the targets: numbered 1, 2, 3… next to
    /// them, and chained from the start (where it was planned; the agent
    /// when there is no start) → order\[0\] → order\[1\] … by a thin line.
    pub order: Vec<usize>,
    pub labels: bool,
    pub title: Option<String>,
    /// Pixels per road unit; `None` fits the network to [`LONG_SIDE`].
    #[serde(default)]
    pub scale: Option<f64>,
}

impl RoadScene {
    /// The checked road at t = 0: its nodes, edges and node names; each fixed
    /// light red iff its offset mod (green + red) ≥ green; the targets of a
    /// fixed `targets: [a, b]` list; the start when it names a node. Random
    /// targets, random lights and `start: random_free` are not drawn. Labels
    /// are on, there is no title.
    pub fn from_spec(road: &spec::Road) -> RoadScene {
        let index: HashMap<&str, usize> = road
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.name.as_str(), i))
            .collect();
        let node = |name: &String| index.get(name.as_str()).copied();
        let targets = match &road.targets {
            spec::RoadTargets::Nodes(names) => names.iter().filter_map(node).collect(),
            _ => Vec::new(),
        };
        RoadScene {
            positions: road.nodes.iter().map(|n| (n.position.x, n.position.y)).collect(),
            names: road.nodes.iter().map(|n| n.name.clone()).collect(),
            edges: road.edges.clone(),
            lights: road.nodes.iter().map(|n| n.light.as_ref().map(red_at_start)).collect(),
            targets,
            start: match &road.start {
                spec::RoadStart::Node(name) => node(name),
                spec::RoadStart::RandomFree => None,
            },
            agent: None,
            route: Vec::new(),
            order: Vec::new(),
            labels: true,
            title: None,
            scale: None,
        }
    }
}

/// A fixed light is red at t = 0 iff its offset, taken mod its period, is
/// past the green phase.
fn red_at_start(light: &spec::Light) -> bool {
    let period = u64::from(light.green) + u64::from(light.red);
    let phase = if period == 0 {
        0
    } else {
        u64::from(light.offset) % period
    };
    phase >= u64::from(light.green)
}

/// Why a road scene cannot be drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum RoadError {
    /// The road has no nodes.
    Empty,
    /// A node's position is infinite or NaN.
    NotFinite {
        node: usize,
        name: Option<String>,
        position: (f64, f64),
    },
    /// The positions are finite but spread further than an `f64` can measure.
    TooWide,
    /// `names` or `lights` has neither one entry per node nor none.
    Lengths {
        field: &'static str,
        len: usize,
        nodes: usize,
    },
    /// An edge, target, route step, order step, the start or the agent names
    /// a node past the last one; `what` says which ("edge 3", "the agent").
    BadNode { what: String, node: usize, nodes: usize },
}

impl std::fmt::Display for RoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RoadError::Empty => write!(f, "the road has no nodes: there is nothing to draw"),
            RoadError::NotFinite { node, name, position } => {
                write!(f, "road node {node}")?;
                if let Some(name) = name {
                    write!(f, " (`{name}`)")?;
                }
                write!(
                    f,
                    " is at ({}, {}): positions must be finite numbers",
                    position.0, position.1
                )
            }
            RoadError::TooWide => write!(
                f,
                "the road's node positions are too far apart to measure: they cannot be fitted in a picture"
            ),
            RoadError::Lengths { field, len, nodes } => write!(
                f,
                "the road scene has {len} {field} for {nodes} node(s): give one per node, or none"
            ),
            RoadError::BadNode { what, node, nodes } => {
                write!(f, "road {what} refers to node {node}, but the road has {nodes} node(s)")
            }
        }
    }
}

impl std::error::Error for RoadError {}

impl From<RoadError> for RenderError {
    fn from(e: RoadError) -> RenderError {
        RenderError::Road(e)
    }
}

// ------------------------------------------------------------ colours

/// The background.
pub const BACKGROUND: (u8, u8, u8) = super::FREE;
/// Roads.
pub const ROAD: (u8, u8, u8) = (0xB0, 0xBE, 0xC5);
/// The arrowheads of one-way roads.
pub const ARROW: (u8, u8, u8) = (0x60, 0x7D, 0x8B);
/// Node discs.
pub const NODE: (u8, u8, u8) = super::WALL;
pub const RED_LIGHT: (u8, u8, u8) = (0xE5, 0x39, 0x35);
pub const GREEN_LIGHT: (u8, u8, u8) = (0x43, 0xA0, 0x47);
/// Target discs, and their rim.
pub const TARGET: (u8, u8, u8) = (0xFF, 0xC1, 0x07);
pub const TARGET_RIM: (u8, u8, u8) = super::GOAL;
pub const START: (u8, u8, u8) = super::START;
pub const AGENT: (u8, u8, u8) = super::PLAN;
/// The route the agent took.
pub const ROUTE: (u8, u8, u8) = (0x1E, 0x88, 0xE5);
/// The planned order's chain, and its numbers.
pub const ORDER: (u8, u8, u8) = (0x8E, 0x24, 0xAA);
pub const ORDER_TEXT: (u8, u8, u8) = (0x6A, 0x1B, 0x9A);
/// Node names.
pub const LABEL: (u8, u8, u8) = (0x54, 0x6E, 0x7A);
pub const TITLE: (u8, u8, u8) = (0x21, 0x21, 0x21);

// ------------------------------------------------------------ layout

/// The canvas' long side in pixels (margins included).
pub const LONG_SIDE: u32 = 640;
/// Space around the outermost nodes, for their marks and labels.
const MARGIN: u32 = 56;
/// Height of the title band, when there is a title.
const TITLE_BAND: u32 = 34;
const TITLE_SIZE: f64 = 18.0;
/// The closest node spacing, in pixels, at which names are still drawn.
const LABEL_SPACING: f64 = 36.0;

/// Road → pixel mapping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RoadFrame {
    min: (f64, f64),
    scale: f64,
    origin: (f64, f64),
}

impl RoadFrame {
    /// The pixel of a road position.
    pub(crate) fn pixel(&self, p: (f64, f64)) -> (i32, i32) {
        // Positions of the scene are inside the canvas; anything else is
        // clamped far outside it, so pixel arithmetic cannot overflow.
        const FAR: f64 = (1 << 24) as f64;
        let at = |v: f64, min: f64, origin: f64| {
            let v = origin + (v - min) * self.scale;
            if v.is_finite() {
                v.round().clamp(-FAR, FAR) as i32
            } else {
                0
            }
        };
        (at(p.0, self.min.0, self.origin.0), at(p.1, self.min.1, self.origin.1))
    }
}

/// The sizes of the marks, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Sizes {
    /// The shortest road's length (or the typical spacing without roads).
    pub(crate) spacing: f64,
    pub(crate) road: u32,
    pub(crate) arrow: u32,
    pub(crate) node: u32,
    pub(crate) target: u32,
    /// A light ring's middle radius and thickness.
    pub(crate) ring: u32,
    pub(crate) ring_width: u32,
    /// Half the start square's side.
    pub(crate) start: u32,
    pub(crate) agent: u32,
    pub(crate) route: u32,
    pub(crate) chain: u32,
    pub(crate) dash: u32,
    pub(crate) gap: u32,
    pub(crate) number_size: f64,
    pub(crate) label_size: f64,
}

impl Sizes {
    fn new(spacing: f64) -> Sizes {
        let px = |fraction: f64, lo: f64, hi: f64| (spacing * fraction).clamp(lo, hi).round() as u32;
        let target = px(0.085, 3.0, 11.0);
        let ring_width = px(0.03, 1.0, 4.0);
        Sizes {
            spacing,
            road: px(0.04, 1.0, 6.0),
            arrow: px(0.11, 4.0, 14.0),
            // At least 2 px unless the nodes are packed closer than 17 px.
            node: px(0.045, (spacing * 0.12).clamp(1.0, 2.0), 6.0),
            target,
            ring: target + ring_width / 2 + px(0.02, 1.0, 3.0),
            ring_width,
            start: px(0.095, 3.0, 12.0),
            agent: px(0.065, 2.0, 8.0),
            route: px(0.03, 1.0, 4.0),
            chain: px(0.015, 1.0, 2.0),
            dash: px(0.06, 3.0, 8.0),
            gap: px(0.04, 2.0, 5.0),
            number_size: f64::from(px(0.12, 9.0, 16.0)),
            label_size: f64::from(px(0.085, 8.0, 12.0)),
        }
    }

    /// How far along each axis from a node's centre its texts start: just
    /// outside a light ring, on the diagonal (clear of grid roads).
    fn text_offset(&self) -> i32 {
        (f64::from(self.ring + self.ring_width) * 0.75).round() as i32 + 1
    }
}

/// Where a text sits relative to its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The point is the text's bottom-left corner.
    LeftBottom,
    /// The point is the text's top-left corner.
    LeftTop,
    /// The point is the text's bottom-right corner.
    RightBottom,
    /// The point is the text's top-right corner.
    RightTop,
    /// The point is the middle of the text's top edge.
    CentreTop,
}

impl Anchor {
    pub(crate) fn pos(self) -> Pos {
        match self {
            Anchor::LeftBottom => Pos::new(HPos::Left, VPos::Bottom),
            Anchor::LeftTop => Pos::new(HPos::Left, VPos::Top),
            Anchor::RightBottom => Pos::new(HPos::Right, VPos::Bottom),
            Anchor::RightTop => Pos::new(HPos::Right, VPos::Top),
            Anchor::CentreTop => Pos::new(HPos::Center, VPos::Top),
        }
    }
}

/// A road scene laid out in pixels.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RoadPicture {
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// Back to front.
    pub(crate) marks: Vec<Shape>,
    pub(crate) frame: RoadFrame,
    pub(crate) sizes: Sizes,
}

impl RoadPicture {
    /// The shapes alone, for painting.
    fn into_picture(self) -> Picture {
        Picture {
            width: self.width,
            height: self.height,
            shapes: self.marks,
        }
    }
}

/// Every index of the scene names a node, every position is finite, and the
/// per-node lists have one entry per node or none.
fn validate(scene: &RoadScene) -> Result<(), RoadError> {
    let nodes = scene.positions.len();
    if nodes == 0 {
        return Err(RoadError::Empty);
    }
    for (field, len) in [("names", scene.names.len()), ("lights", scene.lights.len())] {
        if len != 0 && len != nodes {
            return Err(RoadError::Lengths { field, len, nodes });
        }
    }
    for (node, &position) in scene.positions.iter().enumerate() {
        if !(position.0.is_finite() && position.1.is_finite()) {
            return Err(RoadError::NotFinite {
                node,
                name: scene.names.get(node).cloned(),
                position,
            });
        }
    }
    let check = |what: &dyn Fn() -> String, node: usize| {
        if node < nodes {
            Ok(())
        } else {
            Err(RoadError::BadNode {
                what: what(),
                node,
                nodes,
            })
        }
    };
    for (i, &(a, b)) in scene.edges.iter().enumerate() {
        check(&|| format!("edge {i}"), a)?;
        check(&|| format!("edge {i}"), b)?;
    }
    for (i, &n) in scene.targets.iter().enumerate() {
        check(&|| format!("target {i}"), n)?;
    }
    for (i, &n) in scene.route.iter().enumerate() {
        check(&|| format!("route step {i}"), n)?;
    }
    for (i, &n) in scene.order.iter().enumerate() {
        check(&|| format!("order step {i}"), n)?;
    }
    if let Some(n) = scene.start {
        check(&|| "start".to_string(), n)?;
    }
    if let Some(n) = scene.agent {
        check(&|| "agent".to_string(), n)?;
    }
    Ok(())
}

/// The frame, canvas size and mark sizes of a validated scene.
fn fit(scene: &RoadScene) -> Result<(RoadFrame, u32, u32, Sizes), RoadError> {
    let fold = |f: fn(f64, f64) -> f64, start: f64, axis: fn(&(f64, f64)) -> f64| {
        scene.positions.iter().map(axis).fold(start, f)
    };
    let (x0, x1) = (
        fold(f64::min, f64::INFINITY, |p| p.0),
        fold(f64::max, f64::NEG_INFINITY, |p| p.0),
    );
    let (y0, y1) = (
        fold(f64::min, f64::INFINITY, |p| p.1),
        fold(f64::max, f64::NEG_INFINITY, |p| p.1),
    );
    let (span_x, span_y) = (x1 - x0, y1 - y0);
    if !(span_x.is_finite() && span_y.is_finite()) {
        return Err(RoadError::TooWide);
    }
    let inner = f64::from(LONG_SIDE - 2 * MARGIN);
    let long = span_x.max(span_y);
    let scale = match scene.scale {
        Some(s) if s.is_finite() && s > 0.0 && long > 0.0 => s,
        // All nodes at one point (or closer than a float can divide): one spot.
        _ if long > 0.0 && (inner / long).is_finite() => inner / long,
        _ => 0.0,
    };
    let band = if scene.title.is_some() { TITLE_BAND } else { 0 };
    let longest = match scene.scale {
        Some(_) => u32::MAX / 4,
        None => LONG_SIDE,
    };
    let side = |span: f64| ((span * scale).round().min(f64::from(longest)) as u32) + 2 * MARGIN;
    let (width, height) = (side(span_x), side(span_y) + band);
    let frame = RoadFrame {
        min: (x0, y0),
        scale,
        origin: (f64::from(MARGIN), f64::from(MARGIN + band)),
    };
    // The shortest road sets the sizes; without roads, the spacing of the
    // nodes were they on a square grid.
    let shortest = scene
        .edges
        .iter()
        .filter(|(a, b)| a != b)
        .map(|&(a, b)| {
            let (p, q) = (scene.positions[a], scene.positions[b]);
            (q.0 - p.0).hypot(q.1 - p.1) * scale
        })
        .filter(|len| *len > 0.0 && len.is_finite())
        .fold(f64::INFINITY, f64::min);
    let spacing = if shortest.is_finite() {
        shortest
    } else {
        let per_side = (scene.positions.len() as f64).sqrt().ceil() - 1.0;
        inner / per_side.max(1.0)
    };
    Ok((frame, width, height, Sizes::new(spacing.clamp(2.0, inner))))
}

/// Lay the scene out in pixels: the marks, back to front.
pub(crate) fn road_layout(scene: &RoadScene) -> Result<RoadPicture, RenderError> {
    validate(scene)?;
    let (frame, width, height, sizes) = fit(scene)?;
    let at: Vec<(i32, i32)> = scene.positions.iter().map(|&p| frame.pixel(p)).collect();
    let mut marks = vec![Shape::Rect {
        x0: 0,
        y0: 0,
        x1: width as i32,
        y1: height as i32,
        color: BACKGROUND,
        filled: true,
    }];
    if let Some(title) = &scene.title {
        marks.push(Shape::Text {
            text: title.clone(),
            at: (width as i32 / 2, 10),
            size: TITLE_SIZE,
            color: TITLE,
            anchor: Anchor::CentreTop,
        });
    }

    // Roads: each drawn once, in edge order; one-way roads get an arrowhead,
    // drawn after every road and light so nothing covers one.
    let directed: BTreeSet<(usize, usize)> = scene.edges.iter().copied().collect();
    let mut drawn = BTreeSet::new();
    let mut arrows = Vec::new();
    for &(a, b) in &scene.edges {
        if a == b {
            continue;
        }
        let two_way = directed.contains(&(b, a));
        let key = if two_way { (a.min(b), a.max(b)) } else { (a, b) };
        if !drawn.insert((key, two_way)) {
            continue;
        }
        marks.push(Shape::Line {
            points: vec![at[a], at[b]],
            color: ROAD,
            width: sizes.road,
        });
        if !two_way {
            arrows.extend(arrowhead(at[a], at[b], sizes.arrow));
        }
    }
    // A light is a coloured disc with a white inside over the roads that
    // meet at its node (a junction), a pixel of white around it to part it
    // from the roads.
    let (outer, inner) = (
        sizes.ring + (sizes.ring_width - sizes.ring_width / 2),
        sizes.ring - sizes.ring_width / 2,
    );
    for (n, light) in scene.lights.iter().enumerate() {
        if let Some(red) = light {
            for (radius, color) in [
                (outer + 1, BACKGROUND),
                (outer, if *red { RED_LIGHT } else { GREEN_LIGHT }),
                (inner, BACKGROUND),
            ] {
                marks.push(Shape::Circle {
                    centre: at[n],
                    radius,
                    color,
                });
            }
        }
    }
    marks.extend(arrows);

    let route: Vec<(i32, i32)> = scene.route.iter().map(|&n| at[n]).collect();
    if route.len() > 1 {
        marks.push(Shape::Line {
            points: route,
            color: ROUTE,
            width: sizes.route,
        });
    }
    // the order was planned at the start (or, with none, where the agent is)
    let chain: Vec<(i32, i32)> = scene
        .start
        .or(scene.agent)
        .iter()
        .chain(&scene.order)
        .map(|&n| at[n])
        .collect();
    if chain.len() > 1 {
        marks.push(Shape::Dashed {
            points: chain,
            color: ORDER,
            width: sizes.chain,
            dash: sizes.dash,
            gap: sizes.gap,
        });
    }
    if let Some(s) = scene.start {
        let (x, y) = at[s];
        let h = sizes.start as i32;
        marks.push(Shape::Rect {
            x0: x - h,
            y0: y - h,
            x1: x + h + 1,
            y1: y + h + 1,
            color: START,
            filled: true,
        });
    }
    for &centre in &at {
        marks.push(Shape::Circle {
            centre,
            radius: sizes.node,
            color: NODE,
        });
    }
    let targets: BTreeSet<usize> = scene.targets.iter().copied().collect();
    for &t in &targets {
        marks.push(Shape::Circle {
            centre: at[t],
            radius: sizes.target,
            color: TARGET_RIM,
        });
        marks.push(Shape::Circle {
            centre: at[t],
            radius: sizes.target.saturating_sub((sizes.target / 5).max(1)),
            color: TARGET,
        });
    }
    let offset = sizes.text_offset();
    let labels = scene.labels && sizes.spacing >= LABEL_SPACING;
    // Each planned node's numbers go in the diagonal corner furthest from
    // the roads and chain links that leave it (the names take the lower
    // right one).
    let mut numbers: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    let mut away: BTreeMap<usize, Vec<(i32, i32)>> = BTreeMap::new();
    let chain_nodes: Vec<usize> = scene
        .start
        .or(scene.agent)
        .iter()
        .chain(&scene.order)
        .copied()
        .collect();
    for (i, &n) in scene.order.iter().enumerate() {
        numbers.entry(n).or_default().push((i + 1).to_string());
    }
    for pair in chain_nodes.windows(2) {
        if let [a, b] = *pair {
            for (n, m) in [(a, b), (b, a)] {
                if numbers.contains_key(&n) {
                    away.entry(n).or_default().push(at[m]);
                }
            }
        }
    }
    for &(a, b) in &scene.edges {
        for (n, m) in [(a, b), (b, a)] {
            if numbers.contains_key(&n) {
                away.entry(n).or_default().push(at[m]);
            }
        }
    }
    for (n, list) in numbers {
        let (x, y) = at[n];
        let others = away.get(&n).map(Vec::as_slice).unwrap_or_default();
        let (dx, dy, anchor) = corner((x, y), others, labels);
        marks.push(Shape::Text {
            text: list.join(", "),
            at: (x + dx * offset, y + dy * offset),
            size: sizes.number_size,
            color: ORDER_TEXT,
            anchor,
        });
    }
    if labels {
        for (name, &(x, y)) in scene.names.iter().zip(&at) {
            if !name.is_empty() {
                marks.push(Shape::Text {
                    text: name.clone(),
                    at: (x + offset, y + offset),
                    size: sizes.label_size,
                    color: LABEL,
                    anchor: Anchor::LeftTop,
                });
            }
        }
    }
    if let Some(a) = scene.agent {
        marks.push(Shape::Circle {
            centre: at[a],
            radius: sizes.agent + 2,
            color: BACKGROUND,
        });
        marks.push(Shape::Circle {
            centre: at[a],
            radius: sizes.agent,
            color: AGENT,
        });
    }
    Ok(RoadPicture {
        width,
        height,
        marks,
        frame,
        sizes,
    })
}

/// The diagonal corner of `node` whose direction is furthest in angle from
/// every point of `others`, as the unit steps `(dx, dy)` and the anchor of a
/// text there: upper right first, then upper left, lower left, and lower
/// right unless `labels` take it. Points on the node itself do not count.
fn corner(node: (i32, i32), others: &[(i32, i32)], labels: bool) -> (i32, i32, Anchor) {
    let corners = [
        (1, -1, Anchor::LeftBottom),
        (-1, -1, Anchor::RightBottom),
        (-1, 1, Anchor::RightTop),
        (1, 1, Anchor::LeftTop),
    ];
    let angles: Vec<f64> = others
        .iter()
        .filter(|&&p| p != node)
        .map(|p| f64::from(p.1 - node.1).atan2(f64::from(p.0 - node.0)))
        .collect();
    let clearance = |dx: i32, dy: i32| {
        let own = f64::from(dy).atan2(f64::from(dx));
        angles
            .iter()
            .map(|a| {
                let d = (a - own).rem_euclid(std::f64::consts::TAU);
                d.min(std::f64::consts::TAU - d)
            })
            .fold(std::f64::consts::PI, f64::min)
    };
    let usable = if labels { &corners[..3] } else { &corners[..] };
    let mut best = corners[0];
    let mut best_clearance = f64::NEG_INFINITY;
    for &(dx, dy, anchor) in usable {
        let c = clearance(dx, dy);
        // A clearly wider gap wins; near-ties keep the earlier corner.
        if c > best_clearance + 1e-9 {
            (best, best_clearance) = ((dx, dy, anchor), c);
        }
    }
    best
}

/// A filled triangle `length` pixels long centred on the middle of `a`–`b`,
/// pointing from `a` to `b`; none for a road shorter than the arrow.
fn arrowhead(a: (i32, i32), b: (i32, i32), length: u32) -> Option<Shape> {
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = dx.hypot(dy);
    let length = f64::from(length);
    if len < length {
        return None;
    }
    let (ux, uy) = (dx / len, dy / len);
    let (mx, my) = (f64::from(a.0) + dx / 2.0, f64::from(a.1) + dy / 2.0);
    let half = length / 2.0;
    let wide = length * 0.45;
    let point = |along: f64, across: f64| {
        (
            (mx + along * ux - across * uy).round() as i32,
            (my + along * uy + across * ux).round() as i32,
        )
    };
    Some(Shape::Polygon {
        points: vec![point(half, 0.0), point(-half, wide), point(-half, -wide)],
        color: ARROW,
    })
}

// ------------------------------------------------------------ painting

/// The road scene laid out, for a caption ([`super::captioned`]) or painting.
pub fn road_picture(scene: &RoadScene) -> Result<Picture, RenderError> {
    Ok(road_layout(scene)?.into_picture())
}

/// The road scene as an SVG document.
pub fn road_svg(scene: &RoadScene) -> Result<String, RenderError> {
    picture_svg(&road_layout(scene)?.into_picture())
}

/// The road scene as RGB pixels, row by row from the top:
/// `(pixels, width, height)`.
pub fn road_rgb(scene: &RoadScene) -> Result<(Vec<u8>, u32, u32), RenderError> {
    picture_rgb(&road_layout(scene)?.into_picture())
}

/// The picture's size in pixels for `scene`.
pub fn road_size(scene: &RoadScene) -> Result<(u32, u32), RenderError> {
    road_layout(scene).map(|p| (p.width, p.height))
}

/// Write the road scene to `path` as PNG or SVG, by its extension. Nothing
/// is written when the scene cannot be drawn.
pub fn write_road(scene: &RoadScene, path: &Path) -> Result<(), RenderError> {
    Format::from_path(path).ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
    write_picture(&road_layout(scene)?.into_picture(), path)
}

#[cfg(test)]
#[path = "road_tests.rs"]
mod tests;
