//! Road generators: `road NAME = GENERATOR(…)` lays out nodes and roads.

use crate::signature::params::{component, positive_int, required};
use crate::signature::{Family, Signature};
use crate::spec::{Params, Point, RoadNode};

/// The most nodes a generated road network may have.
pub const MAX_GENERATED_NODES: usize = 100_000;

/// Nodes and directed roads (indices into the nodes).
pub type Generated = (Vec<RoadNode>, Vec<(usize, usize)>);

/// A road generator as the registry lists it.
pub struct RoadGeneratorDescriptor {
    pub signature: fn() -> Signature,
    /// The network, or what is wrong with the arguments.
    pub generate: fn(Params<'_>) -> Result<Generated, String>,
}

/// `grid(width, height)`: the road paper's city. Node `n{x}_{y}` sits at
/// (x, y), index y·w + x, with two-way roads between neighbours.
pub static GRID: RoadGeneratorDescriptor = RoadGeneratorDescriptor {
    signature: || {
        component(
            "grid",
            Family::RoadGenerator,
            "a w x h grid of nodes with two-way roads between neighbours (the paper's 5x5 city)",
            vec![
                required("width", positive_int(), "nodes per row"),
                required("height", positive_int(), "nodes per column"),
            ],
        )
    },
    generate: grid,
};

fn grid(p: Params<'_>) -> Result<Generated, String> {
    let int = |k: &str| p.int(k).ok().and_then(|n| usize::try_from(n).ok()).unwrap_or(0);
    let (w, h) = (int("width"), int("height"));
    if w.saturating_mul(h) > MAX_GENERATED_NODES {
        return Err(format!(
            "grid({w}, {h}) has {} nodes; at most {MAX_GENERATED_NODES}",
            w.saturating_mul(h)
        ));
    }
    let mut nodes = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            nodes.push(RoadNode {
                name: format!("n{x}_{y}"),
                position: Point {
                    x: x as f64,
                    y: y as f64,
                },
                light: None,
            });
        }
    }
    let mut edges = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if x + 1 < w {
                edges.push((i, i + 1));
                edges.push((i + 1, i));
            }
            if y + 1 < h {
                edges.push((i, i + w));
                edges.push((i + w, i));
            }
        }
    }
    Ok((nodes, edges))
}
