//! The checker end to end: the shipped scripts check, specs round-trip,
//! imports resolve, and the CLI keeps its exit-code contract.

use std::path::Path;
use std::process::Command;

use reach::check::{check_path, check_source, DiskLoader, MemoryLoader};
use reach::spec::{Spec, Value};

fn reach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reach"))
}

fn scripts(dir: &str) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("directory exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "reach"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_experiment_and_stdlib_file_passes_reach_check() {
    let mut files = scripts("experiments");
    files.extend(scripts("stdlib"));
    assert!(
        files.len() >= 9,
        "expected the shipped experiments and stdlib, found {files:?}"
    );
    for file in files {
        let out = reach().arg("check").arg(&file).output().expect("reach runs");
        assert!(
            out.status.success(),
            "`reach check {}` failed:\n{}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "warnings for {}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn compiled_specs_round_trip_through_ron_and_json() {
    for file in scripts("experiments") {
        let checked = check_path(&file, &DiskLoader).expect("readable");
        let spec = checked.spec.unwrap_or_else(|| panic!("{} has errors", file.display()));
        let ron = spec.to_ron().expect("serialises");
        assert_eq!(
            Spec::from_ron(&ron).expect("parses back"),
            spec,
            "RON round trip of {}",
            file.display()
        );
        let json = spec.to_json().expect("serialises");
        let back: Spec = serde_json::from_str(&json).expect("JSON parses back");
        assert_eq!(back, spec, "JSON round trip of {}", file.display());
    }
}

#[test]
fn compile_prints_the_spec_and_exit_codes_follow_the_contract() {
    let ok = reach()
        .args(["compile", "experiments/four_rooms.reach"])
        .output()
        .expect("runs");
    assert_eq!(ok.status.code(), Some(0));
    let text = String::from_utf8(ok.stdout).expect("utf-8");
    let spec = Spec::from_ron(&text).expect("stdout is the RON spec");
    assert!(spec.experiments.contains_key("four_rooms_rgl"));

    let json = reach()
        .args(["compile", "--emit", "json", "experiments/four_rooms.reach"])
        .output()
        .expect("runs");
    let value: serde_json::Value = serde_json::from_slice(&json.stdout).expect("stdout is JSON");
    assert_eq!(value["version"], reach::spec::SPEC_VERSION);

    let dir = std::env::temp_dir().join(format!("reach-exit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.reach");
    std::fs::write(&bad, "agent a { policy: dqn(gama: 0.9) }\n").expect("write");
    let out = reach().arg("check").arg(&bad).output().expect("runs");
    assert_eq!(out.status.code(), Some(1), "script errors exit 1");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("error[E0206]: `dqn` has no parameter `gama`"),
        "{stderr}"
    );
    assert!(stderr.contains("did you mean `gamma`?"), "{stderr}");
    assert!(!stderr.contains('\u{1b}'), "no colour when stderr is not a terminal");

    let json = reach()
        .args(["check", "--message-format", "json"])
        .arg(&bad)
        .output()
        .expect("runs");
    let line = String::from_utf8_lossy(&json.stderr);
    let first: serde_json::Value = serde_json::from_str(line.lines().next().expect("one line")).expect("JSON line");
    assert_eq!(first["code"], "E0206");
    assert_eq!(first["line"], 1);
    assert_eq!(first["labels"][0]["column"], 23);

    let missing = reach().args(["check", "no/such/file.reach"]).output().expect("runs");
    assert_eq!(missing.status.code(), Some(2), "I/O errors exit 2");
    let usage = reach().args(["frobnicate"]).output().expect("runs");
    assert_eq!(usage.status.code(), Some(2), "usage errors exit 2");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_lists_the_registry_and_describes_one_component() {
    let all = reach().arg("help").output().expect("runs");
    let text = String::from_utf8_lossy(&all.stdout);
    for name in ["grid_maze", "point_maze", "dqn", "sac", "rgl", "sgm", "aco", "accuracy"] {
        assert!(text.contains(name), "`reach help` lists {name}:\n{text}");
    }
    let one = reach().args(["help", "rgl"]).output().expect("runs");
    let text = String::from_utf8_lossy(&one.stdout);
    assert!(text.contains("eta_node: a number in [0, 1] = 0.5"), "{text}");
    assert!(text.contains("reach_steps: an integer ≥ 1 = 50"), "{text}");
    let unknown = reach().args(["help", "rgll"]).output().expect("runs");
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("did you mean `rgl`?"));
}

/// `reach help NAME` of an item, line or value form: its fields (with
/// types and ranges), its lines and its example.
fn help_of(name: &str) -> String {
    let out = reach().args(["help", name]).output().expect("runs");
    assert!(
        out.status.success(),
        "`reach help {name}` failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn help_describes_items_lines_and_value_forms_with_an_example() {
    let arena = help_of("arena");
    for needle in [
        "arena — item",
        "size: a size `(width, height)` (required)",
        "robot: one of `diff_drive`",
        "lines: box, wall, cylinder",
        "example:",
        "box (4.0, 2.0) size (1.0, 3.0)",
    ] {
        assert!(
            arena.contains(needle),
            "`{needle}` missing from `reach help arena`:\n{arena}"
        );
    }
    let experiment = help_of("experiment");
    for field in [
        "env:",
        "rewards:",
        "agents:",
        "seeds:",
        "budget:",
        "output:",
        "lines: every, publish",
        "every 1_000 steps: evaluate",
    ] {
        assert!(
            experiment.contains(field),
            "`{field}` missing from `reach help experiment`:\n{experiment}"
        );
    }
    let rewards = help_of("rewards");
    assert!(rewards.contains("lines: each, on"), "{rewards}");
    // the box's centre convention
    let boxed = help_of("box");
    assert!(
        boxed.contains("(x, y) is the box's centre and (w, h) its whole width and height"),
        "{boxed}"
    );
    let robot = help_of("diff_drive");
    assert!(robot.contains("wheel_speed: a number > 0 = 0.4"), "{robot}");
    assert!(robot.contains("in: an arena's `robot:`"), "{robot}");
    for name in [
        "use", "let", "maze", "road", "env", "agent", "wall", "cylinder", "node", "edge", "each", "on", "pretrain",
        "every", "publish", "beams",
    ] {
        assert!(help_of(name).contains("example:"), "`reach help {name}` has no example");
    }
    // `reach help` lists the items and lines too
    let all = reach().arg("help").output().expect("runs");
    let all = String::from_utf8_lossy(&all.stdout);
    for needle in [
        "items (",
        "  experiment ",
        "lines inside items:",
        "  box ",
        "value forms:",
        "  diff_drive ",
    ] {
        assert!(all.contains(needle), "`{needle}` missing from `reach help`:\n{all}");
    }
    let unknown = reach().args(["help", "arenna"]).output().expect("runs");
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("did you mean `arena`?"));
}

/// Every example `reach help` shows checks with the real checker, without
/// a single diagnostic.
#[test]
fn every_help_example_checks_clean() {
    let registry = reach::registry::Registry::get();
    assert!(registry.syntax.entries.len() >= 20);
    for s in &registry.syntax.entries {
        let checked = check_source(&format!("{}.reach", s.name()), s.example, &MemoryLoader::new());
        assert!(
            checked.diagnostics.is_empty() && checked.spec.is_some(),
            "the example of `reach help {}` does not check clean:\n{}",
            s.name(),
            reach::diag::render_human(&checked.sources, &checked.diagnostics, reach::diag::ColorMode::Never)
        );
    }
}

/// The checker accepts exactly the fields `reach help ITEM` lists: a field
/// of the list is accepted, any other is refused naming the list.
#[test]
fn the_checker_accepts_the_fields_help_lists() {
    use reach::registry::{Registry, SyntaxKind};
    for s in Registry::get()
        .syntax
        .entries
        .iter()
        .filter(|s| s.kind == SyntaxKind::Item)
    {
        let fields = s.field_names();
        if fields.is_empty() || s.name() == "env" {
            continue;
        }
        // the body of the item itself, not of a `use … {…}` before it
        let at = s
            .example
            .find(&format!("{} ", s.name()))
            .expect("the example holds the item");
        let brace = at + s.example[at..].find('{').expect("the item has a body");
        let bad = format!(
            "{}{{\n  not_a_field: 1\n{}",
            &s.example[..brace],
            &s.example[brace + 1..]
        );
        let checked = check_source("bad.reach", &bad, &MemoryLoader::new());
        let unknown = checked
            .diagnostics
            .iter()
            .find(|d| d.code == "E0214")
            .unwrap_or_else(|| panic!("{}: no E0214 for `not_a_field`", s.name()));
        let help = unknown.help.clone().unwrap_or_default();
        for field in &fields {
            assert!(
                help.contains(&format!("`{field}`")),
                "{}: the checker's fields `{help}` lack `{field}`",
                s.name()
            );
        }
        assert_eq!(help.matches('`').count(), 2 * fields.len(), "{}: {help}", s.name());
    }
}

const MAZES: &str = r#"
maze corridor {
  map: """
    #####
    #S.G#
    #####
  """
}
maze unused {
  size: (4, 4)
  wall (0, 2) -> (3, 2)
}
"#;

#[test]
fn relative_imports_resolve_against_the_importing_file_and_ids_are_qualified() {
    let mut loader = MemoryLoader::new();
    loader.insert("lab/worlds/mazes.reach", MAZES);
    let main = r#"
use "./worlds/mazes.reach"
env e = grid_maze(corridor)
agent a { policy: dqn }
experiment x { env: e, agents: [a], budget: 10 steps }
"#;
    let checked = check_source("lab/main.reach", main, &loader);
    assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
    let spec = checked.spec.clone().expect("no errors");
    // What the root can name is in the spec, under qualified ids.
    assert_eq!(
        spec.mazes.keys().collect::<Vec<_>>(),
        ["worlds/mazes.reach::corridor", "worlds/mazes.reach::unused"]
    );
    assert_eq!(checked.names["corridor"], "worlds/mazes.reach::corridor");
    assert_eq!(checked.names["e"], "e");
    assert_eq!(
        spec.envs["e"].kind.params["world"],
        Value::Ref("worlds/mazes.reach::corridor".into())
    );
    assert_eq!(spec.experiments["x"].seeds, vec![0]);
    assert_eq!(spec.experiments["x"].budget_steps, 10);
}

#[test]
fn lets_are_typed_at_their_use_and_defaults_are_filled() {
    let script = r#"
let eta = 0.1
let wide = [128, 128]
agent a {
  policy: dqn(hidden: wide)
  planner: rgl(eta_node: eta, eta_edge: 2 * eta)
}
"#;
    let checked = check_source("a.reach", script, &MemoryLoader::new());
    let spec = checked.spec.expect("checks");
    let agent = &spec.agents["a"];
    let planner = agent.planner.as_ref().expect("planner");
    assert_eq!(planner.params["eta_node"], Value::Float(0.1));
    assert_eq!(planner.params["eta_edge"], Value::Float(0.2));
    assert_eq!(planner.params["reach_steps"], Value::Int(50), "defaults are filled in");
    let policy = agent.policy.as_ref().expect("policy");
    assert_eq!(
        policy.params["hidden"],
        Value::List(vec![Value::Int(128), Value::Int(128)])
    );
    match &policy.params["her"] {
        Value::Call(c) => assert_eq!((c.name.as_str(), &c.params["k"]), ("future", &Value::Int(4))),
        other => panic!("her default is future(4), found {other:?}"),
    }
}

#[test]
fn the_same_script_compiles_to_the_same_bytes() {
    let a = check_path(Path::new("experiments/road_grid.reach"), &DiskLoader).expect("readable");
    let b = check_path(Path::new("experiments/road_grid.reach"), &DiskLoader).expect("readable");
    let (a, b) = (a.spec.expect("ok"), b.spec.expect("ok"));
    assert_eq!(a.to_ron().expect("ron"), b.to_ron().expect("ron"));
}

#[test]
fn the_readme_tour_checks() {
    let readme = std::fs::read_to_string("README.md").expect("README.md");
    let mut loader = MemoryLoader::new();
    loader.insert("my_mazes.reach", "maze mine { size: (3, 3) }\n");
    loader.insert(
        "lib.reach",
        "maze zigzag { size: (3, 3) }\nmaze comb { size: (4, 4) }\nmaze unused { size: (2, 2) }\n",
    );
    let blocks: Vec<&str> = readme
        .split("```reach")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .collect();
    assert!(blocks.len() >= 2, "the README shows reach code");
    for block in blocks {
        let checked = check_source("README.md", block, &loader);
        let rendered = reach::diag::render_human(&checked.sources, &checked.diagnostics, reach::diag::ColorMode::Never);
        assert!(
            checked.spec.is_some(),
            "a README example does not check:\n{rendered}\n{block}"
        );
    }
}

#[test]
fn deep_formulas_round_trip_and_too_deep_ones_are_refused() {
    let sum = |n: usize| format!("rewards r {{ each step: {} }}\n", vec!["goal_distance"; n].join(" + "));
    let spec = check_source("deep.reach", &sum(250), &MemoryLoader::new())
        .spec
        .expect("250 deep checks");
    let ron = spec.to_ron().expect("serialises past ron's default depth");
    assert_eq!(Spec::from_ron(&ron).expect("reads back"), spec);
    let checked = check_source("deep.reach", &sum(300), &MemoryLoader::new());
    let codes: Vec<&str> = checked.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E0410"]);
}

#[test]
fn a_target_no_episode_can_reach_is_a_warning_naming_it() {
    // d is reached only by a one-way road out of it: from the start a, it cannot be reached
    let script = r#"
road downtown {
  node a (0, 0)
  node b (100, 0)
  node c (100, 80)
  node d (0, 80)
  a <-> b
  b <-> c
  d -> a
  targets: [c, d]
  start: a
}
"#;
    let checked = check_source("a.reach", script, &MemoryLoader::new());
    assert!(checked.spec.is_some(), "a warning does not stop the script");
    let warnings: Vec<_> = checked.diagnostics.iter().filter(|d| !d.is_error()).collect();
    assert_eq!(warnings.len(), 1, "{:?}", checked.diagnostics);
    assert_eq!(warnings[0].code, "W0701");
    assert!(
        warnings[0].message.contains("target `d`") && warnings[0].message.contains("the start `a`"),
        "{}",
        warnings[0].message
    );
    // with random starts the warning names a node an episode may start on
    let random = script.replace("  start: a\n", "");
    let checked = check_source("a.reach", &random, &MemoryLoader::new());
    let w: Vec<_> = checked.diagnostics.iter().filter(|d| !d.is_error()).collect();
    assert_eq!(w.len(), 1, "{:?}", checked.diagnostics);
    assert!(
        w[0].message.contains("target `d`") && w[0].message.contains("may start"),
        "{}",
        w[0].message
    );
    // made two-way, the road reaches every target: no warning
    let fixed = script.replace("d -> a", "d <-> a");
    let checked = check_source("a.reach", &fixed, &MemoryLoader::new());
    assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
    // a target under the fixed start is collected only by coming back to it
    let one_way = "road r {\n  node a (0, 0)\n  node b (1, 0)\n  a -> b\n  targets: [a, b]\n  start: a\n}\n";
    let checked = check_source("a.reach", one_way, &MemoryLoader::new());
    let w: Vec<_> = checked.diagnostics.iter().filter(|d| !d.is_error()).collect();
    assert_eq!(w.len(), 1, "{:?}", checked.diagnostics);
    assert!(w[0].message.contains("target `a`"), "{}", w[0].message);
}

#[test]
fn exact_ordering_on_many_random_targets_is_a_warning_and_on_few_is_fine() {
    let script = |size: u32| {
        format!(
            "road city = grid({size}, {size}) {{ targets: random(p: 0.1) }}\n\
             env e = road_env(city) {{ observation: direction }}\n\
             rewards delivered {{ on reach target: +1 }}\n\
             agent courier {{\n  navigator: ppo(input: state)\n  order: exact\n}}\n\
             experiment x {{\n  env: e\n  rewards: delivered\n  agents: [courier]\n  budget: 1000 steps\n}}\n"
        )
    };
    // 100 nodes at p 0.1: 10 ± 3 targets, more than 15 within reach
    let checked = check_source("a.reach", &script(10), &MemoryLoader::new());
    assert!(checked.spec.is_some(), "a warning does not stop the script");
    let w: Vec<_> = checked.diagnostics.iter().filter(|d| !d.is_error()).collect();
    assert_eq!(w.len(), 1, "{:?}", checked.diagnostics);
    assert_eq!(w[0].code, "W0601");
    // the paper's 5 x 5 city: 2.5 ± 1.5 targets
    let checked = check_source("a.reach", &script(5), &MemoryLoader::new());
    assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
}

#[test]
fn a_planner_on_a_policy_never_trained_is_a_warning() {
    let script = |stages: &str| {
        format!(
            "use std::mazes::{{four_rooms}}\n\
             env grid = grid_maze(four_rooms) {{ start: from_map  goals: uniform_free }}\n\
             env field = playground(10, 10) {{ motion: grid }}\n\
             agent a {{\n  policy: {stages}\n  planner: rgl\n}}\n\
             experiment x {{ env: grid  agents: [a]  budget: 1000 steps }}\n"
        )
    };
    let warnings = |text: &str| -> Vec<(&'static str, String)> {
        let checked = check_source("a.reach", text, &MemoryLoader::new());
        assert!(checked.spec.is_some(), "{:?}", checked.diagnostics);
        checked
            .diagnostics
            .iter()
            .map(|d| (d.code, d.message.clone()))
            .collect()
    };
    let w = warnings(&script("dqn"));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].0, "W0505");
    assert!(w[0].1.contains("agent `a`"), "{}", w[0].1);
    // pretrained, loaded, or a policy with nothing to learn: no warning
    assert!(warnings(&script("dqn\n  pretrain: 10 episodes in field")).is_empty());
    assert!(warnings(&script("dqn\n  load: \"ckpt/a\"")).is_empty());
    assert!(warnings(&script("random")).is_empty());
    // a flat agent that freezes a policy it never trains
    // a planner agent that asks not to freeze: its planner freezes it anyway
    let w = warnings(&script("dqn\n  pretrain: 10 episodes in field\n  freeze: false"));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].0, "W0506");
    assert!(warnings(&script("dqn\n  pretrain: 10 episodes in field\n  freeze: true")).is_empty());
    let frozen = script("dqn\n  freeze: true").replace("  planner: rgl\n", "");
    let w = warnings(&frozen);
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].0, "W0505");
    assert!(w[0].1.contains("freezes a policy that is never trained"), "{}", w[0].1);
    let trained = script("dqn\n  pretrain: 10 episodes in field\n  freeze: true").replace("  planner: rgl\n", "");
    assert!(warnings(&trained).is_empty());
}

/// Five mistakes of different kinds and phases — a syntax error in one item,
/// a range, an unknown parameter, a wrong type and an unknown name in the
/// others — are reported together; a scanner fault (an unbalanced bracket)
/// is reported alone, as the README says.
#[test]
fn five_mistakes_of_different_phases_give_five_errors() {
    let five = r#"
use std::mazes::{four_rooms}

env grid = grid_maze(four_rooms) { max_steps: 0 }

rewards r {
  each step: -1 +
}

agent a {
  policy: dqn(hiden: [64], lr: 1e-3)
}

agent b {
  policy: sac(gamma: "high")
}

experiment e {
  env: gridd
  agents: [a, b]
  budget: 1_000 steps
}
"#;
    let checked = check_source("five.reach", five, &MemoryLoader::new());
    let mut codes: Vec<&str> = checked.diagnostics.iter().map(|d| d.code).collect();
    codes.sort_unstable();
    assert_eq!(codes, ["E0001", "E0201", "E0203", "E0204", "E0206"]);
    let scan = five.replace("[64], lr", "[64, lr");
    let checked = check_source("scan.reach", &scan, &MemoryLoader::new());
    let codes: Vec<&str> = checked.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E0004"]);
    let readme = std::fs::read_to_string("README.md").expect("README.md");
    assert!(readme.contains("A file with five mistakes reports five,\nwhichever phase finds them"));
    assert!(readme.contains("which is reported alone"));
}
