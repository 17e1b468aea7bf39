//! What a `grid_world` agent sees: a symbolic vector, MiniGrid's egocentric
//! (type, colour, state) view, or an RGB image of the whole world.

use super::layout::{Cell, Layout, DIR_VEC};
use super::{GridWorld, Rider};
use crate::spec::{BuildError, DoorState, Params};

/// An env's `observation:`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Observation {
    Symbolic,
    /// MiniGrid's `size × size × 3` partial view.
    Egocentric {
        size: usize,
    },
    /// An RGB image, `width × height × 3`, rows from the top.
    Pixels {
        width: usize,
        height: usize,
    },
}

/// Values per object slot of the symbolic vector: present, x, y, state, colour.
pub const SLOT: usize = 5;
/// The symbolic vector's head: position (2), direction (4), carrying (3), goal (2).
pub const HEAD: usize = 11;
/// Taxi's passenger: position (2), in the taxi, destination (2).
pub const RIDER: usize = 5;

impl Observation {
    pub fn read(p: &Params<'_>) -> Result<Observation, BuildError> {
        let c = p.call("observation")?;
        let q = p.of(c);
        match c.name.as_str() {
            "symbolic" => Ok(Observation::Symbolic),
            "egocentric_view" => {
                let size = q.uint("size")? as usize;
                if size % 2 == 0 {
                    return Err(p.fault(format!("`egocentric_view({size})`: the view's side must be odd")));
                }
                Ok(Observation::Egocentric { size })
            }
            "pixels" => Ok(Observation::Pixels {
                width: q.uint("width")? as usize,
                height: q.uint("height")? as usize,
            }),
            other => Err(p.fault(format!("unknown observation `{other}`"))),
        }
    }

    /// The length of the observation vector, for `slots` keys, balls, doors
    /// and boxes (and a passenger when `taxi`).
    pub fn dim(self, slots: [usize; 4], taxi: bool) -> usize {
        match self {
            Observation::Symbolic => HEAD + SLOT * slots.iter().sum::<usize>() + if taxi { RIDER } else { 0 },
            Observation::Egocentric { size } => size * size * 3,
            Observation::Pixels { width, height } => width * height * 3,
        }
    }
}

/// The state an observation is drawn from: the env's own, or a goal state
/// derived from it (see [`super::goal`]).
#[derive(Clone, Copy, Debug)]
pub struct State<'a> {
    pub layout: &'a Layout,
    pub cells: &'a [Cell],
    /// The symbolic observation's slots: keys, balls, doors, boxes.
    pub slots: [usize; 4],
    pub pos: usize,
    pub dir: u8,
    pub carrying: Option<Cell>,
    pub rider: Rider,
    pub destination: usize,
    /// The goal tile (the symbolic observation lists it).
    pub goal: usize,
}

/// Write `env`'s observation into `out` (of length `observation_dim`) from
/// scratch, pixel by pixel: the reference the env's kept observation
/// ([`Cache`]) equals bit for bit.
pub fn write(env: &GridWorld, out: &mut [f64]) {
    reference(env.observation, &env.state(), out);
}

/// `kind` of `s`, from scratch by the reference algorithms.
pub fn reference(kind: Observation, s: &State<'_>, out: &mut [f64]) {
    match kind {
        Observation::Symbolic => symbolic(s, out),
        Observation::Egocentric { size } => {
            let mut view = [0u8; 15 * 15 * 3];
            egocentric_of(s, size, &mut view);
            for (o, &v) in out.iter_mut().zip(&view[..size * size * 3]) {
                *o = f64::from(v);
            }
        }
        Observation::Pixels { width, height } => pixels_of(s, width, height, out),
    }
}

/// `kind` of `s`, from scratch by the fast paths the [`Cache`] uses
/// (equal to [`reference`] bit for bit).
pub fn draw(kind: Observation, s: &State<'_>, out: &mut [f64]) {
    match kind {
        Observation::Symbolic => symbolic(s, out),
        Observation::Egocentric { size } => {
            egocentric_codes(s, size, &Codes::new(s, size - 1), &mut [0; 225], true, out)
        }
        Observation::Pixels { width, height } => PixelGrid::new(s.layout, width, height).draw_all(s, out),
    }
}

/// The `(x, y)` centre of tile `i` in [0, 1].
#[inline]
fn xy(l: &Layout, i: usize) -> (f64, f64) {
    let (w, h) = (l.width as f64, l.height as f64);
    let c = i % l.width;
    let r = i / l.width;
    ((c as f64 + 0.5) / w, (r as f64 + 0.5) / h)
}

fn symbolic(s: &State<'_>, out: &mut [f64]) {
    out.fill(0.0);
    let l = s.layout;
    let (x, y) = xy(l, s.pos);
    out[0] = x;
    out[1] = y;
    out[2 + s.dir as usize] = 1.0;
    out[6 + match s.carrying {
        None => 0,
        Some(Cell::Key(_)) => 1,
        Some(_) => 2,
    }] = 1.0;
    let (gx, gy) = xy(l, s.goal);
    out[9] = gx;
    out[10] = gy;
    // Slots per kind, in reading order; a carried object fills the first of its kind's.
    let mut next = [0usize; 4];
    let base = slot_bases(s.slots);
    let at = HEAD + SLOT * s.slots.iter().sum::<usize>();
    let mut put = |k: usize, x: f64, y: f64, state: f64, colour: f64| {
        if next[k] < s.slots[k] {
            let o = base[k] + SLOT * next[k];
            out[o..o + SLOT].copy_from_slice(&[1.0, x, y, state, colour]);
            next[k] += 1;
        }
    };
    match s.carrying {
        Some(Cell::Key(c)) => put(0, x, y, 1.0, f64::from(c.index()) / 5.0),
        Some(Cell::Ball(c)) => put(1, x, y, 1.0, f64::from(c.index()) / 5.0),
        _ => {}
    }
    for (i, &cell) in s.cells.iter().enumerate() {
        let (cx, cy) = xy(l, i);
        match cell {
            Cell::Key(c) => put(0, cx, cy, 0.0, f64::from(c.index()) / 5.0),
            Cell::Ball(c) => put(1, cx, cy, 0.0, f64::from(c.index()) / 5.0),
            Cell::Door(c, st) => {
                let state = match st {
                    DoorState::Open => 0.0,
                    DoorState::Closed => 0.5,
                    DoorState::Locked => 1.0,
                };
                put(2, cx, cy, state, f64::from(c.index()) / 5.0)
            }
            Cell::Box => put(3, cx, cy, f64::from(u8::from(l.target[i])), 0.0),
            _ => {}
        }
    }
    if !l.depots.is_empty() {
        let o = at;
        let (px, py, ride) = match s.rider {
            Rider::At(d) => {
                let (px, py) = xy(l, l.depots[d].1);
                (px, py, 0.0)
            }
            Rider::InTaxi => (x, y, 1.0),
            Rider::None => (0.0, 0.0, 0.0),
        };
        let (dx, dy) = xy(l, l.depots[s.destination].1);
        out[o..o + RIDER].copy_from_slice(&[px, py, ride, dx, dy]);
    }
}

/// Where each kind's slots start in the symbolic vector.
fn slot_bases(slots: [usize; 4]) -> [usize; 4] {
    let mut base = [0usize; 4];
    let mut at = HEAD;
    for (b, n) in base.iter_mut().zip(slots) {
        *b = at;
        at += SLOT * n;
    }
    base
}

/// Where a moving agent's symbolic entries are: every tile's [`xy`], and
/// the carried key's and ball's slots and the rider's entries (if any).
#[derive(Clone, Debug, Default)]
pub(crate) struct Moving {
    centres: Vec<(f64, f64)>,
    key: Option<usize>,
    ball: Option<usize>,
    rider: Option<usize>,
}

impl Moving {
    fn new(s: &State<'_>) -> Moving {
        let base = slot_bases(s.slots);
        Moving {
            centres: (0..s.cells.len()).map(|i| xy(s.layout, i)).collect(),
            key: (s.slots[0] > 0).then_some(base[0]),
            ball: (s.slots[1] > 0).then_some(base[1]),
            rider: (!s.layout.depots.is_empty()).then(|| HEAD + SLOT * s.slots.iter().sum::<usize>()),
        }
    }
}

/// The symbolic entries that follow the agent when only it moved or
/// turned (nothing picked up, dropped, toggled or pushed): position,
/// direction, the carried object's slot and a riding passenger's position.
#[inline]
fn symbolic_moved(s: &State<'_>, m: &Moving, out: &mut [f64]) {
    let (x, y) = m.centres[s.pos];
    out[0] = x;
    out[1] = y;
    out[2..6].fill(0.0);
    out[2 + s.dir as usize] = 1.0;
    let carried = match s.carrying {
        Some(Cell::Key(_)) => m.key,
        Some(Cell::Ball(_)) => m.ball,
        _ => None,
    };
    if let Some(o) = carried {
        out[o + 1] = x;
        out[o + 2] = y;
    }
    if let (Some(o), Rider::InTaxi) = (m.rider, s.rider) {
        out[o] = x;
        out[o + 1] = y;
    }
}

/// MiniGrid's `gen_obs`: the `size × size` view in front of the agent (the
/// agent at the bottom centre, facing up), cells beyond the world read as
/// walls, hidden cells (MiniGrid's `process_vis`: nothing is seen behind a
/// wall or a shut door) as 0, the agent's own cell as what it carries.
/// `out[(x · size + y) · 3 + k]`, as numpy flattens MiniGrid's `image`.
pub fn egocentric(env: &GridWorld, size: usize, out: &mut [u8]) {
    egocentric_of(&env.state(), size, out);
}

fn egocentric_of(s: &State<'_>, size: usize, out: &mut [u8]) {
    let l = s.layout;
    let (w, h) = (l.width as i64, l.height as i64);
    let (ax, ay) = ((s.pos % l.width) as i64, (s.pos / l.width) as i64);
    let (fx, fy) = DIR_VEC[s.dir as usize];
    let (rx, ry) = DIR_VEC[(s.dir as usize + 1) % 4];
    let half = (size / 2) as i64;
    let mut grid = [Cell::Wall; 15 * 15];
    // grid[x * size + y]: view x to the right, y down; the agent at (half, size - 1).
    for vx in 0..size {
        for vy in 0..size {
            let f = (size - 1 - vy) as i64;
            let r = vx as i64 - half;
            let (x, y) = (
                ax + f * i64::from(fx) + r * i64::from(rx),
                ay + f * i64::from(fy) + r * i64::from(ry),
            );
            grid[vx * size + vy] = if x >= 0 && y >= 0 && x < w && y < h {
                s.cells[(y * w + x) as usize]
            } else {
                Cell::Wall
            };
        }
    }
    let mut mask = [false; 15 * 15];
    mask[half as usize * size + size - 1] = true;
    for j in (0..size).rev() {
        for i in 0..size - 1 {
            if !mask[i * size + j] || !grid[i * size + j].see_behind() {
                continue;
            }
            mask[(i + 1) * size + j] = true;
            if j > 0 {
                mask[(i + 1) * size + j - 1] = true;
                mask[i * size + j - 1] = true;
            }
        }
        for i in (1..size).rev() {
            if !mask[i * size + j] || !grid[i * size + j].see_behind() {
                continue;
            }
            mask[(i - 1) * size + j] = true;
            if j > 0 {
                mask[(i - 1) * size + j - 1] = true;
                mask[i * size + j - 1] = true;
            }
        }
    }
    grid[half as usize * size + size - 1] = s.carrying.unwrap_or(Cell::Empty);
    for k in 0..size * size {
        let code = if mask[k] { grid[k].encode() } else { [0, 0, 0] };
        out[3 * k..3 * k + 3].copy_from_slice(&code);
    }
}

/// A tile's egocentric code packed in a word: type, colour, state, and
/// whether the agent sees past it, a byte each.
#[inline]
fn pack(cell: Cell) -> u32 {
    let [t, c, st] = cell.encode();
    u32::from(t) | u32::from(c) << 8 | u32::from(st) << 16 | u32::from(cell.see_behind()) << 24
}

/// Every tile's [`pack`]ed code, in a table with a border of walls `pad`
/// tiles wide, so a view never leaves it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Codes {
    table: Vec<u32>,
    stride: usize,
    pad: usize,
}

impl Codes {
    pub fn new(s: &State<'_>, pad: usize) -> Codes {
        let l = s.layout;
        let stride = l.width + 2 * pad;
        let mut codes = Codes {
            table: vec![pack(Cell::Wall); stride * (l.height + 2 * pad)],
            stride,
            pad,
        };
        for i in 0..s.cells.len() {
            codes.update(s, i);
        }
        codes
    }

    #[inline]
    fn update(&mut self, s: &State<'_>, i: usize) {
        let w = s.layout.width;
        let k = (i / w + self.pad) * self.stride + i % w + self.pad;
        self.table[k] = pack(s.cells[i]);
    }
}

/// The egocentric view written straight into `out` as floats, from the
/// code table: the same cells, visibility and codes as [`egocentric`]. Each
/// view row's visibility is a bit mask; MiniGrid's two sweeps along a row
/// (a visible cell one can see past makes its right — then left —
/// neighbour visible, and the two cells above it) become shifts of the
/// row's mask through its see-past bits. `shown` holds the codes `out`
/// shows (0 for a hidden cell); only the cells whose code changed are
/// written (all of them when `all`).
fn egocentric_codes(s: &State<'_>, size: usize, codes: &Codes, shown: &mut [u32; 225], all: bool, out: &mut [f64]) {
    let l = s.layout;
    let n = size;
    let half = n / 2;
    let stride = codes.stride as isize;
    let (ax, ay) = (
        (s.pos % l.width + codes.pad) as isize,
        (s.pos / l.width + codes.pad) as isize,
    );
    let (fx, fy) = DIR_VEC[s.dir as usize];
    let (rx, ry) = DIR_VEC[(s.dir as usize + 1) % 4];
    let forward = fx as isize + fy as isize * stride;
    let right = rx as isize + ry as isize * stride;
    let agent = ay * stride + ax;
    // cells[x * n + y]: view x to the right, y down; the agent at (half, n - 1).
    let mut cells = [0u32; 15 * 15];
    // see[y]: bit x when the view's cell (x, y) lets the agent see past it.
    let mut see = [0u32; 15];
    for vx in 0..n {
        let mut k = agent + (vx as isize - half as isize) * right + (n - 1) as isize * forward;
        for (vy, c) in cells[vx * n..vx * n + n].iter_mut().enumerate() {
            *c = codes.table[k as usize];
            see[vy] |= (*c >> 24 & 1) << vx;
            k -= forward;
        }
    }
    let full = (1u32 << n) - 1;
    // Mirror a row's bits (x ↦ n - 1 - x).
    let mirror = |b: u32| b.reverse_bits() >> (32 - n);
    let mut mask = [0u32; 15];
    mask[n - 1] = 1 << half;
    for j in (0..n).rev() {
        let seen = see[j];
        // Marked cells one sees past mark their right neighbour, on through
        // the run of see-past cells: adding a run's marked bits to it
        // carries to the first cell past the run, and the bits that change
        // are the run from its lowest marked bit to that cell.
        let rightward = fill(mask[j], seen) & full;
        let both = rightward | mirror(fill(mirror(rightward), mirror(seen)));
        mask[j] = both;
        if j > 0 {
            let a = rightward & seen & (full >> 1);
            let b = both & seen & !1;
            mask[j - 1] |= a | a << 1 | b | b >> 1;
        }
    }
    cells[half * n + n - 1] = pack(s.carrying.unwrap_or(Cell::Empty));
    for vx in 0..n {
        for (vy, row) in mask[..n].iter().enumerate() {
            let k = vx * n + vy;
            // the codes alone, without the see-past byte
            let c = if row >> vx & 1 != 0 { cells[k] & 0xff_ffff } else { 0 };
            if c != shown[k] || all {
                shown[k] = c;
                let o = &mut out[3 * k..3 * k + 3];
                o[0] = f64::from(c as u8);
                o[1] = f64::from((c >> 8) as u8);
                o[2] = f64::from((c >> 16) as u8);
            }
        }
    }
}

/// `marked` with every cell a marked see-past cell (a bit of `marked &
/// seen`) makes visible to its right, transitively: for each run of `seen`
/// bits holding a marked bit, from its lowest marked bit up to and
/// including the first bit past the run. Adding the run's marked bits to
/// `seen` clears the run from its lowest marked bit and carries into the
/// first bit past it; the bits that changed are that stretch, less any
/// further marked bits of the run (which `marked` holds).
#[inline]
fn fill(marked: u32, seen: u32) -> u32 {
    marked | ((seen + (marked & seen)) ^ seen)
}

/// The colour of a tile's contents (no agent).
fn tile_rgb(s: &State<'_>, i: usize) -> [u8; 3] {
    let base = match s.cells[i] {
        Cell::Empty => [0, 0, 0],
        Cell::Wall => [100, 100, 100],
        Cell::Goal => [0, 255, 0],
        Cell::Lava => [255, 128, 0],
        Cell::Box => [153, 102, 51],
        Cell::Key(c) | Cell::Ball(c) => c.rgb(),
        Cell::Door(c, st) => {
            let [r, g, b] = c.rgb();
            match st {
                DoorState::Locked => [r, g, b],
                DoorState::Closed => [r / 2, g / 2, b / 2],
                DoorState::Open => [r / 4, g / 4, b / 4],
            }
        }
    };
    if base == [0, 0, 0] {
        if s.layout.target[i] {
            return [80, 0, 80];
        }
        if let Some(d) = s.layout.depots.iter().position(|d| d.1 == i) {
            return [40 + 50 * d as u8, 40, 120];
        }
    }
    base
}

/// The agent's colour: red, white while Taxi's passenger rides.
fn agent_rgb(s: &State<'_>) -> [u8; 3] {
    if s.rider == Rider::InTaxi {
        [255, 255, 255]
    } else {
        [255, 0, 0]
    }
}

/// Taxi's waiting passenger: its depot tile.
fn waiting(s: &State<'_>) -> Option<usize> {
    match s.rider {
        Rider::At(d) => Some(s.layout.depots[d].1),
        _ => None,
    }
}

/// A waiting passenger's colour, a square in the middle of its depot.
const PASSENGER: [u8; 3] = [255, 255, 0];

/// Whether the pixel at (u, v) of a tile (offsets from its centre in tiles)
/// is inside the waiting passenger's square.
#[inline]
fn in_passenger(u: f64, v: f64) -> bool {
    u.abs() < 0.2 && v.abs() < 0.2
}

/// Whether the pixel at (u, v) of the agent's tile (offsets from the tile's
/// centre in tiles) is inside the agent: a triangle with its tip ahead.
#[inline]
fn in_agent(u: f64, v: f64, dir: u8) -> bool {
    let (fx, fy) = DIR_VEC[dir as usize];
    // Forward coordinate a in [-0.5, 0.5] and sideways b.
    let a = u * f64::from(fx) + v * f64::from(fy);
    let b = (u * f64::from(fy) - v * f64::from(fx)).abs();
    a > -0.4 && a < 0.4 && b < (0.4 - a) * 0.5
}

/// An RGB image of the world in [0, 1]: each tile its contents' colour, the
/// agent a red triangle pointing its way (white while Taxi's passenger
/// rides), a waiting passenger a yellow square on its depot. Pixel by
/// pixel: the reference.
pub fn pixels(env: &GridWorld, width: usize, height: usize, out: &mut [f64]) {
    pixels_of(&env.state(), width, height, out);
}

fn pixels_of(s: &State<'_>, width: usize, height: usize, out: &mut [f64]) {
    let l = s.layout;
    let (tw, th) = (width as f64 / l.width as f64, height as f64 / l.height as f64);
    let agent = agent_rgb(s);
    let (ac, ar) = (s.pos % l.width, s.pos / l.width);
    let rider = waiting(s).map(|t| (t % l.width, t / l.width));
    for py in 0..height {
        let ty = ((py as f64 + 0.5) / th) as usize;
        let v = (py as f64 + 0.5) / th - ty as f64 - 0.5;
        for px in 0..width {
            let tx = ((px as f64 + 0.5) / tw) as usize;
            let mut rgb = tile_rgb(s, ty.min(l.height - 1) * l.width + tx.min(l.width - 1));
            let u = (px as f64 + 0.5) / tw - tx as f64 - 0.5;
            if rider == Some((tx, ty)) && in_passenger(u, v) {
                rgb = PASSENGER;
            }
            if tx == ac && ty == ar && in_agent(u, v, s.dir) {
                rgb = agent;
            }
            let o = (py * width + px) * 3;
            for k in 0..3 {
                out[o + k] = f64::from(rgb[k]) / 255.0;
            }
        }
    }
}

/// Which pixels fall on which tile, for drawing an image tile by tile: the
/// same pixel-to-tile rule as [`pixels`] (a pixel belongs to the tile under
/// its centre), so tile rectangles drawn in any order give its image.
#[derive(Clone, Debug)]
pub(crate) struct PixelGrid {
    width: usize,
    tw: f64,
    th: f64,
    /// Per pixel column (row), the tile column (row) under its centre, unclamped.
    tx: Vec<usize>,
    ty: Vec<usize>,
    /// Per tile column (row), its pixel columns (rows) `start..end`.
    cols: Vec<(usize, usize)>,
    rows: Vec<(usize, usize)>,
}

impl PixelGrid {
    pub fn new(l: &Layout, width: usize, height: usize) -> PixelGrid {
        let (tw, th) = (width as f64 / l.width as f64, height as f64 / l.height as f64);
        let tx: Vec<usize> = (0..width).map(|px| ((px as f64 + 0.5) / tw) as usize).collect();
        let ty: Vec<usize> = (0..height).map(|py| ((py as f64 + 0.5) / th) as usize).collect();
        let spans = |t: &[usize], tiles: usize| {
            let mut spans = vec![(0, 0); tiles];
            for (p, &k) in t.iter().enumerate() {
                let k = k.min(tiles - 1);
                if spans[k].1 == spans[k].0 {
                    spans[k] = (p, p + 1);
                } else {
                    spans[k].1 = p + 1;
                }
            }
            spans
        };
        PixelGrid {
            width,
            tw,
            th,
            cols: spans(&tx, l.width),
            rows: spans(&ty, l.height),
            tx,
            ty,
        }
    }

    /// Whether it fits a layout of these dimensions.
    fn fits(&self, l: &Layout, width: usize, height: usize) -> bool {
        self.width == width && self.ty.len() == height && self.cols.len() == l.width && self.rows.len() == l.height
    }

    pub fn draw_all(&self, s: &State<'_>, out: &mut [f64]) {
        for i in 0..s.cells.len() {
            self.draw_tile(s, i, out);
        }
    }

    /// Draw tile `i` (with the agent if it stands there).
    fn draw_tile(&self, s: &State<'_>, i: usize, out: &mut [f64]) {
        let w = s.layout.width;
        let (c, r) = (i % w, i / w);
        let ((x0, x1), (y0, y1)) = (self.cols[c], self.rows[r]);
        if x0 == x1 || y0 == y1 {
            return;
        }
        let f = |rgb: [u8; 3]| rgb.map(|k| f64::from(k) / 255.0);
        let colour = f(tile_rgb(s, i));
        let (agent, rider) = (i == s.pos, waiting(s) == Some(i));
        if agent || rider {
            let (body, passenger) = (f(agent_rgb(s)), f(PASSENGER));
            for py in y0..y1 {
                let ty = self.ty[py];
                let v = (py as f64 + 0.5) / self.th - ty as f64 - 0.5;
                let row = &mut out[(py * self.width + x0) * 3..(py * self.width + x1) * 3];
                for (px, o) in (x0..x1).zip(row.chunks_exact_mut(3)) {
                    let tx = self.tx[px];
                    let on = tx == c && ty == r;
                    let u = (px as f64 + 0.5) / self.tw - tx as f64 - 0.5;
                    o.copy_from_slice(if on && agent && in_agent(u, v, s.dir) {
                        &body
                    } else if on && rider && in_passenger(u, v) {
                        &passenger
                    } else {
                        &colour
                    });
                }
            }
        } else {
            for py in y0..y1 {
                let row = &mut out[(py * self.width + x0) * 3..(py * self.width + x1) * 3];
                for o in row.chunks_exact_mut(3) {
                    o.copy_from_slice(&colour);
                }
            }
        }
    }
}

/// An env's observation, kept current as the env steps: a step records the
/// tiles whose contents it changed ([`Cache::touch`]), and
/// [`Cache::refresh`] redraws only what changed since — the symbolic
/// entries of a moving agent, the egocentric view when anything it could
/// show changed, the pixel tiles changed plus the agent's old and new tile.
/// `observe` copies it out.
#[derive(Clone, Debug)]
pub(crate) struct Cache {
    pub obs: Vec<f64>,
    grid: Option<PixelGrid>,
    codes: Codes,
    /// The egocentric codes `obs` shows.
    shown: [u32; 225],
    moving: Moving,
    /// Everything is to be redrawn.
    all: bool,
    /// Tiles whose contents changed since the last refresh.
    tiles: [usize; 2],
    n: usize,
    /// The agent as last drawn.
    pos: usize,
    dir: u8,
    carrying: Option<Cell>,
    rider: Rider,
}

impl Cache {
    pub fn new(dim: usize) -> Cache {
        Cache {
            obs: vec![0.0; dim],
            grid: None,
            codes: Codes::default(),
            shown: [0; 225],
            moving: Moving::default(),
            all: true,
            tiles: [0; 2],
            n: 0,
            pos: 0,
            dir: 0,
            carrying: None,
            rider: Rider::None,
        }
    }

    /// Redraw everything at the next refresh.
    #[inline]
    pub fn invalidate(&mut self) {
        self.all = true;
    }

    /// Tile `i`'s contents changed.
    #[inline]
    pub fn touch(&mut self, i: usize) {
        if self.n < self.tiles.len() {
            self.tiles[self.n] = i;
            self.n += 1;
        } else {
            self.all = true;
        }
    }

    /// Bring the observation up to date with `s`.
    #[inline]
    pub fn refresh(&mut self, kind: Observation, s: &State<'_>) {
        let agent = self.pos != s.pos || self.dir != s.dir || self.carrying != s.carrying || self.rider != s.rider;
        if !self.all && !agent && self.n == 0 {
            return;
        }
        self.redraw(kind, s, agent);
        self.all = false;
        self.n = 0;
        (self.pos, self.dir, self.carrying, self.rider) = (s.pos, s.dir, s.carrying, s.rider);
    }

    #[inline]
    fn redraw(&mut self, kind: Observation, s: &State<'_>, agent: bool) {
        match kind {
            Observation::Symbolic => {
                if self.all {
                    self.moving = Moving::new(s);
                }
                if self.all || self.n > 0 || self.carrying != s.carrying || self.rider != s.rider {
                    symbolic(s, &mut self.obs);
                } else {
                    symbolic_moved(s, &self.moving, &mut self.obs);
                }
            }
            Observation::Egocentric { size } => {
                if self.all {
                    self.codes = Codes::new(s, size - 1);
                } else {
                    for &t in &self.tiles[..self.n] {
                        self.codes.update(s, t);
                    }
                }
                egocentric_codes(s, size, &self.codes, &mut self.shown, self.all, &mut self.obs)
            }
            Observation::Pixels { width, height } => {
                let grid = match &mut self.grid {
                    Some(g) if g.fits(s.layout, width, height) => g,
                    slot => {
                        self.all = true;
                        slot.insert(PixelGrid::new(s.layout, width, height))
                    }
                };
                if self.all {
                    grid.draw_all(s, &mut self.obs);
                    return;
                }
                for &t in &self.tiles[..self.n] {
                    grid.draw_tile(s, t, &mut self.obs);
                }
                if agent {
                    grid.draw_tile(s, self.pos, &mut self.obs);
                    grid.draw_tile(s, s.pos, &mut self.obs);
                }
            }
        }
    }
}
