//! The objects of a maze world (issue 18): keys, doors, balls, boxes and
//! their targets, Taxi's depots and passenger, lava. A maze's `G` tiles are
//! its goals, as before. Plain serde data, in map coordinates.

use serde::{Deserialize, Serialize};

use super::Tile;

/// MiniGrid's colours, in the order of its `COLOR_TO_IDX`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Colour {
    Red,
    Green,
    Blue,
    Purple,
    Yellow,
    Grey,
}

impl Colour {
    pub const ALL: [Colour; 6] = [
        Colour::Red,
        Colour::Green,
        Colour::Blue,
        Colour::Purple,
        Colour::Yellow,
        Colour::Grey,
    ];
    pub const NAMES: [&'static str; 6] = ["red", "green", "blue", "purple", "yellow", "grey"];

    /// MiniGrid's `COLOR_TO_IDX`.
    pub fn index(self) -> u8 {
        self as u8
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    pub fn from_name(name: &str) -> Option<Colour> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::ALL[i])
    }

    /// MiniGrid's `COLORS` (RGB).
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Colour::Red => [255, 0, 0],
            Colour::Green => [0, 255, 0],
            Colour::Blue => [0, 0, 255],
            Colour::Purple => [112, 39, 195],
            Colour::Yellow => [255, 255, 0],
            Colour::Grey => [100, 100, 100],
        }
    }
}

/// A door's state, with MiniGrid's state numbers (open 0, closed 1, locked 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DoorState {
    Open,
    Closed,
    Locked,
}

impl DoorState {
    pub const NAMES: [&'static str; 3] = ["locked", "closed", "open"];

    pub fn from_name(name: &str) -> Option<DoorState> {
        match name {
            "locked" => Some(DoorState::Locked),
            "closed" => Some(DoorState::Closed),
            "open" => Some(DoorState::Open),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            DoorState::Open => "open",
            DoorState::Closed => "closed",
            DoorState::Locked => "locked",
        }
    }
}

/// What an object is.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectKind {
    /// Picked up and carried; opens the locked doors of its colour.
    Key { colour: Colour },
    /// In a wall line; `locked` opens only by toggling with the key of its colour.
    Door { colour: Colour, state: DoorState },
    /// Picked up and carried.
    Ball { colour: Colour },
    /// Pushed (Sokoban): one at a time, never into a wall or another box.
    Box,
    /// A floor mark a box can stand on.
    Target,
    /// A named Taxi stop, a floor mark.
    Depot { name: String },
    /// An episode end.
    Lava,
}

impl ObjectKind {
    /// The object's word in the language and in messages.
    pub fn word(&self) -> &'static str {
        match self {
            ObjectKind::Key { .. } => "key",
            ObjectKind::Door { .. } => "door",
            ObjectKind::Ball { .. } => "ball",
            ObjectKind::Box => "box",
            ObjectKind::Target => "target",
            ObjectKind::Depot { .. } => "depot",
            ObjectKind::Lava => "lava",
        }
    }

    /// Floor marks share their tile with one movable object (a box on a
    /// target, a passenger at a depot).
    pub fn is_floor_mark(&self) -> bool {
        matches!(self, ObjectKind::Target | ObjectKind::Depot { .. })
    }
}

/// An object on a tile, as the map draws it or an `objects:` entry gives it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    pub kind: ObjectKind,
    pub at: Tile,
}

/// Taxi's passenger: waiting at depot `from`, to be driven to depot `to`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Passenger {
    pub from: String,
    pub to: String,
}
