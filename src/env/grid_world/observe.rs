//! What a `grid_world` agent sees: a symbolic vector, MiniGrid's egocentric
//! (type, colour, state) view, or an RGB image of the whole world.

use super::layout::{Cell, DIR_VEC};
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

/// Write `env`'s observation into `out` (of length `observation_dim`).
pub fn write(env: &GridWorld, out: &mut [f64]) {
    match env.observation {
        Observation::Symbolic => symbolic(env, out),
        Observation::Egocentric { size } => {
            let mut view = [0u8; 15 * 15 * 3];
            egocentric(env, size, &mut view);
            for (o, &v) in out.iter_mut().zip(&view[..size * size * 3]) {
                *o = f64::from(v);
            }
        }
        Observation::Pixels { width, height } => pixels(env, width, height, out),
    }
}

fn symbolic(env: &GridWorld, out: &mut [f64]) {
    out.fill(0.0);
    let (w, h) = (env.layout.width as f64, env.layout.height as f64);
    let xy = |i: usize| {
        let c = i % env.layout.width;
        let r = i / env.layout.width;
        ((c as f64 + 0.5) / w, (r as f64 + 0.5) / h)
    };
    let (x, y) = xy(env.pos);
    out[0] = x;
    out[1] = y;
    out[2 + env.dir as usize] = 1.0;
    out[6 + match env.carrying {
        None => 0,
        Some(Cell::Key(_)) => 1,
        Some(_) => 2,
    }] = 1.0;
    let (gx, gy) = xy(env.goal);
    out[9] = gx;
    out[10] = gy;
    // Slots per kind, in reading order; a carried object fills the first of its kind's.
    let mut next = [0usize; 4];
    let mut base = [0usize; 4];
    let mut at = HEAD;
    for (b, n) in base.iter_mut().zip(env.slots) {
        *b = at;
        at += SLOT * n;
    }
    let mut put = |k: usize, x: f64, y: f64, state: f64, colour: f64| {
        if next[k] < env.slots[k] {
            let o = base[k] + SLOT * next[k];
            out[o..o + SLOT].copy_from_slice(&[1.0, x, y, state, colour]);
            next[k] += 1;
        }
    };
    match env.carrying {
        Some(Cell::Key(c)) => put(0, x, y, 1.0, f64::from(c.index()) / 5.0),
        Some(Cell::Ball(c)) => put(1, x, y, 1.0, f64::from(c.index()) / 5.0),
        _ => {}
    }
    for (i, &cell) in env.cells.iter().enumerate() {
        let (cx, cy) = xy(i);
        match cell {
            Cell::Key(c) => put(0, cx, cy, 0.0, f64::from(c.index()) / 5.0),
            Cell::Ball(c) => put(1, cx, cy, 0.0, f64::from(c.index()) / 5.0),
            Cell::Door(c, s) => {
                let state = match s {
                    DoorState::Open => 0.0,
                    DoorState::Closed => 0.5,
                    DoorState::Locked => 1.0,
                };
                put(2, cx, cy, state, f64::from(c.index()) / 5.0)
            }
            Cell::Box => put(3, cx, cy, f64::from(u8::from(env.layout.target[i])), 0.0),
            _ => {}
        }
    }
    if !env.layout.depots.is_empty() {
        let o = at;
        let (px, py, ride) = match env.rider {
            Rider::At(d) => {
                let (px, py) = xy(env.layout.depots[d].1);
                (px, py, 0.0)
            }
            Rider::InTaxi => (x, y, 1.0),
            Rider::None => (0.0, 0.0, 0.0),
        };
        let (dx, dy) = xy(env.layout.depots[env.destination].1);
        out[o..o + RIDER].copy_from_slice(&[px, py, ride, dx, dy]);
    }
}

/// MiniGrid's `gen_obs`: the `size × size` view in front of the agent (the
/// agent at the bottom centre, facing up), cells beyond the world read as
/// walls, hidden cells (MiniGrid's `process_vis`: nothing is seen behind a
/// wall or a shut door) as 0, the agent's own cell as what it carries.
/// `out[(x · size + y) · 3 + k]`, as numpy flattens MiniGrid's `image`.
pub fn egocentric(env: &GridWorld, size: usize, out: &mut [u8]) {
    let l = &env.layout;
    let (w, h) = (l.width as i64, l.height as i64);
    let (ax, ay) = ((env.pos % l.width) as i64, (env.pos / l.width) as i64);
    let (fx, fy) = DIR_VEC[env.dir as usize];
    let (rx, ry) = DIR_VEC[(env.dir as usize + 1) % 4];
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
                env.cells[(y * w + x) as usize]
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
    grid[half as usize * size + size - 1] = env.carrying.unwrap_or(Cell::Empty);
    for k in 0..size * size {
        let code = if mask[k] { grid[k].encode() } else { [0, 0, 0] };
        out[3 * k..3 * k + 3].copy_from_slice(&code);
    }
}

/// The colour of a tile's contents (no agent).
fn tile_rgb(env: &GridWorld, i: usize) -> [u8; 3] {
    let base = match env.cells[i] {
        Cell::Empty => [0, 0, 0],
        Cell::Wall => [100, 100, 100],
        Cell::Goal => [0, 255, 0],
        Cell::Lava => [255, 128, 0],
        Cell::Box => [153, 102, 51],
        Cell::Key(c) | Cell::Ball(c) => c.rgb(),
        Cell::Door(c, s) => {
            let [r, g, b] = c.rgb();
            match s {
                DoorState::Locked => [r, g, b],
                DoorState::Closed => [r / 2, g / 2, b / 2],
                DoorState::Open => [r / 4, g / 4, b / 4],
            }
        }
    };
    if base == [0, 0, 0] {
        if env.layout.target[i] {
            return [80, 0, 80];
        }
        if let Some(d) = env.layout.depots.iter().position(|d| d.1 == i) {
            return [40 + 50 * d as u8, 40, 120];
        }
    }
    base
}

/// An RGB image of the world in [0, 1]: each tile its contents' colour, the
/// agent a red triangle pointing its way (white while Taxi's passenger rides).
pub fn pixels(env: &GridWorld, width: usize, height: usize, out: &mut [f64]) {
    let l = &env.layout;
    let (tw, th) = (width as f64 / l.width as f64, height as f64 / l.height as f64);
    let agent = if env.rider == Rider::InTaxi {
        [255, 255, 255]
    } else {
        [255, 0, 0]
    };
    let (ac, ar) = (env.pos % l.width, env.pos / l.width);
    let (fx, fy) = DIR_VEC[env.dir as usize];
    for py in 0..height {
        let ty = ((py as f64 + 0.5) / th) as usize;
        let v = (py as f64 + 0.5) / th - ty as f64 - 0.5;
        for px in 0..width {
            let tx = ((px as f64 + 0.5) / tw) as usize;
            let mut rgb = tile_rgb(env, ty.min(l.height - 1) * l.width + tx.min(l.width - 1));
            if tx == ac && ty == ar {
                let u = (px as f64 + 0.5) / tw - tx as f64 - 0.5;
                // Forward coordinate a in [-0.5, 0.5] and sideways b: a triangle with its tip ahead.
                let a = u * f64::from(fx) + v * f64::from(fy);
                let b = (u * f64::from(fy) - v * f64::from(fx)).abs();
                if a > -0.4 && a < 0.4 && b < (0.4 - a) * 0.5 {
                    rgb = agent;
                }
            }
            let o = (py * width + px) * 3;
            for k in 0..3 {
                out[o + k] = f64::from(rgb[k]) / 255.0;
            }
        }
    }
}
