//! `grid_world`: tile worlds with objects (issue 18) — MiniGrid's DoorKey and
//! KeyCorridor, Taxi, Sokoban, or any maze with object glyphs and entries.
//!
//! Two motion models. `egocentric` is MiniGrid's: a direction, actions
//! `left`, `right`, `forward`, `pickup`, `drop`, `toggle`, `done` acting on
//! the tile in front, one object carried, a locked door opened by `toggle`
//! only while carrying the key of its colour. `compass` has four moves
//! (`up`, `down`, `left`, `right`) that also turn the agent, then `pickup`,
//! `drop` and `toggle` on the tile it faces — except that Taxi's passenger
//! is picked up and dropped on the taxi's own tile. In both, walking into a
//! box pushes it one tile when the tile behind it is free floor (Sokoban:
//! never into a wall or another box).
//!
//! The layout is a maze of the script (`grid_world(my_maze)`) or a
//! generator drawn per episode from the run's RNG (`door_key(8)`,
//! `key_corridor(3, 1)`, `taxi()`, `sokoban(7, 7, 2)`, see [`generators`]).
//! `reach goal` is the layout's task: stand on the goal (DoorKey), pick up
//! the ball behind the locked door (KeyCorridor), drop the passenger at its
//! destination (Taxi), every box on a target (Sokoban); the env then ends
//! the episode, as it does on lava.

pub mod generators;
pub mod goal;
pub mod layout;
pub mod observe;
#[cfg(test)]
mod tests;
pub mod view;

use std::sync::Arc;

use rand::Rng as _;

use super::{Action, ActionSpace, Events, GoalEnv, Rng, StepOut};
use crate::spec::{BuildError, DoorState, Params, Spec, Value};
use generators::Generator;
pub use goal::GoalKind;
use layout::{Cell, Layout, Task, DIR_MOVE_BIT};
pub use observe::Observation;
use observe::{Cache, State};

/// Event bits of `grid_world`, in the order of [`GRID_WORLD_EVENTS`].
pub mod event {
    pub const REACH_GOAL: u32 = 0;
    pub const HIT_WALL: u32 = 1;
    pub const TIMEOUT: u32 = 2;
    pub const PICKUP_KEY: u32 = 3;
    pub const PICKUP_BALL: u32 = 4;
    pub const PICKUP_PASSENGER: u32 = 5;
    pub const DROP_KEY: u32 = 6;
    pub const DROP_BALL: u32 = 7;
    pub const DROPOFF_PASSENGER: u32 = 8;
    pub const OPEN_DOOR: u32 = 9;
    pub const CLOSE_DOOR: u32 = 10;
    pub const PUSH_BOX: u32 = 11;
    pub const PLACE_BOX: u32 = 12;
    pub const UNPLACE_BOX: u32 = 13;
    pub const LAVA: u32 = 14;
    pub const INVALID: u32 = 15;
}

/// The events `grid_world` emits, as reward rules name them.
pub const GRID_WORLD_EVENTS: [&str; 16] = [
    "reach goal",
    "hit wall",
    "timeout",
    "pickup key",
    "pickup ball",
    "pickup passenger",
    "drop key",
    "drop ball",
    "dropoff passenger",
    "open door",
    "close door",
    "push box",
    "place box",
    "unplace box",
    "lava",
    "invalid",
];

/// The signals of `grid_world`, in signal-index order.
pub const GRID_WORLD_SIGNALS: [&str; 7] = [
    "carrying",
    "boxes_on_target",
    "boxes",
    "in_taxi",
    "goal_distance",
    "step",
    "max_steps",
];

/// How the agent moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    Egocentric,
    Compass,
}

/// Where the layout comes from.
#[derive(Clone, Debug)]
pub enum Source {
    Fixed(Arc<Layout>),
    Generated(Generator),
}

/// Where Taxi's passenger is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rider {
    /// Waiting at this depot (an index of [`Layout::depots`]).
    At(usize),
    InTaxi,
    /// No passenger in this layout.
    None,
}

/// One grid world.
#[derive(Clone, Debug)]
pub struct GridWorld {
    source: Source,
    /// The episode's layout as reset drew it (its cells are the start state).
    layout: Layout,
    pub(crate) cells: Vec<Cell>,
    motion: Motion,
    observation: Observation,
    max_steps: u32,
    /// The symbolic observation's slots: keys, balls, doors, boxes.
    slots: [usize; 4],
    /// Tile index offsets of MiniGrid's directions.
    delta: [isize; 4],
    pub(crate) pos: usize,
    pub(crate) dir: u8,
    pub(crate) carrying: Option<Cell>,
    pub(crate) rider: Rider,
    pub(crate) destination: usize,
    goal: usize,
    boxes: u32,
    on_target: u32,
    steps: u32,
    /// The observation, kept current by every change of state.
    cache: Cache,
    goal_kind: GoalKind,
    /// A goal observation `set_goal` gave (`goal: observation`); `None`:
    /// the task's goal state.
    target: Option<Vec<f64>>,
}

impl GridWorld {
    /// `max_steps: None` takes the generator's default (MiniGrid's), or 100.
    pub fn new(source: Source, motion: Motion, observation: Observation, max_steps: Option<u32>) -> GridWorld {
        let mut probe = crate::rng::stream(0, 0);
        let (layout, slots, default_steps) = match &source {
            Source::Fixed(l) => ((**l).clone(), l.counts(), 100),
            Source::Generated(g) => (g.generate(&mut probe), g.capacity(), g.max_steps()),
        };
        let w = layout.width as isize;
        let mut world = GridWorld {
            cells: layout.cells.clone(),
            delta: [1, w, -1, -w],
            source,
            layout,
            motion,
            observation,
            max_steps: max_steps.unwrap_or(default_steps),
            slots,
            pos: 0,
            dir: 0,
            carrying: None,
            rider: Rider::None,
            destination: 0,
            goal: 0,
            boxes: 0,
            on_target: 0,
            steps: 0,
            cache: Cache::new(0),
            goal_kind: GoalKind::Position,
            target: None,
        };
        world.cache = Cache::new(world.observation_dim());
        world.begin(&mut probe);
        world
    }

    /// Goals as observations (`goal: observation`) rather than positions.
    pub fn with_goal(mut self, kind: GoalKind) -> GridWorld {
        self.goal_kind = kind;
        self
    }

    pub fn goal_kind(&self) -> GoalKind {
        self.goal_kind
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    pub fn motion(&self) -> Motion {
        self.motion
    }

    pub fn width(&self) -> usize {
        self.layout.width
    }

    pub fn height(&self) -> usize {
        self.layout.height
    }

    /// The current state of a tile.
    pub fn cell(&self, i: usize) -> Cell {
        self.cells[i]
    }

    /// The agent's tile (col, row) and direction.
    pub fn agent(&self) -> ((usize, usize), u8) {
        let w = self.layout.width;
        ((self.pos % w, self.pos / w), self.dir)
    }

    pub fn carrying(&self) -> Option<Cell> {
        self.carrying
    }

    pub fn rider(&self) -> Rider {
        self.rider
    }

    /// Taxi's destination depot tile.
    pub fn destination_tile(&self) -> Option<usize> {
        (self.rider != Rider::None).then(|| self.layout.depots[self.destination].1)
    }

    /// Place the agent (tests, the REPL).
    pub fn place(&mut self, tile: (usize, usize), dir: u8) {
        self.pos = self.layout.index(tile.0, tile.1);
        self.dir = dir % 4;
        self.refresh();
    }

    /// Set the passenger and its destination (tests).
    pub fn set_passenger(&mut self, rider: Rider, destination: usize) {
        self.rider = rider;
        self.destination = destination;
        self.cache.invalidate();
        self.refresh();
    }

    /// The state observations are drawn from.
    pub(crate) fn state(&self) -> State<'_> {
        State {
            layout: &self.layout,
            cells: &self.cells,
            slots: self.slots,
            pos: self.pos,
            dir: self.dir,
            carrying: self.carrying,
            rider: self.rider,
            destination: self.destination,
            goal: self.goal,
        }
    }

    /// Bring the kept observation up to date.
    #[inline]
    fn refresh(&mut self) {
        let s = State {
            layout: &self.layout,
            cells: &self.cells,
            slots: self.slots,
            pos: self.pos,
            dir: self.dir,
            carrying: self.carrying,
            rider: self.rider,
            destination: self.destination,
            goal: self.goal,
        };
        self.cache.refresh(self.observation, &s);
    }

    /// Start the episode on `self.layout`.
    fn begin(&mut self, rng: &mut Rng) {
        self.cells.clone_from(&self.layout.cells);
        let empty = || self.layout.empty_tiles();
        self.pos = match self.layout.start.len() {
            0 => {
                let tiles = empty();
                tiles[rng.random_range(0..tiles.len())]
            }
            1 => self.layout.start[0],
            n => self.layout.start[rng.random_range(0..n)],
        };
        self.dir = match self.layout.start_dir {
            Some(d) => d,
            None => rng.random_range(0..4u8),
        };
        self.carrying = None;
        let depots = self.layout.depots.len();
        (self.rider, self.destination) = match (self.layout.passenger, depots) {
            (Some((from, to)), _) => (Rider::At(from), to),
            (None, n) if n >= 2 => {
                // Gym Taxi: passenger and destination at two different depots.
                let from = rng.random_range(0..n);
                let mut to = rng.random_range(0..n - 1);
                if to >= from {
                    to += 1;
                }
                (Rider::At(from), to)
            }
            _ => (Rider::None, 0),
        };
        self.goal = match self.layout.task {
            Task::ReachGoal => {
                let goals: Vec<usize> = (0..self.cells.len()).filter(|&i| self.cells[i] == Cell::Goal).collect();
                match goals.len() {
                    0 => self.pos,
                    n => goals[rng.random_range(0..n)],
                }
            }
            Task::Deliver => self.layout.depots.get(self.destination).map_or(self.pos, |d| d.1),
            Task::PickupBall(_) => (0..self.cells.len())
                .find(|&i| matches!(self.cells[i], Cell::Ball(_)))
                .unwrap_or(self.pos),
            Task::Solve => (0..self.cells.len())
                .find(|&i| self.layout.target[i])
                .unwrap_or(self.pos),
        };
        self.boxes = self.cells.iter().filter(|&&c| c == Cell::Box).count() as u32;
        self.on_target = (0..self.cells.len())
            .filter(|&i| self.cells[i] == Cell::Box && self.layout.target[i])
            .count() as u32;
        self.steps = 0;
        self.target = None;
        self.cache.invalidate();
        self.refresh();
    }

    /// The tile in direction `dir` of tile `from`, if no wall side closes it.
    #[inline]
    fn next(&self, from: usize, dir: u8) -> Option<usize> {
        if self.layout.moves[from] & (1 << DIR_MOVE_BIT[dir as usize]) != 0 {
            Some(from.wrapping_add_signed(self.delta[dir as usize]))
        } else {
            None
        }
    }

    /// Walk (or push) in `dir`: the agent's move of both motion models.
    #[inline]
    fn walk(&mut self, dir: u8, events: &mut Events) -> bool {
        let Some(to) = self.next(self.pos, dir) else {
            *events = events.with(event::HIT_WALL);
            return false;
        };
        let cell = self.cells[to];
        if cell.passable() {
            self.pos = to;
            return true;
        }
        if cell == Cell::Box {
            if let Some(beyond) = self.next(to, dir) {
                if self.cells[beyond] == Cell::Empty {
                    self.cells[beyond] = Cell::Box;
                    self.cells[to] = Cell::Empty;
                    self.cache.touch(to);
                    self.cache.touch(beyond);
                    self.pos = to;
                    *events = events.with(event::PUSH_BOX);
                    let (was, now) = (self.layout.target[to], self.layout.target[beyond]);
                    if was && !now {
                        self.on_target -= 1;
                        *events = events.with(event::UNPLACE_BOX);
                    } else if now && !was {
                        self.on_target += 1;
                        *events = events.with(event::PLACE_BOX);
                    }
                    return true;
                }
            }
        }
        *events = events.with(event::HIT_WALL);
        false
    }

    /// Pick up the key or ball in front.
    #[inline]
    fn pickup(&mut self, events: &mut Events) -> bool {
        if self.carrying.is_some() {
            return false;
        }
        let Some(front) = self.next(self.pos, self.dir) else {
            return false;
        };
        match self.cells[front] {
            c @ Cell::Key(_) => {
                self.carrying = Some(c);
                self.cells[front] = Cell::Empty;
                self.cache.touch(front);
                *events = events.with(event::PICKUP_KEY);
                true
            }
            c @ Cell::Ball(colour) => {
                self.carrying = Some(c);
                self.cells[front] = Cell::Empty;
                self.cache.touch(front);
                *events = events.with(event::PICKUP_BALL);
                if self.layout.task == Task::PickupBall(colour) {
                    *events = events.with(event::REACH_GOAL);
                }
                true
            }
            _ => false,
        }
    }

    /// Drop the carried object on the empty tile in front.
    #[inline]
    fn drop_carried(&mut self, events: &mut Events) -> bool {
        let Some(c) = self.carrying else {
            return false;
        };
        let Some(front) = self.next(self.pos, self.dir) else {
            return false;
        };
        if self.cells[front] != Cell::Empty {
            return false;
        }
        self.cells[front] = c;
        self.carrying = None;
        self.cache.touch(front);
        *events = events.with(if matches!(c, Cell::Key(_)) {
            event::DROP_KEY
        } else {
            event::DROP_BALL
        });
        true
    }

    /// Toggle the door in front: a locked one opens only with its key.
    #[inline]
    fn toggle(&mut self, events: &mut Events) -> bool {
        let Some(front) = self.next(self.pos, self.dir) else {
            return false;
        };
        let Cell::Door(colour, state) = self.cells[front] else {
            return false;
        };
        let next = match state {
            DoorState::Locked if self.carrying == Some(Cell::Key(colour)) => DoorState::Open,
            DoorState::Locked => return false,
            DoorState::Closed => DoorState::Open,
            DoorState::Open => DoorState::Closed,
        };
        self.cells[front] = Cell::Door(colour, next);
        self.cache.touch(front);
        *events = events.with(if next == DoorState::Open {
            event::OPEN_DOOR
        } else {
            event::CLOSE_DOOR
        });
        true
    }

    /// Taxi's pickup: the passenger waiting at the taxi's depot.
    #[inline]
    fn board(&mut self, events: &mut Events) -> Option<bool> {
        match self.rider {
            Rider::None => None,
            Rider::At(d) if self.layout.depots[d].1 == self.pos => {
                self.rider = Rider::InTaxi;
                *events = events.with(event::PICKUP_PASSENGER);
                Some(true)
            }
            _ => Some(false),
        }
    }

    /// Taxi's dropoff: at any depot; at the destination it is the task.
    #[inline]
    fn alight(&mut self, events: &mut Events) -> Option<bool> {
        match self.rider {
            Rider::None => None,
            Rider::InTaxi => match self.layout.depots.iter().position(|d| d.1 == self.pos) {
                Some(d) => {
                    self.rider = Rider::At(d);
                    *events = events.with(event::DROPOFF_PASSENGER);
                    if d == self.destination {
                        *events = events.with(event::REACH_GOAL);
                    }
                    Some(true)
                }
                None => Some(false),
            },
            Rider::At(_) => Some(false),
        }
    }

    /// One step, without the trait's dispatch: the hot loop.
    #[inline]
    pub fn step_action(&mut self, action: usize) -> StepOut {
        let mut events = Events::NONE;
        let changed = match (self.motion, action) {
            (Motion::Egocentric, 0) => {
                self.dir = (self.dir + 3) % 4;
                true
            }
            (Motion::Egocentric, 1) => {
                self.dir = (self.dir + 1) % 4;
                true
            }
            (Motion::Egocentric, 2) => self.walk(self.dir, &mut events),
            (Motion::Egocentric, 3) => self.pickup(&mut events),
            (Motion::Egocentric, 4) => self.drop_carried(&mut events),
            (Motion::Egocentric, 5) => self.toggle(&mut events),
            (Motion::Compass, a @ 0..=3) => {
                // up, down, left, right as MiniGrid directions.
                self.dir = [3, 1, 2, 0][a];
                self.walk(self.dir, &mut events)
            }
            (Motion::Compass, 4) => match self.board(&mut events) {
                Some(done) => done,
                None => self.pickup(&mut events),
            },
            (Motion::Compass, 5) => match self.alight(&mut events) {
                Some(done) => done,
                None => self.drop_carried(&mut events),
            },
            (Motion::Compass, 6) => self.toggle(&mut events),
            // `done`, and actions out of range.
            _ => false,
        };
        if !changed {
            events = events.with(event::INVALID);
        }
        self.steps += 1;
        let here = self.cells[self.pos];
        let mut done = false;
        if here == Cell::Lava {
            events = events.with(event::LAVA);
            done = true;
        }
        match self.layout.task {
            Task::ReachGoal if self.pos == self.goal => events = events.with(event::REACH_GOAL),
            Task::Solve if self.on_target == self.boxes && events.has(event::PUSH_BOX) => {
                events = events.with(event::REACH_GOAL)
            }
            _ => {}
        }
        let truncated = self.steps >= self.max_steps;
        if truncated {
            events = events.with(event::TIMEOUT);
        }
        self.refresh();
        if let Some(target) = &self.target {
            // A goal observation of `set_goal`: reached when the observation is it.
            events = Events(events.0 & !(1 << event::REACH_GOAL));
            if goal::within(&self.cache.obs, target, self.reach_threshold()) {
                events = events.with(event::REACH_GOAL);
            }
        }
        done |= events.has(event::REACH_GOAL);
        StepOut {
            events,
            truncated,
            done,
        }
    }

    fn centre(&self, i: usize) -> [f64; 2] {
        let w = self.layout.width;
        [
            ((i % w) as f64 + 0.5) / w as f64,
            ((i / w) as f64 + 0.5) / self.layout.height as f64,
        ]
    }
}

impl GoalEnv for GridWorld {
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(match self.motion {
            Motion::Egocentric => 7,
            Motion::Compass => 7,
        })
    }

    fn action_names(&self) -> Vec<(usize, &'static str)> {
        let names: &[&'static str] = match self.motion {
            Motion::Egocentric => &["left", "right", "forward", "pickup", "drop", "toggle", "done"],
            Motion::Compass => &["up", "down", "left", "right", "pickup", "drop", "toggle"],
        };
        names.iter().copied().enumerate().collect()
    }

    fn observation_dim(&self) -> usize {
        self.observation.dim(self.slots, !self.layout.depots.is_empty())
    }

    fn goal_dim(&self) -> usize {
        match self.goal_kind {
            GoalKind::Position => 2,
            GoalKind::Observation => self.observation_dim(),
        }
    }

    fn reset(&mut self, rng: &mut Rng) {
        if let Source::Generated(g) = &self.source {
            self.layout = g.generate(rng);
            let w = self.layout.width as isize;
            self.delta = [1, w, -1, -w];
        }
        self.begin(rng);
    }

    fn step(&mut self, action: Action<'_>, _rng: &mut Rng) -> StepOut {
        match action {
            Action::Discrete(a) => self.step_action(a),
            Action::Continuous(_) => self.step_action(usize::MAX),
        }
    }

    fn observe(&self, out: &mut [f64]) {
        let n = self.cache.obs.len();
        out[..n].copy_from_slice(&self.cache.obs);
    }

    fn goal(&self, out: &mut [f64]) {
        match (self.goal_kind, &self.target) {
            (GoalKind::Position, _) => out[..2].copy_from_slice(&self.centre(self.goal)),
            (GoalKind::Observation, Some(t)) => out[..t.len()].copy_from_slice(t),
            (GoalKind::Observation, None) => goal::task_goal(self, out),
        }
    }

    fn achieved(&self, out: &mut [f64]) {
        match self.goal_kind {
            GoalKind::Position => out[..2].copy_from_slice(&self.centre(self.pos)),
            GoalKind::Observation => self.observe(out),
        }
    }

    fn set_goal(&mut self, goal: &[f64]) {
        if self.goal_kind == GoalKind::Observation {
            let n = self.observation_dim();
            let t = self.target.get_or_insert_with(Vec::new);
            t.clear();
            t.extend(goal.iter().copied().chain(std::iter::repeat(0.0)).take(n));
            return;
        }
        let (w, h) = (self.layout.width, self.layout.height);
        let c = ((goal[0] * w as f64).floor().max(0.0) as usize).min(w - 1);
        let r = ((goal[1] * h as f64).floor().max(0.0) as usize).min(h - 1);
        self.goal = r * w + c;
        if self.observation == Observation::Symbolic {
            self.cache.invalidate();
            self.refresh();
        }
    }

    fn reach_threshold(&self) -> f64 {
        match self.goal_kind {
            GoalKind::Position => 0.5 / self.layout.width.max(self.layout.height) as f64,
            GoalKind::Observation => goal::threshold(self.observation, self.layout.width, self.layout.height),
        }
    }

    /// Observation goals are not drawn from free space (a curriculum's
    /// discs of goals around the agent do not apply to them).
    fn goal_is_free(&self, goal: &[f64]) -> bool {
        if self.goal_kind == GoalKind::Observation {
            return false;
        }
        let (w, h) = (self.layout.width as f64, self.layout.height as f64);
        let (x, y) = (goal[0] * w, goal[1] * h);
        x >= 0.0
            && y >= 0.0
            && x < w
            && y < h
            && self.cells[(y as usize) * self.layout.width + x as usize] != Cell::Wall
    }

    fn goal_dims(&self) -> Vec<usize> {
        if self.goal_kind == GoalKind::Observation {
            return (0..self.observation_dim()).collect();
        }
        match self.observation {
            Observation::Symbolic => vec![0, 1],
            _ => (0..2).collect(),
        }
    }

    fn event_names(&self) -> &'static [&'static str] {
        &GRID_WORLD_EVENTS
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &GRID_WORLD_SIGNALS
    }

    fn signal(&self, index: usize) -> f64 {
        match index {
            0 => match self.carrying {
                Some(c) => f64::from(c.encode()[0]),
                None => 0.0,
            },
            1 => f64::from(self.on_target),
            2 => f64::from(self.boxes),
            3 => f64::from(u8::from(self.rider == Rider::InTaxi)),
            4 => {
                let w = self.layout.width;
                let (a, b) = (self.pos, self.goal);
                let dx = (a % w) as f64 - (b % w) as f64;
                let dy = (a / w) as f64 - (b / w) as f64;
                dx.hypot(dy)
            }
            5 => f64::from(self.steps),
            _ => f64::from(self.max_steps),
        }
    }

    fn steps(&self) -> u32 {
        self.steps
    }

    fn grid_state(&self) -> Option<crate::spec::GridState> {
        Some(view::state(self))
    }
}

/// `grid_world(world)`.
pub static GRID_WORLD: super::EnvDescriptor = super::EnvDescriptor {
    signature,
    discrete: |_| Some(true),
    positions: super::Positions::None,
    build,
    maze: maze_of,
    targets: false,
    trajectories: false,
};

/// The maze a `grid_world` over a script's maze moves in.
fn maze_of(spec: &Spec, p: Params<'_>) -> Option<(crate::spec::Maze, crate::world::Frame)> {
    match p.get("world").ok()? {
        Value::Ref(id) => Some((spec.mazes.get(id)?.clone(), crate::world::Frame::RowCol)),
        _ => None,
    }
}

fn signature() -> crate::signature::Signature {
    use crate::signature::params::{
        choice, component, event, event_on, int, optional, p, positive_int, required, signal, v,
    };
    use crate::signature::{Default as D, Family, ItemRef, Ty};
    let generators = choice(vec![
        v(
            "door_key",
            "MiniGrid DoorKey-NxN: a wall column with a locked yellow door, the key and the agent on its left, the goal in the far corner (sizes 5, 6, 8, 16 are MiniGrid's); max_steps 10·size²",
            vec![required("size", int(5, 64), "side in tiles, walls included")],
        ),
        v(
            "key_corridor",
            "MiniGrid KeyCorridorS{s}R{r}: 3 columns × r rows of s-tile rooms, the middle column a corridor, a ball behind a locked door on the right, its key on the left; the task is to pick the ball up; max_steps 30·s²",
            vec![
                required("s", int(3, 10), "room side in tiles, walls included"),
                required("r", int(1, 6), "rows of rooms"),
            ],
        ),
        v(
            "taxi",
            "gym Taxi-v3: the 5×5 map with thin walls and depots R, G, Y, B; passenger and destination drawn per episode; max_steps 200",
            vec![],
        ),
        v(
            "sokoban",
            "a Sokoban level: gym-sokoban's room topology, boxes on targets, then reverse play; max_steps 120",
            vec![
                required("width", int(5, 30), "width in tiles, walls included"),
                required("height", int(5, 30), "height in tiles, walls included"),
                required("boxes", int(1, 10), "boxes (and targets)"),
            ],
        ),
    ]);
    let mut s = component(
        "grid_world",
        Family::Env,
        "tile worlds with objects: keys, doors, balls, boxes, targets, depots with a passenger, lava, goals (MiniGrid, Taxi, Sokoban); `reach goal` is the layout's task and ends the episode, as lava does",
        vec![
            required(
                "world",
                Ty::Either(Box::new(Ty::Ref(ItemRef::Maze)), Box::new(generators)),
                "a maze (its glyphs and `objects:`), or a generator drawn per episode: `door_key(8)`, `key_corridor(3, 1)`, `taxi()`, `sokoban(7, 7, 2)`",
            ),
            p(
                "motion",
                choice(vec![
                    v(
                        "egocentric",
                        "MiniGrid's: left, right, forward, pickup, drop, toggle, done, on the tile in front",
                        vec![],
                    ),
                    v(
                        "compass",
                        "up, down, left, right (turning too), pickup, drop, toggle; Taxi's pickup and drop on the taxi's tile",
                        vec![],
                    ),
                ]),
                D::Word("egocentric"),
                "how the agent moves",
            ),
            p(
                "observation",
                choice(vec![
                    v(
                        "symbolic",
                        "a flat vector: position, direction, inventory, goal, then per key, ball, door and box slot (present, x, y, state, colour), and Taxi's passenger",
                        vec![],
                    ),
                    v(
                        "egocentric_view",
                        "MiniGrid's partial view: size × size × 3 (type, colour, state), walls hiding what is behind",
                        vec![p("size", int(3, 15), D::Int(7), "odd side of the view")],
                    ),
                    v(
                        "pixels",
                        "an RGB image of the whole world, values in [0, 1], width × height × 3: each tile its contents' colour, the agent a red triangle pointing its way (white while Taxi's passenger rides), a waiting passenger a yellow square on its depot",
                        vec![
                            p("width", int(8, 512), D::Int(64), "pixels across"),
                            p("height", int(8, 512), D::Int(64), "pixels down"),
                        ],
                    ),
                ]),
                D::Word("symbolic"),
                "what the agent sees",
            ),
            optional(
                "max_steps",
                positive_int(),
                "episode length (`timeout`); the generator's MiniGrid default when not given, 100 for a maze",
            ),
            p(
                "goal",
                choice(vec![
                    v(
                        "position",
                        "the task's tile as (x, y) in [0, 1], its centre; reached on that tile",
                        vec![],
                    ),
                    v(
                        "observation",
                        "an observation of the `observation:` kind (so a subgoal can be an image): the goal is that observation of the task's goal state, the current state changed by the fewest changes that do the task (the agent on the goal tile; the ball in its hands; the taxi on the destination with the passenger set down; a box on every target), and `achieved` is the observation itself; reached when they are equal; `set_goal` takes any such vector (HER, planners)",
                        vec![],
                    ),
                ]),
                D::Word("position"),
                "what goals and `achieved` are, for goal-conditioned agents",
            ),
        ],
    );
    s.events = vec![
        event_on("reach", &["goal"], "`reach goal`: the task is done (goal reached, ball picked up, passenger delivered, every box on a target); the episode ends"),
        event_on("hit", &["wall"], "`hit wall`: a move blocked by a wall, a shut door, or an unpushable box"),
        event("timeout", "the episode reached `max_steps`"),
        event_on("pickup", &["key", "ball", "passenger"], "an object picked up (Taxi: the passenger boarded)"),
        event_on("drop", &["key", "ball"], "the carried object put down"),
        event_on("dropoff", &["passenger"], "the passenger set down at a depot"),
        event_on("open", &["door"], "a door opened (a locked one with its key)"),
        event_on("close", &["door"], "an open door closed"),
        event_on("push", &["box"], "a box pushed one tile"),
        event_on("place", &["box"], "a box pushed onto a target"),
        event_on("unplace", &["box"], "a box pushed off a target"),
        event("lava", "the agent stepped onto lava; the episode ends"),
        event("invalid", "an action that changed nothing (pickup facing a wall, toggle of a locked door without its key, `done`)"),
    ];
    s.signals = vec![
        signal(
            "carrying",
            "MiniGrid's type number of the carried object (5 key, 6 ball), 0 for none",
        ),
        signal("boxes_on_target", "boxes standing on targets"),
        signal("boxes", "boxes in the world"),
        signal("in_taxi", "1 while the passenger rides, else 0"),
        signal(
            "goal_distance",
            "straight-line distance in tiles from the agent to the task's tile",
        ),
        signal("step", "steps taken in this episode"),
        signal("max_steps", "the episode length"),
    ];
    debug_assert!(s.signals.iter().map(|x| x.name).eq(GRID_WORLD_SIGNALS));
    s
}

fn build(spec: &Spec, p: Params<'_>, worlds: &mut crate::world::Worlds) -> Result<Box<dyn GoalEnv + Send>, BuildError> {
    let source = match p.get("world")? {
        Value::Ref(id) => {
            let maze = spec
                .mazes
                .get(id)
                .ok_or_else(|| p.fault(format!("unknown maze `{id}`")))?;
            let world = worlds.maze(spec, id)?;
            let layout = Layout::from_maze(maze, &world);
            if layout.start.is_empty() && layout.empty_tiles().is_empty() {
                return Err(p.fault(format!("maze `{id}` has no free tile to start on")));
            }
            Source::Fixed(Arc::new(layout))
        }
        Value::Call(c) => {
            let q = p.of(c);
            let size = |k: &str| q.uint(k).map(|n| n as usize);
            Source::Generated(match c.name.as_str() {
                "door_key" => Generator::DoorKey { size: size("size")? },
                "key_corridor" => Generator::KeyCorridor {
                    room: size("s")?,
                    rows: size("r")?,
                },
                "taxi" => Generator::Taxi,
                "sokoban" => Generator::Sokoban {
                    width: size("width")?,
                    height: size("height")?,
                    boxes: size("boxes")?,
                },
                other => return Err(p.fault(format!("unknown generator `{other}`"))),
            })
        }
        Value::Word(w) if w == "taxi" => Source::Generated(Generator::Taxi),
        _ => return Err(p.fault("`world` is neither a maze nor a generator")),
    };
    if let Source::Generated(Generator::Sokoban { width, height, boxes }) = source {
        if boxes + 2 > (width - 2) * (height - 2) {
            return Err(p.fault(format!(
                "a {width} × {height} Sokoban level has no room for {boxes} boxes and the player"
            )));
        }
    }
    let motion = match p
        .word("motion")
        .or_else(|_| p.call("motion").map(|c| c.name.as_str()))?
    {
        "egocentric" => Motion::Egocentric,
        "compass" => Motion::Compass,
        other => return Err(p.fault(format!("unknown motion `{other}`"))),
    };
    let observation = Observation::read(&p)?;
    let max_steps = if p.has("max_steps") {
        Some(p.uint("max_steps")?)
    } else {
        None
    };
    let goal = match p.word("goal").or_else(|_| p.call("goal").map(|c| c.name.as_str()))? {
        "position" => GoalKind::Position,
        "observation" => GoalKind::Observation,
        other => return Err(p.fault(format!("unknown goal `{other}`"))),
    };
    if let (GoalKind::Observation, Source::Fixed(l)) = (goal, &source) {
        let targets = l.target.iter().filter(|&&t| t).count();
        let boxes = l.counts()[3];
        if l.task == Task::Solve && targets != boxes {
            return Err(p.fault(format!(
                "`goal: observation` on a Sokoban level needs a target per box and no more: this one has {boxes} boxes and {targets} targets, so its solved state is not one state"
            )));
        }
    }
    Ok(Box::new(
        GridWorld::new(source, motion, observation, max_steps).with_goal(goal),
    ))
}
