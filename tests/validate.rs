//! Nothing runs silently wrong (issue 16, items 5–8 and two small ones):
//!
//! * `tests/specs/*.ron`: hand-corrupted specs. Each is checked in-process
//!   as `reach check` / `reach run` check a `spec.ron`, must be refused, and
//!   its located diagnostics are snapshotted in `tests/snapshots/specs/`.
//! * `tests/checkpoints/*.safetensors` + `.ron`: corrupted checkpoints. Each
//!   is loaded by a one-step job in-process, must fail that job, and the
//!   job's diagnostic is snapshotted in `tests/snapshots/checkpoints/`
//!   (`good` and `legacy_v1` must load).
//! * allocation that fails one job only, the cost model's warnings,
//!   evaluation progress, `:load` of a device, piped REPL input.
//!
//! Regenerate snapshots with `INSTA_UPDATE=always cargo test --test validate`
//! and review every changed one by reading it.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;

use reach::check::{check_source, check_spec_path, check_spec_text, resources, Limits, MemoryLoader};
use reach::diag::{render_human, ColorMode, Diagnostic};
use reach::run::{Event, JobId, RunOptions, Sink};
use reach::span::SourceMap;

fn snapshot(folder: &str, name: &str, description: &str, value: &str) {
    insta::with_settings!({
        snapshot_path => folder,
        prepend_module_to_snapshot => false,
        description => description,
        omit_expression => true,
    }, {
        insta::assert_snapshot!(name, value);
    });
}

fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list `{dir}`: {e}"))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
}

fn stem(p: &Path) -> String {
    p.file_stem().and_then(|s| s.to_str()).expect("UTF-8 name").to_string()
}

fn checked(name: &str, text: &str) -> reach::check::Checked {
    let mut loader = MemoryLoader::new();
    loader.insert(name, text);
    check_source(name, text, &loader)
}

#[test]
fn every_corrupted_spec_is_refused_with_a_located_error() {
    let specs = files("tests/specs", "ron");
    let (mut tried, mut refused, mut silent) = (0, 0, Vec::new());
    for path in &specs {
        tried += 1;
        let checked = check_spec_path(path, &reach::check::DiskLoader).expect("readable");
        let errors: Vec<&Diagnostic> = checked.diagnostics.iter().filter(|d| d.is_error()).collect();
        if checked.spec.is_some() || errors.is_empty() {
            silent.push(stem(path));
            continue;
        }
        refused += 1;
        assert!(
            errors.iter().all(|d| d.primary_span().is_some()),
            "{}: every error points into the RON",
            path.display()
        );
        let text = render_human(&checked.sources, &checked.diagnostics, ColorMode::Never);
        snapshot("snapshots/specs", &stem(path), &path.display().to_string(), &text);
    }
    eprintln!(
        "spec corpus: {tried} tried, {refused} refused, {} run silently",
        silent.len()
    );
    assert!(tried >= 30, "the corpus holds {tried} specs");
    assert_eq!(silent, Vec::<String>::new(), "specs that would run");
    assert_eq!(tried, refused);
}

#[test]
fn every_good_spec_and_experiment_validates_clean_through_ron() {
    let mut scripts = files("tests/good", "reach");
    scripts.extend(files("experiments", "reach"));
    for path in scripts {
        let checked = reach::check::check_path(&path, &reach::check::DiskLoader).expect("readable");
        let Some(spec) = checked.spec else {
            panic!("{} does not check", path.display());
        };
        let ron = spec.to_ron().expect("RON");
        let again = check_spec_text("spec.ron", &ron);
        let text = render_human(&again.sources, &again.diagnostics, ColorMode::Never);
        assert!(again.diagnostics.is_empty(), "{}:\n{text}", path.display());
        assert_eq!(again.spec.as_ref(), Some(&spec), "{}", path.display());
    }
}

#[test]
fn check_compile_and_run_take_a_spec_ron_and_run_refuses_a_bad_one() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("validate-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    let reach = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_reach"))
            .args(args)
            .current_dir(&dir)
            .output()
            .expect("reach runs")
    };
    std::fs::write(dir.join("tiny.reach"), TINY).expect("script");
    let out = reach(&["compile", "tiny.reach"]);
    assert!(out.status.success());
    std::fs::write(dir.join("spec.ron"), &out.stdout).expect("spec");
    let check = reach(&["check", "spec.ron"]);
    assert_eq!(
        check.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let compile = reach(&["compile", "spec.ron"]);
    assert_eq!(compile.stdout, out.stdout, "a spec compiles to itself");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for case in ["lr_negative", "budget_steps_0", "unknown_field_in_experiment"] {
        let bad = root.join("tests/specs").join(format!("{case}.ron"));
        let out_dir = dir.join(format!("out-{case}"));
        let run = reach(&[
            "run",
            bad.to_str().expect("path"),
            "--out",
            out_dir.to_str().expect("path"),
            "-q",
        ]);
        assert_eq!(run.status.code(), Some(1), "{case}");
        assert!(!out_dir.exists(), "{case}: nothing was run");
        assert!(
            String::from_utf8_lossy(&run.stderr).contains(".ron:"),
            "{case}: located"
        );
    }
}

const TINY: &str = r#"
env field = playground(4, 4) {
  motion: grid
  max_steps: 10
}
agent a {
  policy: dqn(hidden: [4], batch: 8, buffer: 100, input: tilo)
}
experiment e {
  env: field
  agents: [a]
  seeds: [0]
  budget: 1 steps
}
"#;

#[test]
fn every_corrupted_checkpoint_fails_its_job_with_a_coded_error() {
    let checked = checked("tiny.reach", TINY);
    let base = checked.spec.clone().expect("checks");
    let mut stems: Vec<String> = files("tests/checkpoints", "ron")
        .iter()
        .chain(files("tests/checkpoints", "safetensors").iter())
        .map(|p| stem(p))
        .collect();
    stems.sort();
    stems.dedup();
    let opts = RunOptions {
        jobs: 1,
        ..RunOptions::new("tests/checkpoints")
    };
    let (mut tried, mut refused, mut loaded) = (0, 0, Vec::new());
    for case in &stems {
        let mut spec = base.clone();
        spec.agents.get_mut("a").expect("agent").load = Some(case.clone());
        let report = reach::run::run(&spec, "e", &opts).expect("the run starts");
        if case == "good" || case == "legacy_v1" {
            assert!(report.errors.is_empty(), "{case} loads: {:?}", report.errors);
            continue;
        }
        tried += 1;
        if report.errors.is_empty() {
            loaded.push(case.clone());
            continue;
        }
        refused += 1;
        assert_eq!(report.errors.len(), 1, "{case}");
        assert!(
            report.errors[0].code.starts_with("E11"),
            "{case}: {:?}",
            report.errors[0]
        );
        let text = render_human(&checked.sources, &report.errors, ColorMode::Never);
        snapshot(
            "snapshots/checkpoints",
            case,
            &format!("tests/checkpoints/{case}"),
            &text,
        );
    }
    eprintln!(
        "checkpoint corpus: {tried} tried, {refused} refused, {} loaded silently",
        loaded.len()
    );
    assert!(tried >= 20, "the corpus holds {tried} corrupted checkpoints");
    assert_eq!(loaded, Vec::<String>::new(), "corrupted checkpoints that loaded");
}

#[test]
fn a_job_that_cannot_allocate_fails_alone_and_the_others_write_results() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("validate-alloc");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    std::fs::write(dir.join("two.reach"), TWO).expect("script");
    // 6 GB of address space: the huge replay buffer (53 GiB) cannot be had
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 6000000 && exec '{}' run two.reach --out out -q --no-plots",
            env!("CARGO_BIN_EXE_reach")
        ))
        .current_dir(&dir)
        .output()
        .expect("sh runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "exit 1, not an abort: {stderr}");
    assert!(
        stderr.contains("error[E1008]") && stderr.contains("agent `huge` seed 0"),
        "{stderr}"
    );
    assert!(stderr.contains("warning[W1002]"), "warned at check time: {stderr}");
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).expect("metrics written");
    assert!(metrics.contains(",small,0,"), "{metrics}");
}

const TWO: &str = r#"
env field = playground(4, 4) {
  motion: grid
  max_steps: 10
}
agent small {
  policy: dqn(hidden: [4], batch: 8, buffer: 100, input: tilo)
}
agent huge {
  policy: dqn(hidden: [4], batch: 8, input: tilo, buffer: 1_000_000_000)
}
experiment e {
  env: field
  agents: [small, huge]
  seeds: [0]
  budget: 50 steps
  every 25 steps: evaluate accuracy(goals: 3)
}
"#;

/// The warnings of `script` with the default limits, as codes and messages.
fn warnings(script: &str) -> Vec<(String, String)> {
    let checked = checked("w.reach", script);
    let spec = checked.spec.expect("checks");
    resources(&spec, &Limits::default())
        .into_iter()
        .map(|d| (d.code.to_string(), d.message))
        .collect()
}

fn script(agent: &str, experiment: &str) -> String {
    format!(
        "env field = playground(4, 4) {{\n  motion: grid\n  max_steps: 10\n}}\nagent a {{\n  policy: {agent}\n}}\nexperiment e {{\n  env: field\n  agents: [a]\n{experiment}\n}}\n"
    )
}

#[test]
fn the_checker_warns_about_run_time_bombs_with_estimates() {
    let plain = script(
        "dqn(input: tilo)",
        "  seeds: [0]\n  budget: 1000 steps\n  every 100 steps: evaluate accuracy",
    );
    assert_eq!(warnings(&plain), vec![], "a normal experiment has no warning");
    let memory = warnings(&script("dqn(buffer: 1_000_000_000)", "  budget: 1000 steps"));
    assert!(
        memory.iter().any(|(c, m)| c == "W1002" && m.contains("GiB")),
        "{memory:?}"
    );
    let goals = warnings(&script(
        "dqn",
        "  budget: 1000 steps\n  every 100 steps: evaluate accuracy(goals: 1_000_000_000)",
    ));
    assert!(
        goals
            .iter()
            .any(|(c, m)| c == "W1003" && m.contains("1000000000 goals")),
        "{goals:?}"
    );
    let hidden = warnings(&script("dqn(hidden: [100000])", "  budget: 1000 steps"));
    assert!(
        hidden.iter().any(|(c, m)| c == "W1003" && m.contains("env step")),
        "{hidden:?}"
    );
    let budget = warnings(&script("dqn", "  budget: 1_000_000_000_000_000_000 steps"));
    assert!(
        budget.iter().any(|(c, m)| c == "W1003" && m.contains("trains for")),
        "{budget:?}"
    );
    // a layer wide on both sides runs near the machine's FLOP rate: 10 M steps of a
    // 256-256 PPO with 50 epochs is hours (the thin-product rate said 56 h)
    let wide = warnings(&script(
        "ppo(hidden: [256, 256], n_steps: 500, epochs: 50)",
        "  budget: 10_000_000 steps",
    ));
    assert!(
        !wide.iter().any(|(c, m)| c == "W1003" && m.contains("trains for")),
        "{wide:?}"
    );
    let seeds = warnings(&script("dqn", "  seeds: 0..100000\n  budget: 1000 steps"));
    assert!(
        seeds.iter().any(|(c, m)| c == "W1003" && m.contains("100000 jobs")),
        "{seeds:?}"
    );
    // a limit raised by the flag silences the memory warning
    let checked = checked("w.reach", &script("dqn(buffer: 1_000_000_000)", "  budget: 1000 steps"));
    let spec = checked.spec.expect("checks");
    let raised = resources(&spec, &Limits { memory: 1 << 40 });
    assert!(raised.iter().all(|d| d.code != "W1002"), "{raised:?}");
}

#[test]
fn batch_above_buffer_is_a_check_time_error() {
    let checked = checked("b.reach", &script("dqn(batch: 64, buffer: 32)", "  budget: 10 steps"));
    assert!(checked.spec.is_none());
    let text = render_human(&checked.sources, &checked.diagnostics, ColorMode::Never);
    assert!(
        text.contains("error[E0204]") && text.contains("`batch` at most `buffer`"),
        "{text}"
    );
    assert!(text.contains("b.reach:6:15"), "located at the argument: {text}");
}

/// Every `Evaluating` event, as (metric, done, total, unit).
#[derive(Default)]
struct Evaluations(Mutex<Vec<(String, u64, u64, String)>>);

impl Sink for Evaluations {
    fn event(&self, _: &JobId<'_>, event: &Event<'_>) {
        if let Event::Evaluating {
            metric,
            done,
            total,
            unit,
            ..
        } = event
        {
            if let Ok(mut seen) = self.0.lock() {
                seen.push((metric.to_string(), *done, *total, unit.to_string()));
            }
        }
    }
}

#[test]
fn an_evaluation_reports_its_progress_goal_by_goal() {
    let checked = checked(
        "p.reach",
        &script(
            "dqn(hidden: [4], batch: 8, buffer: 100, input: tilo)",
            "  seeds: [0]\n  budget: 10 steps\n  every 10 steps: evaluate accuracy(goals: 7)",
        ),
    );
    let spec = checked.spec.expect("checks");
    let sink = Evaluations::default();
    let opts = RunOptions {
        jobs: 1,
        ..RunOptions::new(".")
    };
    let report = reach::run::run_with(&spec, "e", &opts, &sink).expect("runs");
    assert!(report.errors.is_empty());
    let seen = sink.0.into_inner().expect("events");
    // evaluations at steps 0 and 10, seven goals each
    let expected: Vec<(String, u64, u64, String)> = (0..2)
        .flat_map(|_| (1..=7).map(|k| ("accuracy".to_string(), k, 7, "goals".to_string())))
        .collect();
    assert_eq!(seen, expected);
}

#[test]
fn load_of_a_device_or_a_huge_file_fails_fast() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("validate-load");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    let huge = dir.join("huge.reach");
    let file = std::fs::File::create(&huge).expect("file");
    file.set_len(reach::check::MAX_SOURCE_BYTES + 1).expect("sparse file");
    let mut session = reach::repl::Session::new(reach::repl::Config::default());
    let started = std::time::Instant::now();
    for (path, why) in [
        ("/dev/zero", "not a regular file"),
        (huge.to_str().expect("path"), "larger than"),
    ] {
        let reply = session.eval(&format!(":load {path}"));
        assert!(reply.failed, "{path}");
        assert!(
            reply.text.contains("error[E0801]") && reply.text.contains(why),
            "{}",
            reply.text
        );
    }
    assert!(started.elapsed().as_secs() < 5, "refused without reading");
    let checked = reach::check::check_path(Path::new("/dev/zero"), &reach::check::DiskLoader);
    assert!(checked.is_err(), "`reach check /dev/zero` refuses too");
}

#[test]
fn piped_input_with_an_open_bracket_at_the_end_is_an_error() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_reach"))
        .arg("repl")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("reach repl starts");
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        stdin
            .write_all(b"let x = 3\nmaze m {\n  map: \"\"\"\n  S.G\n  \"\"\"\n")
            .expect("input");
    }
    let out = child.wait_with_output().expect("exits");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("error[E0004]: unclosed `{`"), "{stdout}");
    assert!(stdout.contains("<repl:2>:1:8"), "located: {stdout}");
    // a complete input piped in still exits 0
    let ok = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "printf 'let x = 3\\n' | '{}' repl",
            env!("CARGO_BIN_EXE_reach")
        ))
        .output()
        .expect("sh runs");
    assert_eq!(ok.status.code(), Some(0), "{}", String::from_utf8_lossy(&ok.stdout));
    let _ = SourceMap::default();
}
