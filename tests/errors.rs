//! One error path: faults outside the checker (a job's checkpoint, an item
//! `reach render` cannot find, a REPL command) are diagnostics with codes,
//! printed as one JSON object under `--message-format json` and as
//! `error[E…]: …` otherwise. Snapshots of both.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn reach(dir: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_reach"));
    command.current_dir(dir);
    command
}

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("errors").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// The one JSON diagnostic of `text`, which has no place in a script;
/// fails on any other line.
fn one_json_diagnostic(text: &str) -> serde_json::Value {
    let value = one_json_line(text);
    assert!(
        value["labels"].as_array().is_some_and(Vec::is_empty),
        "no place in a script: {value}"
    );
    value
}

/// The one JSON error of `text`; fails on any other line.
fn one_json_line(text: &str) -> serde_json::Value {
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one JSON line expected:\n{text}");
    let value: serde_json::Value = serde_json::from_str(lines[0]).expect("a JSON object");
    assert_eq!(value["severity"], "error", "{value}");
    value
}

fn pretty(value: &serde_json::Value) -> String {
    serde_json::to_string_pretty(value).expect("JSON")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const BAD_CHECKPOINT: &str = r#"
env field = playground(4, 4) {
  motion: grid
  max_steps: 10
}
agent loaded {
  policy: dqn(batch: 16, input: tilo)
  load: "weights.safetensors"
}
experiment again {
  env: field
  agents: [loaded]
  seeds: [0]
  budget: 10 steps
}
"#;

#[test]
fn a_bad_checkpoint_is_one_json_diagnostic() {
    let dir = scratch("checkpoint");
    std::fs::write(dir.join("bad.reach"), BAD_CHECKPOINT).expect("script");
    std::fs::write(dir.join("weights.ron"), "not a header").expect("header");
    let run = |format: &str| {
        reach(&dir)
            .args(["run", "bad.reach", "-q", "--message-format", format])
            .output()
            .expect("reach runs")
    };
    let out = run("json");
    assert_eq!(out.status.code(), Some(1), "a failed job exits 1: {}", stderr(&out));
    let value = one_json_line(&stderr(&out));
    assert_eq!(value["code"], "E1101", "{value}");
    // the job's fault points at its agent's line in the script
    assert_eq!(
        (&value["file"], &value["line"], &value["column"]),
        (&"bad.reach".into(), &6.into(), &7.into()),
        "{value}"
    );
    insta::assert_snapshot!("bad_checkpoint_json", pretty(&value));

    let out = run("human");
    assert_eq!(out.status.code(), Some(1));
    insta::assert_snapshot!("bad_checkpoint_human", stderr(&out));
}

const MAZES: &str = r#"maze two_rooms {
  map: """
    #######
    #S.#.G#
    #.....#
    #######
  """
}
"#;

#[test]
fn an_unknown_render_item_is_one_json_diagnostic() {
    let dir = scratch("render");
    std::fs::write(dir.join("mazes.reach"), MAZES).expect("script");
    let render = |format: &str| {
        reach(&dir)
            .args([
                "render",
                "mazes.reach",
                "two_room",
                "--ascii",
                "--message-format",
                format,
            ])
            .output()
            .expect("reach runs")
    };
    let out = render("json");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    let value = one_json_diagnostic(&stderr(&out));
    assert_eq!(value["code"], "E0810", "{value}");
    assert_eq!(value["help"], "did you mean `two_rooms`?", "{value}");
    insta::assert_snapshot!("unknown_render_item_json", pretty(&value));

    let out = render("human");
    assert_eq!(out.status.code(), Some(2));
    insta::assert_snapshot!("unknown_render_item_human", stderr(&out));
}

#[test]
fn a_repl_error_is_one_json_diagnostic() {
    let dir = scratch("repl");
    std::fs::write(dir.join("typo.txt"), ":trian coin\n").expect("transcript");
    let repl = |format: &str| {
        reach(&dir)
            .args(["repl", "--script", "typo.txt", "--message-format", format])
            .output()
            .expect("reach runs")
    };
    let out = repl("json");
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let transcript = String::from_utf8_lossy(&out.stdout);
    let replies: String = transcript
        .lines()
        .filter(|l| !l.starts_with("reach>"))
        .map(|l| format!("{l}\n"))
        .collect();
    let value = one_json_diagnostic(&replies);
    assert_eq!(value["code"], "E1201", "{value}");
    assert_eq!(value["help"], "did you mean `:train`?", "{value}");
    insta::assert_snapshot!("repl_error_json", pretty(&value));

    let out = repl("human");
    insta::assert_snapshot!("repl_error_human", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn cli_faults_are_diagnostics_too() {
    let dir = scratch("cli");
    // a script that cannot be read
    let out = reach(&dir)
        .args(["check", "missing.reach", "--message-format", "json"])
        .output()
        .expect("reach runs");
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(one_json_diagnostic(&stderr(&out))["code"], "E0801");
    // an unknown component
    let out = reach(&dir)
        .args(["help", "rgll", "--message-format", "json"])
        .output()
        .expect("reach runs");
    assert_eq!(out.status.code(), Some(2));
    let value = one_json_diagnostic(&stderr(&out));
    assert_eq!(
        (&value["code"], &value["help"]),
        (&"E0807".into(), &"did you mean `rgl`?".into())
    );
    // an experiment the script lacks, in the human format
    std::fs::write(dir.join("bad.reach"), BAD_CHECKPOINT).expect("script");
    let out = reach(&dir)
        .args(["run", "bad.reach", "nosuch"])
        .output()
        .expect("reach runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).starts_with("error[E0804]: `bad.reach` has no experiment `nosuch`; it has: again"),
        "{}",
        stderr(&out)
    );
}
