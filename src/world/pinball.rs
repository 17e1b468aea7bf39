//! Pinball tables (Konidaris & Barto 2009) as static geometry for
//! `pinball`: polygon obstacles in the unit square, x right and y down from
//! the top-left corner, as the tables' configuration files write them.
//!
//! [`table_faults`] holds the rules a table must meet (polygons of at least
//! 3 distinct points, simple, on the table; starts and the target free);
//! the checker reports them at the script's lines and [`PinballWorld::new`]
//! refuses a hand-edited spec that breaks them. The queries go through
//! parry: a polygon edge's closest point to the ball is parry's segment
//! projection, edge crossings are parry's segment intersection, and
//! "inside a polygon" is parry's point-in-polygon test. A uniform grid of
//! buckets over the table lists the polygons whose bounding box (grown by
//! the ball's radius) meets each cell, so a substep tests only the polygons
//! near the ball; which polygons are hit is exactly what testing them all
//! would say, since each is still tested against its own box first.

use nalgebra::Point2;
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::Segment;
use parry2d_f64::utils::{point_in_poly2d, segments_intersection2d};

use crate::spec;

type P = Point2<f64>;

/// Buckets per side of the table's grid.
const CELLS: usize = 32;

/// Buckets per side of the grid a step's candidates come from.
const WIDE_CELLS: usize = 16;

/// The farthest a step moves the ball along an axis, in ball radii, that
/// the wide grid serves: 21 substeps (the extra move after a hit at the
/// last) of at most `2√2 · radius / 20` each, the speed being at most
/// `2√2` after the clip, with room to spare for rounding.
const WIDE_REACH: f64 = 3.0;

/// At most this many polygons, and edges, are a step's candidates; a step
/// near more tests every polygon near the ball at each substep instead.
const NEAR_POLYGONS: usize = 24;
const NEAR_EDGES: usize = 64;

/// A margin that covers rounding in the conservative box tests: a box test
/// grown by it never refuses what the exact tests could accept.
#[inline]
fn slack(r: f64) -> f64 {
    r * 1e-6 + 1e-12
}

/// One rule a table breaks, with the part of the table it concerns.
#[derive(Clone, Debug, PartialEq)]
pub struct TableFault {
    pub code: &'static str,
    pub message: String,
    pub part: Part,
    /// The polygon a start or the target runs into.
    pub against: Option<usize>,
    pub help: &'static str,
}

/// The part of a table a [`TableFault`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Ball,
    Target,
    /// Start `k`.
    Start(usize),
    /// Polygon `k` (in table order), and the point of it when one is at fault.
    Polygon(usize, Option<usize>),
}

fn p(q: &spec::Point) -> P {
    P::new(q.x, q.y)
}

fn on_table(q: &spec::Point) -> bool {
    (0.0..=1.0).contains(&q.x) && (0.0..=1.0).contains(&q.y)
}

/// The distance from `q` to the nearest edge of `poly` (parry's projection).
fn edge_distance(poly: &[spec::Point], q: P) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| Segment::new(p(&poly[i]), p(&poly[(i + 1) % n])).distance_to_local_point(&q, true))
        .fold(f64::INFINITY, f64::min)
}

/// Whether `q` lies inside polygon `poly` (parry's point-in-polygon test).
pub fn inside_polygon(poly: &[spec::Point], q: (f64, f64)) -> bool {
    let pts: Vec<P> = poly.iter().map(p).collect();
    point_in_poly2d(&P::new(q.0, q.1), &pts)
}

/// Two edges of `poly` that cross or touch where they should not (edges
/// that are not neighbours meeting anywhere; neighbours overlapping along a
/// stretch), or an edge of no length: the indices of the two edges (the
/// same index twice for an edge of no length).
pub fn self_intersection(poly: &[spec::Point]) -> Option<(usize, usize)> {
    let n = poly.len();
    let edge = |i: usize| (p(&poly[i]), p(&poly[(i + 1) % n]));
    for i in 0..n {
        let (a, b) = edge(i);
        if a == b {
            return Some((i, i));
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = edge(i);
            let (c, d) = edge(j);
            let neighbours = j == i + 1 || (i == 0 && j == n - 1);
            match segments_intersection2d(&a, &b, &c, &d, 0.0) {
                None => {}
                // neighbours share one corner, which is no crossing
                Some(parry2d_f64::utils::SegmentsIntersection::Point { .. }) if neighbours => {}
                // a triangle's neighbours are all its edges; two that overlap
                // along a stretch fold the polygon back on itself
                Some(_) => return Some((i, j)),
            }
        }
    }
    None
}

/// Every rule `table` breaks, in table order: the ball's radius, each
/// polygon (at least 3 points, each on the table, no edge of no length, no
/// two edges crossing), each start (on the table, the ball there clear of
/// every polygon) and the target (its centre on the table and outside every
/// polygon).
pub fn table_faults(table: &spec::Table) -> Vec<TableFault> {
    let mut faults = Vec::new();
    let r = table.ball;
    let ball_ok = r.is_finite() && r > 0.0 && r < 0.5;
    if !ball_ok {
        faults.push(TableFault {
            code: "E0204",
            message: format!("a ball of radius {r}: it must be in (0, 0.5), the table being the unit square"),
            against: None,
            part: Part::Ball,
            help: "the shipped tables use 0.015 and 0.02",
        });
    }
    let mut simple = vec![false; table.polygons.len()];
    for (k, poly) in table.polygons.iter().enumerate() {
        if poly.len() < 3 {
            faults.push(TableFault {
                code: "E0330",
                message: format!(
                    "polygon {} has {} point(s); a polygon needs at least 3",
                    k + 1,
                    poly.len()
                ),
                against: None,
                part: Part::Polygon(k, None),
                help: "list the polygon's corners in order, e.g. `polygon [(0.4, 0.4), (0.6, 0.4), (0.5, 0.6)]`",
            });
            continue;
        }
        if let Some(i) = poly
            .iter()
            .position(|q| !q.x.is_finite() || !q.y.is_finite() || !on_table(q))
        {
            faults.push(TableFault {
                code: "E0307",
                message: format!(
                    "point ({}, {}) of polygon {} lies off the table",
                    poly[i].x,
                    poly[i].y,
                    k + 1
                ),
                against: None,
                part: Part::Polygon(k, Some(i)),
                help: "a table is the unit square: 0 <= x, y <= 1, y down from the top-left corner",
            });
            continue;
        }
        match self_intersection(poly) {
            Some((i, j)) if i == j => faults.push(TableFault {
                code: "E0331",
                message: format!(
                    "polygon {} repeats point {} as the next one: an edge of no length",
                    k + 1,
                    i + 1
                ),
                against: None,
                part: Part::Polygon(k, Some((i + 1) % poly.len())),
                help: "drop the repeated point",
            }),
            Some((i, j)) => faults.push(TableFault {
                code: "E0331",
                message: format!(
                    "polygon {} intersects itself: its edges {}–{} and {}–{} cross",
                    k + 1,
                    i + 1,
                    (i + 1) % poly.len() + 1,
                    j + 1,
                    (j + 1) % poly.len() + 1
                ),
                against: None,
                part: Part::Polygon(k, None),
                help: "list the corners in order around the polygon, so that no two edges cross",
            }),
            None => simple[k] = true,
        }
    }
    let usable: Vec<(usize, &Vec<spec::Point>)> =
        table.polygons.iter().enumerate().filter(|(k, _)| simple[*k]).collect();
    for (s, q) in table.starts.iter().enumerate() {
        if !(q.x.is_finite() && q.y.is_finite() && on_table(q)) {
            faults.push(TableFault {
                code: "E0307",
                message: format!("start ({}, {}) lies off the table", q.x, q.y),
                against: None,
                part: Part::Start(s),
                help: "a table is the unit square: 0 <= x, y <= 1, y down from the top-left corner",
            });
            continue;
        }
        for (k, poly) in &usable {
            let inside = inside_polygon(poly, (q.x, q.y));
            if inside || (ball_ok && edge_distance(poly, p(q)) < r) {
                faults.push(TableFault {
                    code: "E0332",
                    message: if inside {
                        format!("start ({}, {}) lies inside polygon {}", q.x, q.y, k + 1)
                    } else {
                        format!(
                            "the ball at start ({}, {}) overlaps polygon {}: it is nearer than the ball's radius {r}",
                            q.x,
                            q.y,
                            k + 1
                        )
                    },
                    against: Some(*k),
                    part: Part::Start(s),
                    help: "move the start into free space, at least the ball's radius from every polygon",
                });
                break;
            }
        }
    }
    let t = &table.target;
    let tr = table.target_radius;
    if !(tr.is_finite() && tr > 0.0) {
        faults.push(TableFault {
            code: "E0204",
            message: format!("a target of radius {tr}: it must be positive"),
            against: None,
            part: Part::Target,
            help: "the shipped tables use 0.04",
        });
    }
    if !(t.x.is_finite() && t.y.is_finite() && on_table(t)) {
        faults.push(TableFault {
            code: "E0333",
            message: format!("the target ({}, {}) lies off the table", t.x, t.y),
            against: None,
            part: Part::Target,
            help: "a table is the unit square: 0 <= x, y <= 1, y down from the top-left corner",
        });
    } else if let Some((k, _)) = usable.iter().find(|(_, poly)| inside_polygon(poly, (t.x, t.y))) {
        faults.push(TableFault {
            code: "E0334",
            message: format!(
                "the target ({}, {}) lies inside polygon {}: the ball can never reach it",
                t.x,
                t.y,
                k + 1
            ),
            against: Some(*k),
            part: Part::Target,
            help: "put the target's centre in free space",
        });
    }
    faults
}

/// One polygon edge: its ends, parry's segment, and the edge vector as the
/// reference's reflection uses it (pointing to +x, or from the second end
/// when it points to −x).
#[derive(Clone, Copy, Debug)]
pub struct Edge {
    pub segment: Segment,
    /// The edge direction with a non-negative x (`b − a`, or `a − b`).
    pub direction: [f64; 2],
    /// The edge's bounding box.
    pub min: [f64; 2],
    pub max: [f64; 2],
}

/// One obstacle: its edges in order and its bounding box.
#[derive(Clone, Debug)]
struct Obstacle {
    edges: Vec<Edge>,
    min: [f64; 2],
    max: [f64; 2],
}

/// What one polygon does to the ball at one substep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hit {
    /// One edge: reflect about it.
    Edge([f64; 2]),
    /// Two or more edges (a corner): reverse.
    Corner,
}

/// A table's obstacles for fast collision queries.
#[derive(Clone, Debug)]
pub struct PinballWorld {
    pub radius: f64,
    obstacles: Vec<Obstacle>,
    /// Per cell (row-major, [`CELLS`] a side), the obstacles whose box grown
    /// by the ball's radius meets it.
    buckets: Vec<Vec<u16>>,
    /// Per cell of a coarser grid ([`WIDE_CELLS`] a side), the obstacles
    /// whose box grown by the radius and the farthest a step can move the
    /// ball ([`WIDE_REACH`] radii) meets it: a step's candidates.
    wide: Vec<Vec<u16>>,
}

/// The polygons, and of each the edges, that the ball can hit during one
/// step ([`PinballWorld::near`]), each with the first substep at which it
/// can: an edge whose distance from the step's start is more than the
/// radius plus what the substeps so far can have moved the ball cannot be
/// hit yet. Testing only these, from their substeps on, finds exactly the
/// hits that testing every polygon at every substep finds.
#[derive(Clone, Copy, Debug)]
pub struct Near {
    /// Candidate polygons: the polygon, its candidates' range in `edges`,
    /// and the first substep any of them can be hit at.
    polygons: [(u16, u8, u8, u8); NEAR_POLYGONS],
    /// Candidate edges: the edge's index in its polygon and its first substep.
    edges: [(u16, u8); NEAR_EDGES],
    len: usize,
    /// More candidates than fit: test every polygon near the ball instead.
    overflow: bool,
}

impl Near {
    /// No polygon can be hit during the step: the ball flies free.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0 && !self.overflow
    }
}

/// The grid cell of a coordinate, clamped to the table.
#[inline]
fn cell(x: f64) -> usize {
    cell_of(x, CELLS)
}

/// The cell of a coordinate on a grid of `cells` a side, clamped to the
/// table (a float-to-integer cast truncates, which for a non-negative value
/// is its floor, and saturates: NaN and negatives give 0).
#[inline]
fn cell_of(x: f64, cells: usize) -> usize {
    ((x * cells as f64) as usize).min(cells - 1)
}

impl PinballWorld {
    /// Fails, naming the fault, for a table [`table_faults`] refuses (a
    /// hand-edited spec the checker would refuse).
    pub fn new(table: &spec::Table) -> Result<PinballWorld, String> {
        if let Some(f) = table_faults(table).into_iter().next() {
            return Err(format!("{} [{}]", f.message, f.code));
        }
        if table.polygons.len() > usize::from(u16::MAX) {
            return Err(format!("{} polygons: at most {}", table.polygons.len(), u16::MAX));
        }
        let r = table.ball;
        let obstacles: Vec<Obstacle> = table
            .polygons
            .iter()
            .map(|poly| {
                let n = poly.len();
                let edges = (0..n)
                    .map(|i| {
                        let (a, b) = (p(&poly[i]), p(&poly[(i + 1) % n]));
                        let v = b - a;
                        let direction = if v.x < 0.0 { [a.x - b.x, a.y - b.y] } else { [v.x, v.y] };
                        Edge {
                            segment: Segment::new(a, b),
                            direction,
                            min: [a.x.min(b.x), a.y.min(b.y)],
                            max: [a.x.max(b.x), a.y.max(b.y)],
                        }
                    })
                    .collect();
                let min = [
                    poly.iter().map(|q| q.x).fold(f64::INFINITY, f64::min),
                    poly.iter().map(|q| q.y).fold(f64::INFINITY, f64::min),
                ];
                let max = [
                    poly.iter().map(|q| q.x).fold(f64::NEG_INFINITY, f64::max),
                    poly.iter().map(|q| q.y).fold(f64::NEG_INFINITY, f64::max),
                ];
                Obstacle { edges, min, max }
            })
            .collect();
        let mut buckets = vec![Vec::new(); CELLS * CELLS];
        for (k, o) in obstacles.iter().enumerate() {
            // grown a little more than the radius, so a ball at a cell's
            // edge finds every polygon its own box test could accept
            let grow = r * (1.0 + 1e-9) + 1e-12;
            let (c0, c1) = (cell(o.min[0] - grow), cell(o.max[0] + grow));
            let (r0, r1) = (cell(o.min[1] - grow), cell(o.max[1] + grow));
            for row in r0..=r1 {
                for col in c0..=c1 {
                    buckets[row * CELLS + col].push(k as u16);
                }
            }
        }
        let mut wide = vec![Vec::new(); WIDE_CELLS * WIDE_CELLS];
        let wide_cell = |x: f64| cell_of(x, WIDE_CELLS);
        for (k, o) in obstacles.iter().enumerate() {
            let grow = r * (1.0 + WIDE_REACH) + 2.0 * slack(r);
            let (c0, c1) = (wide_cell(o.min[0] - grow), wide_cell(o.max[0] + grow));
            let (r0, r1) = (wide_cell(o.min[1] - grow), wide_cell(o.max[1] + grow));
            for row in r0..=r1 {
                for col in c0..=c1 {
                    wide[row * WIDE_CELLS + col].push(k as u16);
                }
            }
        }
        Ok(PinballWorld {
            radius: r,
            obstacles,
            buckets,
            wide,
        })
    }

    /// The polygons and edges the ball at `pos` can hit during a step in
    /// which no substep moves it farther than `step`: those whose
    /// bounding box, grown by the radius, meets the box of half-side 21
    /// steps around `pos` (20 substeps and the extra move after a hit at the
    /// last), and of their edges those nearer to `pos` (parry's distance)
    /// than the radius and 20 steps, each from the first substep `i` at
    /// which `i + 1` steps can bring it within the radius. Every bound has a
    /// little [`slack`], so rounding never drops a polygon or an edge the
    /// exact tests could accept.
    #[inline]
    pub fn near(&self, pos: [f64; 2], step: f64) -> Near {
        let mut near = Near {
            polygons: [(0, 0, 0, 0); NEAR_POLYGONS],
            edges: [(0, 0); NEAR_EDGES],
            len: 0,
            overflow: false,
        };
        let r = self.radius;
        let reach = 21.0 * step;
        let on_table = (0.0..=1.0).contains(&pos[0]) && (0.0..=1.0).contains(&pos[1]);
        if !(on_table && reach <= WIDE_REACH * r) {
            near.overflow = true;
            return near;
        }
        let list = &self.wide[cell_of(pos[1], WIDE_CELLS) * WIDE_CELLS + cell_of(pos[0], WIDE_CELLS)];
        let g = reach + r + 2.0 * slack(r);
        let (lo, hi) = ([pos[0] - g, pos[1] - g], [pos[0] + g, pos[1] + g]);
        let q = P::new(pos[0], pos[1]);
        let mut used = 0;
        for &k in list {
            let o = &self.obstacles[usize::from(k)];
            if lo[0] > o.max[0] || hi[0] < o.min[0] || lo[1] > o.max[1] || hi[1] < o.min[1] {
                continue;
            }
            let start = used;
            let mut first = u8::MAX;
            for (i, e) in o.edges.iter().enumerate() {
                if lo[0] > e.max[0] || hi[0] < e.min[0] || lo[1] > e.max[1] || hi[1] < e.min[1] {
                    continue;
                }
                // how far the ball must move before this edge is within reach
                let excess = e.segment.distance_to_local_point(&q, true) - r - 2.0 * slack(r);
                let at = if excess <= 0.0 {
                    0.0
                } else if step > 0.0 {
                    ((excess / step) * (1.0 - 1e-9)).ceil() - 1.0
                } else {
                    f64::INFINITY
                };
                if at >= 20.0 {
                    continue;
                }
                if used == NEAR_EDGES || i > usize::from(u16::MAX) {
                    near.overflow = true;
                    return near;
                }
                let at = at.max(0.0) as u8;
                near.edges[used] = (i as u16, at);
                used += 1;
                first = first.min(at);
            }
            if used == start {
                continue;
            }
            if near.len == NEAR_POLYGONS || used - start > usize::from(u8::MAX) {
                near.overflow = true;
                return near;
            }
            near.polygons[near.len] = (k, start as u8, (used - start) as u8, first);
            near.len += 1;
        }
        near
    }

    /// [`PinballWorld::hits`] at substep `substep` (from 0) of a step whose
    /// candidates are `near` (from [`PinballWorld::near`]): the same
    /// polygons, the same [`Hit`]s, testing only the candidates that can be
    /// hit by then.
    #[inline]
    pub fn hits_near(&self, near: &Near, substep: u32, pos: [f64; 2], vel: [f64; 2], mut f: impl FnMut(Hit)) -> usize {
        if near.overflow {
            return self.hits(pos, vel, f);
        }
        let r = self.radius;
        let s = slack(r);
        let mut count = 0;
        for &(k, start, len, first) in &near.polygons[..near.len] {
            if u32::from(first) > substep {
                continue;
            }
            let o = &self.obstacles[usize::from(k)];
            // the reference's box test, as `hits` makes it
            if pos[0] - r > o.max[0] || pos[0] + r < o.min[0] || pos[1] - r > o.max[1] || pos[1] + r < o.min[1] {
                continue;
            }
            let mut found: Option<[f64; 2]> = None;
            let mut corner = false;
            let (start, len) = (usize::from(start), usize::from(len));
            for &(i, at) in &near.edges[start..start + len] {
                if u32::from(at) > substep {
                    continue;
                }
                let e = &o.edges[usize::from(i)];
                // an edge whose box the ball's (grown by the slack) misses
                // has no point within the radius
                let far = pos[0] - r - s > e.max[0]
                    || pos[0] + r + s < e.min[0]
                    || pos[1] - r - s > e.max[1]
                    || pos[1] + r + s < e.min[1];
                if !far && intercepts(e, pos, vel, r) {
                    if found.is_some() {
                        corner = true;
                    } else {
                        found = Some(e.direction);
                    }
                }
            }
            if let Some(direction) = found {
                count += 1;
                f(if corner { Hit::Corner } else { Hit::Edge(direction) });
            }
        }
        count
    }

    /// The polygons the ball at `pos` moving with `vel` hits, as the
    /// reference decides it: a polygon whose bounding box the ball's
    /// overlaps, and of its edges those whose closest point is within the
    /// radius and which the ball is not moving away from (the angle between
    /// the way to the closest point and the velocity at most π / 1.99).
    /// Calls `f` with each polygon's [`Hit`]; returns how many were hit.
    #[inline]
    pub fn hits(&self, pos: [f64; 2], vel: [f64; 2], mut f: impl FnMut(Hit)) -> usize {
        let r = self.radius;
        let bucket = &self.buckets[cell(pos[1]) * CELLS + cell(pos[0])];
        let mut count = 0;
        for &k in bucket {
            let o = &self.obstacles[usize::from(k)];
            if pos[0] - r > o.max[0] || pos[0] + r < o.min[0] || pos[1] - r > o.max[1] || pos[1] + r < o.min[1] {
                continue;
            }
            let mut found: Option<&Edge> = None;
            let mut corner = false;
            for e in &o.edges {
                if intercepts(e, pos, vel, r) {
                    if found.is_some() {
                        corner = true;
                    } else {
                        found = Some(e);
                    }
                }
            }
            if let Some(e) = found {
                count += 1;
                f(if corner { Hit::Corner } else { Hit::Edge(e.direction) });
            }
        }
        count
    }

    /// Whether the ball's centre at `pos` lies inside any polygon, or nearer
    /// to one's edge than `depth` (for tests and free goals).
    pub fn inside(&self, pos: [f64; 2], depth: f64) -> bool {
        let q = P::new(pos[0], pos[1]);
        self.obstacles.iter().any(|o| {
            let pts: Vec<P> = o.edges.iter().map(|e| e.segment.a).collect();
            point_in_poly2d(&q, &pts)
                || o.edges
                    .iter()
                    .any(|e| e.segment.distance_to_local_point(&q, true) < depth)
        })
    }

    /// The polygons' corners in order, for drawing.
    pub fn polygons(&self) -> impl Iterator<Item = Vec<[f64; 2]>> + '_ {
        self.obstacles
            .iter()
            .map(|o| o.edges.iter().map(|e| [e.segment.a.x, e.segment.a.y]).collect())
    }
}

/// `(atan2(v.x, v.y))`: the reference's angle of a vector, from +y towards +x.
#[inline]
pub fn heading(v: [f64; 2]) -> f64 {
    v[0].atan2(v[1])
}

/// The reference's `_angle(v1, v2)`: the difference of the two headings, in [0, 2π).
#[inline]
pub fn angle_between(v1: [f64; 2], v2: [f64; 2]) -> f64 {
    let d = heading(v1) - heading(v2);
    if d < 0.0 {
        d + 2.0 * std::f64::consts::PI
    } else {
        d
    }
}

/// The reference's edge test: the edge's closest point (parry's projection)
/// within the radius, and the ball not moving away from it.
#[inline]
fn intercepts(e: &Edge, pos: [f64; 2], vel: [f64; 2], r: f64) -> bool {
    let q = P::new(pos[0], pos[1]);
    let closest = e.segment.project_local_point(&q, true).point;
    let (dx, dy) = (pos[0] - closest.x, pos[1] - closest.y);
    if dx * dx + dy * dy > r * r {
        return false;
    }
    let to_edge = [closest.x - pos[0], closest.y - pos[1]];
    let mut angle = angle_between(to_edge, vel);
    if angle > std::f64::consts::PI {
        angle = 2.0 * std::f64::consts::PI - angle;
    }
    angle <= std::f64::consts::PI / 1.99
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(x: f64, y: f64) -> spec::Point {
        spec::Point { x, y }
    }

    fn table(polygons: Vec<Vec<spec::Point>>, start: spec::Point, target: spec::Point) -> spec::Table {
        spec::Table {
            doc: None,
            ball: 0.02,
            target,
            target_radius: 0.04,
            starts: vec![start],
            polygons,
        }
    }

    fn square(x0: f64, y0: f64, s: f64) -> Vec<spec::Point> {
        vec![pt(x0, y0), pt(x0 + s, y0), pt(x0 + s, y0 + s), pt(x0, y0 + s)]
    }

    #[test]
    fn each_rule_is_found() {
        let codes = |t: &spec::Table| table_faults(t).iter().map(|f| f.code).collect::<Vec<_>>();
        let ok = table(vec![square(0.4, 0.4, 0.2)], pt(0.1, 0.1), pt(0.9, 0.9));
        assert!(codes(&ok).is_empty());
        let two = table(vec![vec![pt(0.1, 0.1), pt(0.2, 0.2)]], pt(0.5, 0.5), pt(0.9, 0.9));
        assert_eq!(codes(&two), ["E0330"]);
        let bow = vec![pt(0.4, 0.4), pt(0.6, 0.6), pt(0.6, 0.4), pt(0.4, 0.6)];
        assert_eq!(codes(&table(vec![bow], pt(0.1, 0.1), pt(0.9, 0.9))), ["E0331"]);
        let repeated = vec![pt(0.4, 0.4), pt(0.6, 0.4), pt(0.6, 0.4), pt(0.5, 0.6)];
        assert_eq!(codes(&table(vec![repeated], pt(0.1, 0.1), pt(0.9, 0.9))), ["E0331"]);
        let inside = table(vec![square(0.4, 0.4, 0.2)], pt(0.5, 0.5), pt(0.9, 0.9));
        assert_eq!(codes(&inside), ["E0332"]);
        let touching = table(vec![square(0.4, 0.4, 0.2)], pt(0.39, 0.5), pt(0.9, 0.9));
        assert_eq!(codes(&touching), ["E0332"]);
        let off = table(vec![square(0.4, 0.4, 0.2)], pt(0.1, 0.1), pt(1.2, 0.5));
        assert_eq!(codes(&off), ["E0333"]);
        let buried = table(vec![square(0.4, 0.4, 0.2)], pt(0.1, 0.1), pt(0.5, 0.5));
        assert_eq!(codes(&buried), ["E0334"]);
        let outside = table(
            vec![vec![pt(0.4, 0.4), pt(1.4, 0.4), pt(0.5, 0.6)]],
            pt(0.1, 0.1),
            pt(0.9, 0.9),
        );
        assert_eq!(codes(&outside), ["E0307"]);
    }

    #[test]
    fn the_world_refuses_a_bad_table_and_finds_hits() {
        let bad = table(vec![vec![pt(0.1, 0.1), pt(0.2, 0.2)]], pt(0.5, 0.5), pt(0.9, 0.9));
        assert!(PinballWorld::new(&bad).unwrap_err().contains("E0330"));
        let good = table(vec![square(0.4, 0.4, 0.2)], pt(0.1, 0.1), pt(0.9, 0.9));
        let w = PinballWorld::new(&good).expect("a good table");
        // just left of the square's left edge, moving right: one edge, the
        // last one ((0.4, 0.6) to (0.4, 0.4)), kept as it is since its x is
        // not negative
        let mut seen = Vec::new();
        assert_eq!(w.hits([0.385, 0.5], [1.0, 0.0], |h| seen.push(h)), 1);
        assert!(
            matches!(seen[..], [Hit::Edge([x, y])] if x == 0.0 && (y + 0.2).abs() < 1e-12),
            "{seen:?}"
        );
        // the same place moving away: no hit
        assert_eq!(w.hits([0.385, 0.5], [-1.0, 0.0], |_| {}), 0);
        // at the corner, moving into it: both edges
        let mut seen = Vec::new();
        assert_eq!(w.hits([0.39, 0.39], [1.0, 1.0], |h| seen.push(h)), 1);
        assert_eq!(seen, [Hit::Corner]);
        assert!(w.inside([0.5, 0.5], 0.0));
        assert!(!w.inside([0.1, 0.1], 0.0));
    }

    /// The step's broad phase finds what testing every polygon finds: for
    /// random balls on a table of many small polygons, moved at substep `i`
    /// up to `i + 1` substeps' length from the step's start, `hits_near`
    /// reports the same hits as `hits`, and a ball far from everything has
    /// no candidates.
    #[test]
    fn the_broad_phase_keeps_every_hit() {
        use rand::{Rng as _, SeedableRng};
        let mut polygons = vec![
            vec![pt(0.0, 0.0), pt(0.0, 0.01), pt(1.0, 0.01), pt(1.0, 0.0)],
            vec![pt(0.0, 0.99), pt(0.0, 1.0), pt(1.0, 1.0), pt(1.0, 0.99)],
        ];
        for k in 0..6 {
            let (x, y) = (0.1 + 0.13 * k as f64, 0.2 + 0.1 * (k % 3) as f64);
            polygons.push(vec![pt(x, y), pt(x + 0.08, y + 0.01), pt(x + 0.03, y + 0.07)]);
            polygons.push(square(x, y + 0.35, 0.05));
        }
        let t = table(polygons, pt(0.5, 0.9), pt(0.5, 0.15));
        let w = PinballWorld::new(&t).expect("a table");
        let r = w.radius;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut hit, mut free) = (0, 0);
        for _ in 0..200_000 {
            let start = [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
            let speed = rng.random_range(0.0..2.0 * std::f64::consts::SQRT_2);
            let step = speed * r / 20.0;
            let near = w.near(start, step * (1.0 + 1e-6) + 1e-15);
            let substep = rng.random_range(0..20u32);
            free += usize::from(near.is_empty());
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            let d = step * f64::from(substep + 1) * rng.random_range(0.0..=1.0f64);
            let pos = [start[0] + d * a.cos(), start[1] + d * a.sin()];
            let vel = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
            let (mut all, mut some) = (Vec::new(), Vec::new());
            let n = w.hits(pos, vel, |h| all.push(h));
            assert_eq!(
                w.hits_near(&near, substep, pos, vel, |h| some.push(h)),
                n,
                "{start:?} -> {pos:?}"
            );
            assert_eq!(all, some, "{start:?} -> {pos:?}");
            if near.is_empty() {
                assert_eq!(n, 0, "no candidates, yet {pos:?} hits");
            }
            hit += usize::from(n > 0);
        }
        assert!(hit > 5_000 && free > 20_000, "{hit} hitting, {free} free");
    }
}
