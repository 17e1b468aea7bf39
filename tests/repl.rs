//! The REPL: transcripts of the backend (insta snapshots) with assertions
//! on what they show, the real binary driven through tmux, and
//! `docs/repl.md`, regenerated from `docs/repl-session.txt` so it cannot go
//! stale (`REACH_BLESS=1 cargo test --test repl` rewrites it).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use reach::repl::{transcript, Config, Reply, Session};

/// A fresh directory for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("repl").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

fn session(dir: &Path) -> Session {
    Session::new(Config {
        base_dir: dir.to_path_buf(),
        ..Config::default()
    })
}

/// Evaluate and require success.
fn ok(s: &mut Session, input: &str) -> String {
    let r = s.eval(input);
    assert!(!r.failed, "`{input}` failed:\n{}", r.text);
    r.text
}

/// Evaluate and require failure.
fn fails(s: &mut Session, input: &str) -> String {
    let r = s.eval(input);
    assert!(r.failed, "`{input}` should fail:\n{}", r.text);
    r.text
}

const TINY: &str = r#"maze tiny {
  map: """
    ######
    #S.#.#
    #....#
    #..#G#
    ######
  """
}"#;

const ENV: &str = "env e = grid_maze(tiny) { start: from_map, goals: uniform_free, max_steps: 20 }";

/// The `position` line of `:state`.
fn position(state: &str) -> &str {
    state
        .lines()
        .find_map(|l| l.trim().strip_prefix("position"))
        .map(str::trim)
        .expect("a position line")
}

#[test]
fn a_maze_is_defined_rendered_and_stepped_into_a_wall() {
    let dir = scratch("maze");
    let mut s = session(&dir);
    let script = format!(
        "{TINY}\n:render tiny\n{ENV}\n:env e\n:step up\n:state\n:step right down*2\n:state\n:reset 3\n:reset 3\n"
    );
    let (text, all_ok) = transcript(&mut s, &script);
    assert!(all_ok, "{text}");
    insta::assert_snapshot!("maze_render_step", text);

    // the same, asserted directly
    let mut s = session(&dir);
    ok(&mut s, TINY);
    let render = ok(&mut s, ":render tiny");
    assert!(render.contains("#S.#.#\n#....#\n#..#G#\n"), "{render}");
    ok(&mut s, ENV);
    let opened = ok(&mut s, ":env e");
    assert_eq!(position(&opened), "(1, 1)");
    let wall = ok(&mut s, ":step up");
    assert!(wall.contains("[hit wall]") && wall.contains("(did not move)"), "{wall}");
    let state = ok(&mut s, ":state");
    assert_eq!(position(&state), "(1, 1)", "a wall is never crossed");
    assert!(state.contains("events    hit wall"), "{state}");
    assert!(state.contains("reward    -1 so far"), "{state}");
    assert!(state.contains("#@.#"), "the agent is drawn:\n{state}");
    let moved = ok(&mut s, ":step right down");
    assert!(!moved.contains("[hit wall]"), "{moved}");
    assert_eq!(position(&ok(&mut s, ":state")), "(2, 2)");
    // one seed fixes the episode
    let a = ok(&mut s, ":reset 3");
    let b = ok(&mut s, ":reset 3");
    assert_eq!(a, b);
    assert!(a.contains("seed 3, step 0"), "{a}");
    // and the seed matters: the goals of seeds 0..8 are not all one tile
    let goals: std::collections::BTreeSet<String> = (0..8)
        .map(|seed| {
            let state = ok(&mut s, &format!(":reset {seed}"));
            state
                .lines()
                .find(|l| l.trim().starts_with("goal"))
                .unwrap_or("")
                .to_string()
        })
        .collect();
    assert!(goals.len() > 1, "{goals:?}");
}

const FLAT: &str = "agent flat { policy: dqn(hidden: [16], batch: 8, buffer: 1000, her: future(2)) }";

#[test]
fn a_tiny_agent_trains_deterministically_and_round_trips_a_checkpoint() {
    let dir = scratch("train");
    let mut s = session(&dir);
    let script = format!(
        "{TINY}\n{ENV}\n{FLAT}\n:train flat in e for 400 steps\n:train flat in e for 400 steps\n\
         :train flat in e for 3 episodes seed 5\n:save flat flat.ckpt\n:load-agent flat flat.ckpt\n"
    );
    let (text, all_ok) = transcript(&mut s, &script);
    assert!(all_ok, "{text}");
    insta::assert_snapshot!("train_save_load", text);

    let mut s = session(&dir);
    ok(&mut s, TINY);
    ok(&mut s, ENV);
    ok(&mut s, FLAT);
    let first = ok(&mut s, ":train flat in e for 400 steps");
    assert!(
        first.starts_with("trained `flat` in `e` (seed 0): 400 steps"),
        "{first}"
    );
    assert_eq!(
        first,
        ok(&mut s, ":train flat in e for 400 steps"),
        "same seed, same numbers"
    );
    let other = ok(&mut s, ":train flat in e for 400 steps seed 1");
    assert_ne!(first, other, "another seed, other episodes");
    let episodes = ok(&mut s, ":train flat in e for 3 episodes");
    assert!(episodes.contains(", 3 episodes ("), "{episodes}");
    let steps: u64 = episodes
        .split(": ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("a step count");
    ok(&mut s, ":save flat flat.ckpt");
    assert!(dir.join("flat.ckpt.safetensors").is_file() && dir.join("flat.ckpt.ron").is_file());
    std::fs::create_dir_all(dir.join("ckpts")).unwrap();
    let text = fails(&mut s, ":save flat ckpts");
    assert!(
        text.contains("error[E1102]: `ckpts` is a directory")
            && text.contains("help: name the checkpoint file, e.g. `ckpts/flat.safetensors`"),
        "{text}"
    );
    assert!(
        !dir.join("ckpts.safetensors").exists(),
        "nothing is written beside the directory"
    );
    // a fresh session builds the learner for the env and loads the weights
    let mut fresh = session(&dir);
    ok(&mut fresh, TINY);
    ok(&mut fresh, ENV);
    ok(&mut fresh, FLAT);
    let loaded = ok(&mut fresh, ":load-agent flat flat.ckpt in e");
    assert!(
        loaded.contains(&format!("(dqn, saved after {steps} steps)")),
        "{loaded}"
    );
    // a checkpoint of another shape is refused
    ok(
        &mut fresh,
        "agent wide { policy: dqn(hidden: [32], batch: 8, buffer: 1000) }",
    );
    let refused = fails(&mut fresh, ":load-agent wide flat.ckpt in e");
    assert!(refused.contains("shape"), "{refused}");
}

#[test]
fn a_planner_agent_plans_around_the_walls_of_four_rooms() {
    let dir = scratch("plan");
    let mut s = session(&dir);
    let script = r#"use std::mazes::{four_rooms}
env rooms = grid_maze(four_rooms) { start: from_map, goals: uniform_free, max_steps: 100 }
env field = playground(40, 40) { motion: grid, max_steps: 70 }
agent rgl {
  policy: dqn(hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 1e-3, buffer: 100_000, batch: 100,
              updates_per_step: 2, her: future(4), relabel: rgl_ratio)
  pretrain: 100 episodes in field
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0, reach_steps: 50, explore_steps: 90,
               explore_range: 5, explore_patience: 8, explore_around: last_goal)
}
:train rgl in rooms for 20000 steps
:graph rgl
:plan rgl from (2, 2) to (38, 2)
"#;
    let (text, all_ok) = transcript(&mut s, script);
    assert!(all_ok, "{text}");
    insta::assert_snapshot!("plan_four_rooms", text);

    let plan = ok(&mut s, ":plan rgl from (2, 2) to (38, 38)");
    let maze = reach::check::check_source(
        "m.reach",
        "use std::mazes::{four_rooms}",
        &reach::check::MemoryLoader::new(),
    )
    .spec
    .and_then(|spec| spec.mazes.get("std::mazes::four_rooms").cloned())
    .expect("four_rooms");
    let reach::spec::Layout::Blocks { rows } = &maze.layout else {
        panic!("four_rooms is a block maze");
    };
    // "  1 (3, 2)": the waypoints in order
    let waypoints: Vec<(usize, usize)> = plan
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("  ")?;
            let (_, p) = rest.split_once(' ')?;
            let (x, y) = p.strip_prefix('(')?.strip_suffix(')')?.split_once(", ")?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect();
    assert!(waypoints.len() >= 3, "a plan across the rooms:\n{plan}");
    let near = |a: (usize, usize), b: (usize, usize), d: f64| {
        let (dx, dy) = (a.0 as f64 - b.0 as f64, a.1 as f64 - b.1 as f64);
        (dx * dx + dy * dy).sqrt() <= d
    };
    assert!(near(waypoints[0], (2, 2), 3.0), "starts at from:\n{plan}");
    assert!(
        near(*waypoints.last().expect("waypoints"), (38, 38), 4.0),
        "ends near to:\n{plan}"
    );
    for (x, y) in &waypoints {
        assert_eq!(
            rows[*y].as_bytes()[*x],
            b'.',
            "waypoint ({x}, {y}) is on a wall:\n{plan}"
        );
    }
    assert!(plan.contains('@') && plan.contains('*'), "{plan}");
    // the picture
    ok(&mut s, ":plan rgl from (2, 2) to (38, 38) -o plan.png");
    assert!(std::fs::metadata(dir.join("plan.png")).expect("plan.png").len() > 1000);
    let graph = ok(&mut s, ":graph rgl");
    let nodes: usize = graph
        .split(": ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("a node count");
    assert!(nodes > 10, "{graph}");
    // the next tile is within reach: no waypoint is needed, and the reply says that is why
    let next = ok(&mut s, ":plan rgl from (2, 2) to (3, 2)");
    assert!(
        next.contains(": 0 waypoints\n  no waypoints: the goal is within reach of the start (distance "),
        "{next}"
    );
    assert!(
        next.contains("at most eta_edge = 0.2); the policy goes straight for it"),
        "{next}"
    );
}

#[test]
fn a_plan_without_waypoints_says_whether_the_goal_is_near_or_the_graph_has_nothing() {
    let dir = scratch("plan_direct");
    let mut s = session(&dir);
    ok(&mut s, TINY);
    ok(&mut s, ENV);
    // SoRB's nodes come from pretraining: with none its graph stays empty
    ok(
        &mut s,
        "agent sorb { policy: dqn(hidden: [8])  planner: sorb(nodes: 4, max_edge: 0.01) }",
    );
    ok(&mut s, ":train sorb in e for 40 steps");
    let far = ok(&mut s, ":plan sorb from (1, 1) to (4, 3)");
    assert!(
        far.contains(": 0 waypoints\n  no waypoints: the graph has no nodes"),
        "{far}"
    );
    assert!(!far.contains("within reach"), "{far}");
    let here = ok(&mut s, ":plan sorb from (1, 1) to (1, 1)");
    assert!(
        here.contains("no waypoints: the goal is within reach of the start (distance 0.000, at most max_edge = 0.01)"),
        "{here}"
    );
    assert!(!here.contains("no nodes") && !here.contains("no route"), "{here}");
}

#[test]
fn ten_different_errors_are_reported_and_the_session_recovers_after_each() {
    let dir = scratch("errors");
    std::fs::write(
        dir.join("more.reach"),
        "maze corridor {\n  map: \"\"\"\n    S..G\n  \"\"\"\n}\n",
    )
    .expect("write");
    // (input that fails, input that then succeeds)
    let steps: Vec<(&str, &str)> = vec![
        // 1. a syntax error, located in the input
        ("env e = grid_maze(tiny) { max_steps: }", ENV),
        // 2. an unknown name, with a suggestion
        ("env e2 = grid_maze(tinny)", "env e2 = grid_maze(tiny)"),
        // 3. a ragged map
        (
            "maze bad {\n  map: \"\"\"\n    ####\n    #S.\n    ####\n  \"\"\"\n}",
            ":render tiny",
        ),
        // 4. an unknown parameter
        ("agent b { policy: dqn(hiden: [8]) }", FLAT),
        // 5. constant arithmetic
        ("let rate = 1 / 0", "let rate = 1 / 4"),
        // 6. an unknown command
        (":rendr tiny", ":render tiny"),
        // 7. an unknown action
        (":step rigth", ":step right"),
        // 8. an unknown agent in :train
        (":train flta in e for 10 steps", ":train flat in e for 10 steps"),
        // 9. :plan on an agent without a planner
        (":plan flat from (1, 1) to (4, 3)", ":state"),
        // 10. a file that is not there
        (":load missing.reach", ":load more.reach"),
        // 11. a redefinition that breaks an env using it: refused, nothing changes
        ("maze tiny {\n  map: \"\"\"\n    ...\n  \"\"\"\n}", ":render tiny"),
        // 12. a type error in an expression
        (":type tiny + 1", ":type rate * 2"),
    ];
    let mut s = session(&dir);
    let mut text = String::new();
    let setup = |input: &str, s: &mut Session, text: &mut String| {
        let (t, all_ok) = transcript(s, input);
        assert!(all_ok, "{t}");
        text.push_str(&t);
    };
    setup(TINY, &mut s, &mut text);
    let mut seen = Vec::new();
    for (bad, good) in &steps {
        let (t, all_ok) = transcript(&mut s, bad);
        assert!(!all_ok, "`{bad}` should fail:\n{t}");
        assert!(t.contains("error"), "{t}");
        seen.push(t.clone());
        text.push_str(&t);
        let (t, all_ok) = transcript(&mut s, good);
        assert!(all_ok, "after `{bad}`, `{good}` should work:\n{t}");
        text.push_str(&t);
        if *good == ENV {
            let (t, all_ok) = transcript(&mut s, ":env e");
            assert!(all_ok, "{t}");
            text.push_str(&t);
        }
    }
    // every error is different
    for (k, a) in seen.iter().enumerate() {
        for b in &seen[k + 1..] {
            assert_ne!(a, b);
        }
    }
    // located diagnostics: the input, line and column, underlined, with a hint
    assert!(text.contains("┌─ <repl:"), "{text}");
    assert!(text.contains("did you mean `tiny`?"), "{text}");
    assert!(text.contains("did you mean `hidden`?"), "{text}");
    assert!(text.contains("did you mean `:render`?"), "{text}");
    assert!(text.contains("did you mean `right`?"), "{text}");
    assert!(text.contains("did you mean `flat`?"), "{text}");
    assert!(
        text.contains("depend on what was redefined; nothing was changed"),
        "{text}"
    );
    // the refused redefinition left the old maze in place
    assert!(ok(&mut s, ":render tiny").contains("#S.#.#"));
    insta::assert_snapshot!("errors_and_recovery", text);
}

#[test]
fn reload_keeps_what_did_not_change() {
    let dir = scratch("reload");
    let file = dir.join("world.reach");
    let world = format!("{TINY}\n{ENV}\n{FLAT}\n");
    std::fs::write(&file, &world).expect("write");
    let mut s = session(&dir);
    let loaded = ok(&mut s, ":load world.reach");
    assert!(
        loaded.contains("maze `tiny`") && loaded.contains("agent `flat`"),
        "{loaded}"
    );
    ok(&mut s, ":env e");
    ok(&mut s, ":train flat in e for 50 steps");
    assert_eq!(ok(&mut s, ":reload"), "no loaded file changed\n");
    // an unrelated item changes: the live env and the agent stay
    std::fs::write(&file, format!("{world}let unrelated = 3\n")).expect("write");
    let reloaded = ok(&mut s, ":reload");
    assert!(
        !reloaded.contains("dropped") && !reloaded.contains("closed"),
        "{reloaded}"
    );
    ok(&mut s, ":state");
    ok(&mut s, ":save flat kept.ckpt");
    // the env changes: both go
    std::fs::write(&file, world.replace("max_steps: 20", "max_steps: 30")).expect("write");
    let reloaded = ok(&mut s, ":reload");
    assert!(reloaded.contains("env `e` changed"), "{reloaded}");
    assert!(reloaded.contains("agent `flat` or its env changed"), "{reloaded}");
    fails(&mut s, ":state");
    fails(&mut s, ":save flat gone.ckpt");
    // a broken file is refused and the session keeps the last good version
    std::fs::write(&file, world.replace("dqn(", "dqm(")).expect("write");
    let refused = fails(&mut s, ":reload");
    assert!(refused.contains("world.reach:"), "located in the file:\n{refused}");
    assert!(ok(&mut s, ":show e").contains("Int(30)"));
}

#[test]
fn cancelling_stops_training_at_the_next_step_and_keeps_the_learner() {
    let dir = scratch("cancel");
    let mut s = session(&dir);
    ok(&mut s, TINY);
    ok(&mut s, ENV);
    ok(&mut s, FLAT);
    let flag = s.interrupt_flag();
    let canceller = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        flag.store(true, Ordering::Relaxed);
    });
    let started = Instant::now();
    let reply = s.eval(":train flat in e for 1_000_000_000 steps");
    canceller.join().expect("canceller");
    assert!(!reply.failed, "{}", reply.text);
    assert!(started.elapsed() < Duration::from_secs(10));
    assert!(reply.text.starts_with("cancelled after "), "{}", reply.text);
    let steps: u64 = reply.text["cancelled after ".len()..]
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .expect("a step count");
    assert!(steps > 0 && steps < 1_000_000_000);
    // the flag is cleared: the next command runs to its end
    ok(&mut s, ":save flat after_cancel.ckpt");
    let next = ok(&mut s, ":train flat in e for 100 steps");
    assert!(next.starts_with("trained `flat`"), "{next}");
}

#[test]
fn expressions_types_help_and_run() {
    let dir = scratch("misc");
    let mut s = session(&dir);
    let script = format!(
        "{TINY}\n{ENV}\n{FLAT}\nlet eta = 0.1\n2 * eta\n:type eta\n:type tiny\n:type 300 episodes\n:type 2 * 150 steps\n\
         dqn(hidden: [8])\n:show tiny\n:help train\n:help planner_nope\n\
         experiment quick {{\n  env: e\n  agents: [flat]\n  seeds: [0, 1]\n  budget: 200 steps\n  \
         every 100 steps: evaluate accuracy(goals: 5)\n}}\n:run quick for 100 steps\n:check\n:quit\n:state\n"
    );
    let (text, _) = transcript(&mut s, &script);
    assert!(text.contains("0.2 : number"), "{text}");
    assert!(text.contains(":type tiny\ntiny : maze (6 x 5 tiles)"), "{text}");
    assert!(text.contains("300 episodes : count of episodes"), "{text}");
    assert!(text.contains("2 * 150 steps : count of steps"), "{text}");
    assert!(
        text.contains("dqn(activation: relu, batch: 100,"),
        "defaults filled in:\n{text}"
    );
    assert!(text.contains("experiment `quick`: 2 jobs, 200 env steps"), "{text}");
    assert!(!text.contains(":state"), "`:quit` ends the transcript:\n{text}");
    insta::assert_snapshot!("expressions_help_run", text);
    let help = ok(&mut s, ":help");
    for needle in [
        ":train AGENT in ENV for N steps|episodes [seed S]",
        "grid_maze",
        "rgl",
        "dqn",
        "parameters: ",
        "items (",
        "  experiment ",
        "  box ",
    ] {
        assert!(help.contains(needle), "`{needle}` missing from :help:\n{help}");
    }
    // `:help NAME` of an item, a line or a value form is `reach help NAME`'s text
    let registry = reach::registry::Registry::get();
    for name in ["arena", "box", "diff_drive", "experiment", "rewards"] {
        let want = registry.describe(name).expect("described");
        assert_eq!(ok(&mut s, &format!(":help {name}")), want, ":help {name}");
    }
    // `env` is a command and an item: both are shown; `:help :env` is the command alone
    let env = ok(&mut s, ":help env");
    assert!(env.starts_with(":env ") && env.contains("env — item"), "{env}");
    assert!(!ok(&mut s, ":help :env").contains("env — item"));
    let r: Reply = s.eval(":quit");
    assert!(r.quit);
}

// ---------------------------------------------------------------- the binary

/// The tmux session of one test, killed when dropped.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn cmd(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs (install tmux to run this test)")
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(
            &self
                .cmd(&["capture-pane", "-p", "-J", "-S", "-200", "-t", "repl"])
                .stdout,
        )
        .into_owned()
    }

    fn send(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "repl"];
        args.extend_from_slice(keys);
        let out = self.cmd(&args);
        assert!(
            out.status.success(),
            "send-keys: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    fn type_line(&self, text: &str) {
        self.send(&["-l", text]);
        self.send(&["Enter"]);
    }

    /// Wait until the screen contains `needle` `times` times.
    fn wait_for(&self, needle: &str, times: usize) -> String {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let screen = self.screen();
            if screen.matches(needle).count() >= times {
                return screen;
            }
            assert!(
                Instant::now() < deadline,
                "timed out waiting for {needle:?}; the screen:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
    }
}

#[test]
fn the_real_binary_in_tmux_edits_completes_renders_cancels_and_quits() {
    let version = Command::new("tmux").arg("-V").output();
    assert!(
        version.as_ref().is_ok_and(|o| o.status.success()),
        "this test drives `reach repl` through tmux, which is not installed: {version:?}"
    );
    let dir = scratch("tmux");
    let history = dir.join("history");
    let tmux = Tmux {
        socket: format!("reach-repl-test-{}", std::process::id()),
    };
    let command = format!(
        "cd {} && REACH_HISTORY={} {} repl",
        dir.display(),
        history.display(),
        env!("CARGO_BIN_EXE_reach")
    );
    let out = tmux.cmd(&["new-session", "-d", "-s", "repl", "-x", "120", "-y", "50", &command]);
    assert!(out.status.success(), "tmux: {}", String::from_utf8_lossy(&out.stderr));
    tmux.wait_for("reach> ", 1);
    // a multi-line item: the editor continues while the brace and the text block are open
    for line in TINY.lines() {
        tmux.type_line(line);
    }
    let screen = tmux.wait_for("maze `tiny`: 6 x 5 tiles", 1);
    // every continued line has the continuation prompt, as docs/repl.md shows
    let typed: Vec<&str> = TINY.lines().collect();
    let mut shown = vec![format!("reach> {}", typed[0])];
    shown.extend(typed[1..].iter().map(|l| format!("  ...> {l}")));
    assert!(
        screen.contains(&format!("{}\nmaze `tiny`", shown.join("\n"))),
        "continued lines without `  ...> `:\n{screen}"
    );
    // Tab completes the command and the name
    tmux.send(&["-l", ":ren"]);
    tmux.send(&["Tab"]);
    tmux.send(&["-l", "ti"]);
    tmux.send(&["Tab"]);
    tmux.send(&["Enter"]);
    let screen = tmux.wait_for("maze `tiny`, 6 x 5 tiles:", 1);
    assert!(screen.contains("reach> :render tiny"), "completed:\n{screen}");
    assert!(screen.contains("#S.#.#\n#....#\n#..#G#"), "{screen}");
    // Ctrl-C drops an open input: the next line starts afresh
    tmux.type_line("maze half {");
    tmux.wait_for("reach> maze half {", 1);
    tmux.send(&["C-c"]);
    tmux.type_line(":type tiny");
    let screen = tmux.wait_for("tiny : maze (6 x 5 tiles)", 1);
    assert!(!screen.contains("maze `half`") && !screen.contains("error"), "{screen}");
    // Ctrl-D inside an input evaluates it as it stands, and the session goes on
    tmux.type_line("let k = (1,");
    // (the prompt of the line Ctrl-C dropped stays on the screen too)
    tmux.wait_for("  ...>", typed.len() + 1);
    tmux.send(&["C-d"]);
    tmux.wait_for("unclosed `(`", 1);
    // a long training, cancelled with Ctrl-C
    tmux.type_line(ENV);
    tmux.type_line(FLAT);
    tmux.wait_for("agent `flat`: dqn", 1);
    tmux.type_line(":train flat in e for 1_000_000_000 steps");
    std::thread::sleep(Duration::from_millis(1500));
    tmux.send(&["C-c"]);
    let screen = tmux.wait_for("cancelled after ", 1);
    assert!(screen.contains("`flat` keeps what it learnt so far"), "{screen}");
    // the progress bar stops where the job stopped, and says so
    let bar = screen
        .lines()
        .rev()
        .find(|l| l.contains("flat seed 0") && l.contains("/1000000000"))
        .unwrap_or_else(|| panic!("no progress bar:\n{screen}"));
    // (a bar as wide as the pane wraps, and `-J` joins the next line to it)
    let bar = bar.split("cancelled after").next().unwrap_or(bar);
    assert!(bar.trim_end().ends_with("cancelled"), "{bar}");
    assert!(
        !bar.contains("1000000000/1000000000"),
        "the bar jumped to its end: {bar}"
    );
    // the session goes on, then quits
    tmux.type_line(":save flat flat.ckpt");
    tmux.wait_for("saved `flat`", 1);
    tmux.type_line(":quit");
    let deadline = Instant::now() + Duration::from_secs(20);
    while tmux.cmd(&["has-session", "-t", "repl"]).status.success() {
        assert!(
            Instant::now() < deadline,
            "`:quit` did not end the REPL:\n{}",
            tmux.screen()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let saved = std::fs::read_to_string(&history).expect("history is saved");
    assert!(saved.contains(":train flat in e for 1_000_000_000 steps"), "{saved}");
    assert!(dir.join("flat.ckpt.safetensors").is_file());
}

// ---------------------------------------------------------------- the docs

#[test]
fn docs_repl_md_holds_the_transcript_of_docs_repl_session() {
    let out = Command::new(env!("CARGO_BIN_EXE_reach"))
        .args(["repl", "--script", "docs/repl-session.txt"])
        .output()
        .expect("reach runs");
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let transcript = String::from_utf8(out.stdout).expect("utf-8");
    let doc_path = Path::new("docs/repl.md");
    let doc = std::fs::read_to_string(doc_path).expect("docs/repl.md");
    let (begin, end) = ("<!-- transcript: begin -->\n", "<!-- transcript: end -->");
    let (head, rest) = doc
        .split_once(begin)
        .expect("docs/repl.md has a transcript: begin marker");
    let (_, tail) = rest.split_once(end).expect("docs/repl.md has a transcript: end marker");
    let fresh = format!("{head}{begin}```text\n{transcript}```\n{end}{tail}");
    if std::env::var_os("REACH_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(doc_path, &fresh).expect("write docs/repl.md");
    } else {
        assert!(
            doc == fresh,
            "docs/repl.md is stale: `REACH_BLESS=1 cargo test --test repl docs` regenerates it"
        );
    }
}

#[test]
fn steps_are_checked_against_the_env_and_a_road_needs_rewards() {
    let dir = scratch("actions");
    let mut s = session(&dir);
    ok(&mut s, "env field = playground(6, 6) { motion: point }");
    ok(&mut s, ":env field");
    for bad in ["(nan, 0)", "(1e400, 0)", "(5, 5)", "(1, 0, 0)"] {
        let text = fails(&mut s, &format!(":step {bad}"));
        assert!(text.contains("with both in [-1, 1]"), "{bad}: {text}");
    }
    let before = position(&ok(&mut s, ":state")).to_string();
    ok(&mut s, ":step (0.5, 0)");
    assert_ne!(position(&ok(&mut s, ":state")), before, "a move in range moves");

    ok(&mut s, "road city = grid(3, 3)");
    ok(&mut s, "env traffic = road_env(city) { max_steps: 50 }");
    ok(&mut s, "agent coin { policy: random }");
    let text = fails(&mut s, ":env city");
    assert!(text.contains("no env named `city`: `city` is a road"), "{text}");
    for (input, form) in [
        (":env traffic", "`:env traffic rewards R`"),
        (
            ":train coin in traffic for 10 steps",
            "`:train coin in traffic for 10 steps rewards R`",
        ),
    ] {
        let text = fails(&mut s, input);
        assert!(text.contains("`road_env`, which has no goal"), "{text}");
        assert!(text.contains(form) && text.contains("traffic_rules"), "{text}");
    }
    ok(&mut s, "use std::rewards::{traffic_rules}");
    ok(&mut s, ":env traffic rewards traffic_rules");
    let stay = ok(&mut s, ":step stay");
    assert!(stay.contains("[idle]") && stay.contains("(did not move)"), "{stay}");
    let text = fails(&mut s, ":step go");
    assert!(text.contains("`stay` (= 4) or an index from 0 to 4"), "{text}");
    ok(&mut s, ":train coin in traffic for 10 steps rewards traffic_rules");

    // a lidar_nav steps by its action words
    ok(&mut s, "arena room { size: (3.0, 3.0)  start: (1.0, 1.0) }");
    ok(&mut s, "env robot = lidar_nav(room) { actions: [forward, ccw] }");
    ok(&mut s, "use std::rewards::{turtle_shaping}");
    ok(&mut s, ":env robot rewards turtle_shaping");
    let text = ok(&mut s, ":step forward ccw");
    assert!(text.contains("forward  -> (1.08, 1)"), "{text}");
    let text = fails(&mut s, ":step stop");
    assert!(
        text.contains("its actions: `forward`, `ccw` or an index from 0 to 1"),
        "{text}"
    );
}

#[test]
fn json_diagnostics_are_one_object_a_line() {
    let mut s = Session::new(Config {
        json: true,
        ..Config::default()
    });
    let text = fails(&mut s, "env x = grid_maze(nosuch)");
    let line = text.lines().find(|l| l.starts_with('{')).expect("a JSON line");
    let v: serde_json::Value = serde_json::from_str(line).expect("valid JSON");
    assert_eq!(v["code"], "E0201", "{v}");
    assert_eq!((v["line"].as_u64(), v["column"].as_u64()), (Some(1), Some(19)), "{v}");
    assert_eq!(v["file"], "<repl:1>", "{v}");
}

#[test]
fn a_shortened_run_leaves_the_full_runs_results_alone() {
    let dir = scratch("short");
    let mut s = session(&dir);
    ok(&mut s, TINY);
    ok(&mut s, ENV);
    ok(&mut s, "agent coin { policy: random }");
    ok(
        &mut s,
        "experiment quick {\n  env: e\n  agents: [coin]\n  budget: 200 steps\n  \
         every 100 steps: evaluate accuracy(goals: 5)\n  output: \"out\"\n}",
    );
    let text = fails(&mut s, ":run quick for 500 steps");
    assert!(
        text.contains("runs for 200 steps; `for 500 steps` can only shorten it"),
        "{text}"
    );
    ok(&mut s, ":run quick");
    let full = std::fs::read(dir.join("out/metrics.csv")).expect("the full run's metrics");
    let text = ok(&mut s, ":run quick for 100 steps");
    assert!(text.contains("for-100-steps"), "{text}");
    let short = std::fs::read_to_string(dir.join("out/for-100-steps/metrics.csv")).expect("the short run's metrics");
    assert!(!short.contains(",200,accuracy,"), "{short}");
    assert_eq!(
        std::fs::read(dir.join("out/metrics.csv")).unwrap(),
        full,
        "the full run's results changed"
    );
}

#[test]
fn run_writes_a_loaded_experiments_output_next_to_its_file() {
    let dir = scratch("run_relative");
    std::fs::create_dir_all(dir.join("sub")).expect("sub");
    let script = format!(
        "{TINY}\n{ENV}\nagent coin {{ policy: random }}\n\
         experiment walk {{\n  env: e\n  agents: [coin]\n  budget: 50 steps\n  output: \"out\"\n}}\n"
    );
    std::fs::write(dir.join("sub/walk.reach"), script).expect("write");
    let mut s = session(&dir);
    ok(&mut s, ":load sub/walk.reach");
    let text = ok(&mut s, ":run walk");
    assert!(dir.join("sub/out/metrics.csv").is_file(), "{text}");
    assert!(!dir.join("out").exists(), "written relative to the session:\n{text}");
    // one typed at the prompt writes relative to the session's directory
    ok(
        &mut s,
        "experiment typed {\n  env: e\n  agents: [coin]\n  budget: 50 steps\n  output: \"typed\"\n}",
    );
    ok(&mut s, ":run typed");
    assert!(dir.join("typed/metrics.csv").is_file());
}

const ROOMS: &str = r#"maze rooms {
  map: """
    #######
    #S.#..#
    #.K#..#
    #..D.G#
    #######
  """
}
env doors = grid_world(rooms) { motion: compass }
env cab = grid_world(taxi()) { motion: compass }
env dk = grid_world(door_key(6))"#;

/// `:step` and `:state` on grid worlds show the objects changing: the key
/// picked up and carried, the locked door opened with it, the goal reached;
/// Taxi's passenger boarding; `:render` draws the live env as text and as
/// a picture.
#[test]
fn grid_worlds_show_their_objects_after_each_step() {
    let dir = scratch("grid_world");
    let mut s = session(&dir);
    let script = format!(
        "{ROOMS}\n:env doors\n:step down right pickup\n:step down right right toggle\n:step right*3\n\
         :env cab\n:step down down left left up up pickup\n:state\n:env dk\n:render\n"
    );
    let (text, all_ok) = transcript(&mut s, &script);
    assert!(all_ok, "{text}");
    insta::assert_snapshot!("grid_world_step", text);

    // the same, asserted directly
    let mut s = session(&dir);
    ok(&mut s, ROOMS);
    let opened = ok(&mut s, ":env doors");
    assert!(
        opened.contains("carrying nothing") && opened.contains("locked yellow door at (3, 3)"),
        "{opened}"
    );
    assert!(
        opened.contains("#.K#..#\n#..D.G#"),
        "the key and the door on the map:\n{opened}"
    );
    let picked = ok(&mut s, ":step down right pickup");
    assert!(
        picked.contains("[pickup key]") && picked.contains("carrying a yellow key"),
        "{picked}"
    );
    assert!(picked.contains("#..#..#\n#@.#..#"), "the key left the floor:\n{picked}");
    let opened = ok(&mut s, ":step down right right toggle");
    assert!(
        opened.contains("[open door]") && opened.contains("open yellow door at (3, 3)"),
        "{opened}"
    );
    assert!(
        opened.contains("#.@_.G#"),
        "the open door's glyph and the agent:\n{opened}"
    );
    let done = ok(&mut s, ":step right*3");
    assert!(done.contains("[reach goal]") && done.contains("episode over"), "{done}");
    ok(&mut s, ":env cab");
    let boarded = ok(&mut s, ":step down down left left up up pickup");
    assert!(boarded.contains("[pickup passenger]"), "{boarded}");
    assert!(boarded.contains("passenger in the taxi, to depot B"), "{boarded}");
    assert!(ok(&mut s, ":state").contains("|@ "), "the taxi on depot R");
    // egocentric: the agent's glyph says where it faces, and turning changes it
    ok(&mut s, ":env dk");
    let before = ok(&mut s, ":render");
    let after = ok(&mut s, ":step left");
    let glyph = |t: &str| {
        t.lines()
            .find_map(|l| l.chars().find(|c| "<>^v".contains(*c) && l.starts_with('#')))
    };
    let turn = |g: char| match g {
        '>' => '^',
        '^' => '<',
        '<' => 'v',
        _ => '>',
    };
    let g = glyph(&before).expect("the agent is drawn");
    assert_eq!(
        glyph(&after),
        Some(turn(g)),
        "left turns anticlockwise:\n{before}\n{after}"
    );
    // and to a picture, its objects in their colours
    let out = ok(&mut s, ":render -o live.png");
    assert!(out.starts_with("wrote `live.png`: env dk, seed 0, step 1"), "{out}");
    assert!(dir.join("live.png").is_file());
    let no_env = fails(&mut session(&dir), ":render");
    assert!(no_env.contains("no live env to render"), "{no_env}");
}

/// A pinball env: `:state` and `:render` show the table as text with the
/// ball, which moves as it is stepped; `:render -o` draws it to a picture.
#[test]
fn a_pinball_env_renders_its_ball_as_text_and_to_a_picture() {
    let dir = scratch("pinball");
    let mut s = session(&dir);
    ok(
        &mut s,
        "use std::tables::{pinball_box}\nuse std::rewards::{pinball}\nenv ball = pinball(pinball_box)",
    );
    let opened = ok(&mut s, ":env ball rewards pinball");
    let table = |t: &str| -> Vec<String> { t.lines().filter(|l| l.starts_with('|')).map(String::from).collect() };
    let ball = |t: &str| {
        table(t)
            .iter()
            .enumerate()
            .find_map(|(r, l)| l.chars().position(|c| c == 'o').map(|c| (c, r)))
    };
    assert_eq!(table(&opened).len(), 24, "{opened}");
    assert!(opened.contains('G') && opened.contains('#'), "{opened}");
    let before = ball(&opened).expect("the ball is drawn");
    let text = ok(&mut s, ":render");
    assert_eq!(ball(&text), Some(before), "{text}");
    ok(&mut s, ":step right*10");
    let after = ball(&ok(&mut s, ":render")).expect("the ball is drawn");
    assert!(
        after.0 > before.0,
        "pushed right, the ball moves right: {before:?} -> {after:?}"
    );
    let out = ok(&mut s, ":render -o ball.svg");
    assert!(out.contains("the ball at ("), "{out}");
    let svg = std::fs::read_to_string(dir.join("ball.svg")).expect("written");
    assert!(svg.contains("#1E88E5"), "the ball's colour");
}
