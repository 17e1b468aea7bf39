//! Pictures of mazes: PNG and SVG through plotters, and ASCII for the
//! terminal.
//!
//! What is drawn is a [`Scene`]: a [`spec::Maze`] plus optional overlays the
//! runtime fills in (trajectories, a planner's graph). Everything is plain
//! data in **map coordinates** (tile units, x to the right, y down from the
//! top-left corner, as in the spec); an env working in another frame converts
//! with [`crate::world::Frame::from_frame`] before handing points over.
//!
//! A scene is first laid out as a list of pixel shapes ([`layout`]), then
//! painted on a plotters backend chosen by the output's extension. Nothing
//! depends on time, randomness or hash order, so the same scene gives the
//! same bytes.
//!
//! - Free tiles are white; wall tiles are filled dark squares, thin walls
//!   (`thin:` maps and `wall` segments) dark bars of a quarter tile with
//!   square ends. The map's edge, always a boundary, is a light grey outline.
//! - Start tiles are green squares, goal candidate tiles orange discs.
//! - Graph edges are green lines while finite, red once pruned or failed
//!   (as in the RGL paper's Figure 3); the current plan is a thick blue
//!   polyline over them, and nodes are indigo dots on top. Trajectories are coloured polylines (one colour each, cycling),
//!   with a dot at their first point and a diamond at their goal (at least
//!   4 and 6 px across, so they show on a large maze's small tiles).
//!
//! [`scene`] holds the plain data, `maze` lays it out and `picture` paints
//! any laid-out picture (the road and arena pictures share it); [`caption`]
//! puts a title above a laid-out picture and a legend of its marks below
//! (the pictures of a run have both). [`ascii`]
//! writes the maps back in the language's own map syntax; [`road`] draws
//! road networks, [`arena`] robot arenas and [`table`] pinball tables in the
//! same style.

pub mod animation;
pub mod arena;
mod ascii;
pub mod caption;
mod maze;
pub mod objects;
mod picture;
pub mod plot;
pub mod road;
pub mod scene;
pub mod sensitivity;
pub mod table;

pub use arena::{arena_rgb, arena_size, arena_svg, write_arena, ArenaScene};
pub use ascii::{ascii, Ascii};
pub use caption::{captioned, Key, Mark};
pub use maze::{image_size, layout, rgb, svg, write};
pub(crate) use picture::{picture_rgb, picture_svg, write_picture};
pub use picture::{Picture, Shape};
pub use road::{road_rgb, road_size, road_svg, write_road, RoadError, RoadScene};
pub use scene::{Edge, Graph, Scene, Trajectory};
pub use table::{table_rgb, table_size, table_svg, table_text, write_table, TableScene};

use std::path::{Path, PathBuf};

/// Pixel scale and size limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Pixels per tile when the picture fits in `max_px`.
    pub tile_px: u32,
    /// The longest side of the map in pixels; larger mazes get fewer pixels
    /// per tile (a whole number while at least 1). Thin-wall maps add a
    /// margin of one wall thickness on each side.
    pub max_px: u32,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            tile_px: 12,
            max_px: 4096,
        }
    }
}

/// The scales `reach render --scale` takes: pixels per tile, metre or road unit.
pub const SCALES: std::ops::RangeInclusive<u32> = 1..=256;

/// The longest side of a picture drawn at a chosen scale, in pixels.
pub const MAX_SIDE: u32 = 16_384;

/// The output formats, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    /// `.png` or `.svg` (any case).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Format::Png),
            "svg" => Some(Format::Svg),
            _ => None,
        }
    }
}

#[derive(Debug)]
pub enum RenderError {
    /// The maze has no tiles.
    Empty { width: u32, height: u32 },
    /// A graph edge names a node that does not exist.
    BadEdge { edge: usize, node: usize, nodes: usize },
    /// The graph's plan names a node that does not exist.
    BadPlan { index: usize, node: usize, nodes: usize },
    /// The output extension is neither `.png` nor `.svg`.
    UnknownFormat(PathBuf),
    /// Writing the file failed.
    Write { path: PathBuf, reason: String },
    /// The drawing backend failed.
    Draw(String),
    /// A road scene that cannot be drawn.
    Road(road::RoadError),
    /// A scale outside [`SCALES`].
    Scale(u32),
    /// At the scale asked for, the picture would be longer than [`MAX_SIDE`].
    TooBig { width: u32, height: u32, scale: u32 },
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Empty { width, height } => {
                write!(f, "the maze is {width} x {height} tiles: there is nothing to draw")
            }
            RenderError::BadEdge { edge, node, nodes } => write!(
                f,
                "graph edge {edge} refers to node {node}, but the graph has {nodes} node(s)"
            ),
            RenderError::BadPlan { index, node, nodes } => write!(
                f,
                "graph plan step {index} refers to node {node}, but the graph has {nodes} node(s)"
            ),
            RenderError::UnknownFormat(path) => write!(
                f,
                "cannot tell the picture format of `{}`: use a `.png` or `.svg` file name",
                path.display()
            ),
            RenderError::Write { path, reason } => write!(f, "cannot write `{}`: {reason}", path.display()),
            RenderError::Draw(reason) => write!(f, "drawing failed: {reason}"),
            RenderError::Road(e) => e.fmt(f),
            RenderError::Scale(s) => write!(
                f,
                "a scale of {s} pixels cannot be drawn: the scale is {} to {} pixels per tile, metre or road unit",
                SCALES.start(),
                SCALES.end()
            ),
            RenderError::TooBig { width, height, scale } => write!(
                f,
                "at {scale} pixels per unit the picture would be {width} x {height} px, more than {MAX_SIDE} px on a side"
            ),
        }
    }
}

impl std::error::Error for RenderError {}

impl From<RenderError> for crate::diag::Diagnostic {
    fn from(e: RenderError) -> Self {
        use crate::diag::{codes, Diagnostic};
        let code = match &e {
            RenderError::UnknownFormat(_) => codes::PICTURE_FORMAT,
            RenderError::Write { .. } => codes::CANNOT_WRITE,
            RenderError::Scale(_) | RenderError::TooBig { .. } => codes::BAD_ARGUMENT,
            _ => codes::DRAWING,
        };
        let d = Diagnostic::error(code, e.to_string());
        match &e {
            RenderError::Scale(_) => d.help("for example `--scale 24`; without `--scale` a maze gets 12 px a tile"),
            RenderError::TooBig { .. } => d.help("use a smaller `--scale`"),
            _ => d,
        }
    }
}

// ------------------------------------------------------------ colours

/// Free tiles and the background.
pub const FREE: (u8, u8, u8) = (0xFF, 0xFF, 0xFF);
/// Wall tiles and thin walls.
pub const WALL: (u8, u8, u8) = (0x26, 0x32, 0x38);
/// The map's edge.
pub const EDGE: (u8, u8, u8) = (0xB0, 0xBE, 0xC5);
pub const START: (u8, u8, u8) = (0x2E, 0x9D, 0x46);
pub const GOAL: (u8, u8, u8) = (0xF5, 0x7C, 0x00);
/// Finite graph edges.
pub const GRAPH_EDGE: (u8, u8, u8) = (0x66, 0xBB, 0x6A);
/// Pruned or failed graph edges.
pub const FAILED_EDGE: (u8, u8, u8) = (0xE5, 0x39, 0x35);
/// The current plan, over the edges.
pub const PLAN: (u8, u8, u8) = (0x29, 0x62, 0xFF);
pub const NODE: (u8, u8, u8) = (0x39, 0x49, 0xAB);
/// Trajectory colours, used in turn.
pub const TRAJECTORY: [(u8, u8, u8); 6] = [
    (0x1E, 0x88, 0xE5),
    (0x8E, 0x24, 0xAA),
    (0x00, 0xAC, 0xC1),
    (0x6D, 0x4C, 0x41),
    (0xD8, 0x1B, 0x60),
    (0x7C, 0xB3, 0x42),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(Format::from_path(Path::new("a/b.PNG")), Some(Format::Png));
        assert_eq!(Format::from_path(Path::new("b.svg")), Some(Format::Svg));
        assert_eq!(Format::from_path(Path::new("b.jpg")), None);
        assert_eq!(Format::from_path(Path::new("png")), None);
    }
}
