//! The types an env shares with the learners and the reward rules that
//! drive it: its action space, an action, and the set of events of a step.
//! A leaf, so that `learn`, `plan` and `reward` need not know `env`.

/// A set of events, one bit per entry of `GoalEnv::event_names` (of `crate::env`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Events(pub u32);

impl Events {
    pub const NONE: Events = Events(0);

    #[inline]
    pub fn with(self, bit: u32) -> Events {
        Events(self.0 | (1 << bit))
    }

    #[inline]
    pub fn has(self, bit: u32) -> bool {
        self.0 & (1 << bit) != 0
    }
}

/// The action space of an environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionSpace {
    Discrete(usize),
    /// A box `[-1, 1]^n`.
    Continuous(usize),
}

/// An action for `GoalEnv::step` (of `crate::env`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action<'a> {
    Discrete(usize),
    Continuous(&'a [f64]),
}
