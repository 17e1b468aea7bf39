//! `corridor(length)`: the smallest goal-reaching task, a chain of cells
//! walked left or right towards a goal cell. A sanity check for learners
//! and reward rules (a chain MDP), and the measure of what a new env kind
//! costs: this file and one line in the registry's `ENVS`.

use rand::Rng as _;

use super::params::{max_steps, maze_events};
use super::{
    maze_event, maze_step_end, Action, ActionSpace, EnvDescriptor, Events, GoalEnv, Positions, Rng, StepOut,
    MAZE_EVENTS, MAZE_SIGNALS,
};
use crate::signature::params::{component, int, required};
use crate::signature::{Family, Signature};
use crate::spec::{BuildError, Params, Spec};
use crate::world::Worlds;

pub static CORRIDOR: EnvDescriptor = EnvDescriptor {
    signature,
    discrete: |_| Some(true),
    positions: Positions::None,
    build,
    maze: super::params::no_maze,
    targets: false,
    trajectories: false,
};

fn signature() -> Signature {
    let mut corridor = component(
        "corridor",
        Family::Env,
        "a chain of cells walked left or right to a goal cell (a chain MDP)",
        vec![required("length", int(2, 1 << 20), "cells in the chain"), max_steps(50)],
    );
    corridor.events = maze_events();
    corridor.signals = super::params::maze_signals(
        "cells between the agent and the goal",
        "the same as `goal_distance`: a chain has one path",
    );
    corridor
}

fn build(_: &Spec, p: Params<'_>, _: &mut Worlds) -> Result<Box<dyn GoalEnv + Send>, BuildError> {
    let length = p.uint("length")?;
    if length < 2 {
        return Err(p.fault(format!("a corridor of {length} cell has no goal apart from its start")));
    }
    Ok(Box::new(Corridor::new(length, p.uint("max_steps")?)))
}

/// The corridor: cells `0..length`, a start and a distinct goal drawn per
/// episode. Observations, goals and P(s) are the cell index.
#[derive(Clone, Debug)]
pub struct Corridor {
    length: u32,
    max_steps: u32,
    cell: u32,
    goal: u32,
    steps: u32,
}

impl Corridor {
    pub fn new(length: u32, max_steps: u32) -> Corridor {
        Corridor {
            length: length.max(2),
            max_steps,
            cell: 0,
            goal: 1,
            steps: 0,
        }
    }
}

impl GoalEnv for Corridor {
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(2)
    }

    fn action_names(&self) -> Vec<(usize, &'static str)> {
        vec![(0, "left"), (1, "right")]
    }

    fn observation_dim(&self) -> usize {
        1
    }

    fn goal_dim(&self) -> usize {
        1
    }

    fn reset(&mut self, rng: &mut Rng) {
        self.cell = rng.random_range(0..self.length);
        // a goal apart from the start: one of the other length - 1 cells
        let other = rng.random_range(0..self.length - 1);
        self.goal = if other >= self.cell { other + 1 } else { other };
        self.steps = 0;
    }

    fn step(&mut self, action: Action<'_>, _: &mut Rng) -> StepOut {
        let mut events = Events::NONE;
        match action {
            Action::Discrete(0) if self.cell > 0 => self.cell -= 1,
            Action::Discrete(1) if self.cell + 1 < self.length => self.cell += 1,
            _ => events = events.with(maze_event::HIT_WALL),
        }
        self.steps += 1;
        maze_step_end(events, self.cell == self.goal, self.steps, self.max_steps)
    }

    fn observe(&self, out: &mut [f64]) {
        out[0] = f64::from(self.cell);
    }

    fn goal(&self, out: &mut [f64]) {
        out[0] = f64::from(self.goal);
    }

    fn achieved(&self, out: &mut [f64]) {
        self.observe(out);
    }

    fn set_goal(&mut self, goal: &[f64]) {
        let last = f64::from(self.length - 1);
        self.goal = goal.first().map_or(0.0, |g| g.round().clamp(0.0, last)) as u32;
    }

    fn reach_threshold(&self) -> f64 {
        0.5
    }

    fn goal_is_free(&self, goal: &[f64]) -> bool {
        goal.first()
            .is_some_and(|g| g.is_finite() && (0.0..=f64::from(self.length - 1)).contains(g))
    }

    fn event_names(&self) -> &'static [&'static str] {
        &MAZE_EVENTS
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &MAZE_SIGNALS
    }

    fn signal(&self, index: usize) -> f64 {
        match index {
            // a chain: the path is the straight line
            0 | 1 => f64::from(self.cell.abs_diff(self.goal)),
            _ => f64::from(self.steps),
        }
    }

    fn steps(&self) -> u32 {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::check::{check_source, MemoryLoader};

    #[test]
    fn walls_goals_and_timeouts() {
        let mut env = Corridor::new(3, 4);
        let mut rng = Rng::seed_from_u64(0);
        for _ in 0..50 {
            env.reset(&mut rng);
            assert!(env.cell < 3 && env.goal < 3 && env.cell != env.goal);
        }
        env.cell = 0;
        env.goal = 2;
        env.steps = 0;
        let left = env.step(Action::Discrete(0), &mut rng);
        assert!(left.events.has(maze_event::HIT_WALL) && env.cell == 0);
        assert!(!env
            .step(Action::Discrete(1), &mut rng)
            .events
            .has(maze_event::REACH_GOAL));
        let there = env.step(Action::Discrete(1), &mut rng);
        assert!(there.events.has(maze_event::REACH_GOAL) && !there.truncated);
        let last = env.step(Action::Discrete(1), &mut rng);
        assert!(last.events.has(maze_event::HIT_WALL) && last.truncated);
    }

    #[test]
    fn a_script_checks_builds_and_runs_it() {
        let script = "env c = corridor(6) {\n  max_steps: 20\n}\n\
                      agent walker {\n  policy: random\n}\n\
                      experiment walk {\n  env: c\n  agents: [walker]\n  seeds: [0]\n  budget: 400 steps\n}\n";
        let checked = check_source("c.reach", script, &MemoryLoader::default());
        assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
        let spec = checked.spec.expect("the script checks");
        let env = crate::build::env(&spec, "c", &mut Worlds::default()).expect("builds");
        assert_eq!(env.action_space(), ActionSpace::Discrete(2));
        let opts = crate::run::RunOptions::new(".");
        let report = crate::run::run(&spec, "walk", &opts).expect("runs");
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        let episodes = &report.jobs[0].episodes;
        // a random walk on six cells reaches its goal within 20 steps often
        let reached = episodes.iter().filter(|e| e.reached).count();
        assert!(reached * 2 > episodes.len(), "{reached} of {}", episodes.len());

        // one cell has no goal apart from the start: the checker says so,
        // and a hand-edited spec is refused when built
        let short = check_source("c.reach", "env c = corridor(1)\n", &MemoryLoader::default());
        assert!(short.spec.is_none() && short.diagnostics[0].message.contains("out of range"));
        let mut edited = spec.clone();
        let c = edited.envs.get_mut("c").expect("env c");
        c.kind.params.insert("length".into(), crate::spec::Value::Int(1));
        let fault = crate::build::env(&edited, "c", &mut Worlds::default())
            .err()
            .expect("refused");
        assert!(fault.to_string().contains("corridor of 1 cell"), "{fault}");
    }
}
