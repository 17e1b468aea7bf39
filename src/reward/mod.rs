//! The reward rule engine: a checked `rewards` block compiled against one
//! environment's vocabulary, then run once per env step.
//!
//! [`RewardProgram::compile`] resolves every event rule to a bit of the env's
//! [`Events`] and every signal to an index of its signals, folds constants,
//! and lowers each formula to a short postfix program over a small `f64`
//! stack (see `eval.rs`). [`RewardProgram::step`] then allocates nothing.
//! This module never reads scripts, never talks to an env directly (the
//! caller passes events and signal values in) and never formats diagnostics:
//! a [`CompileError`] is plain data with a `Display`.
//!
//! # Event vocabulary
//!
//! An env names its events with [`GoalEnv::event_names`] and a rule's
//! [`EventSpec`] is matched against those strings by its canonical text,
//! [`event_text`]: the name, then ` object` if there is one, then `(arg)` if
//! there is one, then ` at X` if there is one. So the vocabulary strings are
//! exactly `"reach goal"`, `"hit wall"`, `"timeout"`, `"stop at red"`,
//! `"run_red(left)"`, …; a single space separates words, nothing else. Every
//! env must list its events this way (the registry's `EventSig`s expand to
//! the same strings).
//!
//! # Use
//!
//! Compile once per (rewards block, env) with the env's `event_names()` and
//! `signal_names()`; after each `reset`, read the env's signals and call
//! [`RewardProgram::begin_episode`]; after each `step`, read them again and
//! call [`RewardProgram::step`] with the step's events and the run's RNG. The
//! episode is over when the outcome says `end` or the env truncated it.
//!
//! # What a step does
//!
//! A rule *fires* when its event's bit is set in the step's [`Events`].
//!
//! - **Reward.** If at least one rule fired, the step's reward is the sum of
//!   the rewards of the rules that fired, in source order. Otherwise it is
//!   the sum of the `each step` formulas (0 if there are none). A firing rule
//!   therefore replaces the per-step formulas on that step, as every paper
//!   reach reproduces does: `sparse` gives −1 per step and 0 at the goal
//!   (hrl_dev's grid and point mazes), and `turtle_shaping` gives −200 on a
//!   collision instead of the heading term (ROBOTIS `setReward` overwrites
//!   `reward`). To add a penalty to the per-step term, write the sum in the
//!   rule (`on hit wall: -2` next to `each step: -1`).
//! - **End.** `end` ends the episode; `end with p P` ends it with
//!   probability P. The draws use the run's RNG and happen in a fixed order:
//!   rules in source order, one `f64` uniform on [0, 1) per rule that fired
//!   and has 0 < P < 1, the episode ending if the draw is below P. Rules with
//!   P = 0 or P = 1, rules that did not fire, and the `each step` formulas
//!   never draw, and a draw happens even when an earlier rule already ended
//!   the episode. So the number of draws depends only on which events fired,
//!   and a fixed seed gives a fixed stream.
//! - **State.** `prev(x)` is the value of signal `x` at the previous step, or
//!   at [`RewardProgram::begin_episode`] on an episode's first step;
//!   `delta(x)` is `prev(x) - x`. After evaluating, the step's signal values
//!   become the previous ones. Before the first `begin_episode` both read NaN.
//!
//! # Formula semantics
//!
//! Numbers are `f64`; conditions are 0 or 1 internally. Comparisons with a
//! NaN operand are false (`!=` is true), as IEEE says. `x % y` is the
//! Euclidean remainder (`f64::rem_euclid`: in [0, |y|), so Python's `%` for a
//! positive `y`). `frac(x)` is `x - floor(x)`; `clip(x, lo, hi)` is `lo` if
//! `x < lo`, else `hi` if `x > hi`, else `x`; `min` and `max` return NaN if
//! either operand is NaN; `atan2(y, x)` is `f64::atan2`. Division by zero and
//! the other IEEE corner cases give ±inf or NaN. A reward that is NaN or
//! infinite is returned as it is in [`Outcome`]: the runner must check
//! [`Outcome::is_finite`] (or call [`Outcome::finite`]) and stop the run with
//! an error naming the rewards block ([`NonFiniteReward`]) rather than feed
//! it to a learner.
//!
//! [`GoalEnv::event_names`]: crate::env::GoalEnv::event_names

mod compile;
mod eval;
#[cfg(test)]
mod tests;

use std::fmt;

use rand::Rng as _;

pub use compile::{CompileError, Part, Problem, Type, MAX_FORMULA_DEPTH};

use crate::rng::Rng;
use crate::space::Events;
use crate::spec::{self, EventSpec};
use eval::{Code, Op};

/// The canonical text of an event, the string an env's vocabulary must hold
/// for a rule on this event to fire: `name`, then ` object`, then `(arg)`,
/// then ` at X`, each only if present (`"reach goal"`, `"stop at red"`,
/// `"run_red(left)"`).
pub fn event_text(event: &EventSpec) -> String {
    let mut text = event.name.clone();
    if let Some(object) = &event.object {
        text.push(' ');
        text.push_str(object);
    }
    if let Some(arg) = &event.arg {
        text.push('(');
        text.push_str(arg);
        text.push(')');
    }
    if let Some(at) = &event.at {
        text.push_str(" at ");
        text.push_str(at);
    }
    text
}

/// What one step's rules decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// May be NaN or infinite; see [`Outcome::is_finite`].
    pub reward: f64,
    /// A rule ended the episode.
    pub end: bool,
}

impl Outcome {
    /// Whether the reward is a finite number. The runner treats a
    /// non-finite reward as a runtime error naming the rewards block.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.reward.is_finite()
    }

    /// The outcome if its reward is finite, else the error the runner
    /// reports, naming the rewards block `rewards` (its spec id).
    pub fn finite(self, rewards: &str) -> Result<Outcome, NonFiniteReward> {
        if self.is_finite() {
            Ok(self)
        } else {
            Err(NonFiniteReward {
                rewards: rewards.to_string(),
                reward: self.reward,
            })
        }
    }
}

/// A step's reward was NaN or infinite.
#[derive(Clone, Debug, PartialEq)]
pub struct NonFiniteReward {
    /// The id of the rewards block.
    pub rewards: String,
    pub reward: f64,
}

impl fmt::Display for NonFiniteReward {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "rewards `{}` gave a reward of {} (a formula divided by zero, took the square root of a negative \
             number, overflowed, or read a signal the env did not provide)",
            self.rewards, self.reward
        )
    }
}

impl std::error::Error for NonFiniteReward {}

/// How a rule ends the episode.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    Never,
    Always,
    /// With this probability, strictly between 0 and 1: one draw.
    Maybe(f64),
}

#[derive(Clone, Debug)]
struct Rule {
    bit: u32,
    reward: Code,
    end: End,
}

/// A rewards block compiled for one env vocabulary, with its per-episode
/// state. Clone it to run several envs in parallel: each clone has its own
/// previous signal values.
#[derive(Clone, Debug)]
pub struct RewardProgram {
    /// The `each step` formulas, summed into one.
    each_step: Code,
    rules: Vec<Rule>,
    /// The union of the rules' event bits.
    mask: u32,
    /// Every formula's ops; a [`Code::Ops`] is a range of it.
    ops: Vec<Op>,
    /// The evaluation stack, as deep as the deepest formula needs.
    stack: Vec<f64>,
    /// Signal values of this step and of the previous one, one per env signal.
    now: Vec<f64>,
    prev: Vec<f64>,
}

impl RewardProgram {
    /// Compile `rewards` for an env whose events are `event_names` (bit `i`
    /// of [`Events`] is `event_names[i]`; at most 32 are addressable) and
    /// whose signals are `signal_names`. A rule whose event is not in the
    /// vocabulary, a signal the env lacks, a formula that is badly typed or
    /// too deep, or an end probability outside [0, 1] is a [`CompileError`]
    /// (the checker rules these out for scripts; specs can be hand-edited).
    pub fn compile(
        rewards: &spec::Rewards,
        event_names: &[&str],
        signal_names: &[&str],
    ) -> Result<RewardProgram, CompileError> {
        compile::compile(rewards, event_names, signal_names)
    }

    /// Start an episode: `signals` (in [`crate::env::GoalEnv::signal_names`]
    /// order) become the previous values for the first step. Missing values
    /// read as NaN; extra ones are ignored.
    pub fn begin_episode(&mut self, signals: &[f64]) {
        load(&mut self.prev, signals);
    }

    /// Score one env step: `events` it reported and the signal values after
    /// it. See the module docs for the reward, the end decision and the RNG
    /// draws. Missing signal values read as NaN; extra ones are ignored.
    pub fn step(&mut self, events: Events, signals: &[f64], rng: &mut Rng) -> Outcome {
        load(&mut self.now, signals);
        let mut reward = 0.0;
        let mut end = false;
        let mut fired = false;
        if events.0 & self.mask != 0 {
            for rule in &self.rules {
                if !events.has(rule.bit) {
                    continue;
                }
                fired = true;
                reward += rule.reward.eval(&self.ops, &mut self.stack, &self.now, &self.prev);
                match rule.end {
                    End::Never => {}
                    End::Always => end = true,
                    // Branch-free: the draw is random, a branch would mispredict.
                    End::Maybe(p) => end |= rng.random::<f64>() < p,
                }
            }
        }
        if !fired {
            reward = self.each_step.eval(&self.ops, &mut self.stack, &self.now, &self.prev);
        }
        std::mem::swap(&mut self.now, &mut self.prev);
        Outcome { reward, end }
    }

    /// Whether any formula reads a signal (`x`, `prev(x)` or `delta(x)`).
    /// When none does, a step's reward depends on its events alone.
    pub fn reads_signals(&self) -> bool {
        self.ops
            .iter()
            .any(|op| matches!(op, Op::Signal(_) | Op::Prev(_) | Op::Delta(_)))
    }

    /// Whether a rule ends the episode with a probability strictly between
    /// 0 and 1 (`end with p P`), so that a step draws from the RNG.
    pub fn ends_by_chance(&self) -> bool {
        self.rules.iter().any(|r| matches!(r.end, End::Maybe(_)))
    }

    /// The outcome of a step with these `events`, for a program that reads
    /// no signals ([`RewardProgram::reads_signals`]) and ends nothing by
    /// chance ([`RewardProgram::ends_by_chance`]): what [`RewardProgram::step`]
    /// returns, without its state. `None` for any other program.
    pub fn outcome_of_events(&self, events: Events) -> Option<Outcome> {
        if self.reads_signals() || self.ends_by_chance() {
            return None;
        }
        let mut reward = 0.0;
        let mut end = false;
        let mut fired = false;
        let mut stack = self.stack.clone();
        for rule in self.rules.iter().filter(|r| events.has(r.bit)) {
            fired = true;
            reward += rule.reward.eval(&self.ops, &mut stack, &[], &[]);
            end |= rule.end == End::Always;
        }
        if !fired {
            reward = self.each_step.eval(&self.ops, &mut stack, &[], &[]);
        }
        Some(Outcome { reward, end })
    }

    /// The reward alone of a step with these `events`, for a program that
    /// reads no signals (`None` otherwise); rules that end the episode by
    /// chance give their reward whatever the draw, so none is made.
    pub fn reward_of_events(&self, events: Events) -> Option<f64> {
        if self.reads_signals() {
            return None;
        }
        let mut reward = 0.0;
        let mut fired = false;
        let mut stack = self.stack.clone();
        for rule in self.rules.iter().filter(|r| events.has(r.bit)) {
            fired = true;
            reward += rule.reward.eval(&self.ops, &mut stack, &[], &[]);
        }
        if !fired {
            reward = self.each_step.eval(&self.ops, &mut stack, &[], &[]);
        }
        Some(reward)
    }

    /// How many ops the compiled formulas hold in all (after constant
    /// folding); for tests and curiosity.
    pub fn op_count(&self) -> usize {
        self.ops.len()
    }
}

/// Copy `values` into `into`, NaN where `values` is too short.
#[inline]
fn load(into: &mut [f64], values: &[f64]) {
    let n = into.len().min(values.len());
    into[..n].copy_from_slice(&values[..n]);
    into[n..].fill(f64::NAN);
}
