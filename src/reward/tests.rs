//! Unit tests of the compiler's internals: canonical event text, constant
//! folding and fused ops, and the errors a hand-edited spec gets. The
//! behaviour end to end (through the front end) is in `tests/reward.rs`.

use rand::SeedableRng;

use super::*;
use crate::check::{check_source, MemoryLoader};
use crate::env::{MAZE_EVENTS, MAZE_SIGNALS};
use crate::spec::{BinaryOp, Formula, Function, RewardRule};

/// A block of `std::rewards`, checked from the embedded stdlib text.
fn stdlib_rewards(block: &str) -> spec::Rewards {
    let Some((file, text)) = crate::stdlib::module("std::rewards") else {
        panic!("no std::rewards");
    };
    let checked = check_source(file, text, &MemoryLoader::new());
    match checked.spec.and_then(|mut spec| spec.rewards.remove(block)) {
        Some(r) => r,
        None => panic!("no std::rewards::{block}"),
    }
}

fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

const LIDAR_EVENTS: [&str; 3] = ["reach goal", "collide", "timeout"];

/// The signals of `lidar_nav`, in order.
const LIDAR: [&str; 5] = [
    "goal_distance",
    "goal_heading",
    "obstacle_distance",
    "obstacle_heading",
    "step",
];

// ------------------------------------------------------------------ vocabulary

#[test]
fn event_text_is_name_object_arg_at() {
    let e = |name: &str, object: Option<&str>, arg: Option<&str>, at: Option<&str>| {
        event_text(&EventSpec {
            name: name.into(),
            object: object.map(Into::into),
            arg: arg.map(Into::into),
            at: at.map(Into::into),
        })
    };
    assert_eq!(e("timeout", None, None, None), "timeout");
    assert_eq!(e("reach", Some("goal"), None, None), "reach goal");
    assert_eq!(e("stop", None, None, Some("red")), "stop at red");
    assert_eq!(e("run_red", None, Some("left"), None), "run_red(left)");
    assert_eq!(e("a", Some("b"), Some("c"), Some("d")), "a b(c) at d");
}

// ------------------------------------------------------------------ folding

#[test]
fn turtle_shaping_is_folded_to_a_short_program() {
    let program = match RewardProgram::compile(&stdlib_rewards("turtle_shaping"), &LIDAR_EVENTS, &LIDAR) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    // `2 * pi` and `-10` are folded; `200 * x`, `x + pi` and the like are
    // single ops. The rules' rewards are constants and take no ops.
    assert_eq!(program.op_count(), 21, "{:?}", program.ops);
    assert_eq!(program.stack.len(), 2);
}

// ------------------------------------------------------------------ compile errors

fn compile_error(rewards: &spec::Rewards, events: &[&str], signals: &[&str]) -> CompileError {
    match RewardProgram::compile(rewards, events, signals) {
        Ok(_) => panic!("compiled"),
        Err(e) => e,
    }
}

#[test]
fn unknown_events_and_signals_name_the_rule() {
    let turtle = stdlib_rewards("turtle_shaping");
    let error = compile_error(&turtle, &MAZE_EVENTS, &LIDAR);
    assert_eq!(
        error.part,
        Part::Rule {
            index: 0,
            event: "collide".into()
        }
    );
    assert_eq!(
        error.to_string(),
        "rule 1 (`on collide`): the env never emits `collide`; its events are `reach goal`, `hit wall`, `timeout`"
    );
    let error = compile_error(&turtle, &["collide", "reach goal"], &MAZE_SIGNALS);
    assert_eq!(
        error.to_string(),
        "`each step` formula 1: the env has no signal `goal_heading`; its signals are `goal_distance`, `path_distance`, `step`"
    );
    let traffic = stdlib_rewards("traffic_rules");
    let error = compile_error(&traffic, &["reach target", "stop at red", "leave road", "u_turn"], &[]);
    assert_eq!(
        error.to_string(),
        "rule 5 (`on run_red(right)`): the env never emits `run_red(right)`; its events are `reach target`, \
         `stop at red`, `leave road`, `u_turn`"
    );
}

fn rule(event: &str, reward: Formula, end: Option<f64>) -> RewardRule {
    RewardRule {
        event: EventSpec {
            name: event.into(),
            object: None,
            arg: None,
            at: None,
        },
        reward,
        end,
    }
}

fn each(formula: Formula) -> spec::Rewards {
    spec::Rewards {
        doc: None,
        each_step: vec![formula],
        rules: Vec::new(),
    }
}

#[test]
fn hand_edited_specs_are_errors_not_panics() {
    let n = |x: f64| Box::new(Formula::Number(x));
    let s = |name: &str| Formula::Signal(name.into());
    let problem = |rewards: &spec::Rewards| compile_error(rewards, &["e"], &["step"]).problem;

    assert_eq!(
        problem(&each(Formula::Not(n(1.0)))),
        Problem::WrongType {
            context: "`not`",
            expected: Type::Condition,
            found: Type::Number
        }
    );
    assert_eq!(
        problem(&each(Formula::Bool(true))),
        Problem::WrongType {
            context: "a reward",
            expected: Type::Number,
            found: Type::Condition
        }
    );
    assert_eq!(
        problem(&each(Formula::Binary(BinaryOp::And, n(1.0), n(0.0)))),
        Problem::WrongType {
            context: "`and`",
            expected: Type::Condition,
            found: Type::Number
        }
    );
    assert_eq!(
        problem(&each(Formula::Binary(
            BinaryOp::Eq,
            n(1.0),
            Box::new(Formula::Bool(true))
        ))),
        Problem::WrongType {
            context: "`==`",
            expected: Type::Number,
            found: Type::Condition
        }
    );
    assert_eq!(
        problem(&each(Formula::If(
            Box::new(Formula::Bool(true)),
            n(1.0),
            Box::new(Formula::Bool(false))
        ))),
        Problem::BranchTypes
    );
    assert_eq!(
        problem(&each(Formula::Call(Function::Abs, vec![]))),
        Problem::WrongArity {
            function: "abs",
            expected: 1,
            found: 0
        }
    );
    assert_eq!(
        problem(&each(Formula::Call(Function::Clip, vec![s("step"), s("step")]))),
        Problem::WrongArity {
            function: "clip",
            expected: 3,
            found: 2
        }
    );
    assert_eq!(
        problem(&each(Formula::Call(Function::Delta, vec![Formula::Number(1.0)]))),
        Problem::NotASignal { function: "delta" }
    );
    assert_eq!(
        problem(&each(Formula::Call(Function::Prev, vec![s("nope")]))),
        Problem::UnknownSignal {
            signal: "nope".into(),
            known: vec!["step".into()]
        }
    );
    for p in [1.5, -0.1, f64::NAN] {
        let rewards = spec::Rewards {
            doc: None,
            each_step: vec![],
            rules: vec![rule("e", Formula::Number(1.0), Some(p))],
        };
        let error = compile_error(&rewards, &["e"], &[]);
        assert!(matches!(error.problem, Problem::BadProbability(q) if q.to_bits() == p.to_bits()));
        assert!(
            error.to_string().starts_with("rule 1 (`on e`): end probability"),
            "{error}"
        );
    }
    let mut deep = Formula::Number(1.0);
    for _ in 0..1000 {
        deep = Formula::Neg(Box::new(deep));
    }
    assert_eq!(problem(&each(deep)), Problem::TooDeep);

    // Only 32 events fit in `Events`.
    let names: Vec<String> = (0..40).map(|i| format!("e{i}")).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let rewards = |event: &str| spec::Rewards {
        doc: None,
        each_step: vec![],
        rules: vec![rule(event, Formula::Number(1.0), None)],
    };
    assert_eq!(
        compile_error(&rewards("e35"), &names, &[]).problem,
        Problem::EventBeyondBits {
            event: "e35".into(),
            index: 35
        }
    );
    let mut program = match RewardProgram::compile(&rewards("e31"), &names, &[]) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(program.step(Events::NONE.with(31), &[], &mut rng(0)).reward, 1.0);
}

#[test]
fn no_rules_and_no_formulas_give_zero() {
    let rewards = spec::Rewards {
        doc: None,
        each_step: vec![],
        rules: vec![],
    };
    let mut program = match RewardProgram::compile(&rewards, &[], &[]) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(
        program.step(Events(u32::MAX), &[], &mut rng(0)),
        Outcome {
            reward: 0.0,
            end: false
        }
    );
}

#[test]
fn the_default_rewards_are_std_sparse() {
    // an experiment without `rewards:` runs `spec::Rewards::sparse()` under
    // the id `std::rewards::sparse`: the two must be the same rules
    let sparse = stdlib_rewards("sparse");
    assert_eq!(spec::Rewards { doc: None, ..sparse }, spec::Rewards::sparse());
    assert_eq!(spec::DEFAULT_REWARDS, "std::rewards::sparse");
}

// ------------------------------------------------------------------ by events alone

#[test]
fn outcomes_by_events_agree_with_steps_and_refuse_what_they_cannot_know() {
    let sparse = stdlib_rewards("sparse");
    let mut p = match RewardProgram::compile(&sparse, &MAZE_EVENTS, &MAZE_SIGNALS) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    assert!(!p.reads_signals() && !p.ends_by_chance());
    p.begin_episode(&[0.0; 3]);
    for bits in 0..8u32 {
        let stepped = p.step(Events(bits), &[1.0, 2.0, 3.0], &mut rng(0));
        assert_eq!(p.outcome_of_events(Events(bits)), Some(stepped), "events {bits:03b}");
        assert_eq!(p.reward_of_events(Events(bits)), Some(stepped.reward));
    }
    // reach goal alone: 0 and the end; hit wall alone: -1, no end
    assert_eq!(
        p.outcome_of_events(Events(1)).map(|o| (o.reward, o.end)),
        Some((0.0, true))
    );
    assert_eq!(
        p.outcome_of_events(Events(2)).map(|o| (o.reward, o.end)),
        Some((-1.0, false))
    );

    let shaped = stdlib_rewards("turtle_shaping");
    let q = match RewardProgram::compile(&shaped, &LIDAR_EVENTS, &LIDAR) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    assert!(q.reads_signals());
    assert_eq!(q.outcome_of_events(Events(0)), None);
    assert_eq!(q.reward_of_events(Events(0)), None);

    let traffic = stdlib_rewards("traffic_rules");
    let events = crate::env::ROAD_EVENTS;
    let signals = crate::env::ROAD_SIGNALS;
    let r = match RewardProgram::compile(&traffic, &events, &signals) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    assert!(r.ends_by_chance() && !r.reads_signals());
    assert_eq!(r.outcome_of_events(Events(0)), None, "an end by chance needs a draw");
    let u_turn = events.iter().position(|e| *e == "u_turn").map(|b| Events(1 << b));
    assert_eq!(u_turn.and_then(|e| r.reward_of_events(e)), Some(-2.0));
}
